//! The controller alone and in closed loop with the plant and the reference, stepped
//! Gauss-Seidel style (reference and plant outputs at t → controller → plant over [t, t+h]).

use cascaded_pid::CascadedPid;
use fmu::{Logger, Model};
use plant::{Dynamics, Quadrotor};
use trajectory::{Shape, Trajectory};

const H: f64 = 1e-3;

fn controller() -> CascadedPid {
    let mut c = CascadedPid::new();
    c.initialize(0.0, &Logger::silent()).unwrap();
    c
}

#[test]
fn zero_error_gives_the_hover_speeds() {
    let mut c = controller();
    c.ports.reference.position = [0.4, -0.3, 2.0];
    c.ports.measured.position = [0.4, -0.3, 2.0];
    c.compute();
    let w = airframe::TABLE1.hover_speed();
    for cmd in c.ports.out.omega_cmd {
        assert!((cmd - w).abs() < 1e-9, "{:?} vs {w}", c.ports.out.omega_cmd);
    }
    assert_eq!(c.ports.out.phi_des, 0.0);
    assert_eq!(c.ports.out.theta_des, 0.0);
}

#[test]
fn rotor_commands_reproduce_the_requested_u() {
    let mut c = controller();
    c.ports.reference.position = [0.2, 0.1, 1.2];
    c.ports.measured.attitude = [0.01, -0.02, 0.001];
    c.ports.measured.position[2] = 1.0;
    c.compute();
    let w2 = c.ports.out.omega_cmd.map(|w| w * w);
    let limit = c.ports.vehicle.omega_max * c.ports.vehicle.omega_max;
    assert!(
        w2.iter().all(|&w| w > 0.0 && w < limit),
        "the request must be feasible: {w2:?}"
    );
    let u = c.ports.vehicle.frame.forward_map(w2);
    for i in 0..4 {
        assert!(
            (u[i] - c.ports.out.u[i]).abs() < 1e-9 * (1.0 + c.ports.out.u[i].abs()),
            "{u:?} vs {:?}",
            c.ports.out.u
        );
    }
}

#[test]
fn each_channel_pushes_the_right_way() {
    let mut c = controller();
    c.ports.reference.position = [1.0, 0.0, 0.0];
    c.compute();
    assert!(
        c.ports.out.theta_des > 0.0 && c.ports.out.phi_des == 0.0,
        "+e_x must pitch nose down toward +x"
    );
    c.ports.reference.position = [0.0, 1.0, 0.0];
    c.compute();
    assert!(
        c.ports.out.phi_des < 0.0 && c.ports.out.theta_des == 0.0,
        "+e_y must roll toward +y (phi < 0)"
    );
    c.ports.reference.position = [0.0, 0.0, 1.0];
    c.compute();
    let weight = c.ports.vehicle.frame.m * c.ports.vehicle.frame.g;
    assert!(c.ports.out.u[0] > weight, "+e_z must raise the thrust");
    c.ports.reference.position = [0.0; 3];
    c.ports.reference.psi = 0.3;
    c.compute();
    assert!(
        c.ports.out.u[3] > 0.0 && c.ports.out.u[1] == 0.0 && c.ports.out.u[2] == 0.0,
        "+e_psi must yaw positive"
    );
    c.ports.reference.psi = 0.0;
    c.ports.measured.attitude = [0.1, 0.0, 0.0];
    c.compute();
    assert!(
        c.ports.out.u[1] < 0.0,
        "a positive roll must be rolled back"
    );
}

#[test]
fn tilt_limit_and_integrator_clamp_hold() {
    let mut c = controller();
    c.ports.reference.position = [100.0, 0.0, 1.0];
    for k in 0..5000 {
        // As the export layer does for this model (STEPS_FROM_OUTPUTS).
        c.calculate_outputs().unwrap();
        c.do_step(k as f64 * H, H, &Logger::silent()).unwrap();
    }
    c.compute();
    assert_eq!(c.ports.out.theta_des, c.params.max_tilt);
    let i = c.integrals();
    assert_eq!(i[0], c.params.integral_limit_xy);
    assert_eq!(i[2], c.params.integral_limit_z);
}

/// One sample of a closed-loop run.
#[allow(dead_code)]
struct Sample {
    t: f64,
    reference: [f64; 4],
    pose: [f64; 4],
    attitude: [f64; 3],
    velocity: [f64; 3],
}

