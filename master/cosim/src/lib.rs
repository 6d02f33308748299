//! `cosim`: a co-simulation master for FMI 2.0 and FMI 3.0 Co-Simulation FMUs and FMI 2.0
//! Model Exchange FMUs (integrated here: [`Solver`]) wired by SSP 1.0 systems. The
//! `quadfmu` command line is a thin layer over it.
//!
//! - [`ssp`]: reading a system (components, connectors, connections with transformations,
//!   units, parameter sets and mappings, the default experiment);
//! - [`slave`]: one FMU instance;
//! - [`wiring`]: the system resolved against the FMUs' declared variables, before any
//!   is instantiated (connections, system connectors, start values, recorded columns);
//! - [`units`] and [`conversion`]: unit conversions, and what connections and parameter
//!   bindings do to a value;
//! - [`schedule`]: the order of gets and sets from the variable-level dependency graph;
//! - [`simulation`]: the system's FMUs and how they are stepped ([`Algorithm`]);
//! - [`run`]: the communication points of a run and the loop that feeds observers;
//! - [`results`]: CSV and Parquet result files;

pub mod access;
pub mod conversion;
pub mod fmu_log;
pub mod integrator;
pub mod ports;
pub mod python_host;
pub mod results;
pub mod run;
pub mod schedule;
pub mod simulation;
pub mod slave;
pub mod ssp;
pub mod units;
pub mod wiring;

pub use integrator::Solver;
pub use model_description::read::VarType;
pub use run::{Observer, Outcome, Plan};
pub use simulation::{Algorithm, Library, Options, Simulation};
