//! The error type of the flow crate.
//!
//! Wraps the finite-element core's [`FemError`] and adds the failures that only a
//! flow solver can have (bad air data, an invalid boundary condition, a mesh motion
//! that would invert a cell), each naming the field, the value and what is allowed.

use thiserror::Error;
use voxrs_fem::FemError;

/// Errors of the flow solver.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FlowError {
    /// An error of the finite-element core (mesh, assembly, linear solver, Newton).
    #[error(transparent)]
    Fem(#[from] FemError),
    /// A parameter out of its allowed range; names the field, the value and the range.
    #[error("invalid flow parameter `{field}` = {value}: {allowed}")]
    InvalidParameter {
        field: &'static str,
        value: String,
        allowed: String,
    },
    /// A boundary condition that cannot be applied (unknown tag, conflicting data).
    #[error("invalid boundary condition: {0}")]
    InvalidBoundary(String),
    /// The mesh motion would make a cell too distorted (or inverted).
    #[error(
        "mesh motion rejected: cell {cell} would reach quality {quality:.3e} (min of area / reference area and corner Jacobian / area), below the limit {limit:.3e}; the mesh was left unchanged"
    )]
    MeshQuality {
        cell: usize,
        quality: f64,
        limit: f64,
    },
    /// A point outside the mesh was given to a probe.
    #[error("point ({x:.6e}, {y:.6e}) m lies outside the fluid mesh")]
    PointOutside { x: f64, y: f64 },
}

/// Result alias of the flow crate.
pub type Result<T> = std::result::Result<T, FlowError>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(FlowError::InvalidParameter {
            field,
            value: format!("{value}"),
            allowed: "must be finite and > 0".into(),
        })
    }
}
