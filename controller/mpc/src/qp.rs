//! The MPC's quadratic program, condensed: the corrections `w_k` to the reference
//! acceleration over the horizon are the only variables.
//!
//! Per axis the error `s = (e, ė)` of the hover model (a double integrator, `ë = w`)
//! evolves as `s_{k+1} = A s_k + B w_k` with the prediction step `dt`
//! (`A = [1 dt; 0 1]`, `B = [dt²/2; dt]`), so `s = Φ s₀ + Γ w` and
//!
//! ```text
//! min ½ wᵀ P w + qᵀ w,   P = 2(ΓᵀQ̄Γ + R̄),   q = 2 ΓᵀQ̄Φ s₀
//! s.t. thrust:  a_min ≤ a_ref,z + w_z,k ≤ a_max
//!      tilt:    |a_ref,x + w_x,k| ≤ tan(max_tilt)·(g + a_ref,z + w_z,k), same for y
//! ```
//!
//! with the reference acceleration held over the horizon (the controller sees no
//! preview). Only `q` and the bounds change between solves: OSQP factorises once and
//! each solve is warm-started from the previous solution.

use nalgebra::{DMatrix, Matrix2, Vector2};
use osqp::{CscMatrix, Problem, Settings};
use serde::{Deserialize, Serialize};

/// Everything that fixes the QP's matrices.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Design {
    pub horizon: usize,
    pub dt: f64,
    pub q_position: f64,
    pub q_velocity: f64,
    pub r_acceleration: f64,
    pub tan_tilt: f64,
}

/// The data of one solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Position and velocity errors (measured − reference) per axis.
    pub error: [[f64; 2]; 3],
    pub reference_acceleration: [f64; 3],
    /// Bounds on the vertical acceleration from the thrust limits.
    pub vertical: (f64, f64),
    pub g: f64,
}

/// Condensed matrices of one axis: `Γ` (2N × N) and `Φ` (2N × 2).
fn prediction(design: &Design) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, dt) = (design.horizon, design.dt);
    let a = Matrix2::new(1.0, dt, 0.0, 1.0);
    let b = Vector2::new(dt * dt / 2.0, dt);
    let mut gamma = DMatrix::<f64>::zeros(2 * n, n);
    let mut phi = DMatrix::<f64>::zeros(2 * n, 2);
    let mut power = Matrix2::identity();
    for k in 0..n {
        power = a * power; // A^(k+1)
        phi.view_mut((2 * k, 0), (2, 2)).copy_from(&power);
        // s_{k+1} = Σ_{i≤k} A^(k−i) B w_i
        let mut ab = b;
        for i in (0..=k).rev() {
            gamma.view_mut((2 * k, i), (2, 1)).copy_from(&ab);
            ab = a * ab;
        }
    }
    (gamma, phi)
}

pub struct Qp {
    design: Design,
    problem: Problem,
    /// `2 ΓᵀQ̄Φ` (N × 2), for the linear cost.
    linear: DMatrix<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
    q: Vec<f64>,
}

/// The outcome of one solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// `w₀` per axis: what the controller applies until the next solve.
    pub first: [f64; 3],
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub iterations: u32,
    /// Whether OSQP met its tolerances (else the iterate after `max_iter` is used).
    pub solved: bool,
}

