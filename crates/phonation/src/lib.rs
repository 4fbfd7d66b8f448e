//! # voxrs-phonation
//!
//! The geometry of the phonation model: parametric M5 vocal folds with four
//! layers, the trachea and a vocal tract built from an area function, their
//! meshes with tagged boundaries and probe points, and the case-file format.

pub mod error;
pub mod fold_mesh;
pub mod geom;
pub mod m5;

pub use error::{PhonationError, Result};
pub mod airway_mesh;
pub mod area_function;
pub mod case;
pub mod modal;
pub mod model;
pub mod preadduction;
pub mod tube1d;
