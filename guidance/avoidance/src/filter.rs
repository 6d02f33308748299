//! The safety filter's mathematics, on the vehicle's acceleration `a` (inertial, m/s²).
//!
//! **Control barrier function** (Ames, Coogan, Egerstedt, Notomista, Sreenath, Tabuada,
//! "Control Barrier Functions: Theory and Applications", ECC 2019). A clearance `h(p) ≥ 0`
//! has relative degree 2 in the acceleration, so the filter keeps the exponential CBF of
//! Nguyen and Sreenath (ACC 2016), `ḧ + (α₁+α₂)·ḣ + α₁α₂·h ≥ 0`, which makes `{h ≥ 0}`
//! forward invariant: `h` can approach 0 no faster than the critically damped system of
//! poles `−α₁, −α₂`.
//!
//! - **An obstacle**: `h = clearance − margin`, `∇h = n` (the surface's outward normal at
//!   the nearest point), `ḣ = n·v`, `ḧ = n·a + vᵀ∇²h v`. For a convex obstacle `∇²h` is
//!   positive semidefinite, so dropping it is conservative: the filter asks
//!   `n·a ≥ −(α₁+α₂)·n·v − α₁α₂·h`.
//! - **Another vehicle** (reciprocal: Wang, Ames, Egerstedt, "Safety Barrier Certificates
//!   for Collisions-Free Multirobot Systems", IEEE T-RO 2017): `h = clearance − margin`,
//!   `e` the unit vector to the neighbour, `ḣ = e·Δv`, `ḧ ≥ e·(a_j − a_i)` (the dropped
//!   term `(|Δv|² − (e·Δv)²)/|Δp|` is ≥ 0). Each vehicle takes its `share` of the bound:
//!   `−e·a_i ≥ share·(−(α₁+α₂)·ḣ − α₁α₂·h)`; two vehicles that each take ½ together keep
//!   the whole.
//!
//! The filter's acceleration is the one nearest the nominal (what the controller would
//! command to track the reference) that meets every constraint: the quadratic program
//! `min |a − a_nom|²  s.t.  gᵢ·a ≥ bᵢ`, solved exactly ([`project`]).
//!
//! **Artificial potential field** (Khatib, "Real-Time Obstacle Avoidance for
//! Manipulators and Mobile Robots", IJRR 1986): within `d₀` of an obstacle the
//! acceleration gains the FIRAS repulsion `η·(1/h − 1/d₀)/h²·n` (for a vehicle, its share
//! along `−e`).

/// A half-space of accelerations, `g·a ≥ b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constraint {
    pub g: [f64; 3],
    pub b: f64,
}

/// The class-K gains of the exponential CBF.
#[derive(Debug, Clone, Copy)]
pub struct Gains {
    pub alpha1: f64,
    pub alpha2: f64,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

impl Constraint {
    fn holds(&self, a: [f64; 3]) -> bool {
        // A hair of slack for the rounding of the projection itself.
        dot(self.g, a) >= self.b - 1e-12 * (1.0 + self.b.abs())
    }

    /// The exponential CBF of an obstacle at clearance `h` (beyond the margin) whose
    /// outward normal at the nearest point is `n`, for a vehicle at velocity `v`.
    pub fn obstacle(h: f64, n: [f64; 3], v: [f64; 3], k: Gains) -> Option<Constraint> {
        (norm(n) > 0.0).then(|| Constraint {
            g: n,
            b: -(k.alpha1 + k.alpha2) * dot(n, v) - k.alpha1 * k.alpha2 * h,
        })
    }

