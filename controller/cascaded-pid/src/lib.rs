//! `CascadedPid`: the seed paper's nested PID controller.
//!
//! Outer loop: position errors → commanded accelerations → desired roll and pitch and
//! the thrust `u1`. Inner loop: attitude errors → moments `u2, u3, u4`. The exact inverse
//! mixer turns `u` into rotor speeds. The controller samples its inputs at each
//! communication point: its outputs follow the inputs directly (feed-through), and its
//! integrators advance over each step with that sample's errors held.
//!
//! As Model Exchange the six error integrals are continuous states (`integral_x` …
//! `integral_psi`, `d/dt ∫e = e`), integrated by the master's solver with the outputs
//! following the inputs at every instant: the continuous-time PID the seed's Simulink
//! model is. The anti-windup clamp becomes a bound on each state: its derivative is 0
//! while it is at a bound and the error pushes outward, and two event indicators per
//! integral (`∫e + limit`, `limit − ∫e`) put a state back on its bound where the solver
//! stepped past it.

mod pid;
mod variables;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};
pub use pid::{Gains, Pid};
use shared::attitude::{thrust_for, tilt_for};
use shared::{DropIn, Ports, mixer};

/// The seed's Table 2.
pub const TABLE2: [Gains; 6] = [
    Gains::new(2.5, 0.05, 1.8), // x
    Gains::new(2.5, 0.05, 1.8), // y
    Gains::new(25.0, 5.0, 8.0), // z
    Gains::new(8.0, 1.5, 0.8),  // phi
    Gains::new(8.0, 1.5, 0.8),  // theta
    Gains::new(6.0, 1.0, 0.6),  // psi
];

/// Channel indices into the gain and PID arrays.
const X: usize = 0;
const Y: usize = 1;
const Z: usize = 2;
const PHI: usize = 3;
const THETA: usize = 4;
const PSI: usize = 5;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub gains: [Gains; 6],
    pub accel_feedforward: bool,
    pub derivative_on_measurement: bool,
    pub max_tilt: f64,
    pub integral_limit_xy: f64,
    pub integral_limit_z: f64,
    pub integral_limit_attitude: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            gains: TABLE2,
            accel_feedforward: true,
            derivative_on_measurement: true,
            max_tilt: 0.5,
            integral_limit_xy: 1.0,
            integral_limit_z: 0.5,
            integral_limit_attitude: 0.5,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CascadedPid {
    /// The drop-in ports and the vehicle constants (shared with every controller).
    pub ports: Ports,
    pub params: Parameters,
    pids: [Pid; 6],
    /// Errors of the current sample, and of the previous one with its period (for the
    /// finite-difference attitude derivative).
    errors: [f64; 6],
    previous_errors: Option<([f64; 6], f64)>,
    /// Model Exchange: the derivatives of the six integrals.
    integral_rates: [f64; 6],
}

impl DropIn for CascadedPid {
    fn ports(&mut self) -> &mut Ports {
        &mut self.ports
    }
}

impl CascadedPid {
    /// The control law at the current sample: sets the errors and all outputs.
    pub fn compute(&mut self) {
        let p = &self.params;
        let (r, m) = (&self.ports.reference, &self.ports.measured);
        let frame = &self.ports.vehicle.frame;
        let g = frame.g;
        let k = &p.gains;
        let mut e = [0.0; 6];
        for (e, (want, have)) in e.iter_mut().zip(r.position.iter().zip(&m.position)) {
            *e = want - have;
        }
        // Position loop: ė = v_ref − v (no numerical differentiation).
        let e_dot = |i: usize| r.velocity[i] - m.velocity[i];
        let feedforward = |i: usize| {
            if p.accel_feedforward {
                r.acceleration[i]
            } else {
                0.0
            }
        };
        let ax = feedforward(X) + self.pids[X].output(&k[X], e[X], e_dot(X));
        let ay = feedforward(Y) + self.pids[Y].output(&k[Y], e[Y], e_dot(Y));
        let (phi_des, theta_des) = tilt_for(ax, ay, r.psi, g);
        let (phi_des, theta_des) = (
            phi_des.clamp(-p.max_tilt, p.max_tilt),
            theta_des.clamp(-p.max_tilt, p.max_tilt),
        );

        // Altitude: the seed's law with z̈_ref and the tilt compensation 1/(cos φ·cos θ),
        // bounded so a steep measured attitude cannot demand unbounded thrust.
        let [phi, theta, psi] = m.attitude;
        let az = r.acceleration[Z] + self.pids[Z].output(&k[Z], e[Z], e_dot(Z));
        let u1 = thrust_for(frame.m, g, az, phi, theta);

        // Attitude loop.
        e[PHI] = phi_des - phi;
        e[THETA] = theta_des - theta;
        e[PSI] = r.psi - psi;
        let attitude_rate = |i: usize| match (p.derivative_on_measurement, &self.previous_errors) {
            (true, _) => -m.rates[i - PHI],
            (false, Some((previous, h))) => (e[i] - previous[i]) / h,
            (false, None) => 0.0,
        };
        let u2 = self.pids[PHI].output(&k[PHI], e[PHI], attitude_rate(PHI));
        let u3 = self.pids[THETA].output(&k[THETA], e[THETA], attitude_rate(THETA));
        let u4 = self.pids[PSI].output(&k[PSI], e[PSI], attitude_rate(PSI));

        let u = [u1, u2, u3, u4];
        self.ports.out = mixer::mix(&self.ports.vehicle, u, phi_des, theta_des);
        self.errors = e;
    }

