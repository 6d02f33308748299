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

use airframe::real;
use nalgebra::RealField;
use num_dual::Dual64;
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

/// What the law reads: the reference, the measurement and the integrals.
struct Sample<T> {
    r_pos: [T; 3],
    r_vel: [T; 3],
    r_acc: [T; 3],
    r_psi: T,
    m_pos: [T; 3],
    m_att: [T; 3],
    m_vel: [T; 3],
    m_rates: [T; 3],
    integrals: [T; 6],
}

impl Sample<f64> {
    fn of(c: &CascadedPid) -> Self {
        let (r, m) = (&c.ports.reference, &c.ports.measured);
        Sample {
            r_pos: r.position,
            r_vel: r.velocity,
            r_acc: r.acceleration,
            r_psi: r.psi,
            m_pos: m.position,
            m_att: m.attitude,
            m_vel: m.velocity,
            m_rates: m.rates,
            integrals: c.integrals(),
        }
    }
}

impl Sample<Dual64> {
    /// `at` with the seed of `along` (its inputs; its integrals too when `states`).
    fn along(at: &CascadedPid, along: &CascadedPid, states: bool) -> Self {
        let (a, b) = (Sample::of(at), Sample::of(along));
        let d3 = |x: [f64; 3], dx: [f64; 3]| std::array::from_fn(|i| Dual64::new(x[i], dx[i]));
        Sample {
            r_pos: d3(a.r_pos, b.r_pos),
            r_vel: d3(a.r_vel, b.r_vel),
            r_acc: d3(a.r_acc, b.r_acc),
            r_psi: Dual64::new(a.r_psi, b.r_psi),
            m_pos: d3(a.m_pos, b.m_pos),
            m_att: d3(a.m_att, b.m_att),
            m_vel: d3(a.m_vel, b.m_vel),
            m_rates: d3(a.m_rates, b.m_rates),
            integrals: std::array::from_fn(|i| {
                Dual64::new(a.integrals[i], if states { b.integrals[i] } else { 0.0 })
            }),
        }
    }
}

/// What the law gives.
struct Law<T> {
    omega_cmd: [T; 4],
    u: [T; 4],
    phi_des: T,
    theta_des: T,
    errors: [T; 6],
}

impl DropIn for CascadedPid {
    fn ports(&mut self) -> &mut Ports {
        &mut self.ports
    }
}

impl CascadedPid {
    /// The control law at the current sample: sets the errors and all outputs.
    pub fn compute(&mut self) {
        let law = self.law(&Sample::of(self));
        self.ports.out = shared::Outputs {
            omega_cmd: law.omega_cmd,
            u: law.u,
            phi_des: law.phi_des,
            theta_des: law.theta_des,
        };
        self.errors = law.errors;
    }

    /// The control law at `s`, in any scalar (`f64`, or dual numbers for the exact
    /// directional derivatives): errors, then the position, altitude and attitude loops
    /// and the mixer.
    fn law<T: RealField + Copy>(&self, s: &Sample<T>) -> Law<T> {
        let p = &self.params;
        let frame = &self.ports.vehicle.frame;
        let g: T = real(frame.g);
        let k = &p.gains;
        let zero = T::zero();
        let mut e = [zero; 6];
        for (e, (want, have)) in e.iter_mut().zip(s.r_pos.iter().zip(&s.m_pos)) {
            *e = *want - *have;
        }
        // Position loop: ė = v_ref − v (no numerical differentiation).
        let e_dot = |i: usize| s.r_vel[i] - s.m_vel[i];
        let feedforward = |i: usize| {
            if p.accel_feedforward {
                s.r_acc[i]
            } else {
                zero
            }
        };
        let ax = feedforward(X) + pid::output(&k[X], s.integrals[X], e[X], e_dot(X));
        let ay = feedforward(Y) + pid::output(&k[Y], s.integrals[Y], e[Y], e_dot(Y));
        let (phi_des, theta_des) = tilt_for(ax, ay, s.r_psi, g);
        let tilt: T = real(p.max_tilt);
        let (phi_des, theta_des) = (phi_des.clamp(-tilt, tilt), theta_des.clamp(-tilt, tilt));

        // Altitude: the seed's law with z̈_ref and the tilt compensation 1/(cos φ·cos θ),
        // bounded so a steep measured attitude cannot demand unbounded thrust.
        let [phi, theta, psi] = s.m_att;
        let az = s.r_acc[Z] + pid::output(&k[Z], s.integrals[Z], e[Z], e_dot(Z));
        let u1 = thrust_for(real(frame.m), g, az, phi, theta);

        // Attitude loop.
        e[PHI] = phi_des - phi;
        e[THETA] = theta_des - theta;
        e[PSI] = s.r_psi - psi;
        let attitude_rate = |i: usize| match (p.derivative_on_measurement, &self.previous_errors) {
            (true, _) => -s.m_rates[i - PHI],
            (false, Some((previous, h))) => (e[i] - real(previous[i])) / real(*h),
            (false, None) => zero,
        };
        let u2 = pid::output(&k[PHI], s.integrals[PHI], e[PHI], attitude_rate(PHI));
        let u3 = pid::output(
            &k[THETA],
            s.integrals[THETA],
            e[THETA],
            attitude_rate(THETA),
        );
        let u4 = pid::output(&k[PSI], s.integrals[PSI], e[PSI], attitude_rate(PSI));

        let u = [u1, u2, u3, u4];
        Law {
            omega_cmd: mixer::rotor_speeds(&self.ports.vehicle, u),
            u,
            phi_des,
            theta_des,
            errors: e,
        }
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

    /// The integrals' rates for errors `e`: each error, or 0 while its integral sits on a
    /// bound and the error pushes outward.
    fn rates_of(&self, e: [f64; 6]) -> [f64; 6] {
        let held = self.held(e);
        std::array::from_fn(|i| if held[i] { 0.0 } else { e[i] })
    }

    /// Which integrals sit on a bound with their error pushing outward.
    fn held(&self, e: [f64; 6]) -> [bool; 6] {
        let limits = self.limits();
        std::array::from_fn(|i| {
            let (integral, limit) = (self.pids[i].integral, limits[i]);
            (integral >= limit && e[i] > 0.0) || (integral <= -limit && e[i] < 0.0)
        })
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
        directional_derivatives: true,
        fmu_state: true,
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
        self.ports.check_outputs()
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
        // `calculate_outputs` has just run the law: the errors are the current ones.
        self.integral_rates = self.rates_of(self.errors);
        Ok(())
    }

    fn directional_derivative(&self, direction: &Self, exchange: bool) -> Result<Self, ModelError> {
        let law = self.law(&Sample::along(self, direction, exchange));
        let eps = |v: &[Dual64]| -> Vec<f64> { v.iter().map(|d| d.eps).collect() };
        let mut d = self.clone();
        d.ports.out = shared::Outputs {
            omega_cmd: eps(&law.omega_cmd).try_into().expect("4"),
            u: eps(&law.u).try_into().expect("4"),
            phi_des: law.phi_des.eps,
            theta_des: law.theta_des.eps,
        };
        if exchange {
            let e: [f64; 6] = eps(&law.errors).try_into().expect("6");
            let held = self.held(law.errors.map(|d| d.re));
            // A rate held at 0 on its bound has no derivative; the others are the error's.
            d.integral_rates = std::array::from_fn(|i| if held[i] { 0.0 } else { e[i] });
        }
        Ok(d)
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
