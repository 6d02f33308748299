//! `SlidingMode`: sliding-mode control per axis with a boundary layer (J.-J. E. Slotine
//! and W. Li, *Applied Nonlinear Control*, 1991, ch. 7; for quadrotors e.g. Bouabdallah &
//! Siegwart, "Backstepping and sliding-mode techniques applied to an indoor micro
//! quadrotor", ICRA 2005).
//!
//! Each axis has the surface `s = ė + λ·e` (error `e` = measured − desired) and the law
//! that makes `s·ṡ ≤ −k·|s|` outside the layer `|s| ≤ Φ`:
//!
//! ```text
//! position, per axis:  a_cmd = a_ref − λ_p ė − k_p sat(s/Φ_p)
//!                      (φ_d, θ_d) from a_cmd and ψ_ref;  u1 = m(g + a_cmd,z)/(cos φ cos θ)
//! attitude (φ, θ, ψ):  v = η̈_d − λ_a ė − k_a sat(s/Φ_a),  η̇_d from the reference jerk
//!                      u2 = Jx v_φ + (Jz − Jy) q r,  u3 = Jy v_θ + (Jx − Jz) p r,
//!                      u4 = Jz v_ψ + (Jy − Jx) p q          (the plant's Euler equations)
//! ```
//!
//! `sat` replaces the discontinuous `sign`: inside the layer the law is linear, so the
//! commands do not chatter at the 1 kHz sample rate, at the price of a bounded tracking
//! error (`|e| ≤ Φ/λ` once on the layer). The law has no state.

mod variables;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};
use shared::attitude::{desired_tilt, euler_moments, thrust_for};
use shared::{DropIn, Ports, mixer, sat};

/// One sliding surface: slope `λ` (1/s), switching gain `k`, boundary layer `Φ`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Surface {
    pub lambda: f64,
    pub k: f64,
    pub boundary: f64,
}

impl Surface {
    /// `−λ ė − k sat(s/Φ)`: the commanded second derivative of the error.
    pub fn law(&self, e: f64, e_dot: f64) -> f64 {
        let s = e_dot + self.lambda * e;
        -self.lambda * e_dot - self.k * sat(s / self.boundary)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SlidingMode {
    pub ports: Ports,
    pub horizontal: Surface,
    pub vertical: Surface,
    pub attitude: Surface,
    pub yaw: Surface,
    pub max_tilt: f64,
}

impl DropIn for SlidingMode {
    fn ports(&mut self) -> &mut Ports {
        &mut self.ports
    }
}

impl SlidingMode {
    pub fn compute(&mut self) {
        let p = &self.ports;
        let (r, y) = (&p.reference, &p.measured);
        let f = &p.vehicle.frame;
        let e = |i: usize| y.position[i] - r.position[i];
        let e_dot = |i: usize| y.velocity[i] - r.velocity[i];
        let ax = r.acceleration[0] + self.horizontal.law(e(0), e_dot(0));
        let ay = r.acceleration[1] + self.horizontal.law(e(1), e_dot(1));
        let az = r.acceleration[2] + self.vertical.law(e(2), e_dot(2));
        let tilt = self.max_tilt;
        let ([phi_d, theta_d], [phi_d_dot, theta_d_dot]) =
            desired_tilt([ax, ay], [r.jerk[0], r.jerk[1]], r.psi, f.g, tilt);

        let [phi, theta, psi] = y.attitude;
        let [pr, qr, rr] = y.rates;
        let u1 = thrust_for(f.m, f.g, az, phi, theta);
        let v_phi = self.attitude.law(phi - phi_d, pr - phi_d_dot);
        let v_theta = self.attitude.law(theta - theta_d, qr - theta_d_dot);
        let v_psi = self.yaw.law(psi - r.psi, rr);
        let [u2, u3, u4] = euler_moments(f, [v_phi, v_theta, v_psi], y.rates);
        let u = [u1, u2, u3, u4];
        self.ports.out = mixer::mix(&self.ports.vehicle, u, phi_d, theta_d);
    }
}

impl Model for SlidingMode {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "SlidingMode",
        model_identifier: "SlidingMode",
        description: "Sliding-mode control with a boundary layer per axis (position and \
                      attitude); a drop-in for CascadedPid",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let mut c = SlidingMode {
            ports: Ports::default(),
            horizontal: Surface {
                lambda: 2.0,
                k: 4.0,
                boundary: 0.4,
            },
            vertical: Surface {
                lambda: 2.0,
                k: 4.0,
                boundary: 0.4,
            },
            attitude: Surface {
                lambda: 8.0,
                k: 40.0,
                boundary: 2.0,
            },
            yaw: Surface {
                lambda: 4.0,
                k: 10.0,
                boundary: 1.0,
            },
            max_tilt: 0.6,
        };
        c.compute();
        c
    }

    fn validate(&self) -> Result<(), ModelError> {
        shared::ports::check_tilt(self.max_tilt)
    }

    fn initialize(&mut self, _start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        Ok(())
    }

    fn do_step(&mut self, _time: f64, _step: f64, _log: &Logger) -> Result<(), ModelError> {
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

    /// Outside the layer the surface is reached: s·ṡ < 0 for the double integrator
    /// ë = law(e, ė) (ṡ = ë + λė = −k·sign(s)).
    #[test]
    fn the_surface_attracts_outside_the_layer() {
        let s = Surface {
            lambda: 2.0,
            k: 4.0,
            boundary: 0.4,
        };
        for (e, e_dot) in [(1.0, 0.5), (-2.0, 0.3), (0.1, -3.0)] {
            let surface = e_dot + s.lambda * e;
            let s_dot = s.law(e, e_dot) + s.lambda * e_dot;
            assert!(surface * s_dot < 0.0);
            assert!((s_dot.abs() - s.k).abs() < 1e-12);
        }
    }
}
