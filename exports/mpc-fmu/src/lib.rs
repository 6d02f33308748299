//! The shared library packaged as `Mpc.fmu`: the FMI functions only (the model lives
//! in its own crate).

fmu::export_fmu!(mpc::Mpc);
