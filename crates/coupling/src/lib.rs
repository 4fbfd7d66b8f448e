//! # voxrs-coupling
//!
//! The coupled fluid-structure-acoustic simulation: a [`FlowSolver`] and an
//! [`HhtIntegrator`] joined on a tagged interface ([`InterfaceMap`]), the fluid mesh
//! moved by a pseudo-elastic [`MeshMotion`], with the glottal closure of the paper
//! ([`GlottalClosure`]); the explicit staggered scheme of the paper and an implicit
//! option ([`Simulation`]); and the paper's phonation model built from a case file
//! ([`Phonation`]), which records the signals it reports, with checkpoints from
//! which a run continues bit for bit ([`checkpoint`]).
//!
//! [`FlowSolver`]: voxrs_flow::solver::FlowSolver
//! [`HhtIntegrator`]: voxrs_fem::solid::HhtIntegrator
//! [`MeshMotion`]: voxrs_flow::mesh_motion::MeshMotion

pub mod checkpoint;
pub mod closure;
pub mod error;
pub mod interface;
pub mod phonation;
pub mod simulation;

pub use checkpoint::{checkpoint_info, CheckpointInfo};
pub use closure::{ClosureOptions, ClosureState, GlottalClosure, Seal};
pub use error::{CouplingError, Result};
pub use interface::InterfaceMap;
pub use phonation::{History, Phonation, PhonationOptions};
pub use simulation::{
    Acceleration, CoupledReport, CouplingOptions, InterfacePredictor, Scheme, Simulation,
};
