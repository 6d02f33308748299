//! The aerodynamic effects against closed-form results: terminal velocity with body
//! drag, rotor drag and flapping in a steady wind, ground effect at hover, the sensor
//! outputs (acceleration, specific force, quaternion).

use fmu::{Logger, Model};
use plant::aero::ground_effect_ratio;
use plant::{Dynamics, Quadrotor};

const STEP: f64 = 1e-3;

fn plant(setup: impl FnOnce(&mut Quadrotor)) -> Quadrotor {
    let mut q = Quadrotor::new();
    setup(&mut q);
    q.initialize(0.0, &Logger::silent())
        .expect("valid parameters");
    q.calculate_outputs().unwrap();
    q
}

fn step(q: &mut Quadrotor, t: f64) {
    q.do_step(t, STEP, &Logger::silent()).unwrap();
    q.calculate_outputs().unwrap();
}

/// Rotors off, level, falling from 2 km with `m·v̇ = −m·g + c_Dz·v²`: `v(t) = −v_t·tanh(g·t/v_t)`
/// with the terminal velocity `v_t = √(m·g/c_Dz)`, in both dynamics modes.
#[test]
fn free_fall_with_body_drag_reaches_the_terminal_velocity() {
    for mode in [Dynamics::Seed, Dynamics::RigidBody] {
        let c = 0.05;
        let mut q = plant(|q| {
            q.params.dynamics = mode as i32;
            q.params.position0[2] = 2000.0;
            q.params.aero.body_drag = [0.02, 0.02, c];
        });
        let f = q.params.frame;
        let vt = (f.m * f.g / c).sqrt();
        for k in 0..20_000 {
            step(&mut q, k as f64 * STEP);
            let t = (k + 1) as f64 * STEP;
            if (k + 1) % 2000 == 0 {
                let want = -vt * (f.g * t / vt).tanh();
                let vz = q.out.velocity[2];
                assert!(
                    (vz - want).abs() < 1e-8 * vt,
                    "{mode:?} t = {t}: {vz} vs {want}"
                );
                // The accelerometer reads the drag alone: c·v²/m up the body axis.
                let drag = c * vz * vz / f.m;
                assert!(
                    (q.out.specific_force[2] - drag).abs() < 1e-9,
                    "{} vs {drag}",
                    q.out.specific_force[2]
                );
            }
        }
        assert!(
            (q.out.velocity[2] + vt).abs() < 1e-3 * vt,
            "terminal {} vs {vt}",
            q.out.velocity[2]
        );
    }
}

/// Hover speeds in a steady wind w along x: the rotor drag pushes with 4·ω·k_h·w, the body
/// drag with c_Dx·w², and the flapping moments pitch the vehicle at 4·k_flap·ω·w/J_y —
/// at the first instant, before anything moves.
#[test]
fn a_steady_wind_pushes_and_pitches_as_the_closed_form_says() {
    let (k_h, c, k_flap, w) = (1.2e-3, 0.1, 2e-4, 3.0);
    let mut q = plant(|q| {
        q.params.dynamics = Dynamics::RigidBody as i32;
        q.params.position0[2] = 10.0;
        q.params.aero.rotor_drag = k_h;
        q.params.aero.body_drag = [c, c, c];
        q.params.aero.flapping = k_flap;
        let hover = q.params.frame.hover_speed();
        q.omega_cmd = [hover; 4];
        q.wind = [w, 0.0, 0.0];
    });
    let f = q.params.frame;
    let omega = f.hover_speed();
    let push = (4.0 * omega * k_h * w + c * w * w) / f.m;
    assert!(
        (q.out.acceleration[0] - push).abs() < 1e-12,
        "{} vs {push}",
        q.out.acceleration[0]
    );
    assert!(q.out.acceleration[1].abs() < 1e-12 && q.out.acceleration[2].abs() < 1e-12);
    // One short step: the pitch rate grows at the flapping moment over Jy. The body moves
    // at v_a = −w·e1 through the air: M = −k_flap·ω·(v_a × e3) = −k_flap·ω·w·e2 per rotor.
    let h = 1e-6;
    q.do_step(0.0, h, &Logger::silent()).unwrap();
    q.calculate_outputs().unwrap();
    let q_dot = q.out.rates[1] / h;
    let want = -4.0 * k_flap * omega * w / f.jy;
    assert!(
        (q_dot - want).abs() < 1e-4 * want.abs(),
        "{q_dot} vs {want}"
    );
}

/// At hover speeds a hub height z above the ground, the thrust gains the ratio
/// 1/(1 − (ρ/4z)²): the vehicle accelerates upward at (ratio − 1)·g.
#[test]
fn ground_effect_lifts_a_hovering_vehicle_by_the_cheeseman_bennett_ratio() {
    let radius = 0.12;
    for z in [0.05, 0.1, 0.3] {
        let q = plant(|q| {
            q.params.position0[2] = z;
            q.params.aero.rotor_radius = radius;
            q.omega_cmd = [q.params.frame.hover_speed(); 4];
        });
        let want = (ground_effect_ratio(radius, z) - 1.0) * q.params.frame.g;
        assert!(
            (q.out.acceleration[2] - want).abs() < 1e-9,
            "z = {z}: {} vs {want}",
            q.out.acceleration[2]
        );
    }
}

/// The sensor outputs: at rest on the ground the accelerometer reads +g and nothing
/// accelerates; the quaternion is the attitude's; in free fall the specific force is 0.
#[test]
fn sensor_outputs_at_rest_in_free_fall_and_tilted() {
    let q = plant(|_| {});
    assert_eq!(q.out.acceleration, [0.0; 3]);
    assert!((q.out.specific_force[2] - q.params.frame.g).abs() < 1e-12);
    assert_eq!(q.out.quaternion, [1.0, 0.0, 0.0, 0.0]);
    for mode in [Dynamics::Seed, Dynamics::RigidBody] {
        let q = plant(|q| {
            q.params.dynamics = mode as i32;
            q.params.position0[2] = 5.0;
            q.params.attitude0 = [0.3, -0.2, 0.7];
        });
        assert!((q.out.acceleration[2] + q.params.frame.g).abs() < 1e-12);
        assert!(
            q.out.specific_force.iter().all(|v| v.abs() < 1e-12),
            "{:?}",
            q.out.specific_force
        );
        let [w, x, y, z] = q.out.quaternion;
        let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        let (phi, theta, psi) = r.euler_angles();
        assert!(
            (phi - 0.3).abs() < 1e-12 && (theta + 0.2).abs() < 1e-12 && (psi - 0.7).abs() < 1e-12
        );
    }
}
