//! Messages to the master through the `fmi2CallbackLogger` it gave at instantiation.

use std::ffi::CString;

use fmi_sys::fmi2::{
    fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status, fmi2Status_fmi2Error,
    fmi2Status_fmi2OK, fmi2Status_fmi2Warning,
};
use model_description::LOG_CATEGORIES;

/// Index of a category in [`LOG_CATEGORIES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Events = 0,
    Warning = 1,
    Error = 3,
}

const LOG_ALL: usize = 5;

/// The master's logger plus which categories it asked for.
///
/// Errors and warnings are always delivered (a master cannot act on an error it never
/// hears of); event messages only when debug logging is on for their category.
pub struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    /// A logger that drops every message (for using a model outside an FMI master).
    pub fn silent() -> Self {
        Logger {
            callback: None,
            environment: std::ptr::null_mut(),
            instance_name: CString::default(),
            enabled: [false; LOG_CATEGORIES.len()],
        }
    }

    pub(crate) fn new(
        callback: fmi2CallbackLogger,
        environment: fmi2ComponentEnvironment,
        instance_name: CString,
        logging_on: bool,
    ) -> Self {
        Logger {
            callback,
            environment,
            instance_name,
            enabled: [logging_on; LOG_CATEGORIES.len()],
        }
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// `fmi2SetDebugLogging`: an empty list switches every category.
    pub(crate) fn set_debug_logging(
        &mut self,
        on: bool,
        categories: &[&str],
    ) -> Result<(), String> {
        if categories.is_empty() {
            self.enabled = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        for name in categories {
            let index = LOG_CATEGORIES
                .iter()
                .position(|(n, _)| n == name)
                .ok_or_else(|| format!("unknown log category \"{name}\""))?;
            self.enabled[index] = on;
        }
        Ok(())
    }

    fn wants(&self, category: Category) -> bool {
        match category {
            Category::Error | Category::Warning => true,
            Category::Events => self.enabled[category as usize] || self.enabled[LOG_ALL],
        }
    }

    pub fn error(&self, message: &str) {
        self.send(fmi2Status_fmi2Error, Category::Error, message);
    }

    pub fn warning(&self, message: &str) {
        self.send(fmi2Status_fmi2Warning, Category::Warning, message);
    }

    pub fn event(&self, message: &str) {
        self.send(fmi2Status_fmi2OK, Category::Events, message);
    }

    fn send(&self, status: fmi2Status, category: Category, message: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        if !self.wants(category) {
            return;
        }
        let category = CString::new(LOG_CATEGORIES[category as usize].0).unwrap_or_default();
        // The message is a printf format string for the master: '%' is doubled so that
        // masters that format it and masters that print it as-is both show the text.
        let message =
            CString::new(message.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
        // SAFETY: the callback and environment are the master's, given at instantiation;
        // every string passed is NUL-terminated and outlives the call.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                message.as_ptr(),
            );
        }
    }
}
