//! Minimum-snap piecewise polynomials through timed waypoints (D. Mellinger and V. Kumar,
//! "Minimum snap trajectory generation and control for quadrotors", ICRA 2011), per axis.
//!
//! With the waypoint times fixed, `min Σ∫ (d⁴p/dt⁴)² dt` subject to the positions at the
//! waypoints and rest (zero velocity, acceleration, jerk) at both ends has a closed-form
//! minimiser: a polynomial of degree 7 on each segment, continuous with its first six
//! derivatives at every interior waypoint (the Euler–Lagrange equation `p⁽⁸⁾ = 0` and its
//! natural conditions). Those conditions are one square linear system per axis, solved
//! here by LU with partial pivoting; the tests check optimality against perturbations.
//! Times are scaled to [0, 1] per segment so the system stays well conditioned.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Polynomial degree + 1.
const N: usize = 8;

/// One timed waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    pub t: f64,
    pub position: [f64; 3],
}

/// The minimum-snap trajectory: per segment and axis, coefficients in the segment's
/// normalised time `s = (t − t_i)/T_i`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MinSnap {
    times: Vec<f64>,
    coefficients: Vec<[[f64; N]; 3]>,
}

/// `n!/(n−k)!`: the factor of the k-th derivative of `s^n`.
fn falling(n: usize, k: usize) -> f64 {
    ((n - k + 1)..=n).map(|v| v as f64).product()
}

/// The k-th derivative of `s^n` at `s`.
fn monomial(n: usize, k: usize, s: f64) -> f64 {
    if k > n {
        0.0
    } else {
        falling(n, k) * s.powi((n - k) as i32)
    }
}

/// Parses waypoints: one per line or separated by `;`, each `t x y z` (commas or blanks
/// between the numbers); `#` starts a comment; a header line of names is skipped.
pub fn parse(text: &str) -> Result<Vec<Waypoint>, String> {
    let mut points = Vec::new();
    for (n, item) in text.split(['\n', ';']).enumerate() {
        let item = item.split('#').next().unwrap_or("").trim();
        if item.is_empty() {
            continue;
        }
        let fields: Vec<&str> = item
            .split([',', ' ', '\t'])
            .filter(|f| !f.is_empty())
            .collect();
        let numbers: Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
        match numbers {
            Ok(v) if v.len() == 4 && v.iter().all(|x| x.is_finite()) => points.push(Waypoint {
                t: v[0],
                position: [v[1], v[2], v[3]],
            }),
            Err(_) if points.is_empty() && fields.iter().all(|f| f.parse::<f64>().is_err()) => {
                // a header such as "t,x,y,z"
            }
            _ => {
                return Err(format!(
                    "waypoint {} \"{item}\": expected four finite numbers t x y z",
                    n + 1
                ));
            }
        }
    }
    if points.len() < 2 {
        return Err(format!(
            "{} waypoint(s) given; a minimum-snap trajectory needs at least two",
            points.len()
        ));
    }
    for pair in points.windows(2) {
        if pair[1].t <= pair[0].t {
            return Err(format!(
                "waypoint times must increase: {} is followed by {}",
                pair[0].t, pair[1].t
            ));
        }
    }
    Ok(points)
}

