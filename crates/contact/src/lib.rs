//! # voxrs-contact
//!
//! Frictional contact between deformable bodies (the two vocal folds), or between
//! a body and a rigid line, for the structural solvers of `voxrs-fem`. A
//! [`ContactPair`] of two tagged surfaces is a symmetric two-pass node-to-segment
//! formulation: normal contact by the augmented Lagrangian (penalty from the
//! materials and the mesh, Uzawa updates to a stated penetration tolerance),
//! regularized Coulomb friction with a stick/slip return mapping, and the exact
//! tangent of both by forward differentiation. It implements
//! [`voxrs_fem::solid::SolidContribution`], so the static and HHT-alpha solves take
//! it as one more contribution to their residual and tangent; the core knows nothing
//! of contact. [`geometry`] holds the projections, [`search`] the bucket grid,
//! [`egg`] the simulated electroglottogram. See `docs/contact.md`.

// Index loops over the six kernel unknowns mirror the index notation of the
// derivatives; iterator rewrites would obscure them.
#![allow(clippy::needless_range_loop)]

pub(crate) mod dual;
pub mod egg;
pub mod error;
pub mod geometry;
pub(crate) mod kernel;
pub mod pair;
pub mod search;

pub use egg::{egg_raw, egg_signal, gaussian_smooth};
pub use error::{ContactError, Result};
pub use geometry::{closest_point_on_segment, ContactSurface, Projection};
pub use kernel::ContactStatus;
pub use pair::{
    ContactOptions, ContactPair, ContactResults, ContactState, PassState, RigidLine, SurfaceResults,
};
pub use search::SegmentGrid;