fn fly(
    dynamics: Dynamics,
    duration: f64,
    setup: impl FnOnce(&mut Trajectory, &mut CascadedPid),
) -> Vec<Sample> {
    let log = Logger::silent();
    let mut traj = Trajectory::new();
    let mut ctrl = CascadedPid::new();
    let mut plant = Quadrotor::new();
    plant.params.dynamics = dynamics as i32;
    setup(&mut traj, &mut ctrl);
    traj.initialize(0.0, &log).unwrap();
    ctrl.initialize(0.0, &log).unwrap();
    plant.initialize(0.0, &log).unwrap();
    let mut samples = Vec::new();
    let steps = (duration / H).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * H;
        // What the export layer does before a master reads outputs.
        traj.calculate_outputs().unwrap();
        plant.calculate_outputs().unwrap();
        let r = &traj.out;
        let o = &plant.out;
        samples.push(Sample {
            t,
            reference: [r.position[0], r.position[1], r.position[2], r.psi],
            pose: [o.position[0], o.position[1], o.position[2], o.attitude[2]],
            attitude: o.attitude,
            velocity: o.velocity,
        });
        if k == steps {
            break;
        }
        ctrl.ports.reference = shared::Reference {
            position: r.position,
            velocity: r.velocity,
            acceleration: r.acceleration,
            jerk: r.jerk,
            psi: r.psi,
            ..Default::default()
        };
        ctrl.ports.measured = shared::Measurement {
            position: o.position,
            attitude: o.attitude,
            velocity: o.velocity,
            rates: o.rates,
            ..Default::default()
        };
        ctrl.calculate_outputs().unwrap();
        plant.omega_cmd = ctrl.ports.out.omega_cmd;
        traj.do_step(t, H, &log).unwrap();
        ctrl.do_step(t, H, &log).unwrap();
        plant.do_step(t, H, &log).unwrap();
    }
    samples
}

/// RMS of the reference−output error of channel `i` over 3 s ≤ t ≤ 10 s.
fn rms(samples: &[Sample], i: usize) -> f64 {
    let window: Vec<f64> = samples
        .iter()
        .filter(|s| (3.0..=10.0).contains(&s.t))
        .map(|s| s.reference[i] - s.pose[i])
        .collect();
    (window.iter().map(|e| e * e).sum::<f64>() / window.len() as f64).sqrt()
}

fn max_abs(samples: &[Sample], i: usize) -> f64 {
    samples
        .iter()
        .filter(|s| (3.0..=10.0).contains(&s.t))
        .map(|s| (s.reference[i] - s.pose[i]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn positive_x_error_tilts_the_vehicle_toward_plus_x() {
    let run = fly(Dynamics::RigidBody, 0.6, |t, _| {
        t.params.shape = Shape::Hover as i32;
        t.params.center = [0.5, 0.0];
    });
    let end = run.last().unwrap();
    assert!(end.attitude[1] > 0.01, "theta = {}", end.attitude[1]);
    assert!(end.velocity[0] > 0.05, "vx = {}", end.velocity[0]);
}

#[test]
fn seed_scenario_meets_the_tracking_bounds_in_both_modes() {
    for mode in [Dynamics::Seed, Dynamics::RigidBody] {
        let run = fly(mode, 10.0, |_, _| {});
        let (x, y, z, yaw) = (rms(&run, 0), rms(&run, 1), rms(&run, 2), max_abs(&run, 3));
        assert!(x <= 0.04 && y <= 0.04, "{mode:?}: RMS x {x}, y {y}");
        assert!(z <= 0.03, "{mode:?}: RMS z {z}");
        assert!(yaw <= 0.05, "{mode:?}: max yaw error {yaw}");
        // The errors are not zero either: the laws leave a residual the seed also reports.
        assert!(
            x > 1e-3 && z > 1e-4,
            "{mode:?}: suspiciously perfect tracking {x} {z}"
        );
    }
}

/// Without the reference acceleration the position loop is a PID on a moving target:
/// for the linearised loop `E/R = s³ / (s³ + Kd·s² + Kp·s + Ki)` at `s = jω`, so a circle of
/// radius R lags with amplitude `R·|E/R|` per axis, RMS `R·|E/R|/√2` (≈0.3 m here).
#[test]
fn without_feedforward_the_lag_matches_the_linear_prediction() {
    let run = fly(Dynamics::RigidBody, 10.0, |_, c| {
        c.params.accel_feedforward = false
    });
    let g = cascaded_pid::TABLE2[0];
    let w: f64 = 1.0;
    // |jw³| / |(jw)³ + Kd (jw)² + Kp jw + Ki| = w³ / |(Ki − Kd w²) + j(Kp w − w³)|
    let re = g.ki - g.kd * w * w;
    let im = g.kp * w - w * w * w;
    let predicted = w.powi(3) / (re * re + im * im).sqrt() / 2f64.sqrt();
    let (x, y) = (rms(&run, 0), rms(&run, 1));
    assert!((0.25..0.35).contains(&predicted), "{predicted}");
    for e in [x, y] {
        assert!(
            (e - predicted).abs() < 0.15 * predicted,
            "RMS {e} vs linear prediction {predicted}"
        );
    }
}
