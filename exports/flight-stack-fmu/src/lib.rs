//! The shared library packaged as `FlightStack.fmu`: the FMI functions only.

fmu::export_fmu!(flight_stack::FlightStack);
