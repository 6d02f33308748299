//! The shared library packaged as `World.fmu`: the FMI functions only.

fmu::export_fmu!(world::World);
