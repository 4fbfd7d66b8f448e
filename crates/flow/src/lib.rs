//! # voxrs-flow
//!
//! Airflow on moving 2D meshes: ALE Navier–Stokes with one pressure-based
//! continuity equation for both the compressible and the incompressible air,
//! pseudo-elastic mesh motion, and acoustic (Helmholtz) modal analysis.

pub mod air;
pub mod bc;
pub mod error;
pub mod mesh_motion;
pub mod ns;
pub mod outputs;
pub mod solver;
pub mod state;
pub mod time;
