//! Physics of the Quadrotor plant, checked against closed-form results.

use nalgebra::{Matrix3, Vector3};

use fmu::{Logger, Model};
use plant::dynamics::{self, RigidState, RotorLoad, rk4};
use plant::{Dynamics, Quadrotor};

const STEP: f64 = 1e-3;
const MODES: [Dynamics; 2] = [Dynamics::Seed, Dynamics::RigidBody];

fn plant(mode: Dynamics, setup: impl FnOnce(&mut Quadrotor)) -> Quadrotor {
    let mut q = Quadrotor::new();
    q.params.dynamics = mode as i32;
    setup(&mut q);
    q.initialize(0.0, &Logger::silent())
        .expect("valid parameters");
    q.calculate_outputs().unwrap();
    q
}

/// Steps the plant for `duration` with the command produced by `command(t)`.
fn fly(q: &mut Quadrotor, duration: f64, mut command: impl FnMut(f64) -> [f64; 4]) {
    let steps = (duration / STEP).round() as usize;
    for k in 0..steps {
        let t = k as f64 * STEP;
        q.omega_cmd = command(t);
        q.do_step(t, STEP, &Logger::silent()).expect("step");
        q.calculate_outputs().unwrap();
    }
}

/// Rotor speeds that produce the virtual inputs `u` on the default airframe.
fn speeds_for(q: &Quadrotor, u: [f64; 4]) -> [f64; 4] {
    q.params.frame.inverse_map(u).map(f64::sqrt)
}

#[test]
fn hover_holds_position_in_both_modes() {
    for mode in MODES {
        let mut q = plant(mode, |q| {
            q.params.position0 = [0.3, -0.2, 1.0];
        });
        let w = q.params.frame.hover_speed();
        fly(&mut q, 10.0, |_| [w; 4]);
        let p = q.out.position;
        let drift = (Vector3::from(p) - Vector3::new(0.3, -0.2, 1.0)).norm();
        assert!(drift <= 1e-9, "{mode:?}: hover drifted {drift} m to {p:?}");
        assert!(
            q.out.attitude.iter().all(|a| a.abs() < 1e-12),
            "{mode:?}: {:?}",
            q.out.attitude
        );
    }
}

#[test]
fn free_fall_follows_half_g_t_squared() {
    for mode in MODES {
        let mut q = plant(mode, |q| {
            q.params.ground_contact = false;
            q.params.position0[2] = 2.0;
        });
        let g = q.params.frame.g;
        for second in 1..=3 {
            fly(&mut q, 1.0, |_| [0.0; 4]);
            let t = second as f64;
            let expected = 2.0 - g * t * t / 2.0;
            assert!(
                (q.out.position[2] - expected).abs() < 1e-9,
                "{mode:?} t={t}: z = {}",
                q.out.position[2]
            );
            assert!((q.out.velocity[2] + g * t).abs() < 1e-9);
        }
    }
}

#[test]
fn ground_stops_a_falling_body() {
    let mut q = plant(Dynamics::RigidBody, |q| q.params.position0[2] = 0.5);
    fly(&mut q, 2.0, |_| [0.0; 4]);
    assert_eq!(q.out.position[2], 0.0);
    assert_eq!(q.out.velocity, [0.0; 3]);
}

#[test]
fn pure_yaw_moment_gives_psi_double_dot_u4_over_jz() {
    for mode in MODES {
        let mut q = plant(mode, |q| q.params.position0[2] = 1.0);
        let (m, g, jz) = (q.params.frame.m, q.params.frame.g, q.params.frame.jz);
        let u4 = 0.01;
        let w = speeds_for(&q, [m * g, 0.0, 0.0, u4]);
        fly(&mut q, 1.0, |_| w);
        let psi_dd = u4 / jz;
        assert!(
            (q.out.attitude[2] - psi_dd / 2.0).abs() < 1e-9,
            "{mode:?}: psi = {}",
            q.out.attitude[2]
        );
        assert!(
            (q.out.rates[2] - psi_dd).abs() < 1e-9,
            "{mode:?}: r = {}",
            q.out.rates[2]
        );
        assert!(q.out.attitude[0].abs() < 1e-12 && q.out.attitude[1].abs() < 1e-12);
        assert!((q.out.position[2] - 1.0).abs() < 1e-9);
    }
}

