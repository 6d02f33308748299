//! The Downwash between two whole Quadrotor models (plant::Quadrotor through the same
//! `Model` calls the export layer makes), wired as a system wires them: each plant's
//! position into the Downwash, the Downwash's wind into each plant.

use fmu::{Logger, Model};
use plant::Quadrotor;

use downwash::Downwash;

/// A Quadrotor with the demos' aerodynamics (the Makefile's AERO), hovering at `z0` with
/// every rotor at the hover speed.
fn plant(x0: f64, z0: f64) -> Quadrotor {
    let mut q = Quadrotor::new();
    let a = &mut q.params.aero;
    a.rotor_drag = 3e-4;
    a.rotor_drag_axial = 5.9e-4;
    a.body_drag = [0.009, 0.009, 0.018];
    q.params.position0 = [x0, 0.0, z0];
    q.params.ground_contact = false;
    q.omega_cmd = [airframe::TABLE1.hover_speed(); 4];
    q.validate().unwrap();
    q.initialize(0.0, &Logger::silent()).unwrap();
    q.calculate_outputs().unwrap();
    q
}

/// Positions in, winds out.
fn exchange(d: &mut Downwash, plants: &mut [Quadrotor]) {
    for (slot, p) in d.slots.iter_mut().zip(plants.iter()) {
        slot.position = p.out.position;
    }
    d.calculate_outputs().unwrap();
    for (slot, p) in d.slots.iter().zip(plants.iter_mut()) {
        p.wind = slot.wind;
        p.calculate_outputs().unwrap();
    }
}

#[test]
fn the_lower_plant_accelerates_by_the_force_over_its_mass() {
    let log = Logger::silent();
    let mut plants = [plant(0.0, 1.0), plant(0.02, 2.0)];
    let mut d = Downwash::new();
    d.params.vehicles = 2;
    d.validate().unwrap();
    d.initialize(0.0, &log).unwrap();
    exchange(&mut d, &mut plants);
    let force = d.slots[0].force;
    assert!(force < -0.07, "{force}");
    // At hover, thrust and weight cancel exactly: what is left is the aerodynamics in the
    // Downwash's wind, which is its force.
    let m = airframe::TABLE1.m;
    let a = plants[0].out.acceleration;
    assert!((a[2] - force / m).abs() < 1e-9 * (force / m).abs(), "{a:?}");
    assert!(a[0].abs() < 1e-12 && a[1].abs() < 1e-12, "{a:?}");
    assert!(plants[1].out.acceleration.iter().all(|x| x.abs() < 1e-12));

    // Half a second open loop, exchanging every millisecond: the lower one sinks, the
    // upper one holds. In a vertical wind w the plant's drag pulls its vertical speed
    // towards w's (airspeed 0): near-linear, 4 ω_h k_z, so it sinks as a first-order lag,
    // |w| (t − τ(1 − e^(−t/τ))) with τ = m / (4 ω_h k_z).
    let h = 1e-3;
    let w = d.slots[0].wind[2];
    for k in 0..500 {
        let t = k as f64 * h;
        for p in plants.iter_mut() {
            p.do_step(t, h, &log).unwrap();
            p.calculate_outputs().unwrap();
        }
        d.do_step(t, h, &log).unwrap();
        exchange(&mut d, &mut plants);
    }
    let sink = 1.0 - plants[0].out.position[2];
    let tau = m / d.params.conversion.sensitivity();
    let lag = w.abs() * (0.5 - tau * (1.0 - (-0.5 / tau).exp()));
    assert!((sink / lag - 1.0).abs() < 0.02, "{sink} vs {lag}");
    assert!((plants[1].out.position[2] - 2.0).abs() < 1e-9);
}
