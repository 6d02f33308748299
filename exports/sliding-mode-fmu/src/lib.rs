//! The shared library packaged as `SlidingMode.fmu`: the FMI functions only (the model lives
//! in its own crate).

fmu::export_fmu!(sliding_mode::SlidingMode);
