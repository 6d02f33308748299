//! A propeller's thrust and torque coefficients tabulated over the advance ratio and the
//! edgewise advance ratio: what the plant evaluates at every solver stage. Without
//! Reynolds-number effects the blade-element momentum loads scale exactly as
//!
//! ```text
//! T = ρ n² D⁴ C_T(J, μ),   Q = ρ n² D⁵ C_Q(J, μ),   J = V/(n D),   μ = V_e/(n D)
//! ```
//!
//! (n in revolutions per second), so one table, built once, serves every rotor speed and
//! air density. Between grid points the coefficients are bilinear; beyond the grid, and
//! where momentum theory has no solution (fast descent), the nearest solved point's.

use nalgebra::RealField;

use crate::bemt::Conditions;
use crate::propeller::Propeller;

/// The grid: J from [`J_MIN`] to [`J_MAX`] in steps of [`J_STEP`], μ from 0 to
/// [`MU_MAX`] in steps of [`MU_STEP`].
pub const J_MIN: f64 = -0.3;
pub const J_MAX: f64 = 0.8;
pub const J_STEP: f64 = 0.02;
pub const MU_MAX: f64 = 0.5;
pub const MU_STEP: f64 = 0.05;

#[derive(Debug, Clone, PartialEq)]
pub struct RotorTable {
    pub diameter: f64,
    nj: usize,
    nmu: usize,
    /// Row-major: `[mu][j]`.
    ct: Vec<f64>,
    cq: Vec<f64>,
    /// Grid points without a momentum solution (held from the nearest solved one).
    pub unsolved: usize,
}

impl RotorTable {
    /// Solves the propeller on the grid (see [`Propeller::loads`]).
    pub fn build(prop: &Propeller) -> Result<RotorTable, String> {
        let nj = ((J_MAX - J_MIN) / J_STEP).round() as usize + 1;
        let nmu = (MU_MAX / MU_STEP).round() as usize + 1;
        // Any speed and density: the coefficients do not depend on them.
        let (n, d, rho) = (70.0, prop.diameter(), 1.225);
        let omega = 2.0 * std::f64::consts::PI * n;
        let mut ct = vec![0.0; nj * nmu];
        let mut cq = vec![0.0; nj * nmu];
        let mut unsolved = 0;
        for m in 0..nmu {
            let mu = m as f64 * MU_STEP;
            let solved: Vec<Option<(f64, f64)>> = (0..nj)
                .map(|k| {
                    let at = Conditions {
                        omega,
                        axial_speed: (J_MIN + k as f64 * J_STEP) * n * d,
                        rho,
                        edgewise_speed: mu * n * d,
                    };
                    prop.loads(&at).ok().map(|l| {
                        (
                            l.thrust / (rho * n * n * d.powi(4)),
                            l.torque / (rho * n * n * d.powi(5)),
                        )
                    })
                })
                .collect();
            let valid: Vec<usize> = (0..nj).filter(|&k| solved[k].is_some()).collect();
            if valid.is_empty() {
                return Err(format!(
                    "the propeller {} has no momentum solution at an edgewise advance ratio of \
                     {mu} for any J in [{J_MIN}, {J_MAX}]",
                    prop.name
                ));
            }
            for k in 0..nj {
                let from = *valid
                    .iter()
                    .min_by_key(|&&i| i.abs_diff(k))
                    .expect("a solved point");
                unsolved += usize::from(from != k);
                let (t, q) = solved[from].expect("a solved point");
                ct[m * nj + k] = t;
                cq[m * nj + k] = q;
            }
        }
        Ok(RotorTable {
            diameter: d,
            nj,
            nmu,
            ct,
            cq,
            unsolved,
        })
    }

    /// `C_T`, `C_Q` at `(j, mu)`: bilinear, held beyond the grid.
    pub fn coefficients<T: RealField + Copy>(&self, j: T, mu: T) -> (T, T) {
        let real = |v: f64| T::from_f64(v).expect("f64 converts");
        let x = ((j - real(J_MIN)) / real(J_STEP))
            .max(T::zero())
            .min(real((self.nj - 1) as f64));
        let y = (mu / real(MU_STEP))
            .max(T::zero())
            .min(real((self.nmu - 1) as f64));
        let (k, m) = (cell(x, self.nj), cell(y, self.nmu));
        let (tx, ty) = (x - real(k as f64), y - real(m as f64));
        let at = |t: &[f64]| {
            let (a, b) = (t[m * self.nj + k], t[m * self.nj + k + 1]);
            let (c, d) = (t[(m + 1) * self.nj + k], t[(m + 1) * self.nj + k + 1]);
            let low = real(a) + (real(b) - real(a)) * tx;
            let high = real(c) + (real(d) - real(c)) * tx;
            low + (high - low) * ty
        };
        (at(&self.ct), at(&self.cq))
    }

