//! `Lqr`: infinite-horizon linear-quadratic regulation about hover, with integral action
//! on position and the reference's acceleration as feed-forward.
//!
//! At initialization the plant's own equations are linearised about hover
//! ([`linearize::hover`]: 12 states, 4 inputs, plus 3 position integrators) and the
//! Riccati equation is solved for the weights `Q = diag(q_position·I, q_velocity·I,
//! q_attitude·I, q_rate·I, q_integral·I)`, `R = diag(r_thrust, r_moment·I)`:
//!
//! ```text
//! AᵀP + PA − PBR⁻¹BᵀP + Q = 0,   K = R⁻¹BᵀP,   δu = −K·x̃
//! x̃ = [Rz(ψ_ref)ᵀ(p − p_ref), Rz(ψ_ref)ᵀ(v − v_ref), η − η_ff, Ω, Rz(ψ_ref)ᵀ∫(p − p_ref)]
//! η_ff = (φ_ff, θ_ff, ψ_ref),  θ_ff = (a_x cψ + a_y sψ)/g,  φ_ff = (a_x sψ − a_y cψ)/g
//! u1 = (m·(g + a_z,ref) + δu1)/(cos φ cos θ),   u2..u4 = δu2..4
//! ```
//!
//! The gain is applied as the cascade it is equivalent to, so the tilt can be limited:
//! the roll and pitch at which the translational part of `K` asks for no moment are
//! `phi_des`, `theta_des` (clamped to `max_tilt`), and the moments are `K`'s attitude and
//! rate columns applied to `η − η_des`, `Ω`. Unsaturated, this is `δu = −K·x̃` exactly.
//! Gains that the hover structure makes zero (e.g. altitude on roll) are set exactly to
//! zero, so the declared dependencies hold bit for bit.

pub mod linearize;
pub mod riccati;
mod variables;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};
use shared::attitude::tilt_for;
use shared::integral::Integral;
use shared::{DropIn, Ports, mixer};

use linearize::{INPUTS, STATES};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Weights {
    pub position: f64,
    pub velocity: f64,
    pub attitude: f64,
    pub rate: f64,
    pub integral: f64,
    pub thrust: f64,
    pub moment: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            position: 100.0,
            velocity: 10.0,
            attitude: 100.0,
            rate: 1.0,
            integral: 50.0,
            thrust: 0.1,
            moment: 5.0,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Lqr {
    pub ports: Ports,
    pub weights: Weights,
    pub max_tilt: f64,
    pub integral_limit: f64,
    pub integral_zone: f64,
    /// `K` (4 × 15, row-major), computed at initialization.
    pub gain: Vec<f64>,
    pub integral: Integral,
    /// The inertial position error of the current sample.
    error: [f64; 3],
}

impl DropIn for Lqr {
    fn ports(&mut self) -> &mut Ports {
        &mut self.ports
    }
}

/// State indices.
const POS: usize = 0;
const VEL: usize = 3;
const ATT: usize = 6;
const RATE: usize = 9;
const INT: usize = 12;

impl Lqr {
    /// Solves for `K` from the linearisation and the weights.
    pub fn design(&mut self) -> Result<(), String> {
        let (a, b) = linearize::hover(&self.ports.vehicle);
        let w = &self.weights;
        let mut q = DVector::<f64>::zeros(STATES);
        for i in 0..3 {
            q[POS + i] = w.position;
            q[VEL + i] = w.velocity;
            q[ATT + i] = w.attitude;
            q[RATE + i] = w.rate;
            q[INT + i] = w.integral;
        }
        let r = DVector::from_vec(vec![w.thrust, w.moment, w.moment, w.moment]);
        let (_, k) = riccati::care(
            &a,
            &b,
            &DMatrix::from_diagonal(&q),
            &DMatrix::from_diagonal(&r),
        )?;
        let largest = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        self.gain = (0..INPUTS)
            .flat_map(|i| (0..STATES).map(move |j| (i, j)))
            .map(|(i, j)| k[(i, j)])
            .map(|v| if v.abs() <= 1e-9 * largest { 0.0 } else { v })
            .collect();
        Ok(())
    }

    fn k(&self, input: usize, state: usize) -> f64 {
        self.gain[input * STATES + state]
    }

    /// The control law at the current sample.
    pub fn compute(&mut self) {
        let p = &self.ports;
        let (r, y) = (&p.reference, &p.measured);
        let (m, g) = (p.vehicle.frame.m, p.vehicle.frame.g);
        let (s, c) = r.psi.sin_cos();
        // Inertial → heading frame (the frame the hover model was linearised in).
        let heading = |v: [f64; 3]| [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]];
        let mut x = [0.0; STATES];
        let e: [f64; 3] = std::array::from_fn(|i| y.position[i] - r.position[i]);
        let e_v: [f64; 3] = std::array::from_fn(|i| y.velocity[i] - r.velocity[i]);
        x[POS..POS + 3].copy_from_slice(&heading(e));
        x[VEL..VEL + 3].copy_from_slice(&heading(e_v));
        x[INT..INT + 3].copy_from_slice(&heading(self.integral.value));
        x[RATE..RATE + 3].copy_from_slice(&y.rates);
        let [ax, ay, az] = r.acceleration;
        let (phi_ff, theta_ff) = tilt_for(ax, ay, r.psi, g);

        let translational: [f64; INPUTS] = std::array::from_fn(|input| {
            (POS..ATT)
                .chain(INT..STATES)
                .map(|j| self.k(input, j) * x[j])
                .sum()
        });
        // The attitude at which the translational columns ask no moment, limited.
        let tilt = self.max_tilt;
        let phi_des = (phi_ff - translational[1] / self.k(1, ATT)).clamp(-tilt, tilt);
        let theta_des = (theta_ff - translational[2] / self.k(2, ATT + 1)).clamp(-tilt, tilt);
        x[ATT] = y.attitude[0] - phi_des;
        x[ATT + 1] = y.attitude[1] - theta_des;
        x[ATT + 2] = y.attitude[2] - r.psi;
        let inner = |input: usize| -> f64 { (ATT..INT).map(|j| self.k(input, j) * x[j]).sum() };

        let du1 = -(translational[0] + inner(0));
        let cos_tilt = (y.attitude[0].cos() * y.attitude[1].cos()).max(0.1);
        let u1 = (m * (g + az) + du1) / cos_tilt;
        let u = [u1, -inner(1), -inner(2), -(translational[3] + inner(3))];
        self.error = e;
        self.ports.out = mixer::mix(&self.ports.vehicle, u, phi_des, theta_des);
    }
}

