//! Ctrl-C during Rust work.
//!
//! Python runs its signal handlers only when the interpreter gets control, so a long
//! Rust call would ignore Ctrl-C until it returns. [`interruptible`] runs the work on a
//! scoped thread (without the GIL) while the calling thread waits on it in slices of
//! 50 ms and runs Python's signal handlers between them. When a handler raises
//! (`KeyboardInterrupt` for Ctrl-C), it asks the numeric crates to stop
//! (`voxrs_fem::interrupt::request`), waits for the work to return at its next check
//! and re-raises the handler's exception; the work's own result is discarded.

use crate::errors::VoxrsError;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// Turns a panic payload into `voxrs.VoxrsError` (a bug, never expected).
pub fn panic_error(what: &str, p: Box<dyn std::any::Any + Send>) -> PyErr {
    let msg = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    VoxrsError::new_err(format!("internal error in {what}: {msg}"))
}

/// What a worker thread sends back: its result, or the payload of its panic.
type Outcome<R> = std::thread::Result<R>;

/// Waits one 50 ms slice for the worker's result, without the GIL: `Some` once the
/// worker has ended (its value, or the error of its panic or of a lost worker), `None`
/// on time-out. Gives the receiver back.
fn poll<R: Send>(
    py: Python<'_>,
    what: &str,
    rx: mpsc::Receiver<Outcome<R>>,
) -> (mpsc::Receiver<Outcome<R>>, Option<PyResult<R>>) {
    let (rx, got) = py.detach(move || {
        let got = rx.recv_timeout(Duration::from_millis(50));
        (rx, got)
    });
    let out = match got {
        Ok(Ok(r)) => Some(Ok(r)),
        Ok(Err(p)) => Some(Err(panic_error(what, p))),
        Err(mpsc::RecvTimeoutError::Disconnected) => Some(Err(VoxrsError::new_err(format!(
            "internal error in {what}: the worker ended without a result"
        )))),
        Err(mpsc::RecvTimeoutError::Timeout) => None,
    };
    (rx, out)
}

/// Runs `work` (`what` names it in the message of a panic) so that Ctrl-C stops it.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    what: &str,
    work: impl FnOnce() -> PyResult<T> + Send,
) -> PyResult<T> {
    begin(py)?;
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel();
        s.spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
            // The receiver is gone only if the caller stopped waiting, which it does not.
            let _ = tx.send(r);
        });
        let mut rx = rx;
        loop {
            let (back, out) = poll(py, what, rx);
            rx = back;
            if let Some(r) = out {
                return r.and_then(|r| r);
            }
            if let Err(signal) = py.check_signals() {
                voxrs_fem::interrupt::request();
                // The work returns at its next interrupt check; its result is dropped.
                let _ = py.detach(move || rx.recv());
                voxrs_fem::interrupt::clear();
                return Err(signal);
            }
        }
    })
}

/// Workers abandoned by [`interruptible_owned`] that have not returned yet.
static STRAYS: AtomicUsize = AtomicUsize::new(0);

/// Clears the interrupt flag for a new computation, once no abandoned worker still
/// needs it set (they stop at their next check; waiting stays interruptible).
fn begin(py: Python<'_>) -> PyResult<()> {
    while STRAYS.load(Ordering::SeqCst) > 0 {
        py.detach(|| std::thread::sleep(Duration::from_millis(10)));
        py.check_signals()?;
    }
    voxrs_fem::interrupt::clear();
    Ok(())
}

/// Like [`interruptible`] for work that owns its data (`'static`), which need not be
/// waited for: after Ctrl-C it gets [`GRACE`] to return at an interrupt check; if it is
/// inside a step without checks (a sparse factorization), the exception is raised at
/// once and the work, abandoned, ends in the background at its next check, its result
/// dropped. So Ctrl-C returns within about a second whatever the work is doing.
pub fn interruptible_owned<T, E>(
    py: Python<'_>,
    what: &str,
    work: impl FnOnce() -> Result<T, E> + Send + 'static,
    to_py: impl FnOnce(E) -> PyErr,
) -> PyResult<T>
where
    T: Send + 'static,
    E: Send + 'static,
{
    begin(py)?;
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
        let _ = tx.send(r);
    });
    let mut rx = rx;
    loop {
        let (back, out) = poll(py, what, rx);
        rx = back;
        if let Some(r) = out {
            return r.and_then(|r| r.map_err(to_py));
        }
        if let Err(signal) = py.check_signals() {
            voxrs_fem::interrupt::request();
            let (back, got) = py.detach(move || {
                let got = rx.recv_timeout(GRACE);
                (rx, got)
            });
            if got.is_ok() {
                voxrs_fem::interrupt::clear();
            } else {
                STRAYS.fetch_add(1, Ordering::SeqCst);
                std::thread::spawn(move || {
                    let _ = back.recv();
                    STRAYS.fetch_sub(1, Ordering::SeqCst);
                });
            }
            return Err(signal);
        }
    }
}

/// How long Ctrl-C waits for owned work to stop before abandoning it.
const GRACE: Duration = Duration::from_millis(500);
