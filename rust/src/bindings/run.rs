//! Running core work from Python: no panic crosses the FFI ([`guarded`]), and every long call
//! runs through [`run_interruptible`]: on worker threads with the GIL released, progress
//! relayed, Ctrl-C / SIGTERM (Python's signal handlers) turned into a cancellation that every
//! worker sees within milliseconds.

use super::errors::{internal_error, panicked};
use crate::control::Control;
use crate::error::panic_message;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{mpsc, Mutex};
use std::time::Duration;

/// How often the waiting thread checks for signals and reports progress.
const POLL: Duration = Duration::from_millis(100);

/// Run `f`, turning a panic into an InternalError. Every `#[pyfunction]` runs inside it.
pub fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|p| Err(internal_error(&panic_message(p.as_ref()))))
}

/// Panics are caught and reported as exceptions or `error` values; the default hook would also
/// print them to stderr (breaking the one-line error contract), so it only runs when
/// `PGR_DEBUG` is set.
pub fn quiet_panics() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::env::var_os("PGR_DEBUG").is_some() {
            default(info);
        }
    }));
}

/// Run `job` in a rayon pool of `threads` workers (already validated, see
/// [`crate::control::thread_count`]) on a helper thread while this thread, with the GIL
/// released, polls: every [`POLL`] it checks Python's signals and calls `progress(done, total)`.
/// A signal or an exception from `progress` cancels the job (the workers stop within
/// milliseconds), waits for it, and is returned.
pub fn run_interruptible<T: Send>(
    py: Python<'_>,
    threads: usize,
    control: &Control,
    progress: Option<&Bound<'_, PyAny>>,
    job: impl FnOnce(&Control) -> T + Send,
) -> PyResult<T> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| internal_error(&format!("cannot start worker threads: {}", e)))?;
    let report = |control: &Control| -> PyResult<()> {
        match progress {
            Some(cb) => cb.call1(control.progress()).map(|_| ()),
            None => Ok(()),
        }
    };
    let (tx, rx) = mpsc::channel();
    // the receiver is Send but not Sync: the GIL-free waits borrow it through a mutex
    let rx = Mutex::new(rx);
    let wait = |timeout: Option<Duration>| {
        py.detach(|| match rx.lock() {
            Ok(r) => match timeout {
                Some(t) => r.recv_timeout(t),
                None => r.recv().map_err(|_| mpsc::RecvTimeoutError::Disconnected),
            },
            Err(_) => Err(mpsc::RecvTimeoutError::Disconnected),
        })
    };
    std::thread::scope(|scope| {
        scope.spawn(move || {
            let r = catch_unwind(AssertUnwindSafe(|| pool.install(|| job(control))));
            let _ = tx.send(r);
        });
        loop {
            match wait(Some(POLL)) {
                Ok(Ok(value)) => {
                    report(control)?;
                    return Ok(value);
                }
                Ok(Err(p)) => return Err(panicked("a worker panicked", p.as_ref())),
                Err(mpsc::RecvTimeoutError::Disconnected) => return Err(internal_error("the worker thread vanished")),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
            }
            if let Err(e) = py.check_signals().and_then(|_| report(control)) {
                control.stop();
                let _ = wait(None);
                return Err(e);
            }
        }
    })
}
