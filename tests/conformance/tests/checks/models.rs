//! Every quadfmu model against their own variable tables: exact dependencies, and
//! outputs through the C API equal to the model's after every call.

use conformance::{
    Sample, check_against_the_model, check_declared_dependencies, check_dependencies,
};

use plant::Quadrotor;
use trajectory::Trajectory;

fn hover() -> f64 {
    airframe::TABLE1.hover_speed()
}

// --- Quadrotor ---------------------------------------------------------------------------

fn plant_samples() -> Vec<Sample> {
    let w = hover();
    let flying = [
        ("omega_cmd[1]", w * 1.01),
        ("omega_cmd[2]", w * 0.99),
        ("omega_cmd[3]", w * 1.02),
        ("omega_cmd[4]", w),
        ("z0", 2.0),
        ("x0", 0.3),
        ("y0", -0.2),
        ("phi0", 0.1),
        ("theta0", -0.2),
        ("psi0", 0.4),
        ("vx0", 0.5),
        ("vy0", -0.3),
        ("vz0", 0.2),
        ("p0", 0.3),
        ("q0", -0.2),
        ("r0", 0.1),
    ];
    let mut samples = Vec::new();
    for dynamics in [1.0, 2.0] {
        let mut values = flying.to_vec();
        values.push(("dynamics", dynamics));
        samples.push(Sample::new(&values).after(20, 1e-3));
        values.push(("motor_time_constant", 0.02));
        values.push(("rotor_inertia", 3e-5));
        samples.push(Sample::new(&values).after(20, 1e-3));
    }
    samples.push(Sample::new(&[]).after(5, 1e-3));
    // Aerodynamics on: the acceleration outputs depend on every coefficient.
    let mut windy = flying.to_vec();
    windy.extend([
        ("drag_x", 0.1),
        ("drag_y", 0.12),
        ("drag_z", 0.2),
        ("rotor_drag", 1e-3),
        ("rotor_drag_axial", 5e-4),
        ("flapping", 1e-4),
        ("rotor_radius", 0.12),
        ("wind_x", 3.0),
        ("wind_y", -2.0),
        ("wind_z", 0.5),
    ]);
    samples.push(Sample::new(&windy).after(20, 1e-3));
    // Propulsion on: BEMT propellers, motors under speed-holding ESCs, then under
    // throttle control, on a battery (docs/propulsion.md).
    let mut powered = flying.to_vec();
    powered.extend([
        ("bemt", 1.0),
        ("rotor_inertia", 3e-5),
        ("wind_x", 3.0),
        ("wind_y", -2.0),
        ("wind_z", 0.5),
    ]);
    samples.push(
        Sample::new(&powered)
            .text("propeller_file", PROPELLER)
            .after(20, 1e-3),
    );
    powered.extend([
        ("electric", 1.0),
        ("battery", 1.0),
        ("motor_time_constant", 0.02),
    ]);
    samples.push(
        Sample::new(&powered)
            .text("propeller_file", PROPELLER)
            .after(20, 1e-3),
    );
    powered.extend([
        ("throttle_control", 1.0),
        ("throttle[1]", 0.6),
        ("throttle[2]", 0.62),
        ("throttle[3]", 0.58),
        ("throttle[4]", 0.61),
    ]);
    samples.push(
        Sample::new(&powered)
            .text("propeller_file", PROPELLER)
            .after(20, 1e-3),
    );
    samples
}

const PROPELLER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../propulsion/propellers/apcsf-10x4.7.toml"
);

#[test]
fn quadrotor_declares_exactly_its_dependencies() {
    check_dependencies::<Quadrotor>(&plant_samples());
}

#[test]
fn quadrotor_outputs_through_the_c_api_are_the_models() {
    let w = hover();
    let ranges: Vec<(&str, f64, f64)> = (1..=4)
        .map(|i| {
            (
                [
                    "omega_cmd[1]",
                    "omega_cmd[2]",
                    "omega_cmd[3]",
                    "omega_cmd[4]",
                ][i - 1],
                0.9 * w,
                1.1 * w,
            )
        })
        .chain([
            ("wind_x", -3.0, 3.0),
            ("wind_y", -3.0, 3.0),
            ("wind_z", -1.0, 1.0),
        ])
        .collect();
    for sample in plant_samples() {
        check_against_the_model::<Quadrotor>(&sample, &ranges, 400);
    }
}

