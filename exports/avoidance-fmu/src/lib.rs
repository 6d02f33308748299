//! The shared library packaged as `Avoidance.fmu`: the FMI functions only.

fmu::export_fmu!(avoidance::Avoidance);
