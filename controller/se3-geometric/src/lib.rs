//! `Se3Geometric`: geometric tracking control on SE(3), T. Lee, M. Leok and
//! N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)", CDC 2010,
//! written for the z-up frame of docs/conventions.md (the paper's e3 points down).
//!
//! ```text
//! e_x = x − x_d,  e_v = v − v_d
//! F_d = −k_x e_x − k_v e_v + m g e3 + m ẍ_d          (tilted back to max_tilt)
//! f   = F_d · R e3
//! R_d = [b1d, b3d × b1d, b3d],  b3d = F_d/|F_d|,  heading ψ_d
//! Ω_d = vee(R_dᵀ Ṙ_d)  from  Ḟ_d = −k_x e_v − k_v e_a − k_i e_x + m x⃛_d  (jerk
//!                              feed-forward), against |F_d| ≥ m g
//! e_R = ½ vee(R_dᵀ R − Rᵀ R_d),  e_Ω = Ω − Rᵀ R_d Ω_d
//! M   = −k_R e_R − k_Ω e_Ω + Ω × JΩ − J (Ω̂ Rᵀ R_d Ω_d − Rᵀ R_d Ω̇_d),  Ω̇_d = 0
//! ```
//!
//! One addition to the 2010 paper, as its sequel (Lee, Leok & McClamroch, "Nonlinear
//! robust tracking control of a quadrotor UAV on SE(3)", 2013) and PX4 do: an integral
//! term `−k_i ∫e_x dt` in `F_d`, clamped, so an unmodelled mass leaves no steady altitude
//! error (`ki = 0` gives the paper's law exactly). The law samples its inputs at each
//! communication point and holds its outputs over the step; the integral advances over
//! the step with that sample's error held.

mod variables;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};
use shared::attitude::{desired_attitude, hat, limit_tilt, roll_pitch, rotation, vee};
use shared::integral::Integral;
use shared::{DropIn, Ports, mixer};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Gains {
    /// Position and velocity gains (N/m, N·s/m).
    pub kx: f64,
    pub kv: f64,
    /// Attitude and angular-rate gains (N·m/rad, N·m·s/rad).
    pub kr: f64,
    pub komega: f64,
    /// Integral gain (N/(m·s)) and the bound on each component of `∫e_x` (m·s).
    pub ki: f64,
    pub integral_limit: f64,
    /// Position errors larger than this (m) are not integrated (conditional
    /// integration: the take-off transient does not wind the integral up).
    pub integral_zone: f64,
}

impl Default for Gains {
    fn default() -> Self {
        // Translational loop `m s³ + k_v s² + k_x s + k_i` with a triple pole at −2.5 rad/s
        // for 1.2 kg; attitude ω_n ≈ 11 rad/s, ζ ≈ 0.85 about x and y for 0.023 kg·m²:
        // four times faster, and slow enough for a 40 ms motor lag.
        Gains {
            kx: 22.5,
            kv: 9.0,
            kr: 3.0,
            komega: 0.45,
            ki: 18.75,
            integral_limit: 1.0,
            integral_zone: 0.5,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Se3Geometric {
    pub ports: Ports,
    pub gains: Gains,
    pub max_tilt: f64,
    pub jerk_feedforward: bool,
    /// `∫e_x dt`, and the error of the current sample it integrates.
    pub integral: Integral,
    error: [f64; 3],
}

impl DropIn for Se3Geometric {
    fn ports(&mut self) -> &mut Ports {
        &mut self.ports
    }
}

impl Se3Geometric {
    /// The control law at the current sample.
    pub fn compute(&mut self) {
        let (k, p) = (&self.gains, &self.ports);
        let (r, y) = (&p.reference, &p.measured);
        let (m, g) = (p.vehicle.frame.m, p.vehicle.frame.g);
        let e3 = Vector3::z();
        let v3 = |a: [f64; 3]| Vector3::from(a);

        let e_x = v3(y.position) - v3(r.position);
        let e_v = v3(y.velocity) - v3(r.velocity);
        let wanted = -k.kx * e_x - k.kv * e_v - k.ki * v3(self.integral.value)
            + m * g * e3
            + m * v3(r.acceleration);
        // At least a tenth of the weight: in a dive the desired attitude stays defined
        // (Ω_d divides by |F_d|).
        let min_up = 0.1 * m * g;
        let f_d = limit_tilt(wanted, self.max_tilt, min_up);
        let rot = rotation(y.attitude);
        let f = f_d.dot(&(rot * e3));
        let r_d = desired_attitude(&f_d, r.psi);

        // Ω_d from the rate of F_d, with the acceleration the thrust f gives now,
        // e_a = a − ẍ_d. A feed-forward must not blow up where the desired thrust is small
        // (a dive): the rate of the thrust direction is taken against at least the weight.
        let omega_d = if self.jerk_feedforward {
            let a = rot * e3 * (f / m) - g * e3;
            let e_a = a - v3(r.acceleration);
            let f_d_dot = -k.kx * e_v - k.kv * e_a - k.ki * e_x + m * v3(r.jerk);
            let (b1d, b2d, b3d) = (r_d.column(0), r_d.column(1), r_d.column(2));
            let h = (f_d_dot - b3d * b3d.dot(&f_d_dot)) / f_d.norm().max(m * g);
            Vector3::new(-h.dot(&b2d), h.dot(&b1d), 0.0)
        } else {
            Vector3::zeros()
        };

        let j = p.vehicle.inertia();
        let omega = v3(y.rates);
        let e_r = vee(&(r_d.transpose() * rot - rot.transpose() * r_d)) * 0.5;
        let omega_d_body = rot.transpose() * r_d * omega_d;
        let e_omega = omega - omega_d_body;
        let moment = -k.kr * e_r - k.komega * e_omega + omega.cross(&(j * omega))
            - j * (hat(&omega) * omega_d_body);

        let (phi_des, theta_des) = roll_pitch(&r_d);
        let u = [f, moment.x, moment.y, moment.z];
        self.error = e_x.into();
        self.ports.out = mixer::mix(&self.ports.vehicle, u, phi_des, theta_des);
    }
}

impl Model for Se3Geometric {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Se3Geometric",
        model_identifier: "Se3Geometric",
        description: "Geometric tracking control on SE(3) (Lee, Leok & McClamroch 2010) with \
                      acceleration and jerk feed-forward; a drop-in for CascadedPid",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    // The step integrates the error of the sample the outputs were computed from.
    const STEPS_FROM_OUTPUTS: bool = true;

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let mut c = Se3Geometric {
            ports: Ports::default(),
            gains: Gains::default(),
            max_tilt: 0.6,
            jerk_feedforward: true,
            integral: Integral::default(),
            error: [0.0; 3],
        };
        c.compute();
        c
    }

    fn validate(&self) -> Result<(), ModelError> {
        shared::ports::check_tilt(self.max_tilt)
    }

    fn initialize(&mut self, _start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.integral = Integral::default();
        Ok(())
    }

    fn do_step(&mut self, _time: f64, step: f64, _log: &Logger) -> Result<(), ModelError> {
        let k = &self.gains;
        self.integral
            .advance(self.error, step, k.integral_limit, k.integral_zone);
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.compute();
        self.ports.check_outputs()
    }
}