// --- Trajectory --------------------------------------------------------------------------

fn trajectory_samples() -> Vec<Sample> {
    let mut samples = Vec::new();
    for shape in [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0] {
        for start in [0.0, 0.7, 1.5] {
            let values = [
                ("shape", shape),
                ("center_x", 0.2),
                ("center_y", -0.1),
                ("phase", 0.3),
                ("yaw", 0.2),
                ("step_z", 0.5),
                ("step_y", 0.4),
            ];
            samples.push(Sample::new(&values).at(start).after(3, 0.1));
        }
    }
    samples
}

#[test]
fn trajectory_declares_exactly_its_dependencies() {
    check_dependencies::<Trajectory>(&trajectory_samples());
}

#[test]
fn trajectory_outputs_through_the_c_api_are_the_models() {
    for sample in trajectory_samples() {
        check_against_the_model::<Trajectory>(&sample, &[], 100);
    }
}

// --- Wind ----------------------------------------------------------------------------------

/// Calm, a mean wind with a gust, and turbulence (whose intensities follow the altitude).
fn wind_samples() -> Vec<Sample> {
    vec![
        Sample::new(&[]).after(3, 1e-2),
        Sample::new(&[
            ("mean_x", 2.0),
            ("gust_y", 1.5),
            ("gust_start", 0.01),
            ("gust_duration", 0.1),
        ])
        .after(4, 1e-2),
        Sample::new(&[
            ("w20", 15.4),
            ("z", 20.0),
            ("seed", 5.0),
            ("turbulence_airspeed", 8.0),
        ])
        .after(10, 1e-2),
    ]
}

#[test]
fn wind_declares_exactly_its_dependencies() {
    check_dependencies::<wind::Wind>(&wind_samples());
}

#[test]
fn wind_outputs_through_the_c_api_are_the_models() {
    for sample in wind_samples() {
        check_against_the_model::<wind::Wind>(&sample, &[("z", 5.0, 200.0)], 300);
    }
}

// --- Sensors -------------------------------------------------------------------------------

/// A flying truth (every input away from 0), sampled where every sensor is due (0.1 s: the
/// IMU, GPS, barometer and magnetometer grids meet), with and without GPS latency.
fn sensor_samples() -> Vec<Sample> {
    let truth = [
        ("specific_force_x", 0.3),
        ("specific_force_y", -0.2),
        ("specific_force_z", 9.9),
        ("p", 0.1),
        ("q", -0.05),
        ("r", 0.02),
        ("x", 1.0),
        ("y", -2.0),
        ("z", 3.0),
        ("vx", 0.5),
        ("vy", 0.4),
        ("vz", -0.1),
        ("q_w", 0.98),
        ("q_x", 0.1),
        ("q_y", -0.1),
        ("q_z", 0.15),
    ];
    let mut immediate = truth.to_vec();
    immediate.push(("gps_latency", 0.0));
    let mut scaled = immediate.clone();
    scaled.extend([
        ("accel_scale_error", 0.01),
        ("gyro_scale_error", -0.02),
        ("seed", 7.0),
    ]);
    vec![
        Sample::new(&truth).after(100, 1e-3),
        Sample::new(&immediate).after(100, 1e-3),
        Sample::new(&scaled).after(200, 1e-3),
        Sample::new(&immediate).after(102, 1e-3),
    ]
}

#[test]
fn sensors_declare_exactly_their_dependencies() {
    check_dependencies::<sensors::Sensors>(&sensor_samples());
}

#[test]
fn sensor_outputs_through_the_c_api_are_the_models() {
    let ranges = [
        ("specific_force_z", 9.0, 10.5),
        ("p", -0.2, 0.2),
        ("x", -1.0, 1.0),
        ("z", 0.0, 2.0),
        ("q_z", 0.1, 0.2),
    ];
    for sample in sensor_samples() {
        check_against_the_model::<sensors::Sensors>(&sample, &ranges, 300);
    }
}

