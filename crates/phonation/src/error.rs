//! The one error type of the phonation crate.
//!
//! Case-file errors name the field (its dotted path in the TOML file), the value
//! found and what is allowed, so a message is actionable without the source.

use thiserror::Error;
use voxrs_fem::FemError;

/// Errors of geometry, meshing and case handling.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PhonationError {
    /// A case-file field is missing, of the wrong type or out of range.
    #[error("case field '{field}': {problem} (got {value}; allowed: {allowed})")]
    Field {
        /// Dotted path of the field, e.g. `geometry.fold.glottal_gap_mm`.
        field: String,
        /// What is wrong.
        problem: String,
        /// The value found, as written (or `nothing` when missing).
        value: String,
        /// What would be accepted.
        allowed: String,
    },
    /// A case file that is not valid TOML or does not match the format.
    #[error("case file {path}: {message}")]
    Parse { path: String, message: String },
    /// A file that could not be read.
    #[error("cannot read {path}: {message}")]
    Io { path: String, message: String },
    /// A geometry that cannot be built from valid-looking parameters.
    #[error("geometry: {0}")]
    Geometry(String),
    /// An error of the finite-element core.
    #[error(transparent)]
    Fem(#[from] FemError),
}

impl PhonationError {
    /// A field error.
    pub fn field(
        field: impl Into<String>,
        problem: impl Into<String>,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        PhonationError::Field {
            field: field.into(),
            problem: problem.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Result alias of the phonation crate.
pub type Result<T> = std::result::Result<T, PhonationError>;
