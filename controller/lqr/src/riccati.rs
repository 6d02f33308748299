//! The continuous-time algebraic Riccati equation `AᵀP + PA − PBR⁻¹BᵀP + Q = 0`, solved
//! by the matrix sign function of the Hamiltonian (J. D. Roberts, "Linear model
//! reduction and solution of the algebraic Riccati equation by use of the sign
//! function", 1971/1980; with determinant scaling, C. Kenney and A. J. Laub 1995).
//!
//! Written here because no well-kept Rust crate solves it; the method needs only matrix
//! inverses, which nalgebra provides, and converges quadratically. The tests check the
//! residual, closed-loop stability and a problem with a closed-form answer.

use nalgebra::DMatrix;

/// The most sweeps of the SVD (it converges in tens): nalgebra's unbounded iteration need
/// not end on a badly scaled matrix.
const MAX_ITERATIONS: usize = 10_000;

/// `sign(M)` by Newton's iteration `Z ← (Z/c + c·Z⁻¹)/2`, `c = |det Z|^(1/n)`, until
/// `Z² = I`; `None` when an iterate is singular (an eigenvalue on the imaginary axis) or
/// it does not converge in 100 steps.
fn sign(m: DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = m.nrows();
    let mut z = m;
    for _ in 0..100 {
        let lu = z.clone().lu();
        let det = lu.determinant().abs();
        let inv = lu.try_inverse()?;
        let c = if det.is_finite() && det > 0.0 {
            det.powf(1.0 / n as f64)
        } else {
            1.0
        };
        let next = (&z / c + inv * c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < 1e-13 {
            return z.iter().all(|x| x.is_finite()).then_some(z);
        }
    }
    None
}

/// The stabilising solution `P` (symmetric, positive semi-definite) and the gain
/// `K = R⁻¹BᵀP` of `u = −K·x`.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), String> {
    let n = a.nrows();
    let finite = |m: &DMatrix<f64>| m.iter().all(|x| x.is_finite());
    if ![a, b, q, r].into_iter().all(finite) {
        return Err("the Riccati equation's matrices are not all finite numbers".into());
    }
    let r_inv = r
        .clone()
        .try_inverse()
        .ok_or("R is singular: every input needs a positive weight")?;
    let g = b * &r_inv * b.transpose();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));

    let z = sign(h).ok_or(
        "the sign-function iteration for the Riccati equation did not converge: the \
         Hamiltonian has eigenvalues on or near the imaginary axis (is (A, B) stabilisable \
         and (A, Q) detectable?), or weights and vehicle constants of very different \
         magnitudes",
    )?;
    // [W12; W22 + I]·P = −[W11 + I; W21], solved in the least-squares sense.
    let w11 = z.view((0, 0), (n, n)).into_owned();
    let w12 = z.view((0, n), (n, n)).into_owned();
    let w21 = z.view((n, 0), (n, n)).into_owned();
    let w22 = z.view((n, n), (n, n)).into_owned();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n)).copy_from(&(w22 + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(w11 + &eye)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w21));
    // Bounded iterations: nalgebra's unbounded SVD and Schur iterations need not end on
    // badly scaled matrices.
    let p = lhs
        .try_svd(true, true, f64::EPSILON, MAX_ITERATIONS)
        .ok_or("Riccati: the SVD of the stable subspace did not converge")?
        .solve(&rhs, 1e-14)
        .map_err(|e| format!("Riccati: {e}"))?;
    let p = (&p + p.transpose()) * 0.5;
    let k = r_inv * b.transpose() * &p;
    // An unstabilisable mode still gives a solution of the iteration, not a stabilising one.
    // A − BK is Hurwitz exactly when its sign is −I: the same quadratically convergent
    // iteration, where an eigenvalue solver (nalgebra's Schur) took minutes on the LQR's
    // 15 states at q_position = 1e6.
    let closed = a - b * &k;
    let stable = finite(&closed)
        && sign(closed).is_some_and(|s| (s + &eye).norm() <= 1e-6 * (n as f64).sqrt());
    if !stable {
        return Err(
            "no stabilising Riccati solution (A − BK is not Hurwitz): (A, B) is not \
             stabilisable or (A, Q) not detectable"
                .into(),
        );
    }
    Ok((p, k))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn residual(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        p: &DMatrix<f64>,
    ) -> f64 {
        let r_inv = r.clone().try_inverse().unwrap();
        (a.transpose() * p + p * a - p * b * r_inv * b.transpose() * p + q).norm()
    }

    /// `ẍ = u` with `Q = diag(q1, q2)`, `R = r`: `K = [√(q1/r), √(q2/r + 2√(q1/r))]`.
    #[test]
    fn double_integrator_has_the_closed_form_gain() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let (q1, q2, r) = (4.0, 3.0, 0.5);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![q1, q2]));
        let rm = DMatrix::from_element(1, 1, r);
        let (p, k) = care(&a, &b, &q, &rm).unwrap();
        let k1 = (q1 / r).sqrt();
        let k2 = (q2 / r + 2.0 * k1).sqrt();
        assert!(
            (k[(0, 0)] - k1).abs() < 1e-10 && (k[(0, 1)] - k2).abs() < 1e-10,
            "{k}"
        );
        assert!(residual(&a, &b, &q, &rm, &p) < 1e-10);
    }

    /// An unstable, coupled system: the residual vanishes and A − BK is Hurwitz.
    #[test]
    fn coupled_unstable_system_is_stabilised() {
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, -0.5, 0.3, 1.0, 0.0, 0.0, 2.0]);
        let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 0.0, 0.5, 1.0]);
        let q = DMatrix::identity(3, 3);
        let r = DMatrix::from_row_slice(2, 2, &[2.0, 0.1, 0.1, 1.0]);
        let (p, k) = care(&a, &b, &q, &r).unwrap();
        assert!(residual(&a, &b, &q, &r, &p) < 1e-9);
        let closed = &a - &b * &k;
        for ev in closed.complex_eigenvalues().iter() {
            assert!(ev.re < 0.0, "closed-loop eigenvalue {ev}");
        }
        assert!(p.clone().cholesky().is_some(), "P is positive definite");
    }

    #[test]
    fn an_uncontrollable_unstable_mode_is_refused() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        assert!(care(&a, &b, &q, &r).is_err());
    }
}
