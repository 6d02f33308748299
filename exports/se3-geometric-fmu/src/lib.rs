//! The shared library packaged as `Se3Geometric.fmu`: the FMI functions only (the model lives
//! in its own crate).

fmu::export_fmu!(se3_geometric::Se3Geometric);
