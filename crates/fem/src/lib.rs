//! # voxrs-fem
//!
//! The finite-element core of voxrs: 2D meshes of mixed tri3/quad4 cells with
//! regions and tagged boundaries ([`mesh`]), quadrature ([`quadrature`]),
//! buffer-filling reference elements ([`element`]), dof maps ([`dofmap`]),
//! fixed-pattern parallel deterministic assembly ([`assembly`]), Dirichlet
//! conditions that keep the pattern ([`dirichlet`]), sparse LU/Cholesky over
//! faer with symbolic reuse ([`linsolve`]), Newton with line search
//! ([`newton`]) and a shift-invert Lanczos eigen solver ([`eigen`]).
//!
//! Units are SI throughout.

// Index loops mirror the index notation of the weak forms (i, j over shape
// functions, a, b over components); iterator rewrites would obscure them.
#![allow(clippy::needless_range_loop)]

pub mod assembly;
pub mod bench;
pub mod dirichlet;
pub mod dofmap;
pub mod eigen;
pub mod element;
pub mod envelope_lu;
pub mod error;
pub mod interrupt;
pub mod kernels;
pub mod krylov;
pub mod linsolve;
pub mod mesh;
pub mod newton;
pub mod quadrature;
pub mod sparse;
pub mod split_lu;
pub mod stateio;

pub use assembly::{Assembler, LocalSystem};
pub use dirichlet::DirichletBc;
pub use dofmap::DofMap;
pub use element::{BoundaryEdgeValues, CellValues, EdgeValues, ReferenceElement};
pub use envelope_lu::EnvelopeLu;
pub use error::{FemError, Result};
pub use linsolve::{FactorPrecision, LinearSolver, SolverKind, SparseCholesky, SparseLu};
pub use mesh::{BoundaryEdge, CellKind, EdgeKind, Mesh};
pub use newton::{Newton, NewtonOptions, NewtonReport, NonlinearSystem};
pub use sparse::{CscMatrix, SparsityPattern};
pub mod solid;