/// Faster rotor 2 at (+l, +l), spinning CCW: rolls right (+p), pitches nose down (−q)
/// and yaws clockwise (−r) from the drag reaction — the signs of docs/conventions.md.
#[test]
fn a_single_rotor_moves_the_body_as_its_hub_position_says() {
    for mode in MODES {
        let mut q = plant(mode, |q| q.params.position0[2] = 1.0);
        let w = q.params.frame.hover_speed();
        fly(&mut q, 0.05, |_| [w, w * 1.01, w, w]);
        let [p, qq, r] = q.out.rates;
        assert!(
            p > 1e-3 && qq < -1e-3 && r < -1e-5,
            "{mode:?}: rates {:?}",
            q.out.rates
        );
        assert!(
            (p + qq).abs() < 1e-3 * p,
            "rotor 2 sits on the diagonal: |p| = |q|, got {p}, {qq}"
        );
    }
}

/// Runs both modes on the same open-loop command and returns the largest difference in
/// position (m) and attitude (rad).
fn mode_difference(command: impl Fn(f64) -> [f64; 4] + Copy, duration: f64) -> (f64, f64) {
    let run = |mode| {
        let mut q = plant(mode, |q| q.params.position0[2] = 5.0);
        let mut trace = Vec::new();
        let steps = (duration / STEP).round() as usize;
        for k in 0..steps {
            let t = k as f64 * STEP;
            q.omega_cmd = command(t);
            q.do_step(t, STEP, &Logger::silent()).unwrap();
            q.calculate_outputs().unwrap();
            trace.push((q.out.position, q.out.attitude));
        }
        trace
    };
    let (a, b) = (run(Dynamics::Seed), run(Dynamics::RigidBody));
    let mut dp: f64 = 0.0;
    let mut da: f64 = 0.0;
    for ((pa, aa), (pb, ab)) in a.iter().zip(&b) {
        dp = dp.max((Vector3::from(*pa) - Vector3::from(*pb)).norm());
        da = da.max((Vector3::from(*aa) - Vector3::from(*ab)).amax());
    }
    (dp, da)
}

#[test]
fn modes_agree_on_a_gentle_manoeuvre_and_differ_on_an_aggressive_one() {
    let probe = Quadrotor::new();
    let frame = probe.params.frame;
    let weight = frame.m * frame.g;
    // Gentle: a small roll doublet, then a small pitch doublet (peak tilt ≈ 0.6°).
    let gentle = move |t: f64| {
        let pulse = |t0: f64| {
            if (t0..t0 + 0.25).contains(&t) {
                1.0
            } else if (t0 + 0.25..t0 + 0.5).contains(&t) {
                -1.0
            } else {
                0.0
            }
        };
        let u = [weight, 0.002 * pulse(0.0), 0.002 * pulse(0.6), 0.0];
        frame.inverse_map(u).map(f64::sqrt)
    };
    let (dp, da) = mode_difference(gentle, 2.0);
    assert!(dp < 1e-3 && da < 1e-3, "gentle: {dp} m, {da} rad");
    // Aggressive: roll and yaw together at high rates, where eta_dot != Omega matters.
    let aggressive = move |t: f64| {
        let u = if t < 0.4 {
            [weight, 0.05, 0.03, 0.02]
        } else {
            [weight, 0.0, 0.0, 0.0]
        };
        frame.inverse_map(u).map(|w2| w2.max(0.0).sqrt())
    };
    let (dp, da) = mode_difference(aggressive, 1.0);
    assert!(da > 0.05, "aggressive: attitude differs by only {da} rad");
    assert!(dp > 1e-3, "aggressive: position differs by only {dp} m");
}

