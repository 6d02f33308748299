//! Work that runs without the GIL and stops at Ctrl-C.
//!
//! Python takes SIGINT on its main thread and raises KeyboardInterrupt only when Python
//! code (or `PyErr_CheckSignals`) runs there. So the work goes to a thread of its own;
//! the calling thread, without the GIL, waits for it and looks at the signals every
//! 50 ms: on Ctrl-C it sets the work's stop flag (the master ends the run at the next
//! step, as `quadfmu run` does on Ctrl-C), waits for it to end and raises.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

const POLL: Duration = Duration::from_millis(50);

/// Runs `work(stop)` on a thread of its own with the GIL released; its value, or
/// KeyboardInterrupt once it has stopped after a Ctrl-C.
pub fn interruptible<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    let stop = AtomicBool::new(false);
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|scope| {
        let (stop, done) = (&stop, &done);
        let handle = std::thread::Builder::new()
            .name("quadfmu".into())
            .spawn_scoped(scope, move || {
                // Sets the flag when dropped: at the end, and at a panic too.
                struct Finished<'a>(&'a (Mutex<bool>, Condvar));
                impl Drop for Finished<'_> {
                    fn drop(&mut self) {
                        *self.0.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
                        self.0.1.notify_all();
                    }
                }
                let _finished = Finished(done);
                work(stop)
            })
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start a thread: {e}")))?;
        let mut interrupted = None;
        loop {
            let finished = py.detach(|| {
                let guard = done.0.lock().unwrap_or_else(|e| e.into_inner());
                let (guard, _) = done
                    .1
                    .wait_timeout_while(guard, POLL, |finished| !*finished)
                    .unwrap_or_else(|e| e.into_inner());
                *guard
            });
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::SeqCst);
                interrupted = Some(e);
                break;
            }
        }
        // After a Ctrl-C the work ends at its next step.
        let value = py.detach(|| handle.join()).map_err(|panic| {
            let why = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "a panic".into());
            PyRuntimeError::new_err(format!("quadfmu: internal error: {why}"))
        })?;
        match interrupted {
            Some(e) => Err(e),
            None => Ok(value),
        }
    })
}