// --- Ekf -------------------------------------------------------------------------------------

/// A first IMU sample and measurements in the inputs, then the horizon moved past them.
fn ekf_samples() -> Vec<Sample> {
    let inputs = [
        ("accel_x", 0.2),
        ("accel_y", -0.1),
        ("accel_z", 9.9),
        ("gyro_x", 0.02),
        ("gyro_y", -0.01),
        ("gyro_z", 0.03),
        ("imu_count", 1.0),
        ("gps_x", 0.1),
        ("gps_y", 0.05),
        ("gps_z", -0.02),
        ("gps_vx", 0.1),
        ("gps_count", 1.0),
        ("baro_pressure", 101_320.0),
        ("baro_count", 1.0),
        ("mag_x", 19.0),
        ("mag_y", 1.0),
        ("mag_z", -45.0),
        ("mag_count", 1.0),
        ("psi0", 0.2),
        ("z0", 0.5),
    ];
    let mut late = inputs.to_vec();
    late.extend([("fusion_delay", 0.0), ("use_mag", 0.0)]);
    vec![
        Sample::new(&[]).after(5, 1e-3),
        Sample::new(&inputs).after(200, 1e-3),
        Sample::new(&late).after(50, 1e-3),
    ]
}

#[test]
fn ekf_declares_exactly_its_dependencies() {
    check_dependencies::<ekf::Ekf>(&ekf_samples());
}

#[test]
fn ekf_outputs_through_the_c_api_are_the_models() {
    let ranges = [
        ("accel_z", 9.5, 10.1),
        ("gyro_x", -0.05, 0.05),
        ("gps_x", -0.1, 0.1),
        ("mag_y", -1.0, 1.0),
    ];
    for sample in ekf_samples() {
        check_against_the_model::<ekf::Ekf>(&sample, &ranges, 300);
    }
}

// --- World ---------------------------------------------------------------------------------

const COURSE: &str = r#"{"obstacle": [
    {"shape": "cylinder", "center": [1.5, 1.5], "radius": 0.15, "top": 3},
    {"shape": "box", "center": [2, -3, 0.5], "size": [0.5, 0.5, 1], "yaw": 45},
    {"shape": "sphere", "center": [0, 0, 2.6], "radius": 0.5}]}"#;

/// Three vehicles among a pole, a crate and a balloon, one near each; and the same without
/// obstacles.
fn world_samples() -> Vec<Sample> {
    let places = [
        ("vehicles", 3.0),
        ("x_1", 1.2),
        ("y_1", 1.4),
        ("z_1", 1.0),
        ("x_2", 2.3),
        ("y_2", -2.8),
        ("z_2", 0.9),
        ("x_3", 0.2),
        ("y_3", -0.1),
        ("z_3", 1.8),
        ("vx_1", 0.5),
        ("vy_2", -0.3),
        ("vz_3", 0.2),
        ("phi_1", 0.1),
        ("theta_2", -0.2),
        ("psi_3", 0.7),
    ];
    let mut noisy = places.to_vec();
    noisy.extend([("ray_noise", 0.02), ("contact", 1.0)]);
    vec![
        Sample::new(&places).text("world", COURSE).after(3, 1e-3),
        Sample::new(&places).after(2, 1e-3),
        Sample::new(&noisy)
            .text("world", COURSE)
            .text(
                "ray_directions",
                "1 0 0; 0 0 -1; 1 1 0; 0.3 -1 0.2; 0 1 0; -1 0 0; 0 0 1; 1 0 -1",
            )
            .after(3, 1e-3),
    ]
}

