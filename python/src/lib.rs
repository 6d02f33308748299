//! quadfmu's native part for Python (`quadfmu._native`): the master's run, sweep and
//! compare (master.rs), the vector environment of Quadrotor FMUs (env/), and the command
//! line. The Python package (python/quadfmu) is the interface users import.

mod env;
mod errors;
mod interrupt;
mod master;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("QuadfmuError", m.py().get_type::<errors::QuadfmuError>())?;
    m.add("UsageError", m.py().get_type::<errors::UsageError>())?;
    m.add_function(wrap_pyfunction!(master::run, m)?)?;
    m.add_function(wrap_pyfunction!(master::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(master::compare, m)?)?;
    m.add_function(wrap_pyfunction!(master::main, m)?)?;
    m.add_class::<env::VecEnv>()?;
    Ok(())
}