impl MinSnap {
    pub fn through(points: &[Waypoint]) -> Result<Self, String> {
        let m = points.len() - 1;
        let times: Vec<f64> = points.iter().map(|p| p.t).collect();
        let durations: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let size = N * m;
        let mut a = DMatrix::<f64>::zeros(size, size);
        let mut row = 0;
        let column = |segment: usize, n: usize| segment * N + n;
        // Positions at both ends of every segment.
        for i in 0..m {
            for n in 0..N {
                a[(row, column(i, n))] = monomial(n, 0, 0.0);
                a[(row + 1, column(i, n))] = monomial(n, 0, 1.0);
            }
            row += 2;
        }
        // Rest at the ends: derivatives 1..3 zero (scaled by 1/T^k, which is irrelevant for 0).
        for k in 1..=3 {
            for n in 0..N {
                a[(row, column(0, n))] = monomial(n, k, 0.0);
                a[(row + 1, column(m - 1, n))] = monomial(n, k, 1.0);
            }
            row += 2;
        }
        // Interior waypoints: derivatives 1..6 continuous in real time, d^k/dt^k = (1/T^k) d^k/ds^k.
        for i in 0..m.saturating_sub(1) {
            for k in 1..=6 {
                let (left, right) = (durations[i].powi(k as i32), durations[i + 1].powi(k as i32));
                for n in 0..N {
                    a[(row, column(i, n))] = monomial(n, k, 1.0) / left;
                    a[(row, column(i + 1, n))] = -monomial(n, k, 0.0) / right;
                }
                row += 1;
            }
        }
        debug_assert_eq!(row, size);
        let lu = a.lu();
        let mut coefficients = vec![[[0.0; N]; 3]; m];
        for axis in 0..3 {
            let mut b = DVector::<f64>::zeros(size);
            for i in 0..m {
                b[2 * i] = points[i].position[axis];
                b[2 * i + 1] = points[i + 1].position[axis];
            }
            let x = lu
                .solve(&b)
                .ok_or("the waypoint system is singular (repeated or too close times?)")?;
            for (i, c) in coefficients.iter_mut().enumerate() {
                for n in 0..N {
                    c[axis][n] = x[column(i, n)];
                }
            }
        }
        Ok(MinSnap {
            times,
            coefficients,
        })
    }

    pub fn start_time(&self) -> f64 {
        self.times[0]
    }

    pub fn end_time(&self) -> f64 {
        *self.times.last().unwrap_or(&0.0)
    }

    /// Derivatives 0..=4 (position, velocity, acceleration, jerk, snap) at `t`; before the
    /// first waypoint and after the last the vehicle holds the end position.
    pub fn at(&self, t: f64) -> [[f64; 3]; 5] {
        let last = self.coefficients.len() - 1;
        let (segment, s, hold) = if t < self.times[0] {
            (0, 0.0, true)
        } else if t > self.end_time() {
            (last, 1.0, true)
        } else {
            let i = self.times.partition_point(|&ti| ti <= t) - 1;
            let i = i.min(last);
            let duration = self.times[i + 1] - self.times[i];
            (i, (t - self.times[i]) / duration, false)
        };
        let duration = self.times[segment + 1] - self.times[segment];
        let mut out = [[0.0; 3]; 5];
        for (k, derivative) in out.iter_mut().enumerate() {
            if hold && k > 0 {
                continue;
            }
            for (value, c) in derivative.iter_mut().zip(&self.coefficients[segment]) {
                let v: f64 = (0..N).map(|n| c[n] * monomial(n, k, s)).sum();
                *value = v / duration.powi(k as i32);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tour() -> Vec<Waypoint> {
        parse(include_str!("../resources/waypoints.csv")).unwrap()
    }

    #[test]
    fn passes_through_every_waypoint_and_rests_at_the_ends() {
        let points = tour();
        let traj = MinSnap::through(&points).unwrap();
        for p in &points {
            let here = traj.at(p.t)[0];
            for axis in 0..3 {
                assert!(
                    (here[axis] - p.position[axis]).abs() < 1e-9,
                    "{p:?}: {here:?}"
                );
            }
        }
        for t in [points[0].t, points.last().unwrap().t] {
            for k in 1..=3 {
                assert!(
                    traj.at(t)[k].iter().all(|v| v.abs() < 1e-9),
                    "derivative {k} at {t}"
                );
            }
        }
    }

    #[test]
    fn velocity_acceleration_jerk_and_snap_are_continuous() {
        let points = tour();
        let traj = MinSnap::through(&points).unwrap();
        for p in &points[1..points.len() - 1] {
            let (before, after) = (traj.at(p.t - 1e-9), traj.at(p.t + 1e-9));
            for k in 0..=4 {
                for axis in 0..3 {
                    assert!(
                        (before[k][axis] - after[k][axis]).abs() < 1e-5,
                        "derivative {k} jumps at {}",
                        p.t
                    );
                }
            }
        }
    }

    #[test]
    fn derivatives_are_those_of_the_position() {
        let traj = MinSnap::through(&tour()).unwrap();
        let h = 1e-5;
        for t in [0.3, 1.7, 4.2, 6.6, 9.1] {
            let (a, b, c) = (traj.at(t - h), traj.at(t), traj.at(t + h));
            for k in 1..=4 {
                for axis in 0..3 {
                    let fd = (c[k - 1][axis] - a[k - 1][axis]) / (2.0 * h);
                    assert!(
                        (fd - b[k][axis]).abs() < 1e-5 * (1.0 + b[k][axis].abs()),
                        "d{k} axis {axis} at {t}: {fd} vs {}",
                        b[k][axis]
                    );
                }
            }
        }
    }

    /// Polynomial product (coefficients lowest power first).
    fn times(a: &[f64], b: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; a.len() + b.len() - 1];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                out[i + j] += x * y;
            }
        }
        out
    }

