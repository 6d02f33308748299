//! The conformance checks in one test binary: each model's FMI layer is compiled once for
//! all three (as three binaries it was compiled three times, a minute of CI).

mod extremes;
mod memory;
mod models;
