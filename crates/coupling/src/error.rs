//! Errors of the coupled simulation.

use thiserror::Error;
use voxrs_fem::FemError;
use voxrs_flow::error::FlowError;
use voxrs_phonation::PhonationError;

/// Why a coupled simulation could not be built or stepped.
#[derive(Debug, Error)]
pub enum CouplingError {
    /// A parameter outside its range.
    #[error("{field} = {value} is not allowed (must be {allowed})")]
    InvalidInput {
        field: String,
        value: String,
        allowed: String,
    },
    /// The fluid and solid interfaces do not fit together.
    #[error("interface: {0}")]
    Interface(String),
    /// A step failed; the simulation is left at the start of the step.
    #[error("coupled step from t = {t_s:.6e} s failed in the {phase}: {source}; the simulation is left at t = {t_s:.6e} s")]
    StepFailed {
        t_s: f64,
        phase: &'static str,
        #[source]
        source: Box<CouplingError>,
    },
    /// The implicit coupling did not converge.
    #[error("implicit coupling at t = {t_s:.6e} s: the interface residual {residual:.3e} (relative) is above {tolerance:.1e} after {iterations} sub-iterations")]
    NotConverged {
        t_s: f64,
        residual: f64,
        tolerance: f64,
        iterations: usize,
    },
    /// A checkpoint that could not be written or read, or that belongs to another
    /// case, other options or another model; the message names the file and what
    /// is wrong.
    #[error("checkpoint {path}: {problem}")]
    Checkpoint { path: String, problem: String },
    #[error(transparent)]
    Fem(#[from] FemError),
    #[error(transparent)]
    Flow(#[from] FlowError),
    #[error(transparent)]
    Phonation(#[from] PhonationError),
}

impl CouplingError {
    pub(crate) fn input(field: &str, value: impl std::fmt::Display, allowed: &str) -> Self {
        CouplingError::InvalidInput {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Result of the coupling crate.
pub type Result<T> = std::result::Result<T, CouplingError>;