    /// Optimality: an admissible variation δ keeps every constraint (here
    /// `δ(u) = u·(u − a)⁴·(b − u)⁴` about an interior waypoint, `u = t − t_i`: zero at the
    /// waypoint, zero with three derivatives at the neighbouring ones, but it changes the
    /// velocity at t_i). The cost changes by `2∫p⁗·δ⁗ + ∫(δ⁗)²`; only at the minimiser
    /// does the first-order term vanish for every such δ — a C³ spline through the same
    /// points (e.g. the minimum-jerk one) would fail this.
    #[test]
    fn no_admissible_variation_lowers_the_snap_cost() {
        let points = tour();
        let traj = MinSnap::through(&points).unwrap();
        for (i, axis) in [(1, 0), (2, 2), (3, 1), (2, 0)] {
            let (ti, a, b) = (
                points[i].t,
                points[i - 1].t - points[i].t,
                points[i + 1].t - points[i].t,
            );
            let mut poly = vec![0.0, 1.0];
            for _ in 0..4 {
                poly = times(&poly, &[-a, 1.0]);
                poly = times(&poly, &[b, -1.0]);
            }
            let d4 = |u: f64| -> f64 {
                poly.iter()
                    .enumerate()
                    .map(|(n, c)| c * monomial(n, 4, u))
                    .sum()
            };
            let n = 8000;
            let h = (b - a) / n as f64;
            let (mut cross, mut own, mut base) = (0.0, 0.0, 0.0);
            for k in 0..=n {
                let w = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let u = a + k as f64 * h;
                let p4 = traj.at(ti + u)[4][axis];
                cross += w * p4 * d4(u);
                own += w * d4(u) * d4(u);
                base += w * p4 * p4;
            }
            assert!(
                cross.abs() < 1e-6 * (own * base).sqrt(),
                "waypoint {i}, axis {axis}: first-order term {cross} (own {own}, base {base})"
            );
        }
    }

    #[test]
    fn bad_waypoints_are_refused_with_a_reason() {
        assert!(parse("0 0 0 1").unwrap_err().contains("at least two"));
        assert!(parse("0 0 0 1; 0 1 1 1").unwrap_err().contains("increase"));
        assert!(
            parse("0 0 0 1; 1 1 x 1")
                .unwrap_err()
                .contains("four finite numbers")
        );
        assert_eq!(parse("t,x,y,z\n0,0,0,1\n1,1,1,1\n").unwrap().len(), 2);
        assert_eq!(
            parse("0 0 0 1; 2 1 0 1 # comment").unwrap()[1].position,
            [1.0, 0.0, 1.0]
        );
    }
}
