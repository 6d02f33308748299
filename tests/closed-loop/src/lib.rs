//! A controller, the `Trajectory` and the `Quadrotor` models in one loop, stepped as the
//! native master's default algorithm does (reference and plant outputs at t → controller
//! sample → every model over [t, t + h]), with the tracking metrics of the run.

use fmu::{Logger, Model};
use metrics::{Metrics, Tracker};
use plant::Quadrotor;
use shared::DropIn;
use trajectory::Trajectory;

pub const H: f64 = 1e-3;

/// What changes between runs: the plant, the reference, the controller.
pub struct Setup<C> {
    pub plant: Quadrotor,
    pub trajectory: Trajectory,
    pub controller: C,
    pub duration: f64,
}

impl<C: Model + DropIn> Setup<C> {
    /// The seed scenario: rigid-body plant at rest at the origin, the seed's circle, 10 s.
    pub fn seed() -> Self {
        Setup {
            plant: Quadrotor::new(),
            trajectory: Trajectory::new(),
            controller: C::new(),
            duration: 10.0,
        }
    }
}

/// The result of one flight.
pub struct Flight {
    pub metrics: Metrics,
    /// Largest tilt of the body from the vertical (rad).
    pub max_tilt: f64,
    /// Largest position error anywhere in the run (m).
    pub max_error: f64,
    pub finite: bool,
    /// Reversals per second of the roll-moment command over 3–10 s (sign changes of its
    /// increments): a smooth law tracking the circle has a few, a chattering one hundreds.
    pub reversals_per_second: f64,
}

pub fn fly<C: Model + DropIn>(mut s: Setup<C>) -> Flight {
    let log = Logger::silent();
    s.trajectory.initialize(0.0, &log).expect("trajectory");
    s.controller.initialize(0.0, &log).expect("controller");
    s.plant.initialize(0.0, &log).expect("plant");
    let mut tracker = Tracker::new();
    let (mut max_tilt, mut max_error, mut finite) = (0.0f64, 0.0f64, true);
    let (mut last_u2, mut last_delta, mut reversals) = (None::<f64>, 0.0f64, 0usize);
    let steps = (s.duration / H).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * H;
        s.trajectory.calculate_outputs().unwrap();
        s.plant.calculate_outputs().unwrap();
        let (r, o) = (&s.trajectory.out, &s.plant.out);
        tracker.sample(
            t,
            [r.position[0], r.position[1], r.position[2], r.psi],
            [o.position[0], o.position[1], o.position[2], o.attitude[2]],
        );
        let [phi, theta, _] = o.attitude;
        max_tilt = max_tilt.max((phi.cos() * theta.cos()).clamp(-1.0, 1.0).acos());
        let e: f64 = (0..3)
            .map(|i| (r.position[i] - o.position[i]).powi(2))
            .sum();
        max_error = max_error.max(e.sqrt());
        finite &= o.position.iter().all(|v| v.is_finite());
        if k == steps || !finite {
            break;
        }
        let ports = s.controller.ports();
        ports.reference = shared::Reference {
            position: r.position,
            velocity: r.velocity,
            acceleration: r.acceleration,
            jerk: r.jerk,
            psi: r.psi,
            ..Default::default()
        };
        ports.measured = shared::Measurement {
            position: o.position,
            attitude: o.attitude,
            velocity: o.velocity,
            rates: o.rates,
            ..Default::default()
        };
        s.controller.calculate_outputs().unwrap();
        let u2 = s.controller.ports().out.u[1];
        if (metrics::WINDOW.0..=metrics::WINDOW.1).contains(&t) {
            if let Some(last) = last_u2 {
                let delta = u2 - last;
                if delta * last_delta < 0.0 {
                    reversals += 1;
                }
                if delta != 0.0 {
                    last_delta = delta;
                }
            }
            last_u2 = Some(u2);
        }
        s.plant.omega_cmd = s.controller.ports().out.omega_cmd;
        s.trajectory.do_step(t, H, &log).unwrap();
        s.controller.do_step(t, H, &log).unwrap();
        s.plant.do_step(t, H, &log).unwrap();
    }
    Flight {
        metrics: tracker.metrics().expect("a run over the window"),
        max_tilt,
        max_error,
        finite,
        reversals_per_second: reversals as f64 / (metrics::WINDOW.1 - metrics::WINDOW.0),
    }
}

fn nominal<C: Model + DropIn>() -> Flight {
    fly(Setup::<C>::seed())
}

fn perturbed<C: Model + DropIn>(mass: f64, lag: f64) -> Flight {
    let mut s = Setup::<C>::seed();
    s.plant.params.frame.m *= mass;
    s.plant.params.motor_time_constant = lag;
    fly(s)
}

/// What every drop-in law passes: on the seed circle with the rigid-body plant, RMS x, y,
/// z ≤ 0.02 m over 3–10 s without chattering; every other reference shape stable and
/// within 0.1 m; stable with +30 % unmodelled mass and a 40 ms motor lag. Panics with the
/// first miss.
pub fn check<C: Model + DropIn>() {
    check_within::<C>(0.02)
}

/// [`check`] with another bound on the seed circle's RMS errors (the seed's own law with
/// its Table 2 gains tracks to 3 cm, not 2).
pub fn check_within<C: Model + DropIn>(rms: f64) {
    let name = C::INFO.model_name;
    let f = nominal::<C>();
    let m = f.metrics;
    eprintln!(
        "{name}: nominal RMS {:?}, max tilt {:.3}, u2 reversals {:.1}/s",
        m.rms, f.max_tilt, f.reversals_per_second
    );
    assert!(
        f.reversals_per_second < 20.0,
        "{name} chatters: {} reversals/s",
        f.reversals_per_second
    );
    for (axis, e) in ["x", "y", "z"].iter().zip(m.rms) {
        assert!(e <= rms, "{name}: RMS {axis} {e} > {rms} m");
    }
    // Every other reference shape, nominal plant: stable and close.
    for shape in [
        trajectory::Shape::FigureEight,
        trajectory::Shape::Helix,
        trajectory::Shape::MinSnap,
        trajectory::Shape::Step,
    ] {
        let mut s = Setup::<C>::seed();
        s.trajectory.params.shape = shape as i32;
        let f = fly(s);
        let worst = f.metrics.rms.iter().cloned().fold(0.0, f64::max);
        eprintln!("{name}: {shape:?}: RMS {:?}", f.metrics.rms);
        assert!(
            f.finite && worst < 0.1,
            "{name} on {shape:?}: RMS {:?}",
            f.metrics.rms
        );
    }
    for (mass, lag) in [(1.3, 0.0), (1.0, 0.04), (1.3, 0.04)] {
        let f = perturbed::<C>(mass, lag);
        eprintln!(
            "{name}: mass x{mass}, lag {lag}: RMS {:?}, max error {:.3}",
            f.metrics.rms, f.max_error
        );
        assert!(f.finite, "{name}: diverged with mass x{mass}, lag {lag}");
        // Stable: the vehicle stays on the circle (errors bounded, no growth to the end).
        let worst = f.metrics.rms.iter().cloned().fold(0.0, f64::max);
        assert!(
            worst < 0.3,
            "{name}: mass x{mass}, lag {lag}: RMS {:?}",
            f.metrics.rms
        );
    }
}