    /// This vehicle's share of the exponential CBF between it and a neighbour at
    /// clearance `h` (beyond the margin), at relative position `dp` and velocity `dv`.
    pub fn vehicle(h: f64, dp: [f64; 3], dv: [f64; 3], share: f64, k: Gains) -> Option<Constraint> {
        let d = norm(dp);
        (d > 0.0).then(|| {
            let e = dp.map(|x| x / d);
            let h_dot = dot(e, dv);
            Constraint {
                g: e.map(|x| -x),
                b: share * (-(k.alpha1 + k.alpha2) * h_dot - k.alpha1 * k.alpha2 * h),
            }
        })
    }
}

/// The acceleration nearest `nominal` in every half-space of `constraints` (at most two:
/// the nearest obstacle and the nearest vehicle). The quadratic program is solved by
/// trying its active sets — none, each one, both — and keeping the nearest point that
/// meets them all, which is its exact optimum (the problem is strictly convex). With
/// two constraints that no acceleration meets (opposed normals), the tighter is kept.
pub fn project(nominal: [f64; 3], constraints: &[Constraint]) -> [f64; 3] {
    if constraints.iter().all(|c| c.holds(nominal)) {
        return nominal;
    }
    let onto = |c: &Constraint, a: [f64; 3]| {
        let gg = dot(c.g, c.g);
        let lambda = ((c.b - dot(c.g, a)) / gg).max(0.0);
        std::array::from_fn(|i| a[i] + lambda * c.g[i])
    };
    let distance = |a: [f64; 3]| norm(std::array::from_fn(|i| a[i] - nominal[i]));
    let mut best: Option<[f64; 3]> = None;
    let mut consider = |a: [f64; 3]| {
        if constraints.iter().all(|c| c.holds(a)) && best.is_none_or(|b| distance(a) < distance(b))
        {
            best = Some(a);
        }
    };
    for c in constraints {
        consider(onto(c, nominal));
    }
    if let [c1, c2] = constraints {
        // Both active: a = nominal + λ₁g₁ + λ₂g₂ on both planes, λ ≥ 0.
        let (g11, g12, g22) = (dot(c1.g, c1.g), dot(c1.g, c2.g), dot(c2.g, c2.g));
        let (r1, r2) = (c1.b - dot(c1.g, nominal), c2.b - dot(c2.g, nominal));
        let det = g11 * g22 - g12 * g12;
        if det > 1e-12 * g11 * g22 {
            let l1 = (r1 * g22 - r2 * g12) / det;
            let l2 = (g11 * r2 - g12 * r1) / det;
            if l1 >= 0.0 && l2 >= 0.0 {
                consider(std::array::from_fn(|i| {
                    nominal[i] + l1 * c1.g[i] + l2 * c2.g[i]
                }));
            }
        }
    }
    best.unwrap_or_else(|| {
        // Infeasible: the constraint the nominal violates most.
        let worst = constraints
            .iter()
            .max_by(|a, b| {
                let gap = |c: &Constraint| (c.b - dot(c.g, nominal)) / norm(c.g);
                gap(a).total_cmp(&gap(b))
            })
            .expect("a violated constraint");
        onto(worst, nominal)
    })
}

/// Khatib's FIRAS repulsion at clearance `h` (beyond the margin) along the unit vector
/// `away`, within influence distance `d0`: `η·(1/h − 1/d₀)/h²`, with `h` held at least
/// `floor` (inside the margin the push stays finite).
pub fn repulsion(h: f64, away: [f64; 3], eta: f64, d0: f64, floor: f64) -> [f64; 3] {
    let n = norm(away);
    if h >= d0 || n == 0.0 {
        return [0.0; 3];
    }
    let h = h.max(floor);
    let push = eta * (1.0 / h - 1.0 / d0) / (h * h);
    away.map(|x| push * x / n)
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: Gains = Gains {
        alpha1: 2.0,
        alpha2: 2.0,
    };

    #[test]
    fn a_nominal_that_is_safe_passes_untouched() {
        let c = Constraint::obstacle(5.0, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], K).unwrap();
        let a = [-0.3, 0.2, 0.0];
        assert_eq!(project(a, &[c]), a);
    }

    #[test]
    fn one_constraint_projects_onto_its_plane() {
        // Heading at 1 m/s into a wall 0.2 m away: n·a ≥ 4·1 − 4·0.2 = 3.2.
        let c = Constraint::obstacle(0.2, [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], K).unwrap();
        assert!((c.b - 3.2).abs() < 1e-12);
        let a = project([-1.0, 0.5, 0.0], &[c]);
        assert!((a[0] - 3.2).abs() < 1e-12 && a[1] == 0.5, "{a:?}");
    }

