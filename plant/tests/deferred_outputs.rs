//! The deferred outputs (roll, acceleration, specific force) through the FMI 2.0 API: an
//! instance whose master reads the other outputs only after most steps reports, whenever
//! it reads them, the bits an instance read in full after every step reports — also in
//! the Error state and across an FMU state.

use fmu::fmi2::*;
use fmu::sys::*;
use plant::{Dynamics, Quadrotor};

fn vr(name: &str) -> u32 {
    <Quadrotor as fmu::Model>::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}")) as u32
}

/// An initialized instance with aerodynamics on, hovering at 1 m.
fn instance(dynamics: Dynamics) -> fmi2Component {
    let c = fmu::testing::initializing::<Quadrotor>("deferred", &fmu::testing::SILENT);
    let names = ["z0", "r0", "drag_x", "drag_z", "rotor_drag", "flapping"];
    let vrs = names.map(vr);
    let values = [1.0, 0.5, 0.009, 0.018, 3e-4, 1e-4];
    // SAFETY: a live instance; arrays of the announced lengths.
    unsafe {
        assert_eq!(
            set_real::<Quadrotor>(c, vrs.as_ptr(), 6, values.as_ptr()),
            fmi2Status_fmi2OK
        );
        let d = [vr("dynamics")];
        assert_eq!(
            set_integer::<Quadrotor>(c, d.as_ptr(), 1, &(dynamics as i32)),
            fmi2Status_fmi2OK
        );
        assert_eq!(exit_initialization_mode::<Quadrotor>(c), fmi2Status_fmi2OK);
    }
    c
}

const PROMPT: [&str; 13] = [
    "x", "y", "z", "vx", "vy", "vz", "q_w", "q_x", "q_y", "q_z", "p", "q", "r",
];

fn outputs() -> Vec<u32> {
    let variables = <Quadrotor as fmu::Model>::variables();
    (0..variables.len() as u32)
        .filter(|&i| variables[i as usize].causality == fmu::model_description::Causality::Output)
        .collect()
}

fn get(c: fmi2Component, vrs: &[u32]) -> (fmi2Status, Vec<u64>) {
    let mut values = vec![0.0; vrs.len()];
    // SAFETY: a live instance; arrays of the announced lengths.
    let status = unsafe { get_real::<Quadrotor>(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
    (status, values.iter().map(|v| v.to_bits()).collect())
}

/// Inputs of step `i`: rotor commands about hover and a changing wind.
fn inputs(c: fmi2Component, i: usize) {
    let w = airframe::TABLE1.hover_speed();
    let d = ((i % 7) as f64 - 3.0) * 0.05;
    let vrs = [
        "omega_cmd[1]",
        "omega_cmd[2]",
        "omega_cmd[3]",
        "omega_cmd[4]",
        "wind_x",
        "wind_y",
        "wind_z",
    ]
    .map(vr);
    let values = [
        w + d,
        w - d,
        w + 0.5 * d,
        w - 0.5 * d,
        2.0 + d,
        -1.0,
        0.1 * d,
    ];
    // SAFETY: a live instance; arrays of the announced lengths.
    let status = unsafe { set_real::<Quadrotor>(c, vrs.as_ptr(), 7, values.as_ptr()) };
    assert_eq!(status, fmi2Status_fmi2OK);
}

fn step(c: fmi2Component, i: usize) {
    // SAFETY: a live instance.
    let status = unsafe { do_step::<Quadrotor>(c, i as f64 * 1e-3, 1e-3, 1) };
    assert_eq!(status, fmi2Status_fmi2OK);
}

#[test]
fn deferred_outputs_read_as_if_computed_after_every_step() {
    let (all, prompt) = (outputs(), PROMPT.map(vr));
    for dynamics in [Dynamics::Seed, Dynamics::RigidBody] {
        let (lazy, eager) = (instance(dynamics), instance(dynamics));
        for i in 0..300 {
            for c in [lazy, eager] {
                inputs(c, i);
                step(c, i);
            }
            let full = get(eager, &all);
            assert_eq!(get(lazy, &prompt).1, get(eager, &prompt).1, "step {i}");
            if i % 7 == 3 {
                // Mixed: a deferred output amid the others, then all of them.
                let mixed = [vr("x"), vr("ax"), vr("phi"), vr("q_w")];
                assert_eq!(get(lazy, &mixed).1, get(eager, &mixed).1, "step {i}");
            }
            if i % 5 == 0 {
                assert_eq!(get(lazy, &all), full, "step {i}");
            }
        }
        // SAFETY: live instances, freed once.
        unsafe {
            free_instance::<Quadrotor>(lazy);
            free_instance::<Quadrotor>(eager);
        }
    }
}

#[test]
fn the_error_state_shows_the_outputs_of_the_last_read() {
    let (all, prompt) = (outputs(), PROMPT.map(vr));
    let (lazy, eager) = (instance(Dynamics::RigidBody), instance(Dynamics::RigidBody));
    for c in [lazy, eager] {
        for i in 0..50 {
            inputs(c, i);
            step(c, i);
        }
    }
    get(lazy, &prompt);
    get(eager, &all);
    let (nan, wind) = ([f64::NAN], [vr("wind_x")]);
    for c in [lazy, eager] {
        // New inputs and a step after the read, then a refused value: the Error state.
        inputs(c, 50);
        step(c, 50);
        // SAFETY: a live instance; arrays of the announced lengths.
        let status = unsafe { set_real::<Quadrotor>(c, wind.as_ptr(), 1, nan.as_ptr()) };
        assert_eq!(status, fmi2Status_fmi2Error);
    }
    let (status, values) = get(lazy, &all);
    assert_eq!(status, fmi2Status_fmi2OK);
    assert_eq!(values, get(eager, &all).1);
    // SAFETY: live instances, freed once.
    unsafe {
        free_instance::<Quadrotor>(lazy);
        free_instance::<Quadrotor>(eager);
    }
}

#[test]
fn an_fmu_state_taken_between_has_every_output() {
    let (all, prompt) = (outputs(), PROMPT.map(vr));
    let (lazy, eager) = (instance(Dynamics::RigidBody), instance(Dynamics::RigidBody));
    for c in [lazy, eager] {
        for i in 0..20 {
            inputs(c, i);
            step(c, i);
        }
    }
    get(lazy, &prompt);
    get(eager, &all);
    let mut saved: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instances; the FMU state is this instance's and freed once.
    unsafe {
        assert_eq!(
            get_fmu_state::<Quadrotor>(lazy, &mut saved),
            fmi2Status_fmi2OK
        );
        for i in 20..40 {
            inputs(lazy, i);
            step(lazy, i);
            get(lazy, &prompt);
        }
        assert_eq!(set_fmu_state::<Quadrotor>(lazy, saved), fmi2Status_fmi2OK);
        assert_eq!(get(lazy, &all), get(eager, &all));
        assert_eq!(
            free_fmu_state::<Quadrotor>(lazy, &mut saved),
            fmi2Status_fmi2OK
        );
        free_instance::<Quadrotor>(lazy);
        free_instance::<Quadrotor>(eager);
    }
}
