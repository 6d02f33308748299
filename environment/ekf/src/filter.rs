//! The error-state Kalman filter (J. Solà, "Quaternion kinematics for the error-state
//! Kalman filter", 2017, §5–7, with the attitude error local: R_true = R̂·Exp(δθ)).
//! Nominal state: position p, velocity v (inertial), attitude q (body to inertial),
//! accelerometer bias b_a, gyroscope bias b_g. Error state δx = (δp, δv, δθ, δb_a, δb_g).

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

pub type Cov = SMatrix<f64, 15, 15>;
pub type Error = SVector<f64, 15>;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Nominal {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    pub q: UnitQuaternion<f64>,
    pub ba: Vector3<f64>,
    pub bg: Vector3<f64>,
}

/// An IMU sample: specific force and body rates as measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    pub time: f64,
    pub accel: Vector3<f64>,
    pub gyro: Vector3<f64>,
}

/// The IMU's noise as the filter models it (continuous densities): white noise on the
/// measured specific force and rates, random-walk biases.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct ProcessNoise {
    pub accel: f64,
    pub gyro: f64,
    pub accel_walk: f64,
    pub gyro_walk: f64,
}

pub fn skew(v: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

impl Nominal {
    /// Moves the nominal state over `dt` with the sample `imu` held (zero-order hold, as
    /// the IMU gives it), gravity `g` along −z.
    pub fn propagate(&self, imu: &Imu, g: f64, dt: f64) -> Nominal {
        let r = self.q;
        let a = r * (imu.accel - self.ba) + Vector3::new(0.0, 0.0, -g);
        let w = imu.gyro - self.bg;
        Nominal {
            p: self.p + self.v * dt + 0.5 * a * dt * dt,
            v: self.v + a * dt,
            q: r * UnitQuaternion::from_scaled_axis(w * dt),
            ..*self
        }
    }

    /// Folds an estimated error into the nominal state.
    pub fn inject(&mut self, dx: &Error) {
        self.p += dx.fixed_rows::<3>(0);
        self.v += dx.fixed_rows::<3>(3);
        self.q *= UnitQuaternion::from_scaled_axis(dx.fixed_rows::<3>(6).into_owned());
        self.ba += dx.fixed_rows::<3>(9);
        self.bg += dx.fixed_rows::<3>(12);
    }
}

/// The error state's transition over `dt` (Solà §7.2, first order in dt).
pub fn transition(x: &Nominal, imu: &Imu, dt: f64) -> Cov {
    let r = *x.q.to_rotation_matrix().matrix();
    let a = imu.accel - x.ba;
    let w = imu.gyro - x.bg;
    let mut f = Cov::identity();
    let i3 = nalgebra::Matrix3::<f64>::identity();
    f.fixed_view_mut::<3, 3>(0, 3).copy_from(&(i3 * dt));
    f.fixed_view_mut::<3, 3>(3, 6)
        .copy_from(&(-r * skew(&a) * dt));
    f.fixed_view_mut::<3, 3>(3, 9).copy_from(&(-r * dt));
    let turn = *UnitQuaternion::from_scaled_axis(w * dt)
        .to_rotation_matrix()
        .matrix();
    f.fixed_view_mut::<3, 3>(6, 6).copy_from(&turn.transpose());
    f.fixed_view_mut::<3, 3>(6, 12).copy_from(&(-i3 * dt));
    f
}

/// The covariance over `dt`: `F P Fᵀ + Q`.
pub fn propagate_covariance(x: &Nominal, p: &Cov, imu: &Imu, noise: &ProcessNoise, dt: f64) -> Cov {
    let f = transition(x, imu, dt);
    let mut q = Cov::zeros();
    let diag = [
        (3, noise.accel * noise.accel * dt),
        (6, noise.gyro * noise.gyro * dt),
        (9, noise.accel_walk * noise.accel_walk * dt),
        (12, noise.gyro_walk * noise.gyro_walk * dt),
    ];
    for (at, v) in diag {
        for i in 0..3 {
            q[(at + i, at + i)] = v;
        }
    }
    let next = f * p * f.transpose() + q;
    0.5 * (next + next.transpose())
}

/// A linearised measurement: `z ≈ h(x̂) + H δx + n`, `n ~ N(0, R)`.
pub struct Measurement<const M: usize> {
    pub innovation: SVector<f64, M>,
    pub h: SMatrix<f64, M, 15>,
    pub r: SMatrix<f64, M, M>,
}

/// The normalised innovation squared of the last update, for consistency checks.
pub fn update<const M: usize>(x: &mut Nominal, p: &mut Cov, m: &Measurement<M>) -> Option<f64> {
    let s = m.h * *p * m.h.transpose() + m.r;
    let s_inv = s.try_inverse()?;
    let k = *p * m.h.transpose() * s_inv;
    let dx = k * m.innovation;
    // Joseph form: stays symmetric positive definite.
    let ikh = Cov::identity() - k * m.h;
    let mut next = ikh * *p * ikh.transpose() + k * m.r * k.transpose();
    x.inject(&dx);
    // The reset: the attitude error is now about the corrected attitude (Solà §6.3).
    let mut g = Cov::identity();
    let half = skew(&dx.fixed_rows::<3>(6).into_owned()) * 0.5;
    g.fixed_view_mut::<3, 3>(6, 6)
        .copy_from(&(nalgebra::Matrix3::identity() - half));
    next = g * next * g.transpose();
    *p = 0.5 * (next + next.transpose());
    Some((m.innovation.transpose() * s_inv * m.innovation)[(0, 0)])
}

/// GPS position (3) and velocity (3).
pub fn gps(
    x: &Nominal,
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    sigma: [f64; 3],
    sigma_v: f64,
) -> Measurement<6> {
    let mut h = SMatrix::<f64, 6, 15>::zeros();
    h.fixed_view_mut::<6, 6>(0, 0)
        .copy_from(&SMatrix::<f64, 6, 6>::identity());
    let mut innovation = SVector::<f64, 6>::zeros();
    innovation
        .fixed_rows_mut::<3>(0)
        .copy_from(&(position - x.p));
    innovation
        .fixed_rows_mut::<3>(3)
        .copy_from(&(velocity - x.v));
    let r = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::<f64, 6>::from([
        sigma[0] * sigma[0],
        sigma[1] * sigma[1],
        sigma[2] * sigma[2],
        sigma_v * sigma_v,
        sigma_v * sigma_v,
        sigma_v * sigma_v,
    ]));
    Measurement { innovation, h, r }
}