    #[test]
    fn two_constraints_meet_in_a_corner() {
        // Walls on −x and −y: both active, the corner of the two half-spaces.
        let c1 = Constraint {
            g: [1.0, 0.0, 0.0],
            b: 1.0,
        };
        let c2 = Constraint {
            g: [0.0, 1.0, 0.0],
            b: 2.0,
        };
        assert_eq!(project([-1.0, -1.0, 0.5], &[c1, c2]), [1.0, 2.0, 0.5]);
        // An oblique pair, both violated: projecting onto x ≥ 1 alone breaks x + y ≥ 1,
        // and both active needs λ₁ = −2 < 0; onto x + y ≥ 1 alone, (2, −1), meets both
        // (the KKT point: λ₂ = 2, λ₁ = 0 with x ≥ 1 slack).
        let c3 = Constraint {
            g: [1.0, 1.0, 0.0],
            b: 1.0,
        };
        let a = project([0.0, -3.0, 0.0], &[c1, c3]);
        assert!(
            (a[0] - 2.0).abs() < 1e-12 && (a[1] + 1.0).abs() < 1e-12,
            "{a:?}"
        );
        // Where each projection alone breaks the other half-space: the corner (1, 0).
        let a = project(
            [0.0, 5.0, 0.0],
            &[
                c1,
                Constraint {
                    g: [-1.0, -1.0, 0.0],
                    b: -1.0,
                },
            ],
        );
        assert!((a[0] - 1.0).abs() < 1e-12 && a[1].abs() < 1e-12, "{a:?}");
    }

    #[test]
    fn opposed_walls_keep_the_tighter() {
        let c1 = Constraint {
            g: [1.0, 0.0, 0.0],
            b: 1.0,
        };
        let c2 = Constraint {
            g: [-1.0, 0.0, 0.0],
            b: 2.0,
        };
        assert_eq!(project([0.0; 3], &[c1, c2]), [-2.0, 0.0, 0.0]);
    }

    /// A double integrator driven at a wall by a nominal that would hit it never
    /// crosses h = 0 under the filter, and comes to rest short of it.
    #[test]
    fn the_filtered_double_integrator_stays_clear() {
        let (mut x, mut v, h) = (3.0f64, -1.5f64, 1e-3);
        let mut min = f64::INFINITY;
        for _ in 0..20_000 {
            let nominal = [2.0 * (-1.0 - x) + 1.8 * (0.0 - v), 0.0, 0.0]; // toward x = −1
            let c = Constraint::obstacle(x, [1.0, 0.0, 0.0], [v, 0.0, 0.0], K).unwrap();
            let a = project(nominal, &[c])[0];
            v += a * h;
            x += v * h;
            min = min.min(x);
        }
        assert!(min > 0.0 && x.abs() < 1e-3, "min {min}, end {x}");
    }

    /// Two vehicles head on, each taking half: their separation stays positive.
    #[test]
    fn reciprocal_shares_keep_two_vehicles_apart() {
        let (mut p, mut v, h) = ([0.0f64, 4.0], [1.0f64, -1.0], 1e-3);
        let mut min = f64::INFINITY;
        for _ in 0..10_000 {
            let gap = p[1] - p[0] - 1.0; // clearance of two spheres, 0.5 m each
            let mut a = [0.0; 2];
            for i in 0..2 {
                let (j, s) = (1 - i, if i == 0 { 1.0 } else { -1.0 });
                let dp = [p[j] - p[i], 0.0, 0.0];
                let dv = [v[j] - v[i], 0.0, 0.0];
                let c = Constraint::vehicle(gap, dp, dv, 0.5, K).unwrap();
                // Each wants to keep going at 1 m/s towards the other.
                let nominal = [2.0 * (s - v[i]), 0.0, 0.0];
                a[i] = project(nominal, &[c])[0];
            }
            for i in 0..2 {
                v[i] += a[i] * h;
                p[i] += v[i] * h;
            }
            min = min.min(p[1] - p[0] - 1.0);
        }
        assert!(min > 0.0, "closest {min}");
    }

    #[test]
    fn repulsion_is_khatibs_within_its_range_only() {
        assert_eq!(repulsion(2.0, [1.0, 0.0, 0.0], 0.5, 1.0, 0.05), [0.0; 3]);
        let r = repulsion(0.5, [0.0, 2.0, 0.0], 0.5, 1.0, 0.05);
        assert!((r[1] - 0.5 * (2.0 - 1.0) / 0.25).abs() < 1e-12 && r[0] == 0.0);
        // Inside the margin it stays finite.
        assert!(repulsion(-1.0, [1.0, 0.0, 0.0], 0.5, 1.0, 0.05)[0].is_finite());
    }
}
