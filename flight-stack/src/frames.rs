//! The plant's frames and the stacks'.
//!
//! The plant: inertial x north, y west, z up (NWU; the Sensors' magnetic field points
//! north along +x), body x forward, y left, z up (FLU). The stacks: world north, east,
//! down (NED), body forward, right, down (FRD). One frame goes to the other by a half
//! turn about x: vectors `(a, b, c) → (a, −b, −c)` in both, the rotation `R' = C·R·C`
//! with `C = diag(1, −1, −1)`, the quaternion `(w, x, y, z) → (w, x, −y, −z)`, Euler
//! angles `(φ, θ, ψ) → (φ, −θ, −ψ)`.

/// A vector of the plant's frames (NWU or FLU) in the stacks' (NED or FRD), and back:
/// the map is its own inverse.
pub fn flip(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[1], -v[2]]
}

/// The plant's attitude quaternion (FLU body to NWU, w first) as FRD body to NED; its own
/// inverse.
pub fn flip_quaternion(q: [f64; 4]) -> [f64; 4] {
    [q[0], q[1], -q[2], -q[3]]
}

/// Where each stack's motor outputs go among the plant's rotors: `ROTOR[i]` is the plant
/// rotor (0-based) that motor output `i` (0-based, the stack's own order) drives.
///
/// The plant's rotors (seen from above, x forward): 1 rear right CCW, 2 front left CCW,
/// 3 rear left CW, 4 front right CW: Betaflight's "props out" (`yaw_motors_reversed`).
pub mod order {
    /// Betaflight SITL's motor packet: front right, rear left, front left, rear right.
    pub const BETAFLIGHT: [usize; 4] = [3, 2, 1, 0];
    /// PX4's quadrotor X (`CA_ROTOR0..3`): front right, rear left, front left, rear right.
    pub const PX4: [usize; 4] = [3, 2, 1, 0];
    /// ArduPilot's `FRAME_TYPE = 18` (BetaFlightX reversed): rear right, front right, rear
    /// left, front left.
    pub const ARDUPILOT: [usize; 4] = [0, 3, 2, 1];
}

/// Rotor speed commands from motor outputs in `[0, 1]` (the stack's order): the motor
/// map `ω = ω_max·u`, each output clamped to `[0, 1]` first (a NaN reads 0).
pub fn rotor_speeds(outputs: [f64; 4], order: [usize; 4], omega_max: f64) -> [f64; 4] {
    let mut omega = [0.0; 4];
    for (u, rotor) in outputs.into_iter().zip(order) {
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        omega[rotor] = omega_max * u;
    }
    omega
}

/// The outputs in the plant's rotor order (rotor 1 first).
pub fn in_rotor_order(outputs: [f64; 4], order: [usize; 4]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (u, rotor) in outputs.into_iter().zip(order) {
        out[rotor] = u;
    }
    out
}

/// The standard atmosphere's pressure (ISA troposphere) at `altitude` above a point at
/// `p0`: what a barometer reads where there is no Sensors FMU.
pub fn pressure_at(altitude: f64, p0: f64) -> f64 {
    p0 * (1.0 - 2.25577e-5 * altitude).powf(5.25588)
}

/// Latitude and longitude (degrees) and altitude (m) of a local NED position about a
/// home point, on a sphere of the WGS-84 equatorial radius (the flat-earth map PX4's and
/// ArduPilot's simulators use over a flight's few hundred metres).
pub fn geodetic(ned: [f64; 3], home: [f64; 3]) -> [f64; 3] {
    const R: f64 = 6_378_137.0;
    let lat0 = home[0].to_radians();
    let lat = home[0] + (ned[0] / R).to_degrees();
    let lon = home[1] + (ned[1] / (R * lat0.cos())).to_degrees();
    [lat, lon, home[2] - ned[2]]
}

/// The rotation matrix of a unit quaternion (w, x, y, z).
pub fn matrix(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotate(r: [[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| (0..3).map(|j| r[i][j] * v[j]).sum())
    }

    #[test]
    fn the_flipped_quaternion_rotates_flipped_vectors() {
        // An attitude with every angle non-zero.
        let q = {
            let (a, b, c, d): (f64, f64, f64, f64) = (0.9, 0.2, -0.3, 0.25);
            let n = (a * a + b * b + c * c + d * d).sqrt();
            [a / n, b / n, c / n, d / n]
        };
        let v_body = [0.3, -1.2, 2.5];
        let v_world = rotate(matrix(q), v_body);
        let v_ned = rotate(matrix(flip_quaternion(q)), flip(v_body));
        for (a, b) in flip(v_world).iter().zip(v_ned) {
            assert!((a - b).abs() < 1e-12, "{v_world:?} vs {v_ned:?}");
        }
        // Round trips are exact.
        assert_eq!(flip(flip(v_body)), v_body);
        assert_eq!(flip_quaternion(flip_quaternion(q)), q);
    }

    #[test]
    fn level_at_rest_reads_minus_g_down_the_frd_z_axis() {
        // The plant's specific force at rest is +g along z_b (up).
        assert_eq!(flip([0.0, 0.0, 9.81]), [0.0, 0.0, -9.81]);
        // A nose-down pitch (the plant's θ > 0 about y left) is a negative FRD pitch.
        let theta: f64 = 0.2;
        let q = [(theta / 2.0).cos(), 0.0, (theta / 2.0).sin(), 0.0];
        let f = flip_quaternion(q);
        let pitch_frd = (2.0 * (f[0] * f[2] - f[3] * f[1])).asin();
        assert!((pitch_frd + theta).abs() < 1e-12);
    }

    #[test]
    fn each_stack_drives_the_rotor_at_its_motor_position() {
        // (x forward, y left) of the plant's rotors 1..4, l = 1.
        let hub = [[-1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [1.0, -1.0]];
        let spin_ccw = [true, true, false, false];
        // Each stack's motors: position (forward, right) and spin.
        let fr = ([1.0, 1.0], false);
        let rl = ([-1.0, -1.0], false);
        let fl = ([1.0, -1.0], true);
        let rr = ([-1.0, 1.0], true);
        for (order, motors) in [
            (order::BETAFLIGHT, [fr, rl, fl, rr]),
            (order::PX4, [fr, rl, fl, rr]),
            (order::ARDUPILOT, [rr, fr, rl, fl]),
        ] {
            for (rotor, (at_frd, ccw)) in order.into_iter().zip(motors) {
                assert_eq!([at_frd[0], -at_frd[1]], hub[rotor]);
                assert_eq!(ccw, spin_ccw[rotor], "rotor {}", rotor + 1);
            }
        }
    }

    #[test]
    fn the_motor_map_is_linear_and_clamped() {
        let omega = rotor_speeds([0.5, 1.5, -0.1, f64::NAN], order::BETAFLIGHT, 1000.0);
        assert_eq!(omega, [0.0, 0.0, 1000.0, 500.0]);
    }

    #[test]
    fn pressure_and_geodetic_positions() {
        assert_eq!(pressure_at(0.0, 101_325.0), 101_325.0);
        assert!((pressure_at(100.0, 101_325.0) - 100_129.0).abs() < 2.0);
        let [lat, lon, alt] = geodetic([111.32, 0.0, -10.0], [47.0, 8.0, 400.0]);
        assert!((lat - 47.001).abs() < 1e-5 && lon == 8.0 && alt == 410.0);
    }
}