/// A tumbling body with an asymmetric inertia, integrated by the plant's own RK4 and
/// equations, without renormalising the quaternion.
fn tumble(duration: f64, mut check: impl FnMut(&RigidState)) {
    let mut q = Quadrotor::new();
    q.params.frame.jx = 0.02;
    q.params.frame.jy = 0.03;
    q.params.frame.jz = 0.046;
    let j = q.params.inertia();
    let j_inv = j.try_inverse().unwrap();
    let frame = q.params.frame;
    let load = RotorLoad::ideal([0.0; 4]);
    let mut x = RigidState::zeros();
    x[6] = 1.0;
    x[10] = 1.0;
    x[11] = 2.5;
    x[12] = 0.5;
    for _ in 0..(duration / STEP).round() as usize {
        x = rk4(&x, STEP, |_, x| {
            dynamics::rigid_body(&frame, &j, &j_inv, x, &load)
        });
        check(&x);
    }
}

#[test]
fn quaternion_norm_stays_one_without_renormalisation() {
    let mut worst: f64 = 0.0;
    tumble(10.0, |x| {
        worst = worst.max((x.fixed_rows::<4>(6).norm() - 1.0).abs())
    });
    assert!(worst < 1e-9, "quaternion norm drifted by {worst}");
}

#[test]
fn torque_free_spin_conserves_inertial_angular_momentum() {
    let j = Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.046));
    let momentum = |x: &RigidState| {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            x[6], x[7], x[8], x[9],
        ));
        q * (j * Vector3::new(x[10], x[11], x[12]))
    };
    let mut first = None;
    let mut worst: f64 = 0.0;
    let mut body_rate_change: f64 = 0.0;
    tumble(10.0, |x| {
        let l = momentum(x);
        let l0 = *first.get_or_insert(l);
        worst = worst.max((l - l0).norm() / l0.norm());
        body_rate_change = body_rate_change.max((x[11] - 2.5).abs());
    });
    assert!(
        body_rate_change > 0.5,
        "the body rates should change ({body_rate_change}) for this to test anything"
    );
    assert!(
        worst < 1e-8,
        "inertial angular momentum drifted by {worst} (relative)"
    );
}

#[test]
fn torque_free_spin_in_the_plant_conserves_momentum_and_energy() {
    let mut q = plant(Dynamics::RigidBody, |q| {
        q.params.ground_contact = false;
        q.params.frame.jx = 0.02;
        q.params.frame.jy = 0.03;
        q.params.rates0 = [1.0, 2.5, 0.5];
    });
    let j = q.params.inertia();
    let state = |q: &Quadrotor| {
        let w = q.body_rates();
        (q.attitude() * (j * w), 0.5 * w.dot(&(j * w)))
    };
    let (l0, e0) = state(&q);
    fly(&mut q, 10.0, |_| [0.0; 4]);
    let (l1, e1) = state(&q);
    assert!((l1 - l0).norm() / l0.norm() < 1e-8, "{l0} -> {l1}");
    assert!((e1 - e0).abs() / e0 < 1e-8, "{e0} -> {e1}");
    assert!((q.quaternion_norm() - 1.0).abs() < 1e-12);
}

#[test]
fn constant_roll_rate_turns_phi_linearly() {
    let mut q = plant(Dynamics::RigidBody, |q| {
        q.params.ground_contact = false;
        q.params.rates0 = [0.5, 0.0, 0.0];
    });
    fly(&mut q, 2.0, |_| [0.0; 4]);
    assert!(
        (q.out.attitude[0] - 1.0).abs() < 1e-9,
        "phi = {}",
        q.out.attitude[0]
    );
}