impl Model for Lqr {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Lqr",
        model_identifier: "Lqr",
        description: "Infinite-horizon LQR about hover with integral action on position; gains \
                      from the plant's linearised equations and Q, R at initialization; a \
                      drop-in for CascadedPid",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    const STEPS_FROM_OUTPUTS: bool = true;

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let mut c = Lqr {
            ports: Ports::default(),
            weights: Weights::default(),
            max_tilt: 0.6,
            integral_limit: 1.0,
            integral_zone: 0.5,
            gain: vec![0.0; INPUTS * STATES],
            integral: Integral::default(),
            error: [0.0; 3],
        };
        c.design().expect("the default weights have a solution");
        c.compute();
        c
    }

    fn validate(&self) -> Result<(), ModelError> {
        shared::ports::check_tilt(self.max_tilt)?;
        let w = &self.weights;
        if !(w.thrust > 0.0 && w.moment > 0.0) {
            return Err("r_thrust and r_moment must be positive (R must be invertible)".into());
        }
        if !(w.position > 0.0 && w.attitude > 0.0) {
            return Err(
                "q_position and q_attitude must be positive (every mode must be seen)".into(),
            );
        }
        Ok(())
    }

    fn initialize(&mut self, _start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.design()?;
        self.integral = Integral::default();
        Ok(())
    }

    fn do_step(&mut self, _time: f64, step: f64, _log: &Logger) -> Result<(), ModelError> {
        self.integral
            .advance(self.error, step, self.integral_limit, self.integral_zone);
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.compute();
        self.ports.check_outputs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The yaw channel decouples at hover: `ψ̈ = u4/Jz` with weights q_attitude on ψ,
    /// q_rate on r and r_moment on u4. With `u = Jz·v` it is the double integrator
    /// `ψ̈ = v` with `R' = r_moment·Jz²`, whose gain is `[√(q/R'), √(q_r/R' + 2√(q/R'))]`;
    /// so `K_u4 = Jz·[√(q/R'), √(q_r/R' + 2√(q/R'))]`.
    #[test]
    fn yaw_gains_are_the_double_integrators_closed_form() {
        let c = Lqr::new();
        let w = &c.weights;
        let jz = c.ports.vehicle.frame.jz;
        let r = w.moment * jz * jz;
        let k1 = (w.attitude / r).sqrt();
        let k2 = (w.rate / r + 2.0 * k1).sqrt();
        let (angle, rate) = (c.k(3, ATT + 2), c.k(3, RATE + 2));
        assert!(
            (angle - jz * k1).abs() < 1e-6 * jz * k1,
            "{angle} vs {}",
            jz * k1
        );
        assert!(
            (rate - jz * k2).abs() < 1e-6 * jz * k2,
            "{rate} vs {}",
            jz * k2
        );
        // Nothing else reaches the yaw moment, and yaw reaches nothing else.
        for j in 0..STATES {
            if j != ATT + 2 && j != RATE + 2 {
                assert_eq!(c.k(3, j), 0.0, "K[u4][{j}]");
            }
        }
        for i in 0..3 {
            assert_eq!(c.k(i, ATT + 2), 0.0, "K[u{}][psi]", i + 1);
        }
    }

    /// A heavy position weight and a light integral weight design at once and stabilise
    /// the hover model. The closed-loop check by eigenvalues (nalgebra's unbounded Schur
    /// iteration) took 346 s and 261 s on these; the sign of A − BK takes milliseconds.
    #[test]
    fn far_apart_weights_design_a_stabilising_gain() {
        // (q_position, q_integral, a time by which every mode has decayed: a light
        // integral weight makes a slow integral mode.)
        for (position, integral, long) in [(1e6, None, 2e3), (1.0, Some(1e-6), 1e6)] {
            let mut c = Lqr::new();
            c.weights.position = position;
            if let Some(q) = integral {
                c.weights.integral = q;
            }
            c.design().expect("a stabilising design");
            let (a, b) = linearize::hover(&c.ports.vehicle);
            let k = DMatrix::from_fn(INPUTS, STATES, |i, j| c.k(i, j));
            // Every mode decays: e^((A − BK)·T) is small after long enough.
            let decay = ((a - b * k) * long).exp().norm();
            assert!(decay < 1e-3, "q_position {position}, {integral:?}: {decay}");
        }
    }

    /// At zero error the outputs are hover: every rotor at the hover speed.
    #[test]
    fn zero_error_is_hover() {
        let mut c = Lqr::new();
        c.ports.reference.position = [0.3, -0.2, 1.5];
        c.ports.measured.position = [0.3, -0.2, 1.5];
        c.compute();
        let w = c.ports.vehicle.frame.hover_speed();
        for cmd in c.ports.out.omega_cmd {
            assert!((cmd - w).abs() < 1e-9, "{cmd} vs {w}");
        }
    }
}
