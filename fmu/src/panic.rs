//! Panics stay inside the FMU: every entry point runs under [`catch`], and in an FMU
//! library the panic hook is replaced by one that keeps the message for the FMU's logger
//! instead of printing it (and a backtrace) on the host's stderr.
//!
//! An FMU library links its own copy of the Rust standard library, so its hook sees only
//! its own panics, never the host's. Rust code that links a model crate directly (tests,
//! a native master) keeps its own hook unless it calls [`quiet`].

use std::any::Any;
use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Once;

thread_local! {
    /// The message of the last panic the quiet hook swallowed on this thread.
    static CAUGHT: RefCell<Option<String>> = const { RefCell::new(None) };
}

static QUIET: Once = Once::new();

/// Replaces this library's panic hook by one that records the message and location for
/// [`catch`] to report. Called by every entry point `export_fmu!` defines; cheap after the
/// first call.
pub fn quiet() {
    QUIET.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let message = payload_text(info.payload());
            let text = match info.location() {
                Some(l) => format!("{message} (at {}:{})", l.file(), l.line()),
                None => message,
            };
            let _ = CAUGHT.try_with(|c| c.replace(Some(text)));
        }));
    });
}

fn payload_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `f`; a panic comes back as its message instead of unwinding further.
pub fn catch<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        CAUGHT
            .try_with(|c| c.take())
            .ok()
            .flatten()
            .unwrap_or_else(|| payload_text(payload.as_ref()))
    })
}
