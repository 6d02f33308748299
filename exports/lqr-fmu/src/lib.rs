//! The shared library packaged as `Lqr.fmu`: the FMI functions only (the model lives
//! in its own crate).

fmu::export_fmu!(lqr::Lqr);
