//! Messages to the master through the `fmi2CallbackLogger` it gave at instantiation,
//! filtered by the log categories the modelDescription declares.
//!
//! Reading of the standard: `loggingOn` and `fmi2SetDebugLogging` control what is
//! delivered. The status categories (warnings, discards, errors) start enabled whatever
//! `loggingOn` says, so that a master that never calls `fmi2SetDebugLogging` still hears
//! why a call failed; `logEvents` starts as `loggingOn` says. `fmi2SetDebugLogging`
//! switches any of them, errors included: with no categories it switches all; `logAll`
//! stands for all; an unknown name refuses the whole call and changes nothing.

use std::ffi::CString;

use fmi_sys::fmi2::{
    fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status, fmi2Status_fmi2Discard,
    fmi2Status_fmi2Error, fmi2Status_fmi2OK, fmi2Status_fmi2Warning,
};
use model_description::LOG_CATEGORIES;

use crate::call::Version;

/// Index of a category in [`LOG_CATEGORIES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Category {
    Events = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
}

/// `logAll`: the last declared category, an alias for all the others.
const LOG_ALL: usize = LOG_CATEGORIES.len() - 1;

/// Where messages go: the FMI 2.0 logger (a printf-style callback with the instance
/// name) or the FMI 3.0 one (plain text; the instance environment identifies the
/// instance).
#[derive(Clone, Copy)]
enum Sink {
    Fmi2(fmi2CallbackLogger, fmi2ComponentEnvironment),
    Fmi3(
        crate::sys3::fmi3LogMessageCallback,
        crate::sys3::fmi3InstanceEnvironment,
    ),
}

/// The master's logger plus which categories are switched on.
pub struct Logger {
    sink: Sink,
    instance_name: CString,
    enabled: [bool; LOG_ALL],
}

impl Logger {
    /// A logger that drops every message (for using a model outside an FMI master).
    pub fn silent() -> Self {
        Logger {
            sink: Sink::Fmi2(None, std::ptr::null_mut()),
            instance_name: CString::default(),
            enabled: [false; LOG_ALL],
        }
    }

    pub(crate) fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: CString,
        logging_on: bool,
    ) -> Self {
        let mut enabled = [true; LOG_ALL];
        enabled[Category::Events as usize] = logging_on;
        Logger {
            sink: Sink::Fmi2(callback, environment),
            instance_name,
            enabled,
        }
    }

    /// The FMI version whose logger this is: it decides how messages name functions.
    pub(crate) fn version(&self) -> Version {
        match self.sink {
            Sink::Fmi2(..) => Version::Fmi2,
            Sink::Fmi3(..) => Version::Fmi3,
        }
    }

    /// A logger for an FMI 3.0 instance: its messages name the FMI 3.0 functions.
    pub(crate) fn new3(
        callback: crate::sys3::fmi3LogMessageCallback,
        environment: crate::sys3::fmi3InstanceEnvironment,
        instance_name: CString,
        logging_on: bool,
    ) -> Self {
        let mut logger = Logger::new(None, std::ptr::null_mut(), instance_name, logging_on);
        logger.sink = Sink::Fmi3(callback, environment);
        logger
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// `fmi2SetDebugLogging`: all names are checked before any category is switched.
    pub(crate) fn set_debug_logging(
        &mut self,
        on: bool,
        categories: &[&str],
    ) -> Result<(), String> {
        let mut indices = Vec::with_capacity(categories.len());
        for name in categories {
            let index = LOG_CATEGORIES
                .iter()
                .position(|(n, _)| n == name)
                .ok_or_else(|| {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    format!(
                        "unknown log category \"{name}\" (declared: {}); no category was changed",
                        known.join(", ")
                    )
                })?;
            indices.push(index);
        }
        if indices.is_empty() || indices.contains(&LOG_ALL) {
            self.enabled = [on; LOG_ALL];
        }
        for i in indices.into_iter().filter(|&i| i != LOG_ALL) {
            self.enabled[i] = on;
        }
        Ok(())
    }

    pub fn error(&self, message: &str) {
        self.send(fmi2Status_fmi2Error, Category::Error, message);
    }

    pub fn warning(&self, message: &str) {
        self.send(fmi2Status_fmi2Warning, Category::Warning, message);
    }

    pub fn discard(&self, message: &str) {
        self.send(fmi2Status_fmi2Discard, Category::Discard, message);
    }

    pub fn event(&self, message: &str) {
        self.send(fmi2Status_fmi2OK, Category::Events, message);
    }

    fn send(&self, status: fmi2Status, category: Category, message: &str) {
        if !self.enabled[category as usize] {
            return;
        }
        let name = CString::new(LOG_CATEGORIES[category as usize].0).unwrap_or_default();
        match self.sink {
            Sink::Fmi2(None, _) | Sink::Fmi3(None, _) => {}
            Sink::Fmi2(Some(callback), environment) => {
                // The message is a printf format string for the master: '%' is doubled so
                // that masters that format it and masters that print it as-is both show
                // the text.
                let message =
                    CString::new(message.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
                // SAFETY: the callback and environment are the master's, given at
                // instantiation; every string passed is NUL-terminated and outlives the call.
                unsafe {
                    callback(
                        environment,
                        self.instance_name.as_ptr(),
                        status,
                        name.as_ptr(),
                        message.as_ptr(),
                    );
                }
            }
            Sink::Fmi3(Some(callback), environment) => {
                let text = format!("{}: {message}", self.instance_name());
                let message = CString::new(text.replace('\0', " ")).unwrap_or_default();
                // SAFETY: as above; fmi3Status has the values of fmi2Status for OK to Error.
                unsafe { callback(environment, status, name.as_ptr(), message.as_ptr()) };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_categories_start_on_and_events_follow_logging_on() {
        let log = Logger::new(None, std::ptr::null_mut(), CString::default(), false);
        assert_eq!(log.enabled, [false, true, true, true]);
        let log = Logger::new(None, std::ptr::null_mut(), CString::default(), true);
        assert_eq!(log.enabled, [true; 4]);
    }

    #[test]
    fn an_unknown_name_changes_nothing() {
        let mut log = Logger::new(None, std::ptr::null_mut(), CString::default(), false);
        let err = log
            .set_debug_logging(true, &["logEvents", "bogus"])
            .unwrap_err();
        assert!(err.starts_with("unknown log category \"bogus\""), "{err}");
        assert_eq!(log.enabled, [false, true, true, true]);
        log.set_debug_logging(false, &["logStatusError"]).unwrap();
        assert_eq!(log.enabled, [false, true, true, false]);
        log.set_debug_logging(true, &["logAll"]).unwrap();
        assert_eq!(log.enabled, [true; 4]);
        log.set_debug_logging(false, &[]).unwrap();
        assert_eq!(log.enabled, [false; 4]);
    }
}