/// All 16 slots in use, spread on a spiral within range of a balloon, two of them close
/// beside it: each one's clearances move with its own position and its neighbour's.
fn crowded_world_samples() -> Vec<Sample> {
    const NAMES: [[&str; 3]; 16] = {
        macro_rules! slots {
            ($($k:literal)*) => { [$([concat!("x_", $k), concat!("y_", $k), concat!("z_", $k)]),*] };
        }
        slots!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    };
    (0..8)
        .map(|pair| {
            let mut values = vec![("vehicles", 16.0)];
            for (k, names) in NAMES.iter().enumerate() {
                let (a, r) = (k as f64 * 0.7, 4.0 + 1.5 * k as f64);
                let mut p = [r * a.cos(), r * a.sin(), 1.0 + 0.05 * k as f64];
                if k / 2 == pair {
                    p = [0.6 + 0.35 * (k % 2) as f64, 0.4, 2.2 + 0.1 * (k % 2) as f64];
                }
                values.extend(names.iter().copied().zip(p));
            }
            Sample::new(&values)
                .text(
                    "world",
                    r#"{"obstacle": [{"shape": "sphere", "center": [0, 0, 2.6], "radius": 0.5}]}"#,
                )
                .after(1, 1e-3)
        })
        .collect()
}

/// Every output that moves with an input declares it. Not the exact check: the collision
/// flags and the nearest-obstacle and -vehicle numbers change at thresholds that nudges
/// rarely cross, and a clearance moves with only the nearest other vehicle at a time.
#[test]
fn world_declares_every_dependency_it_has() {
    let mut samples = world_samples();
    samples.extend(crowded_world_samples());
    check_declared_dependencies::<world::World>(&samples);
}

#[test]
fn world_outputs_through_the_c_api_are_the_models() {
    for sample in world_samples() {
        let ranges = [("x_1", 0.5, 2.5), ("y_2", -3.5, -2.0), ("z_3", 0.5, 3.0)];
        check_against_the_model::<world::World>(&sample, &ranges, 300);
    }
}

// --- Avoidance -----------------------------------------------------------------------------

/// A vehicle on a reference that runs into an obstacle, a neighbour closing in: both
/// constraints active, each alone, and far from everything.
fn avoidance_samples() -> Vec<Sample> {
    let moving = [
        ("x_ref_in", 2.0),
        ("y_ref_in", 0.3),
        ("z_ref_in", 1.0),
        ("vx_ref_in", 1.0),
        ("vy_ref_in", 0.2),
        ("vz_ref_in", 0.1),
        ("ax_ref_in", 0.2),
        ("ay_ref_in", -0.1),
        ("az_ref_in", 0.05),
        ("psi_ref_in", 0.3),
        ("jx_ref_in", 0.4),
        ("sz_ref_in", 0.5),
        ("x", 0.0),
        ("y", 0.1),
        ("z", 0.9),
        ("vx", 1.0),
        ("vy", 0.1),
        ("vz", -0.1),
    ];
    let near = |obstacle: f64, vehicle: f64, apf: f64| {
        let mut v = moving.to_vec();
        v.extend([
            ("obstacle_clearance", obstacle),
            ("obstacle_nx", -0.8),
            ("obstacle_ny", 0.6),
            ("obstacle_dx", 0.4),
            ("vehicle_clearance", vehicle),
            ("neighbor_dx", 0.3),
            ("neighbor_dy", -0.9),
            ("neighbor_dz", 0.1),
            ("neighbor_dvx", -0.5),
            ("neighbor_dvy", 1.2),
            ("neighbor_dvz", 0.1),
            ("potential_field", apf),
        ]);
        Sample::new(&v).after(3, 1e-3)
    };
    vec![
        near(0.3, 0.35, 0.0),
        near(0.3, 5.0, 0.0),
        near(5.0, 0.3, 0.0),
        near(0.5, 0.6, 1.0),
        near(100.0, 100.0, 0.0),
    ]
}

/// Every output that moves with an input declares it (not the exact check: with the
/// filter idle the corrected outputs do not move with the perception they declare).
#[test]
fn avoidance_declares_every_dependency_it_has() {
    check_declared_dependencies::<avoidance::Avoidance>(&avoidance_samples());
}

