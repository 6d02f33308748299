//! What a fuzzer over the C API found: `z_ref = 1e308` made `u1 = inf` with an OK status.

use cascaded_pid::CascadedPid;
use fmu::{Logger, Model};

/// The call now refuses, naming the output and the input; a large finite error saturates
/// the rotors instead.
#[test]
fn an_error_that_overflows_is_refused_not_passed_on() {
    let mut c = CascadedPid::new();
    c.initialize(0.0, &Logger::silent()).unwrap();
    c.ports.reference.position[2] = 1e308;
    let err = c.calculate_outputs().unwrap_err().0;
    assert!(
        err.starts_with("u1 = inf: the control law overflows") && err.contains("z_ref = 1e308"),
        "{err}"
    );
    c.ports.reference.position[2] = 1e6;
    c.calculate_outputs().unwrap();
    let w = c.ports.vehicle.omega_max;
    assert!(
        c.ports.out.omega_cmd.iter().all(|&x| x == w),
        "{:?}",
        c.ports.out
    );
}