/// An altitude (from the barometer).
pub fn altitude(x: &Nominal, z: f64, sigma: f64) -> Measurement<1> {
    let mut h = SMatrix::<f64, 1, 15>::zeros();
    h[(0, 2)] = 1.0;
    Measurement {
        innovation: SVector::<f64, 1>::new(z - x.p.z),
        h,
        r: SMatrix::<f64, 1, 1>::new(sigma * sigma),
    }
}

/// The Earth's field `field` (inertial) as the magnetometer sees it, `Rᵀ·field`:
/// with R = R̂·Exp(δθ), `∂/∂δθ = [R̂ᵀ field]×`.
pub fn magnetometer(
    x: &Nominal,
    measured: Vector3<f64>,
    field: Vector3<f64>,
    sigma: f64,
) -> Measurement<3> {
    let predicted = x.q.inverse_transform_vector(&field);
    let mut h = SMatrix::<f64, 3, 15>::zeros();
    h.fixed_view_mut::<3, 3>(0, 6).copy_from(&skew(&predicted));
    Measurement {
        innovation: measured - predicted,
        h,
        r: SMatrix::<f64, 3, 3>::identity() * (sigma * sigma),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at_rest() -> Nominal {
        Nominal {
            p: Vector3::zeros(),
            v: Vector3::zeros(),
            q: UnitQuaternion::identity(),
            ba: Vector3::zeros(),
            bg: Vector3::zeros(),
        }
    }

    /// The error-state Jacobians against finite differences of the nominal propagation:
    /// perturb the true state by δx, propagate both, and compare the new error with F·δx.
    #[test]
    fn the_transition_matrix_is_the_derivative_of_the_propagation() {
        let x = Nominal {
            p: Vector3::new(1.0, 2.0, 3.0),
            v: Vector3::new(0.5, -0.2, 0.1),
            q: UnitQuaternion::from_euler_angles(0.2, -0.1, 0.7),
            ba: Vector3::new(0.05, -0.02, 0.1),
            bg: Vector3::new(0.01, 0.02, -0.01),
        };
        let imu = Imu {
            time: 0.0,
            accel: Vector3::new(0.3, -0.4, 9.9),
            gyro: Vector3::new(0.2, -0.3, 0.5),
        };
        let (g, dt) = (9.81, 0.004);
        let f = transition(&x, &imu, dt);
        let nominal_next = x.propagate(&imu, g, dt);
        for j in 0..15 {
            let mut dx = Error::zeros();
            dx[j] = 1e-6;
            let mut truth = x;
            truth.inject(&dx);
            let truth_next = truth.propagate(&imu, g, dt);
            let mut err = Error::zeros();
            err.fixed_rows_mut::<3>(0)
                .copy_from(&(truth_next.p - nominal_next.p));
            err.fixed_rows_mut::<3>(3)
                .copy_from(&(truth_next.v - nominal_next.v));
            err.fixed_rows_mut::<3>(6)
                .copy_from(&(nominal_next.q.inverse() * truth_next.q).scaled_axis());
            err.fixed_rows_mut::<3>(9)
                .copy_from(&(truth_next.ba - nominal_next.ba));
            err.fixed_rows_mut::<3>(12)
                .copy_from(&(truth_next.bg - nominal_next.bg));
            let predicted = f * dx;
            for i in 0..15 {
                // First order in dt: the neglected terms are O(dt²) of the perturbation.
                assert!(
                    (predicted[i] - err[i]).abs() < 1e-6 * 1e-3,
                    "F[{i}][{j}]: {} vs {}",
                    predicted[i] / 1e-6,
                    err[i] / 1e-6
                );
            }
        }
    }

    #[test]
    fn a_position_fix_pulls_the_estimate_by_the_kalman_gain() {
        let mut x = at_rest();
        let mut p = Cov::identity() * 0.01;
        let m = gps(
            &x,
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::zeros(),
            [0.1; 3],
            0.1,
        );
        let nis = update(&mut x, &mut p, &m).unwrap();
        // Scalar case: gain 0.01 / (0.01 + 0.01) = 1/2.
        assert!((x.p.x - 0.5).abs() < 1e-12);
        assert!((p[(0, 0)] - 0.005).abs() < 1e-12);
        assert!((nis - 1.0 / 0.02).abs() < 1e-9);
    }

    #[test]
    fn the_magnetometer_jacobian_is_the_derivative() {
        let x = Nominal {
            q: UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1),
            ..at_rest()
        };
        let field = Vector3::new(20.0, 0.0, -45.0);
        let m0 = magnetometer(&x, Vector3::zeros(), field, 1.0);
        for j in 6..9 {
            let mut dx = Error::zeros();
            dx[j] = 1e-7;
            let mut y = x;
            y.inject(&dx);
            let m1 = magnetometer(&y, Vector3::zeros(), field, 1.0);
            // innovation = −h(x): its change is −H δx.
            let d = -(m1.innovation - m0.innovation) / 1e-7;
            for i in 0..3 {
                assert!(
                    (d[i] - m0.h[(i, j)]).abs() < 1e-5,
                    "{i},{j}: {} vs {}",
                    d[i],
                    m0.h[(i, j)]
                );
            }
        }
    }
}