impl Qp {
    pub fn new(design: Design) -> Result<Self, String> {
        let n = design.horizon;
        let (gamma, phi) = prediction(&design);
        let mut qbar = DMatrix::<f64>::zeros(2 * n, 2 * n);
        for k in 0..n {
            qbar[(2 * k, 2 * k)] = design.q_position;
            qbar[(2 * k + 1, 2 * k + 1)] = design.q_velocity;
        }
        let hessian = (gamma.transpose() * &qbar * &gamma
            + DMatrix::<f64>::identity(n, n) * design.r_acceleration)
            * 2.0;
        let linear = gamma.transpose() * &qbar * &phi * 2.0;
        // Weights so far apart (or so large) that the Hessian is not a positive definite
        // matrix of numbers: refused here, with the weights, before OSQP says only
        // "non-convex".
        if !hessian.iter().chain(linear.iter()).all(|x| x.is_finite())
            || hessian.clone().cholesky().is_none()
        {
            return Err(format!(
                "MPC: the QP's Hessian is not positive definite in floating point (q_position = \
                 {}, q_velocity = {}, r_acceleration = {}): choose weights of closer magnitudes",
                design.q_position, design.q_velocity, design.r_acceleration
            ));
        }
        // Variables [w_x; w_y; w_z]: P is block diagonal, upper triangle stored.
        let mut p = DMatrix::<f64>::zeros(3 * n, 3 * n);
        for axis in 0..3 {
            p.view_mut((axis * n, axis * n), (n, n)).copy_from(&hessian);
        }
        let p = CscMatrix::from(&dense_rows(&p)[..]).into_upper_tri();
        // Constraints per step k: thrust on w_z,k; tilt ±x, ±y.
        let t = design.tan_tilt;
        let mut a = DMatrix::<f64>::zeros(5 * n, 3 * n);
        for k in 0..n {
            let (x, y, z) = (k, n + k, 2 * n + k);
            a[(5 * k, z)] = 1.0;
            a[(5 * k + 1, x)] = 1.0;
            a[(5 * k + 1, z)] = -t;
            a[(5 * k + 2, x)] = -1.0;
            a[(5 * k + 2, z)] = -t;
            a[(5 * k + 3, y)] = 1.0;
            a[(5 * k + 3, z)] = -t;
            a[(5 * k + 4, y)] = -1.0;
            a[(5 * k + 4, z)] = -t;
        }
        let a = CscMatrix::from(&dense_rows(&a)[..]);
        let (l, u) = (vec![-f64::INFINITY; 5 * n], vec![f64::INFINITY; 5 * n]);
        let q = vec![0.0; 3 * n];
        // Fixed rho and no polishing: a solve depends only on its data and its warm start,
        // so a restored FMU state repeats the same iterations.
        let settings = Settings::default()
            .verbose(false)
            .adaptive_rho(false)
            .polish(false)
            .warm_start(true)
            .eps_abs(1e-5)
            .eps_rel(1e-5)
            .max_iter(2000)
            .check_termination(Some(5));
        let problem = Problem::new(&p, &q, &a, &l, &u, &settings)
            .map_err(|e| format!("MPC: the QP cannot be set up: {e:?}"))?;
        Ok(Qp {
            design,
            problem,
            linear,
            l,
            u,
            q,
        })
    }

    pub fn design(&self) -> &Design {
        &self.design
    }

    pub fn variables(&self) -> usize {
        3 * self.design.horizon
    }

    pub fn constraints(&self) -> usize {
        5 * self.design.horizon
    }

    /// Solves for `sample`, warm-started from `warm` (x, y) when given.
    pub fn solve(&mut self, sample: &Sample, warm: Option<(&[f64], &[f64])>) -> Solution {
        let n = self.design.horizon;
        for axis in 0..3 {
            let s0 = sample.error[axis];
            for k in 0..n {
                self.q[axis * n + k] = self.linear[(k, 0)] * s0[0] + self.linear[(k, 1)] * s0[1];
            }
        }
        let [ax, ay, az] = sample.reference_acceleration;
        let t = self.design.tan_tilt;
        let (lo, hi) = sample.vertical;
        let up = t * (sample.g + az);
        for k in 0..n {
            self.l[5 * k] = lo - az;
            self.u[5 * k] = hi - az;
            // ±a_x − t·a_z ≤ t·g  ⇔  ±w_x − t·w_z ≤ up ∓ a_x
            self.u[5 * k + 1] = up - ax;
            self.u[5 * k + 2] = up + ax;
            self.u[5 * k + 3] = up - ay;
            self.u[5 * k + 4] = up + ay;
        }
        self.problem.update_lin_cost(&self.q);
        self.problem.update_bounds(&self.l, &self.u);
        match warm {
            Some((x, y)) if x.len() == self.variables() && y.len() == self.constraints() => {
                self.problem.warm_start(x, y)
            }
            _ => self
                .problem
                .warm_start(&vec![0.0; self.variables()], &vec![0.0; self.constraints()]),
        }
        let status = self.problem.solve();
        let iterations = status.iter();
        let (solution, solved) = match &status {
            osqp::Status::Solved(s) => (Some(s.clone()), true),
            osqp::Status::SolvedInaccurate(s)
            | osqp::Status::MaxIterationsReached(s)
            | osqp::Status::TimeLimitReached(s) => (Some(s.clone()), false),
            _ => (None, false),
        };
        match solution {
            Some(s) => Solution {
                first: [s.x()[0], s.x()[n], s.x()[2 * n]],
                x: s.x().to_vec(),
                y: s.y().to_vec(),
                iterations,
                solved,
            },
            // Only numerical trouble can land here (the feasible set always holds w with
            // a_cmd = 0 when the thrust bounds include hover): apply no correction.
            None => Solution {
                first: [0.0; 3],
                x: vec![0.0; self.variables()],
                y: vec![0.0; self.constraints()],
                iterations,
                solved: false,
            },
        }
    }
}