#[test]
fn motor_lag_is_first_order() {
    let mut q = plant(Dynamics::RigidBody, |q| q.params.motor_time_constant = 0.05);
    fly(&mut q, 0.05, |_| [400.0; 4]);
    let expected = 400.0 * (1.0 - (-1.0f64).exp());
    assert!(
        (q.out.omega[0] - expected).abs() < 1e-9,
        "omega = {}",
        q.out.omega[0]
    );
    fly(&mut q, 0.01, |_| [5000.0; 4]);
    assert!(q.out.omega[0] <= q.params.omega_max);
}

/// Spinning up the CCW rotors raises h_r along +z_b; the body reacts with −ḣ_r, a
/// negative yaw acceleration, even with no drag torque (kd = 0).
#[test]
fn rotor_acceleration_reaction_yaws_the_body() {
    for mode in MODES {
        let mut q = plant(mode, |q| {
            q.params.ground_contact = false;
            q.params.frame.kd = 0.0;
            q.params.rotor_inertia = 1e-4;
            q.params.motor_time_constant = 0.02;
        });
        fly(&mut q, 0.1, |_| [300.0, 300.0, 0.0, 0.0]);
        // r = −ΔH/Jz exactly: angular momentum about z is shared between body and rotors.
        let h = 1e-4 * (q.out.omega[0] + q.out.omega[1]);
        assert!(
            (q.out.rates[2] + h / q.params.frame.jz).abs() < 1e-7 * h / q.params.frame.jz,
            "{mode:?}: r = {} vs {}",
            q.out.rates[2],
            -h / q.params.frame.jz
        );
    }
}

/// With rotor momentum h_r along z_b and a pitch rate q, the gyroscopic torque −Ω × h_r
/// has an x component −q·h_r.
#[test]
fn rotor_gyroscopic_torque_couples_pitch_into_roll() {
    let mut q = plant(Dynamics::RigidBody, |q| {
        q.params.ground_contact = false;
        q.params.frame.kd = 0.0;
        q.params.rotor_inertia = 1e-4;
        q.params.rates0 = [0.0, 0.2, 0.0];
    });
    // Rotors 1, 2 (CCW) at 500, rotors 3, 4 off: h_r = 1e-4 · 1000 = 0.1 N·m·s.
    // Thrusts of rotors 1 and 2 cancel in roll and pitch (hubs at ∓(l, l)).
    fly(&mut q, 0.01, |_| [500.0, 500.0, 0.0, 0.0]);
    let p_dot_expected = -0.2 * 0.1 / q.params.frame.jx;
    let p_dot = q.out.rates[0] / 0.01;
    assert!(
        (p_dot - p_dot_expected).abs() < 0.01 * p_dot_expected.abs(),
        "p' = {p_dot} vs {p_dot_expected}"
    );
}

#[test]
fn dynamics_override_selects_the_mode() {
    let mut q = Quadrotor::new();
    assert_eq!(q.params.dynamics(), Dynamics::RigidBody);
    q.params.dynamics_override = Dynamics::Seed as i32;
    assert_eq!(q.params.dynamics(), Dynamics::Seed);
    q.params.dynamics = Dynamics::Seed as i32;
    q.params.dynamics_override = Dynamics::RigidBody as i32;
    assert_eq!(q.params.dynamics(), Dynamics::RigidBody);
    q.params.dynamics_override = 0;
    assert_eq!(q.params.dynamics(), Dynamics::Seed);
}

