//! The filter in the loop: the seed scenario flown by CascadedPid on the Ekf's estimate,
//! the Ekf fed by the Sensors on the true plant, stepped as the native master does. The
//! filter is consistent (its average NEES over Monte Carlo runs within the χ² bounds), its
//! estimate close, and the flight within 0.15 m RMS per axis of the reference.

use cascaded_pid::CascadedPid;
use ekf::Ekf;
use fmu::{Logger, Model};
use nalgebra::{SVector, UnitQuaternion, Vector3};
use plant::Quadrotor;
use sensors::Sensors;
use shared::DropIn;
use trajectory::Trajectory;

const H: f64 = 1e-3;

/// What the truth was at each step.
#[derive(Clone, Copy)]
struct Truth {
    p: Vector3<f64>,
    v: Vector3<f64>,
    q: UnitQuaternion<f64>,
    ba: Vector3<f64>,
    bg: Vector3<f64>,
}

struct Run {
    /// (time, NEES) at the fusion horizon, every 0.1 s.
    nees: Vec<(f64, f64)>,
    /// RMS over 3–10 s of the true position's error against the reference, per axis.
    tracking: [f64; 3],
    /// RMS over 3–10 s of the estimate's (outputs', at now) position and yaw errors.
    estimate_position: f64,
    estimate_attitude: f64,
}

fn fly(seed: i32, setup: impl Fn(&mut Sensors, &mut Ekf)) -> Run {
    let log = Logger::silent();
    let mut plant = Quadrotor::new();
    let mut trajectory = Trajectory::new();
    let mut controller = CascadedPid::new();
    let mut sensors = Sensors::new();
    let mut ekf = Ekf::new();
    sensors.params.seed = seed;
    setup(&mut sensors, &mut ekf);
    trajectory.initialize(0.0, &log).unwrap();
    controller.initialize(0.0, &log).unwrap();
    plant.initialize(0.0, &log).unwrap();
    sensors.initialize(0.0, &log).unwrap();
    ekf.initialize(0.0, &log).unwrap();
    let steps = 10_000;
    let mut history: Vec<Truth> = Vec::with_capacity(steps + 1);
    let mut nees = Vec::new();
    let (mut track, mut est_p, mut est_a, mut n) = ([0.0; 3], 0.0, 0.0, 0usize);
    for k in 0..=steps {
        let t = k as f64 * H;
        trajectory.calculate_outputs().unwrap();
        plant.calculate_outputs().unwrap();
        let o = plant.out;
        let s = &mut sensors.truth;
        s.specific_force = o.specific_force;
        s.rates = o.rates;
        s.position = o.position;
        s.velocity = o.velocity;
        s.quaternion = o.quaternion;
        sensors.calculate_outputs().unwrap();
        let (ba, bg) = sensors.biases();
        let [w, x, y, z] = o.quaternion;
        let q_true = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        history.push(Truth {
            p: o.position.into(),
            v: o.velocity.into(),
            q: q_true,
            ba: ba.into(),
            bg: bg.into(),
        });
        // One struct at both ends: the bus's SensorReadings.
        ekf.input = sensors.out;
        ekf.calculate_outputs().unwrap();
        let e = ekf.out;
        let r = trajectory.out;
        if (3.0..=10.0).contains(&t) {
            for (a, sum) in track.iter_mut().enumerate() {
                *sum += (o.position[a] - r.position[a]).powi(2);
            }
            est_p += (0..3)
                .map(|a| (o.position[a] - e.position[a]).powi(2))
                .sum::<f64>();
            let [qw, qx, qy, qz] = e.quaternion;
            let q_est = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qw, qx, qy, qz));
            est_a += q_est.angle_to(&q_true).powi(2);
            n += 1;
        }
        // NEES at the fusion horizon, every 0.1 s once it is past the start.
        let f = ekf.filter;
        if k % 100 == 0 && f.time > 1.0 {
            let truth = history[(f.time / H).round() as usize];
            let mut dx = SVector::<f64, 15>::zeros();
            dx.fixed_rows_mut::<3>(0).copy_from(&(truth.p - f.x.p));
            dx.fixed_rows_mut::<3>(3).copy_from(&(truth.v - f.x.v));
            dx.fixed_rows_mut::<3>(6)
                .copy_from(&(f.x.q.inverse() * truth.q).scaled_axis());
            dx.fixed_rows_mut::<3>(9).copy_from(&(truth.ba - f.x.ba));
            dx.fixed_rows_mut::<3>(12).copy_from(&(truth.bg - f.x.bg));
            let p_inv = ekf.covariance.try_inverse().expect("P invertible");
            nees.push((f.time, (dx.transpose() * p_inv * dx)[(0, 0)]));
        }
        let ports = controller.ports();
        ports.reference = shared::Reference {
            position: r.position,
            velocity: r.velocity,
            acceleration: r.acceleration,
            jerk: r.jerk,
            psi: r.psi,
            ..Default::default()
        };
        ports.measured = shared::Measurement {
            position: e.position,
            attitude: e.attitude,
            velocity: e.velocity,
            rates: e.rates,
            ..Default::default()
        };
        controller.calculate_outputs().unwrap();
        plant.omega_cmd = controller.ports().out.omega_cmd;
        if k == steps {
            break;
        }
        trajectory.do_step(t, H, &log).unwrap();
        controller.do_step(t, H, &log).unwrap();
        plant.do_step(t, H, &log).unwrap();
        sensors.do_step(t, H, &log).unwrap();
        ekf.do_step(t, H, &log).unwrap();
    }
    Run {
        nees,
        tracking: track.map(|s| (s / n as f64).sqrt()),
        estimate_position: (est_p / n as f64).sqrt(),
        estimate_attitude: (est_a / n as f64).sqrt(),
    }
}