    /// Advances the integrators over a step with the current sample's errors held.
    fn integrate(&mut self, h: f64) {
        let limits = self.limits();
        for ((pid, e), limit) in self.pids.iter_mut().zip(self.errors).zip(limits) {
            pid.integrate(e, h, limit);
        }
        self.previous_errors = Some((self.errors, h));
    }

    pub fn integrals(&self) -> [f64; 6] {
        self.pids.each_ref().map(|p| p.integral)
    }

    /// The anti-windup bound of each integral.
    fn limits(&self) -> [f64; 6] {
        let p = &self.params;
        [
            p.integral_limit_xy,
            p.integral_limit_xy,
            p.integral_limit_z,
            p.integral_limit_attitude,
            p.integral_limit_attitude,
            p.integral_limit_attitude,
        ]
    }
}

impl Model for CascadedPid {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: the six integrals as continuous states, two bounds each.
        directional_derivatives: false,
        model_exchange: Some(fmu::model_description::ModelExchange {
            event_indicators: 12,
            sampled: false,
        }),
        model_name: "CascadedPid",
        model_identifier: "CascadedPid",
        description: "The seed paper's nested PID quadrotor controller (Table 2 gains): \
                      position loop, attitude loop and the exact inverse mixer",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    // The step integrates the errors of the sample the outputs were computed from.
    const STEPS_FROM_OUTPUTS: bool = true;

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let mut c = CascadedPid {
            ports: Ports::default(),
            params: Parameters::default(),
            pids: Default::default(),
            errors: [0.0; 6],
            previous_errors: None,
            integral_rates: [0.0; 6],
        };
        c.compute();
        c
    }

    fn validate(&self) -> Result<(), ModelError> {
        let tilt = self.params.max_tilt;
        if !(tilt > 0.0 && tilt < std::f64::consts::FRAC_PI_2) {
            return Err(format!("max_tilt = {tilt} must be below pi/2 and above 0").into());
        }
        Ok(())
    }

    fn initialize(&mut self, _start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.pids = Default::default();
        self.previous_errors = None;
        Ok(())
    }

    fn do_step(&mut self, _time: f64, step: f64, _log: &Logger) -> Result<(), ModelError> {
        // The layer has run `compute` for the sample at the start of the step (see
        // STEPS_FROM_OUTPUTS): its errors are held while integrating.
        self.integrate(step);
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.compute();
        Ok(())
    }

    fn derivatives(&mut self) -> Result<(), ModelError> {
        if !self.params.derivative_on_measurement {
            return Err(
                "derivative_on_measurement = false differentiates the sampled \
                        errors, which has no continuous-time meaning: Model Exchange needs \
                        the attitude D terms on the measured rates (true, the default)"
                    .into(),
            );
        }
        self.compute();
        let limits = self.limits();
        let channels = self.pids.iter().zip(self.errors).zip(limits);
        for (rate, ((pid, e), limit)) in self.integral_rates.iter_mut().zip(channels) {
            let integral = pid.integral;
            let outward = (integral >= limit && e > 0.0) || (integral <= -limit && e < 0.0);
            *rate = if outward { 0.0 } else { e };
        }
        Ok(())
    }

    fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), ModelError> {
        for (i, (pid, limit)) in self.pids.iter().zip(self.limits()).enumerate() {
            z[2 * i] = pid.integral + limit;
            z[2 * i + 1] = limit - pid.integral;
        }
        Ok(())
    }

    /// A bound crossed: the integral goes back onto it.
    fn update_discrete_states(&mut self, _time: f64, _log: &Logger) -> Result<bool, ModelError> {
        let limits = self.limits();
        let mut changed = false;
        for (pid, limit) in self.pids.iter_mut().zip(limits) {
            let bounded = pid.integral.clamp(-limit, limit);
            changed |= bounded != pid.integral;
            pid.integral = bounded;
        }
        Ok(changed)
    }
}
