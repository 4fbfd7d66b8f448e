//! The one error type of the finite-element core.
//!
//! Every variant names what is wrong and where (cell index, dof, iteration), so
//! that a message reaching a Python user is actionable on its own.

use thiserror::Error;

/// Errors raised by the finite-element core.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FemError {
    /// A mesh failed validation; the message names the entity (cell, edge, node) and its index.
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// A cell whose Jacobian is non-positive somewhere (inverted or degenerate).
    #[error(
        "invalid mesh: cell {cell} is {what} (Jacobian determinant {det:.3e} at corner {corner})"
    )]
    BadCell {
        cell: usize,
        what: &'static str,
        corner: usize,
        det: f64,
    },
    /// Input of the wrong size or out of range.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A sparse factorization failed (singular matrix, non positive-definite, out of memory).
    #[error("linear solver failed: {0}")]
    LinearSolver(String),
    /// Newton's method did not converge; carries the residual history.
    #[error("{}", newton_message(.reason, .history))]
    NewtonDiverged {
        reason: String,
        /// Residual norm at each iteration, starting with the initial residual.
        history: Vec<f64>,
    },
    /// An eigen solve did not converge.
    #[error("eigen solver failed: {0}")]
    Eigen(String),
    /// The computation stopped at a check of [`crate::interrupt::check`] because the user
    /// asked it to (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
    /// A checkpoint's data that cannot be read into this model (see
    /// [`crate::stateio`]); the message names the value and where.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
}

fn newton_message(reason: &str, history: &[f64]) -> String {
    let hist: Vec<String> = history.iter().map(|r| format!("{r:.3e}")).collect();
    format!(
        "Newton solver failed: {reason}; residual history [{}]",
        hist.join(", ")
    )
}

/// Result alias of the finite-element core.
pub type Result<T> = std::result::Result<T, FemError>;
