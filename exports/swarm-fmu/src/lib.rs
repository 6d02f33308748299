//! The shared library packaged as `Swarm.fmu`: the FMI functions only.

fmu::export_fmu!(swarm::Swarm);
