//! `Backstepping`: integral backstepping on the full nonlinear model, after S. Bouabdallah
//! and R. Siegwart, "Backstepping and sliding-mode techniques applied to an indoor micro
//! quadrotor" (ICRA 2005) and "Full control of a quadrotor" (IROS 2007, the integral
//! term on position).
//!
//! Each subsystem `ẍ₁ = f(x) + b·u` is stabilised in two steps, with the Lyapunov
//! function `V = ½z₁² + ½z₂²`:
//!
//! ```text
//! z₁ = x₁d − x₁,   α = ẋ₁d + c₁z₁ + λχ,   χ = ∫z₁ dt,   z₂ = ẋ₁ − α
//! ẍ₁ := ẍ₁d + (1 − c₁² + λ)z₁ − (c₁ + c₂)z₂ − c₁λχ      (so that V̇ = −c₁z₁² − c₂z₂²
//!                                                           with λ = 0)
//! ```
//!
//! Position (x, y, z, with the integral χ): the commanded accelerations give the desired
//! roll and pitch and `u1 = m(g + z̈)/(cos φ cos θ)`. Attitude (φ, θ, ψ, no integral,
//! `η̇ ≈ Ω` as in the seed's model, desired rates from the reference jerk): the commanded
//! angular accelerations through the plant's Euler equations,
//! `u2 = Jx φ̈ + (Jz − Jy) q r`, `u3 = Jy θ̈ + (Jx − Jz) p r`, `u4 = Jz ψ̈ + (Jy − Jx) p q`.

mod variables;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};
use shared::attitude::{desired_tilt, euler_moments, thrust_for};
use shared::integral::Integral;
use shared::{DropIn, Ports, mixer};

/// The two backstepping gains of one subsystem (1/s) and its integral gain (1/s²).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Step {
    pub c1: f64,
    pub c2: f64,
    pub lambda: f64,
}

impl Step {
    /// The commanded second derivative of `x₁` for tracking `x₁d` (with `ẋ₁d`, `ẍ₁d`).
    pub fn law(&self, desired: [f64; 3], x: f64, x_dot: f64, chi: f64) -> f64 {
        let Step { c1, c2, lambda } = *self;
        let z1 = desired[0] - x;
        let z2 = x_dot - (desired[1] + c1 * z1 + lambda * chi);
        desired[2] + (1.0 - c1 * c1 + lambda) * z1 - (c1 + c2) * z2 - c1 * lambda * chi
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Backstepping {
    pub ports: Ports,
    pub horizontal: Step,
    pub vertical: Step,
    pub attitude: Step,
    pub yaw: Step,
    pub max_tilt: f64,
    pub integral_limit: f64,
    pub integral_zone: f64,
    /// `χ = ∫z₁ dt` of x, y, z, and the `z₁` of the current sample.
    pub integral: Integral,
    z1: [f64; 3],
}

impl DropIn for Backstepping {
    fn ports(&mut self) -> &mut Ports {
        &mut self.ports
    }
}

impl Backstepping {
    pub fn compute(&mut self) {
        let p = &self.ports;
        let (r, y) = (&p.reference, &p.measured);
        let f = &p.vehicle.frame;
        let chi = self.integral.value;
        let desired = |i: usize| [r.position[i], r.velocity[i], r.acceleration[i]];
        let ax = self
            .horizontal
            .law(desired(0), y.position[0], y.velocity[0], chi[0]);
        let ay = self
            .horizontal
            .law(desired(1), y.position[1], y.velocity[1], chi[1]);
        let az = self
            .vertical
            .law(desired(2), y.position[2], y.velocity[2], chi[2]);
        let tilt = self.max_tilt;
        let ([phi_d, theta_d], [phi_d_dot, theta_d_dot]) =
            desired_tilt([ax, ay], [r.jerk[0], r.jerk[1]], r.psi, f.g, tilt);

        let [phi, theta, psi] = y.attitude;
        let [pr, qr, rr] = y.rates;
        let u1 = thrust_for(f.m, f.g, az, phi, theta);
        let phi_dd = self.attitude.law([phi_d, phi_d_dot, 0.0], phi, pr, 0.0);
        let theta_dd = self
            .attitude
            .law([theta_d, theta_d_dot, 0.0], theta, qr, 0.0);
        let psi_dd = self.yaw.law([r.psi, 0.0, 0.0], psi, rr, 0.0);
        let [u2, u3, u4] = euler_moments(f, [phi_dd, theta_dd, psi_dd], y.rates);
        let u = [u1, u2, u3, u4];
        self.z1 = std::array::from_fn(|i| r.position[i] - y.position[i]);
        self.ports.out = mixer::mix(&self.ports.vehicle, u, phi_d, theta_d);
    }
}

impl Model for Backstepping {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Backstepping",
        model_identifier: "Backstepping",
        description: "Integral backstepping on the full nonlinear quadrotor model (Bouabdallah \
                      & Siegwart 2005, 2007); a drop-in for CascadedPid",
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
        let mut c = Backstepping {
            ports: Ports::default(),
            horizontal: Step {
                c1: 2.0,
                c2: 3.0,
                lambda: 1.0,
            },
            vertical: Step {
                c1: 2.0,
                c2: 3.0,
                lambda: 3.0,
            },
            attitude: Step {
                c1: 8.0,
                c2: 8.0,
                lambda: 0.0,
            },
            yaw: Step {
                c1: 4.0,
                c2: 4.0,
                lambda: 0.0,
            },
            max_tilt: 0.6,
            integral_limit: 1.0,
            integral_zone: 0.5,
            integral: Integral::default(),
            z1: [0.0; 3],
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
        self.integral
            .advance(self.z1, step, self.integral_limit, self.integral_zone);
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

    /// Without the integral, `ẍ = law(...)` makes `V = ½z₁² + ½z₂²` decrease at
    /// `−c₁z₁² − c₂z₂²` (checked at random points, reference at rest).
    #[test]
    fn the_lyapunov_function_decreases_at_the_designed_rate() {
        let s = Step {
            c1: 2.0,
            c2: 3.0,
            lambda: 0.0,
        };
        for (x, v) in [(0.3, -1.0), (-2.0, 0.5), (1.0, 1.0)] {
            let z1 = -x;
            let z2 = v - s.c1 * z1;
            let acc = s.law([0.0; 3], x, v, 0.0);
            // ż₁ = −ẋ, ż₂ = ẍ − c₁ż₁
            let (z1_dot, z2_dot) = (-v, acc + s.c1 * v);
            let v_dot = z1 * z1_dot + z2 * z2_dot;
            let want = -s.c1 * z1 * z1 - s.c2 * z2 * z2;
            assert!((v_dot - want).abs() < 1e-12, "{v_dot} vs {want}");
        }
    }
}