/// Tumbling freely in pitch (no gravity, no thrust) through several loops: the reported
/// angles stay in their documented ranges in both modes, and after each whole loop the
/// attitude outputs are back where they started — psi does not drift by π at each pass
/// through θ = ±90° (it did: −2π after one loop).
#[test]
fn angles_stay_in_range_and_return_after_a_loop() {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    // Exactly through ±90° (the ZYX angles flip), and with some roll (the heading swings).
    for (mode, roll) in [
        (MODES[0], 0.0),
        (MODES[1], 0.0),
        (MODES[0], 0.2),
        (MODES[1], 0.2),
    ] {
        let rate = 1.0;
        let mut q = plant(mode, |q| {
            q.params.frame.g = 0.0;
            q.params.position0[2] = 10.0;
            q.params.attitude0 = [roll, 0.0, 0.3];
            q.params.rates0 = [0.0, rate, 0.0];
        });
        let start = q.out.attitude;
        let loop_steps = (TAU / rate / STEP).round() as usize;
        let mut largest_jump: f64 = 0.0;
        let mut previous = start;
        for k in 0..3 * loop_steps {
            q.do_step(k as f64 * STEP, STEP, &Logger::silent()).unwrap();
            q.calculate_outputs().unwrap();
            let [phi, theta, psi] = q.out.attitude;
            assert!(phi > -PI && phi <= PI, "{mode:?}: phi {phi}");
            assert!(theta.abs() <= FRAC_PI_2, "{mode:?}: theta {theta}");
            largest_jump = largest_jump.max((psi - previous[2]).abs());
            previous = q.out.attitude;
            if (k + 1) % loop_steps == 0 {
                let t = (k + 1) as f64 * STEP;
                // The loop closes at t = 2π/rate, up to the step's rounding of 2π.
                let tolerance = 2.0 * rate * (t - TAU * ((k + 1) / loop_steps) as f64).abs() + 1e-6;
                for i in 0..3 {
                    assert!(
                        (q.out.attitude[i] - start[i]).abs() < tolerance,
                        "{mode:?}: after loop {}: {:?} vs {start:?}",
                        (k + 1) / loop_steps,
                        q.out.attitude
                    );
                }
            }
        }
        // Never more than a flip of π or the uncounted swing through ±π near vertical.
        assert!(
            largest_jump < TAU + 0.1,
            "{mode:?}: psi jumped by {largest_jump}"
        );
        if roll == 0.0 {
            assert!(
                largest_jump < PI + 0.1,
                "{mode:?}: psi jumped by {largest_jump}"
            );
        }
    }
}

#[test]
fn a_roll_of_minus_pi_is_reported_as_plus_pi() {
    for mode in MODES {
        let q = plant(mode, |q| {
            q.params.attitude0 = [-std::f64::consts::PI, 0.0, 0.0]
        });
        assert_eq!(q.out.attitude[0], std::f64::consts::PI, "{mode:?}");
    }
}

/// A vehicle resting tilted on the ground, with less thrust than its weight, stays where
/// it is (it used to slide 1.17 mm/s: the step's sideways motion was kept).
#[test]
fn a_vehicle_resting_tilted_on_the_ground_does_not_slide() {
    for mode in MODES {
        let mut q = plant(mode, |q| q.params.attitude0 = [0.3, -0.2, 0.0]);
        let w = q.params.frame.hover_speed() * 0.7;
        fly(&mut q, 2.0, |_| [w; 4]);
        assert_eq!(q.out.position, [0.0; 3], "{mode:?}");
        assert_eq!(q.out.velocity, [0.0; 3], "{mode:?}");
    }
}

/// A spin about the vertical counts its turns: psi grows past 2π without a jump.
#[test]
fn a_yaw_spin_counts_whole_turns() {
    for mode in MODES {
        let mut q = plant(mode, |q| {
            q.params.frame.g = 0.0;
            q.params.position0[2] = 10.0;
            q.params.rates0 = [0.0, 0.0, 2.0];
        });
        let mut previous = q.out.attitude[2];
        for k in 0..10_000 {
            q.do_step(k as f64 * STEP, STEP, &Logger::silent()).unwrap();
            q.calculate_outputs().unwrap();
            let psi = q.out.attitude[2];
            assert!(
                (psi - previous - 2.0 * STEP).abs() < 1e-9,
                "{mode:?}: {previous} -> {psi}"
            );
            previous = psi;
        }
        assert!((previous - 20.0).abs() < 1e-6, "{mode:?}: {previous}");
    }
}
