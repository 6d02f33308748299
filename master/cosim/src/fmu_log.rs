//! What FMUs log. The `fmi` crate routes each FMU's logger callback to the `log` crate
//! with the instance name as target; this logger prints warnings and errors to stderr
//! and keeps the last error of each instance, so a failure can quote it.
//!
//! An FMU may log without an instance name (pythonfmu does, when its Python module fails
//! to import during `fmi2Instantiate`): such an error is kept for the thread that made
//! the call, and the next [`last_error`] asked on that thread quotes it.

use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::Mutex;

struct FmuLogger {
    quiet: bool,
    last_errors: Mutex<HashMap<String, String>>,
}

static LOGGER: std::sync::OnceLock<FmuLogger> = std::sync::OnceLock::new();

thread_local! {
    /// The last error logged on this thread without an instance name.
    static UNNAMED: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installs the logger (once per process).
pub fn install(quiet: bool) {
    let logger = LOGGER.get_or_init(|| FmuLogger {
        quiet,
        last_errors: Mutex::new(HashMap::new()),
    });
    if log::set_logger(logger).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
}

/// ": <message>" with the last error `instance` logged (or, when it logged none, the last
/// one this thread heard without an instance name), or "" when there is none.
pub fn last_error(instance: &str) -> String {
    let unnamed = UNNAMED.with(|u| u.borrow_mut().take());
    LOGGER
        .get()
        .and_then(|l| l.last_errors.lock().ok()?.get(instance).cloned())
        .or(unnamed)
        .map(|m| format!(": {m}"))
        .unwrap_or_default()
}

/// The instance a record is about and its message: FMI 2.0 messages come with the
/// instance as target ("" when the FMU gave none); FMI 3.0 ones with the log category
/// (`log…`), and quadfmu FMUs begin them with "instance: ".
fn split(target: &str, message: String) -> (String, String) {
    if target.starts_with("log")
        && let Some((name, rest)) = message.split_once(": ")
    {
        return (name.to_string(), rest.to_string());
    }
    (target.to_string(), message)
}

impl log::Log for FmuLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Warn
    }

    fn log(&self, record: &log::Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        let (instance, message) = split(record.target(), record.args().to_string());
        if record.level() == log::Level::Error {
            if instance.is_empty() {
                UNNAMED.with(|u| *u.borrow_mut() = Some(message.clone()));
            } else if let Ok(mut last) = self.last_errors.lock() {
                last.insert(instance.clone(), message.clone());
            }
        }
        if !self.quiet {
            let shown = if instance.is_empty() {
                "an FMU, without its instance name"
            } else {
                &instance
            };
            eprintln!(
                "[{shown}] {}: {message}",
                record.level().as_str().to_lowercase()
            );
        }
    }

    fn flush(&self) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_without_an_instance_name_is_quoted_on_its_thread() {
        install(true);
        log::error!(target: "", "No module named 'numpy'");
        assert_eq!(last_error("controller"), ": No module named 'numpy'");
        // Quoted once, and never on another thread.
        assert_eq!(last_error("controller"), "");
        log::error!(target: "", "elsewhere");
        let other = std::thread::spawn(|| last_error("controller"))
            .join()
            .unwrap();
        assert_eq!(other, "");
    }

    /// The logger the master gives every FMI 2.0 instance, called as an FMU may call it.
    fn fmi2_logger() -> unsafe extern "C" fn(
        *mut std::ffi::c_void,
        *const std::ffi::c_char,
        u32,
        *const std::ffi::c_char,
        *const std::ffi::c_char,
        ...
    ) {
        let logger = fmi::fmi2::CallbackFunctions::default().logger;
        logger.expect("the fmi crate gives a logger")
    }

    const ERROR: u32 = fmi::fmi2::binding::fmi2Status_fmi2Error;
    const NULL: *const std::ffi::c_char = std::ptr::null();

    #[test]
    fn fmi2_null_strings_are_logged_safely() {
        install(true);
        let log = fmi2_logger();
        let env = std::ptr::null_mut();
        // SAFETY: NULL is what the logger must survive; the rest are C string literals.
        unsafe {
            log(env, NULL, ERROR, NULL, NULL);
            assert_eq!(last_error("a"), ": (the FMU logged a NULL message)");
            log(env, NULL, ERROR, NULL, c"Python: ImportError".as_ptr());
            assert_eq!(last_error("a"), ": Python: ImportError");
            log(env, c"n1".as_ptr(), ERROR, NULL, c"named".as_ptr());
            assert_eq!(last_error("n1"), ": named");
        }
    }

    #[test]
    fn fmi2_messages_are_formatted_and_bad_text_replaced() {
        install(true);
        let log = fmi2_logger();
        let env = std::ptr::null_mut();
        // SAFETY: each format's conversions match the arguments passed.
        unsafe {
            log(
                env,
                c"f1".as_ptr(),
                ERROR,
                c"logStatusError".as_ptr(),
                c"m = %g is %s (%d%%)".as_ptr(),
                1.5f64,
                c"below zero".as_ptr(),
                7i32,
            );
            assert_eq!(last_error("f1"), ": m = 1.5 is below zero (7%)");
            log(env, c"f2".as_ptr(), ERROR, NULL, c"caf\xe9".as_ptr());
            assert_eq!(last_error("f2"), ": caf\u{fffd}");
            log(env, c"f\xff3".as_ptr(), ERROR, NULL, c"x".as_ptr());
            assert_eq!(last_error("f\u{fffd}3"), ": x");
            // A status no FMU may log with: kept as an error, and said.
            log(env, c"f4".as_ptr(), 99, NULL, c"odd".as_ptr());
            assert_eq!(
                last_error("f4"),
                ": odd (logged with an invalid fmi2Status)"
            );
        }
    }

    #[test]
    fn fmi3_null_strings_are_logged_safely() {
        install(true);
        let error = fmi::fmi3::binding::fmi3Status_fmi3Error;
        let env = std::ptr::null_mut();
        // SAFETY: NULL and C string literals, as an FMU may pass them.
        unsafe {
            fmi::fmi3::logger::callback_log(env, error, NULL, NULL);
            assert_eq!(last_error("b"), ": (the FMU logged a NULL message)");
            let message = c"g1: caf\xe9".as_ptr();
            fmi::fmi3::logger::callback_log(env, error, c"logStatusError".as_ptr(), message);
            assert_eq!(last_error("g1"), ": caf\u{fffd}");
        }
    }

    #[test]
    fn fmi3_messages_name_their_instance() {
        assert_eq!(
            split("logStatusError", "plant: m = -1 is out of range".into()),
            ("plant".into(), "m = -1 is out of range".into())
        );
        assert_eq!(
            split("plant", "a: b".into()),
            ("plant".into(), "a: b".into())
        );
    }
}