/// Row slices of a dense matrix, as `CscMatrix::from` takes them (exact zeros dropped).
fn dense_rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design() -> Design {
        Design {
            horizon: 20,
            dt: 0.05,
            q_position: 10.0,
            q_velocity: 1.0,
            r_acceleration: 0.1,
            tan_tilt: 0.6f64.tan(),
        }
    }

    fn sample(error: [[f64; 2]; 3]) -> Sample {
        Sample {
            error,
            reference_acceleration: [0.0; 3],
            vertical: (-8.0, 15.0),
            g: 9.81,
        }
    }

    /// The prediction is the double integrator stepped by hand.
    #[test]
    fn prediction_matches_stepping_the_model() {
        let d = design();
        let (gamma, phi) = prediction(&d);
        let w: Vec<f64> = (0..d.horizon).map(|k| (k as f64 * 0.7).sin()).collect();
        let (mut e, mut v) = (0.3, -0.2);
        for k in 0..d.horizon {
            e += v * d.dt + w[k] * d.dt * d.dt / 2.0;
            v += w[k] * d.dt;
            let predicted = phi.view((2 * k, 0), (2, 2)) * Vector2::new(0.3, -0.2)
                + gamma.view((2 * k, 0), (2, d.horizon)) * nalgebra::DVector::from_vec(w.clone());
            assert!((predicted[0] - e).abs() < 1e-12 && (predicted[1] - v).abs() < 1e-12);
        }
    }

    /// Unconstrained, the QP's answer is the least-squares optimum `w = −P⁻¹q`.
    #[test]
    fn unconstrained_solution_is_the_optimum() {
        let d = design();
        let mut qp = Qp::new(d).unwrap();
        let s = qp.solve(&sample([[0.1, 0.0], [-0.05, 0.02], [0.02, 0.0]]), None);
        assert!(s.solved);
        let (gamma, phi) = prediction(&d);
        let n = d.horizon;
        let mut qbar = DMatrix::<f64>::zeros(2 * n, 2 * n);
        for k in 0..n {
            qbar[(2 * k, 2 * k)] = d.q_position;
            qbar[(2 * k + 1, 2 * k + 1)] = d.q_velocity;
        }
        let h =
            gamma.transpose() * &qbar * &gamma + DMatrix::<f64>::identity(n, n) * d.r_acceleration;
        let lin = gamma.transpose() * &qbar * &phi;
        let w = -h.lu().solve(&(lin * Vector2::new(0.1, 0.0))).unwrap();
        assert!(
            (s.first[0] - w[0]).abs() < 1e-3 * (1.0 + w[0].abs()),
            "{} vs {}",
            s.first[0],
            w[0]
        );
        assert!(s.first[0] < 0.0, "a positive error is pushed back");
    }

    /// A large error asks for more than the limits allow: the first move sits on them.
    #[test]
    fn thrust_and_tilt_limits_hold() {
        let d = design();
        let mut qp = Qp::new(d).unwrap();
        let s = qp.solve(&sample([[-5.0, 0.0], [0.0, 0.0], [-5.0, 0.0]]), None);
        let [wx, _, wz] = s.first;
        assert!(wz <= 15.0 + 1e-3, "thrust bound: {wz}");
        assert!(
            wx.abs() <= d.tan_tilt * (9.81 + wz) + 1e-3,
            "tilt bound: {wx} at {wz}"
        );
        assert!(wx > 5.0, "the horizontal move uses the tilt it has: {wx}");
        // Downward: the vertical lower bound.
        let s = qp.solve(&sample([[0.0, 0.0], [0.0, 0.0], [5.0, 0.0]]), None);
        assert!(s.first[2] >= -8.0 - 1e-3, "{:?}", s.first);
    }

    /// Warm-started from the previous answer, the same problem needs fewer iterations, and
    /// a solve repeats exactly from the same warm start.
    #[test]
    fn warm_start_helps_and_solves_repeat() {
        let mut qp = Qp::new(design()).unwrap();
        let smp = sample([[0.3, -0.1], [-0.2, 0.1], [0.1, 0.0]]);
        let cold = qp.solve(&smp, None);
        let warm = qp.solve(&smp, Some((&cold.x, &cold.y)));
        assert!(
            warm.iterations < cold.iterations,
            "{} vs {}",
            warm.iterations,
            cold.iterations
        );
        let again = qp.solve(&smp, Some((&cold.x, &cold.y)));
        assert_eq!(again, warm);
    }
}
