//! The shared library packaged as `Ekf.fmu`: the FMI functions only.

fmu::export_fmu!(ekf::Ekf);