#[test]
fn avoidance_outputs_through_the_c_api_are_the_models() {
    for sample in avoidance_samples() {
        let ranges = [
            ("x", -1.0, 1.0),
            ("obstacle_clearance", 0.0, 1.0),
            ("neighbor_dvy", -2.0, 2.0),
        ];
        check_against_the_model::<avoidance::Avoidance>(&sample, &ranges, 300);
    }
}

// --- Downwash ------------------------------------------------------------------------------

/// Four vehicles in a loose stack (each wake reaches the ones below it, one across the zero
/// width at 0.6875 m), and the same with the downwash bounded and off.
fn downwash_samples() -> Vec<Sample> {
    let stack = [
        ("vehicles", 4.0),
        ("x_1", 0.0),
        ("y_1", 0.0),
        ("z_1", 1.0),
        ("x_2", 0.03),
        ("y_2", -0.02),
        ("z_2", 1.6),
        ("x_3", 0.1),
        ("y_3", 0.05),
        ("z_3", 2.3),
        ("x_4", -0.2),
        ("y_4", 0.1),
        ("z_4", 3.1),
    ];
    let mut bounded = stack.to_vec();
    bounded.extend([("min_delta_z", 0.8), ("drag_z", 0.0)]);
    let mut off = stack.to_vec();
    off.push(("enabled", 0.0));
    vec![
        Sample::new(&stack).after(2, 1e-3),
        Sample::new(&bounded).after(1, 1e-3),
        Sample::new(&off),
    ]
}

/// Every output that moves with an input declares it. Not the exact check: every wind
/// declares every slot's position, and a vehicle moves only the ones below it.
#[test]
fn downwash_declares_every_dependency_it_has() {
    check_declared_dependencies::<downwash::Downwash>(&downwash_samples());
}

#[test]
fn downwash_outputs_through_the_c_api_are_the_models() {
    for sample in downwash_samples() {
        let ranges = [("x_2", -0.3, 0.3), ("z_1", 0.5, 1.5), ("y_4", -0.5, 0.5)];
        check_against_the_model::<downwash::Downwash>(&sample, &ranges, 300);
    }
}

// --- Swarm ---------------------------------------------------------------------------------

const GOALS: &str = "3 0 2; -3 0 2; 0 3 1.5";

/// Three vehicles crossing near the centre (ORCA at work after some steps): leaving at
/// once, and still holding before start_time; and one leaving at initialization, its
/// reference starting from its measured velocity.
fn swarm_samples() -> Vec<Sample> {
    let state = [
        ("vehicles", 3.0),
        ("x_1", -0.6),
        ("y_1", 0.1),
        ("z_1", 0.2),
        ("vx_1", 0.3),
        ("vy_1", -0.1),
        ("vz_1", 0.2),
        ("x_2", 0.7),
        ("y_2", -0.1),
        ("z_2", 0.1),
        ("vx_2", -0.2),
        ("x_3", 0.1),
        ("y_3", -1.0),
        ("z_3", 0.0),
        ("vy_3", 0.4),
    ];
    let mut now = state.to_vec();
    now.push(("start_time", 0.0));
    let mut later = state.to_vec();
    later.push(("start_time", 0.05));
    vec![
        Sample::new(&now).text("goals", GOALS).after(40, 1e-2),
        Sample::new(&later).text("goals", GOALS).after(3, 1e-2),
        Sample::new(&now).text("goals", GOALS).at(1.0),
        Sample::new(&[("x_1", 0.3), ("vx_1", 0.2), ("vy_1", -0.1)]).after(5, 1e-3),
    ]
}

#[test]
fn swarm_declares_exactly_its_dependencies() {
    check_dependencies::<swarm::Swarm>(&swarm_samples());
}

#[test]
fn swarm_outputs_through_the_c_api_are_the_models() {
    let ranges = [
        ("x_1", -1.0, 1.0),
        ("y_2", -1.0, 1.0),
        ("z_3", 0.0, 2.0),
        ("vx_1", -1.0, 1.0),
    ];
    for sample in swarm_samples() {
        check_against_the_model::<swarm::Swarm>(&sample, &ranges, 300);
    }
}
