//! Every model but the drop-in controllers (each checks itself: `conformance::drop_in_tests!`)
//! under extreme but legal inputs, parameters and steps: finite outputs, or a refusal with
//! a message (`conformance::check_extremes`).

use conformance::{Sample, check_extremes};

/// Random mixtures of extreme inputs per model, beside every input alone at each extreme.
const MIXES: usize = 300;

#[test]
fn trajectory_stays_finite_or_says_why() {
    for shape in 1..=7 {
        check_extremes::<trajectory::Trajectory>(
            &Sample::new(&[("shape", f64::from(shape))]),
            20,
            &[],
        );
    }
}

#[test]
fn wind_stays_finite_or_says_why() {
    let gusty = [("w20", 15.0), ("gust_x", 3.0), ("gust_duration", 2.0)];
    check_extremes::<wind::Wind>(&Sample::new(&gusty), MIXES, &[]);
}

#[test]
fn sensors_stay_finite_or_say_why() {
    check_extremes::<sensors::Sensors>(&Sample::new(&[]), MIXES, &[]);
}

#[test]
fn ekf_stays_finite_or_says_why() {
    check_extremes::<ekf::Ekf>(&Sample::new(&[]), MIXES, &[]);
}

#[test]
fn world_stays_finite_or_says_why() {
    const COURSE: &str = r#"{"obstacle": [
        {"shape": "cylinder", "center": [1.5, 1.5], "radius": 0.15, "top": 3},
        {"shape": "box", "center": [2, -3, 0.5], "size": [0.5, 0.5, 1], "yaw": 45},
        {"shape": "sphere", "center": [0, 0, 2.6], "radius": 0.5}]}"#;
    let sample = Sample::new(&[("vehicles", 3.0)]).text("world", COURSE);
    check_extremes::<world::World>(&sample, MIXES, &[]);
    let crashing = Sample::new(&[("vehicles", 3.0), ("contact", 1.0), ("ray_noise", 0.1)])
        .text("world", COURSE);
    check_extremes::<world::World>(&crashing, MIXES, &[]);
}

#[test]
fn avoidance_stays_finite_or_says_why() {
    check_extremes::<avoidance::Avoidance>(&Sample::new(&[]), MIXES, &[]);
    let field = Sample::new(&[("potential_field", 1.0)]);
    check_extremes::<avoidance::Avoidance>(&field, MIXES, &[]);
}

#[test]
fn downwash_stays_finite_or_says_why() {
    let stack = [("vehicles", 3.0), ("z_2", 1.5), ("x_2", 0.05), ("z_3", 2.0)];
    check_extremes::<downwash::Downwash>(&Sample::new(&stack), MIXES, &[]);
}

#[test]
fn quadrotor_stays_finite_or_says_why() {
    for dynamics in [1.0, 2.0] {
        let sample = Sample::new(&[("dynamics", dynamics), ("z0", 1.0)]);
        // Pacing to the wall clock (realtime_factor = 1e-300 waits for ages, as asked) and
        // the telemetry port are not the model's arithmetic.
        check_extremes::<plant::Quadrotor>(&sample, MIXES, &["realtime_factor", "telemetry_port"]);
    }
}

#[test]
fn swarm_stays_finite_or_says_why() {
    let sample = Sample::new(&[
        ("vehicles", 3.0),
        ("start_time", 0.0),
        ("x_2", 1.0),
        ("y_3", 1.0),
    ])
    .text("goals", "3 0 2; -3 0 2; 0 3 1.5");
    check_extremes::<swarm::Swarm>(&sample, MIXES, &[]);
}
