//! What FMUs log. The `fmi` crate routes each FMU's logger callback to the `log` crate
//! with the instance name as target; this logger prints warnings and errors to stderr
//! and keeps the last error of each instance, so a failure can quote it.

use std::collections::HashMap;
use std::sync::Mutex;

struct FmuLogger {
    quiet: bool,
    last_errors: Mutex<HashMap<String, String>>,
}

static LOGGER: std::sync::OnceLock<FmuLogger> = std::sync::OnceLock::new();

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

/// ": <message>" with the last error `instance` logged, or "" when it logged none.
pub fn last_error(instance: &str) -> String {
    LOGGER
        .get()
        .and_then(|l| l.last_errors.lock().ok()?.get(instance).cloned())
        .map(|m| format!(": {m}"))
        .unwrap_or_default()
}

impl log::Log for FmuLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Warn
    }

    fn log(&self, record: &log::Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        let mut message = record.args().to_string();
        // FMI 2.0 messages come with the instance as target; FMI 3.0 ones with the log
        // category, and quadfmu FMUs begin them with "instance: ".
        let mut instance = record.target().to_string();
        if instance.starts_with("log")
            && let Some((name, rest)) = message.split_once(": ")
        {
            instance = name.to_string();
            message = rest.to_string();
        }
        if record.level() == log::Level::Error
            && let Ok(mut last) = self.last_errors.lock()
        {
            last.insert(instance.clone(), message.clone());
        }
        if !self.quiet {
            eprintln!(
                "[{instance}] {}: {message}",
                record.level().as_str().to_lowercase()
            );
        }
    }

    fn flush(&self) {}
}
