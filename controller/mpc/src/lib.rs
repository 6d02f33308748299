//! `Mpc`: linear model-predictive control of the translational dynamics on the hover
//! model, with thrust and tilt constraints, and an attitude loop on the plant's Euler
//! equations.
//!
//! Every `control_period` a QP ([`qp`]) over `horizon` steps of `prediction_step` finds
//! the corrections `w` to the reference acceleration that bring the position and velocity
//! errors to zero at least cost, within the thrust and tilt limits; OSQP solves it,
//! warm-started from the previous solution. Between solves the first correction is held:
//!
//! ```text
//! a_cmd = a_ref + w₀;   (φ_d, θ_d) from a_cmd and ψ_ref;   u1 = m(g + a_cmd,z)/(cos φ cos θ)
//! u2 = Jx(ω_a²(φ_d − φ) + 2ζ_a ω_a(φ̇_d − p)) + (Jz − Jy) q r,   likewise θ, and ψ with ω_ψ
//! ```
//!
//! (`φ̇_d`, `θ̇_d` from the reference jerk.) For offset-free tracking under a constant
//! disturbance the QP's model does not have (an unmodelled mass), `−k_i ∫e dt` is added
//! to `a_cmd` (conditional integration, bounded). The output `solve_time` is the wall-clock time
//! of the last solve, `qp_iterations` its ADMM iterations.

pub mod qp;
mod variables;

use std::time::Instant;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};
use shared::attitude::{desired_tilt, euler_moments, thrust_for};
use shared::integral::Integral;
use shared::{DropIn, Ports, mixer};

use qp::{Design, Qp, Sample, Solution};

/// The OSQP workspace, rebuilt from the parameters when missing: a copy of the model (an
/// FMU state, a reset) starts without one. Every solve is warm-started explicitly from
/// the stored solution, so a rebuilt workspace gives the same answers.
#[derive(Default)]
pub struct Solver(Option<Qp>);

impl Clone for Solver {
    fn clone(&self) -> Self {
        Solver(None)
    }
}

impl std::fmt::Debug for Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Solver(ready)"
        } else {
            "Solver(none)"
        })
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub horizon: i32,
    pub prediction_step: f64,
    pub control_period: f64,
    pub q_position: f64,
    pub q_velocity: f64,
    pub r_acceleration: f64,
    pub thrust_min: f64,
    pub thrust_max: f64,
    pub max_tilt: f64,
    pub attitude_frequency: f64,
    pub attitude_damping: f64,
    pub yaw_frequency: f64,
    pub yaw_damping: f64,
    pub measure_solve_time: bool,
    pub ki: f64,
    pub integral_limit: f64,
    pub integral_zone: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            horizon: 20,
            prediction_step: 0.05,
            control_period: 0.001,
            q_position: 20.0,
            q_velocity: 2.0,
            r_acceleration: 0.05,
            thrust_min: 2.0,
            thrust_max: 30.0,
            max_tilt: 0.6,
            attitude_frequency: 14.0,
            attitude_damping: 0.8,
            yaw_frequency: 6.0,
            yaw_damping: 0.8,
            measure_solve_time: true,
            ki: 4.0,
            integral_limit: 1.0,
            integral_zone: 0.5,
        }
    }
}

/// What the last solve reported.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Report {
    pub solve_time: f64,
    pub iterations: f64,
    pub solved: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Mpc {
    pub ports: Ports,
    pub params: Parameters,
    pub report: Report,
    /// `∫e dt` of the position error (offset-free tracking), and this sample's error.
    pub integral: Integral,
    error: [f64; 3],
    /// The time of the current sample, and of the next solve.
    time: f64,
    next_solve: f64,
    /// The solution in force (held between solves), and the one this sample computed
    /// (in force after the step, if this is a solve sample).
    held: Option<Solution>,
    pending: Option<Solution>,
    #[serde(skip)]
    solver: Solver,
}

impl DropIn for Mpc {
    fn ports(&mut self) -> &mut Ports {
        &mut self.ports
    }
}

impl Mpc {
    fn design(&self) -> Design {
        let p = &self.params;
        Design {
            horizon: p.horizon.max(1) as usize,
            dt: p.prediction_step,
            q_position: p.q_position,
            q_velocity: p.q_velocity,
            r_acceleration: p.r_acceleration,
            tan_tilt: p.max_tilt.tan(),
        }
    }

    fn solver(&mut self) -> Result<&mut Qp, String> {
        let design = self.design();
        if self
            .solver
            .0
            .as_ref()
            .is_none_or(|qp| *qp.design() != design)
        {
            self.solver.0 = Some(Qp::new(design)?);
        }
        Ok(self.solver.0.as_mut().expect("just built"))
    }

