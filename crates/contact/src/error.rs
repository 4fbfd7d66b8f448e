//! The one error type of the contact crate.

use thiserror::Error;
use voxrs_fem::FemError;

/// Errors of contact pairs.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ContactError {
    /// A bad pair definition or option; the message names it, its value and what is allowed.
    #[error("invalid contact input: {0}")]
    InvalidInput(String),
    /// The augmented-Lagrangian updates did not bring the penetration under the tolerance.
    #[error("contact: {0}")]
    Augmentation(String),
    /// An error of the finite-element core (unknown tag, bad mesh).
    #[error(transparent)]
    Fem(#[from] FemError),
}

impl From<ContactError> for FemError {
    /// Contact errors travel through the solid solvers as core errors: bad input as
    /// `InvalidInput`, a failed augmentation as a non-converged nonlinear solve.
    fn from(e: ContactError) -> FemError {
        match e {
            ContactError::InvalidInput(m) => FemError::InvalidInput(format!("contact: {m}")),
            ContactError::Augmentation(m) => FemError::NewtonDiverged {
                reason: format!("contact: {m}"),
                history: vec![],
            },
            ContactError::Fem(e) => e,
        }
    }
}

/// Result alias of the contact crate.
pub type Result<T> = std::result::Result<T, ContactError>;
