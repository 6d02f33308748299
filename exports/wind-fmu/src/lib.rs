//! The shared library packaged as `Wind.fmu`: the FMI functions only.

fmu::export_fmu!(wind::Wind);
