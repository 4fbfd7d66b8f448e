//! # voxrs-flow
//!
//! Airflow on moving 2D meshes: ALE Navier–Stokes with one pressure-based
//! continuity equation for both the compressible and the incompressible air,
//! pseudo-elastic mesh motion, and acoustic (Helmholtz) modal analysis.
//!
//! [`solver::FlowSolver`] is the entry point: a mesh, [`solver::FlowOptions`]
//! (model, air, dt, rho_inf, Newton) and [`bc::BoundaryCondition`]s; `step()` advances
//! one generalized-alpha step ([`time`]) with the stabilized kernel of [`ns`];
//! [`outputs`] reads fields, probes, flow rates; [`mesh_motion`] moves the fluid mesh.
//! Methods and measured verification: `docs/flow.md`.

pub mod acoustic;
pub mod air;
pub mod bc;
pub mod error;
pub mod mesh_motion;
pub mod ns;
pub mod outputs;
pub mod solver;
pub mod state;
pub mod time;