    /// The QP of the current sample.
    fn solve(&mut self) -> Result<Solution, String> {
        let p = &self.ports;
        let (r, y) = (&p.reference, &p.measured);
        let f = p.vehicle.frame;
        let sample = Sample {
            error: std::array::from_fn(|i| {
                [y.position[i] - r.position[i], y.velocity[i] - r.velocity[i]]
            }),
            reference_acceleration: r.acceleration,
            vertical: (
                self.params.thrust_min / f.m - f.g,
                self.params.thrust_max / f.m - f.g,
            ),
            g: f.g,
        };
        let measure = self.params.measure_solve_time;
        let warm = self.held.take();
        let started = Instant::now();
        let solution = {
            let qp = self.solver()?;
            qp.solve(&sample, warm.as_ref().map(|s| (&s.x[..], &s.y[..])))
        };
        self.report = Report {
            solve_time: if measure {
                started.elapsed().as_secs_f64()
            } else {
                0.0
            },
            iterations: solution.iterations as f64,
            solved: solution.solved,
        };
        self.held = warm;
        Ok(solution)
    }

    pub fn compute(&mut self) -> Result<(), String> {
        let due = self.time >= self.next_solve - 1e-9 * self.params.control_period;
        self.pending = if due { Some(self.solve()?) } else { None };
        let w = self
            .pending
            .as_ref()
            .or(self.held.as_ref())
            .map_or([0.0; 3], |s| s.first);
        let prm = &self.params;
        let p = &self.ports;
        let (r, y) = (&p.reference, &p.measured);
        let f = &p.vehicle.frame;
        // The integral removes the offset a constant disturbance (an unmodelled mass)
        // leaves: the QP's model has none.
        let integral = self.integral.value;
        let a: [f64; 3] = std::array::from_fn(|i| r.acceleration[i] + w[i] - prm.ki * integral[i]);
        let tilt = prm.max_tilt;
        let ([phi_d, theta_d], [phi_d_dot, theta_d_dot]) =
            desired_tilt([a[0], a[1]], [r.jerk[0], r.jerk[1]], r.psi, f.g, tilt);
        let [phi, theta, psi] = y.attitude;
        let [pr, qr, rr] = y.rates;
        let pd = |w: f64, zeta: f64, e: f64, e_dot: f64| w * w * e + 2.0 * zeta * w * e_dot;
        let (wa, za) = (prm.attitude_frequency, prm.attitude_damping);
        let (wy, zy) = (prm.yaw_frequency, prm.yaw_damping);
        let accel = [
            pd(wa, za, phi_d - phi, phi_d_dot - pr),
            pd(wa, za, theta_d - theta, theta_d_dot - qr),
            pd(wy, zy, r.psi - psi, -rr),
        ];
        let [u2, u3, u4] = euler_moments(f, accel, y.rates);
        let u = [thrust_for(f.m, f.g, a[2], phi, theta), u2, u3, u4];
        let error = std::array::from_fn(|i| y.position[i] - r.position[i]);
        self.error = error;
        self.ports.out = mixer::mix(&self.ports.vehicle, u, phi_d, theta_d);
        Ok(())
    }
}

impl Model for Mpc {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Mpc",
        model_identifier: "Mpc",
        description: "Linear MPC on the hover model with thrust and tilt constraints (OSQP, \
                      warm-started, solved every control period) and an attitude loop; a \
                      drop-in for CascadedPid",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    // The step commits the solution the outputs were computed from.
    const STEPS_FROM_OUTPUTS: bool = true;

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let mut c = Mpc {
            ports: Ports::default(),
            params: Parameters::default(),
            report: Report::default(),
            integral: Integral::default(),
            error: [0.0; 3],
            time: 0.0,
            next_solve: 0.0,
            held: None,
            pending: None,
            solver: Solver::default(),
        };
        c.params.measure_solve_time = false;
        c.compute().expect("the default QP can be set up");
        c.params.measure_solve_time = true;
        c.report = Report::default();
        c.pending = None;
        c
    }

    fn validate(&self) -> Result<(), ModelError> {
        let p = &self.params;
        shared::ports::check_tilt(p.max_tilt)?;
        if !(p.horizon >= 1 && p.horizon <= 500) {
            return Err(format!("horizon = {} must be within 1..=500 steps", p.horizon).into());
        }
        if p.thrust_min >= p.thrust_max || p.thrust_min.is_nan() || p.thrust_max.is_nan() {
            return Err(format!(
                "thrust_min = {} must be below thrust_max = {}",
                p.thrust_min, p.thrust_max
            )
            .into());
        }
        let hover = self.ports.vehicle.frame.m * self.ports.vehicle.frame.g;
        if !(p.thrust_min <= hover && hover <= p.thrust_max) {
            return Err(format!(
                "the hover thrust m*g = {hover} N must lie within thrust_min..thrust_max \
                 ({}..{} N)",
                p.thrust_min, p.thrust_max
            )
            .into());
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.time = start_time;
        self.next_solve = start_time;
        self.integral = Integral::default();
        self.held = None;
        self.pending = None;
        self.report = Report::default();
        self.solver()?;
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, log: &Logger) -> Result<(), ModelError> {
        if let Some(solution) = self.pending.take() {
            if !solution.solved {
                log.warning(&format!(
                    "t = {time}: the MPC's QP did not reach its tolerances in {} iterations; \
                     its last iterate is applied",
                    solution.iterations
                ));
            }
            self.held = Some(solution);
            self.next_solve = time + self.params.control_period;
        }
        let p = &self.params;
        self.integral
            .advance(self.error, step, p.integral_limit, p.integral_zone);
        self.time = time + step;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.compute()?;
        self.ports.check_outputs()
    }
}
