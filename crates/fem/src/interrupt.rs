//! Cooperative interruption of long computations (Ctrl-C from Python or the CLI).
//!
//! The numeric crates know nothing of signals or Python. A caller that can observe a
//! user's interrupt (the binding watches Python's signal handlers while Rust works)
//! calls [`request`]; long loops (Newton iterations, Lanczos steps, mesh generation,
//! assembly of large systems, time steps) call [`check`], which then returns
//! [`FemError::Interrupted`] so that the computation unwinds through its ordinary
//! error path, leaving no partial state behind that a later call would trust. The flag
//! is global (one user, one process); the caller clears it before the next computation.
//!
//! Other crates (the flow solver's Newton loop, the phonation meshers) use the same
//! flag: `voxrs_fem::interrupt::check()?` once per iteration.

use crate::error::{FemError, Result};
use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every running computation to stop at its next [`check`].
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Withdraws a request (before starting a new computation).
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}

/// Whether an interrupt has been requested and not cleared.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(FemError::Interrupted)` if an interrupt has been requested, else `Ok(())`.
/// Cheap (one relaxed atomic load): call it once per iteration of a long loop.
pub fn check() -> Result<()> {
    if requested() {
        Err(FemError::Interrupted)
    } else {
        Ok(())
    }
}
