//! The shared library packaged as `Downwash.fmu`: the FMI functions only.

fmu::export_fmu!(downwash::Downwash);
