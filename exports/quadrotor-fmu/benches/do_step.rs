//! Cost of the Quadrotor's C API: one 1 ms `fmi2DoStep` in both modes beside a direct
//! call of the model's step (the difference is the export layer's), and `fmi2GetReal` /
//! `fmi2SetReal` of a master's step. Run with `make bench`; criterion prints the times.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fmu::sys::*;
use plant::{Dynamics, Quadrotor};
use quadrotor_fmu::*;

const STEP: f64 = 1e-3;

/// An initialized instance hovering at 1 m with the given `dynamics` value.
///
/// # Safety
/// The caller frees the instance once, with fmi2FreeInstance.
unsafe fn hovering(dynamics: i32) -> fmi2Component {
    let vr = |n: &str| {
        <Quadrotor as fmu::Model>::variables()
            .iter()
            .position(|v| v.name == n)
            .unwrap() as u32
    };
    // The exported functions below take the instance the layer made: both are the layer's
    // calls for Quadrotor.
    let c = fmu::testing::initializing::<Quadrotor>("bench", &fmu::testing::SILENT);
    // SAFETY: the component is a live instance made by `hovering`; arrays match their lengths.
    unsafe {
        let w = airframe::TABLE1.hover_speed();
        let vrs = [
            vr("omega_cmd[1]"),
            vr("omega_cmd[2]"),
            vr("omega_cmd[3]"),
            vr("omega_cmd[4]"),
            vr("z0"),
        ];
        let values = [w, w, w, w, 1.0];
        assert_eq!(
            fmi2SetReal(c, vrs.as_ptr(), vrs.len(), values.as_ptr()),
            fmi2Status_fmi2OK
        );
        let d = [vr("dynamics")];
        assert_eq!(
            fmi2SetInteger(c, d.as_ptr(), 1, &dynamics),
            fmi2Status_fmi2OK
        );
        assert_eq!(fmi2ExitInitializationMode(c), fmi2Status_fmi2OK);
        c
    }
}

fn do_step(c: &mut Criterion) {
    for (label, dynamics) in [
        ("seed", Dynamics::Seed),
        ("rigid_body", Dynamics::RigidBody),
    ] {
        // SAFETY: the component is a live instance made by `hovering`; arrays match their lengths.
        let component = unsafe { hovering(dynamics as i32) };
        let mut t = 0.0;
        c.bench_function(&format!("fmi2DoStep 1 ms, dynamics = {label}"), |b| {
            b.iter(|| {
                // SAFETY: the component is a live instance made by `hovering`; arrays match their lengths.
                let status = unsafe { fmi2DoStep(black_box(component), t, STEP, 1) };
                assert_eq!(status, fmi2Status_fmi2OK);
                t += STEP;
            })
        });
        // SAFETY: the component is a live instance made by `hovering`; arrays match their lengths.
        unsafe { fmi2FreeInstance(component) };
    }
}

/// The other half of a master's step: reading all 16 outputs and setting the 4 inputs.
fn get_and_set(c: &mut Criterion) {
    // SAFETY: the component is a live instance made by `hovering`; arrays match their lengths.
    let component = unsafe { hovering(Dynamics::RigidBody as i32) };
    let variables = <Quadrotor as fmu::Model>::variables();
    let outputs: Vec<u32> = (0..variables.len() as u32)
        .filter(|&i| variables[i as usize].causality == fmu::model_description::Causality::Output)
        .collect();
    let inputs: Vec<u32> = (0..4).collect();
    let mut values = vec![0.0; outputs.len()];
    let w = [airframe::TABLE1.hover_speed(); 4];
    c.bench_function("fmi2GetReal of the 16 outputs", |b| {
        // SAFETY: the component is a live instance made by `hovering`; arrays match their lengths.
        b.iter(|| unsafe {
            fmi2GetReal(
                component,
                outputs.as_ptr(),
                outputs.len(),
                values.as_mut_ptr(),
            )
        })
    });
    c.bench_function("fmi2SetReal of the 4 inputs", |b| {
        // SAFETY: the component is a live instance made by `hovering`; arrays match their lengths.
        b.iter(|| unsafe { fmi2SetReal(component, inputs.as_ptr(), 4, w.as_ptr()) })
    });
    // SAFETY: the component is a live instance made by `hovering`; arrays match their lengths.
    unsafe { fmi2FreeInstance(component) };
}

/// The model's own step, called directly: what `fmi2DoStep` costs beyond the layer.
fn direct_step(c: &mut Criterion) {
    use fmu::Model;
    let log = fmu::Logger::silent();
    for (label, dynamics) in [
        ("seed", Dynamics::Seed),
        ("rigid_body", Dynamics::RigidBody),
    ] {
        let mut q = Quadrotor::new();
        q.params.dynamics = dynamics as i32;
        q.params.position0[2] = 1.0;
        q.omega_cmd = [airframe::TABLE1.hover_speed(); 4];
        q.initialize(0.0, &log).unwrap();
        let mut t = 0.0;
        c.bench_function(
            &format!("Model::do_step 1 ms (direct), dynamics = {label}"),
            |b| {
                b.iter(|| {
                    black_box(&mut q).do_step(t, STEP, &log).unwrap();
                    t += STEP;
                })
            },
        );
    }
}

criterion_group!(benches, do_step, direct_step, get_and_set);
criterion_main!(benches);
