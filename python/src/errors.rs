//! The master's errors as Python exceptions, with its message: `UsageError` where it
//! refuses what was asked (names, values, a plan the system cannot take: the command
//! line's exit status 2), `QuadfmuError` for a run that failed.

use pyo3::create_exception;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

create_exception!(
    quadfmu,
    QuadfmuError,
    PyRuntimeError,
    "A run, sweep or comparison failed; the message is the master's."
);
create_exception!(
    quadfmu,
    UsageError,
    QuadfmuError,
    "What was asked cannot be run: an unknown name, a bad value, a plan the system cannot take."
);

/// An error of the master as the exception it is.
pub fn to_py(error: anyhow::Error) -> PyErr {
    let message = format!("{error:#}");
    if error.chain().any(|e| e.is::<sweep::Refused>()) {
        UsageError::new_err(message)
    } else {
        QuadfmuError::new_err(message)
    }
}

/// A refusal of the options themselves.
pub fn usage(message: &str) -> PyErr {
    UsageError::new_err(message.to_string())
}