/// The p-quantile of χ² with k degrees of freedom (Wilson–Hilferty; within 0.1 % for
/// k ≥ 100).
fn chi2_quantile(z: f64, k: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

#[test]
fn the_filter_is_consistent_and_the_flight_tracks_within_15_cm() {
    let runs: Vec<Run> = (1..=10).map(|seed| fly(seed, |_, _| {})).collect();
    let m = runs.len() as f64;
    // Average NEES over the runs at each instant, against the two-sided 95 % χ² band of
    // 15·M degrees of freedom, divided by M.
    let (lo, hi) = (
        chi2_quantile(-1.959964, 15.0 * m) / m,
        chi2_quantile(1.959964, 15.0 * m) / m,
    );
    let instants = runs[0].nees.len();
    let mut inside = 0;
    let mut mean = 0.0;
    for j in 0..instants {
        let anees = runs.iter().map(|r| r.nees[j].1).sum::<f64>() / m;
        mean += anees / instants as f64;
        if (lo..=hi).contains(&anees) {
            inside += 1;
        } else {
            eprintln!("t = {:.1} s: ANEES {anees:.2}", runs[0].nees[j].0);
        }
    }
    let fraction = inside as f64 / instants as f64;
    eprintln!(
        "ANEES band [{lo:.2}, {hi:.2}], mean {mean:.2}, {:.0} % of {instants} instants inside",
        100.0 * fraction
    );
    for (seed, r) in runs.iter().enumerate() {
        eprintln!(
            "seed {}: tracking RMS {:.4} {:.4} {:.4} m, estimate RMS {:.4} m, {:.5} rad",
            seed + 1,
            r.tracking[0],
            r.tracking[1],
            r.tracking[2],
            r.estimate_position,
            r.estimate_attitude
        );
    }
    assert!((lo..=hi).contains(&mean), "mean ANEES {mean}");
    assert!(fraction >= 0.9, "only {:.0} % inside", 100.0 * fraction);
    for r in &runs {
        assert!(r.tracking.iter().all(|e| *e < 0.15), "{:?}", r.tracking);
        assert!(r.estimate_position < 0.03 && r.estimate_attitude < 0.02);
    }
}