    /// Thrust (N) and torque (N·m) at rotor speed `omega` (rad/s), axial air speed
    /// `axial` and edgewise air speed `edgewise` (m/s) in air of density `rho`. A rotor at
    /// rest carries nothing.
    pub fn loads<T: RealField + Copy>(&self, omega: T, axial: T, edgewise: T, rho: f64) -> (T, T) {
        let real = |v: f64| T::from_f64(v).expect("f64 converts");
        let n = omega / real(2.0 * std::f64::consts::PI);
        if n <= real(1e-9) {
            return (T::zero(), T::zero());
        }
        let d = real(self.diameter);
        let (ct, cq) = self.coefficients(axial / (n * d), edgewise / (n * d));
        let q = real(rho) * n * n * d * d * d * d;
        (q * ct, q * d * cq)
    }
}

/// The cell `k` (0 ≤ k ≤ count − 2) of a grid position `x` in [0, count − 1]: the largest
/// `k` with `k ≤ x`, by comparisons (the scalar may be a dual number).
fn cell<T: RealField + Copy>(x: T, count: usize) -> usize {
    let (mut lo, mut hi) = (0usize, count - 2);
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        if x >= T::from_f64(mid as f64).expect("f64 converts") {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apc() -> Propeller {
        Propeller::parse(include_str!("../propellers/apcsf-10x4.7.toml")).unwrap()
    }

    #[test]
    fn the_table_gives_the_solved_loads_at_its_points_and_between_them() {
        let prop = apc();
        let t = std::time::Instant::now();
        let table = RotorTable::build(&prop).unwrap();
        eprintln!(
            "built in {:?}, {} of {} points unsolved",
            t.elapsed(),
            table.unsolved,
            table.ct.len()
        );
        let omega = 443.0;
        let n = omega / (2.0 * std::f64::consts::PI);
        let d = prop.diameter();
        for (j, mu) in [
            (0.0, 0.0),
            (0.2, 0.1),
            (0.13, 0.07),
            (0.05, 0.33),
            (0.31, 0.42),
            (0.57, 0.21),
            (-0.07, 0.03),
        ] {
            let at = Conditions {
                omega,
                axial_speed: j * n * d,
                rho: 1.2,
                edgewise_speed: mu * n * d,
            };
            let solved = prop.loads(&at).unwrap();
            let (thrust, torque) = table.loads(omega, at.axial_speed, at.edgewise_speed, 1.2);
            // On grid points exact; between them within 0.5 % of the hover thrust (the
            // bilinear error, and the kinks where an inner section changes balance).
            let tol = if j == 0.0 && mu == 0.0 { 1e-12 } else { 5e-3 };
            let hover = table.loads(omega, 0.0, 0.0, 1.2);
            assert!(
                (thrust - solved.thrust).abs() < tol * hover.0,
                "{j} {mu}: {thrust} vs {}",
                solved.thrust
            );
            assert!(
                (torque - solved.torque).abs() < tol * hover.1,
                "{j} {mu}: {torque} vs {}",
                solved.torque
            );
        }
        assert_eq!(table.loads(0.0, 3.0, 1.0, 1.2), (0.0, 0.0));
    }

    #[test]
    fn the_loads_are_smooth_in_edgewise_flow() {
        let prop = apc();
        let (omega, d) = (443.0, prop.diameter());
        let nd = omega / (2.0 * std::f64::consts::PI) * d;
        for j in [-0.1, 0.0, 0.1, 0.2, 0.4] {
            let thrust = |mu: f64| {
                prop.loads(&Conditions {
                    omega,
                    axial_speed: j * nd,
                    rho: 1.2,
                    edgewise_speed: mu * nd,
                })
                .unwrap()
                .thrust
            };
            // Where an inner section near stall leaves one balance for another the loads
            // kink or step (docs/propulsion.md): at most 2.5 % between steps of 0.01 in
            // μ from hover to climb, 4 % in descent (the table the plant uses is bilinear
            // between its points, so continuous).
            let t: Vec<f64> = (0..=50).map(|k| thrust(k as f64 * 0.01)).collect();
            let bound = if j < 0.0 { 4e-2 } else { 2.5e-2 };
            let step = t
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max)
                / t[0];
            eprintln!("J {j}: the largest step {:.2} %", 100.0 * step);
            assert!(step < bound, "J {j}: {t:?}");
        }
    }

    #[test]
    fn the_grid_cell_is_found_by_comparisons() {
        assert_eq!(cell(0.0, 5), 0);
        assert_eq!(cell(2.5, 5), 2);
        assert_eq!(cell(3.0, 5), 3);
        assert_eq!(cell(4.0, 5), 3);
    }
}
