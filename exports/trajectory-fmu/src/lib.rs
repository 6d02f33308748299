//! The shared library packaged as `Trajectory.fmu`. It only exports the FMI functions: the
//! model lives in its own crate, so other Rust code can link the model without these
//! symbols (two FMUs' exports in one binary would clash).

fmu::export_fmu!(trajectory::Trajectory);
