//! The shared library packaged as `Sensors.fmu`: the FMI functions only.

fmu::export_fmu!(sensors::Sensors);
