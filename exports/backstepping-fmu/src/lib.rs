//! The shared library packaged as `Backstepping.fmu`: the FMI functions only (the model lives
//! in its own crate).

fmu::export_fmu!(backstepping::Backstepping);
