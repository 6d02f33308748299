//! Optimal Reciprocal Collision Avoidance in the plane: J. van den Berg, S. J. Guy,
//! M. Lin, D. Manocha, "Reciprocal n-Body Collision Avoidance", Robotics Research (ISRR
//! 2009), Springer Tracts in Advanced Robotics 70, 2011, pp. 3–19 — the algorithm of their
//! RVO2 library, written here from the paper.
//!
//! Each agent A, for each neighbour B, computes the half-plane ORCA^τ_{A|B} of the
//! velocities that keep A and B apart for the time horizon τ if B does its half (§4): `u`
//! is the smallest change of the relative velocity `v_A − v_B` that takes it out of the
//! truncated velocity obstacle VO^τ_{A|B} (a cone with apex 0, legs tangent to the disc of
//! radius (r_A + r_B)/τ around (p_B − p_A)/τ, cut off by that disc), `n` the outward normal
//! there, and
//!
//! ```text
//! ORCA^τ_{A|B} = { v | (v − (v_A + u/2)) · n ≥ 0 }.
//! ```
//!
//! A then takes the velocity nearest its preferred one within all its half-planes and its
//! speed limit (a 2-D linear program, §5.2: [`linear_program2`]); when they have no common
//! point (a dense crowd), the velocity that violates the farthest half-plane the least
//! (§5.3: [`linear_program3`]). Agents that overlap already (they should not) get the
//! half-plane that separates them within one time step instead.
//!
//! A [`Line`] holds a half-plane as a point on its boundary and the boundary's direction:
//! the permitted velocities lie on its left, `det(direction, v − point) ≥ 0`.

use serde::{Deserialize, Serialize};

/// Lines closer to parallel than this (the cross product of their unit directions) are
/// treated as parallel in the linear programs.
const EPSILON: f64 = 1e-5;

/// How far (rad) an agent with neighbours turns its preferred velocity clockwise. ORCA
/// stalls in perfect symmetry: two agents head-on, each half-plane square to the line
/// between them, slow down and stop face to face. RVO2's examples perturb the preferred
/// velocities at random; here, deterministically, every agent near others leans right, so
/// agents meeting head-on pass each other on the right (and a ring of agents crossing its
/// centre turns as a roundabout). Alone, an agent flies its preferred velocity exactly.
/// 0.2 rad: eight single-integrator agents swapping across a circle of 4 m at 1 m/s
/// arrive in 10.8 s (15.2 s at 0.05 rad); across 3 m they jam in a ring below 0.5 rad.
pub const KEEP_RIGHT: f64 = 0.2;

/// A vector of the horizontal plane.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct V2 {
    pub x: f64,
    pub y: f64,
}

impl V2 {
    pub const ZERO: V2 = V2 { x: 0.0, y: 0.0 };

    pub const fn new(x: f64, y: f64) -> Self {
        V2 { x, y }
    }

    pub fn dot(self, o: V2) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// The 2-D cross product `det(self, o)`: positive when `o` is to the left of `self`.
    pub fn det(self, o: V2) -> f64 {
        self.x * o.y - self.y * o.x
    }

    pub fn abs_sq(self) -> f64 {
        self.dot(self)
    }

    /// The length, without overflow for components near `f64::MAX`.
    pub fn abs(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// `self` scaled down to at most `max` long (unchanged if shorter), also for
    /// components too large for their squares (or infinite): the direction is kept.
    pub fn limit(self, max: f64) -> V2 {
        let s = self.x.abs().max(self.y.abs());
        if s == 0.0 || self.abs() <= max {
            return self;
        }
        let unit = if s.is_infinite() {
            let sign = |c: f64| if c.is_infinite() { c.signum() } else { 0.0 };
            V2::new(sign(self.x), sign(self.y))
        } else {
            V2::new(self.x / s, self.y / s)
        };
        unit * (max / unit.abs())
    }
}

impl std::ops::Add for V2 {
    type Output = V2;
    fn add(self, o: V2) -> V2 {
        V2::new(self.x + o.x, self.y + o.y)
    }
}

impl std::ops::Sub for V2 {
    type Output = V2;
    fn sub(self, o: V2) -> V2 {
        V2::new(self.x - o.x, self.y - o.y)
    }
}

impl std::ops::Mul<f64> for V2 {
    type Output = V2;
    fn mul(self, k: f64) -> V2 {
        V2::new(self.x * k, self.y * k)
    }
}

impl std::ops::Neg for V2 {
    type Output = V2;
    fn neg(self) -> V2 {
        V2::new(-self.x, -self.y)
    }
}

/// A half-plane of velocities: those on the left of the directed line through `point`
/// along the unit vector `direction`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    pub point: V2,
    pub direction: V2,
}

impl Line {
    /// How far `v` lies outside the half-plane (negative: inside).
    pub fn violation(&self, v: V2) -> f64 {
        self.direction.det(self.point - v)
    }
}

/// An agent as ORCA sees it: a disc moving at a velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agent {
    pub position: V2,
    pub velocity: V2,
    pub radius: f64,
}

/// What every agent shares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// τ: the half-planes keep the agents apart for this long (s).
    pub time_horizon: f64,
    /// The time step (s): how soon agents that already overlap are to be apart.
    pub time_step: f64,
    /// Only agents nearer than this (m) are neighbours.
    pub neighbor_dist: f64,
    /// The speed limit (m/s): the linear programs' circle.
    pub max_speed: f64,
    /// How far (rad) an agent with neighbours turns its preferred velocity clockwise, to
    /// break the symmetry in which ORCA stalls ([`KEEP_RIGHT`] by default).
    pub keep_right: f64,
}

/// ORCA^τ_{A|B} for agent `a` against `b` (§4). `first`: whether `a` comes before `b` in
/// the agents' order, which decides the side two coincident agents at equal velocities
/// (no direction to separate them along) are pushed to: opposite sides, as reciprocity
/// needs.
pub fn half_plane(a: &Agent, b: &Agent, s: &Settings, first: bool) -> Line {
    let relative_position = b.position - a.position;
    let relative_velocity = a.velocity - b.velocity;
    let dist_sq = relative_position.abs_sq();
    let r = a.radius + b.radius;
    let r_sq = r * r;
    let (direction, u);
    if dist_sq > r_sq {
        let inv_tau = 1.0 / s.time_horizon;
        // From the centre of the cut-off disc to the relative velocity.
        let w = relative_velocity - relative_position * inv_tau;
        let w_sq = w.abs_sq();
        let dot1 = w.dot(relative_position);
        if dot1 < 0.0 && dot1 * dot1 > r_sq * w_sq {
            // Nearest the cut-off disc: u along w to its rim.
            let w_len = w_sq.sqrt();
            let unit_w = w * (1.0 / w_len);
            direction = V2::new(unit_w.y, -unit_w.x);
            u = unit_w * (r * inv_tau - w_len);
        } else {
            // Nearest a leg: the tangents from the apex to the disc, at ±asin(r/|p|).
            let leg = (dist_sq - r_sq).sqrt();
            let p = relative_position;
            direction = if p.det(w) > 0.0 {
                V2::new(p.x * leg - p.y * r, p.x * r + p.y * leg) * (1.0 / dist_sq)
            } else {
                -V2::new(p.x * leg + p.y * r, -p.x * r + p.y * leg) * (1.0 / dist_sq)
            };
            // The relative velocity projected on the leg, minus itself.
            u = direction * relative_velocity.dot(direction) - relative_velocity;
        }
    } else {
        // Overlapping: the disc of the time step instead of τ, to be apart after one step.
        let inv_dt = 1.0 / s.time_step;
        let w = relative_velocity - relative_position * inv_dt;
        let w_len = w.abs();
        let unit_w = if w_len > 0.0 {
            w * (1.0 / w_len)
        } else if first {
            V2::new(1.0, 0.0)
        } else {
            V2::new(-1.0, 0.0)
        };
        direction = V2::new(unit_w.y, -unit_w.x);
        u = unit_w * (r * inv_dt - w_len);
    }
    // A takes half the change: B, reciprocally, the other half.
    Line {
        point: a.velocity + u * 0.5,
        direction,
    }
}

/// The new velocity of agent `i` among `agents` preferring `preferred` (§5): its
/// half-planes against every other agent within `neighbor_dist` (nearest first, as RVO2
/// orders them; ties by index), then the linear programs, for the preferred velocity
/// turned right by `keep_right`.
pub fn new_velocity(agents: &[Agent], i: usize, preferred: V2, s: &Settings) -> V2 {
    let a = &agents[i];
    let mut neighbours: Vec<(f64, usize)> = agents
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != i)
        .map(|(j, b)| ((b.position - a.position).abs_sq(), j))
        .filter(|&(d, _)| d < s.neighbor_dist * s.neighbor_dist)
        .collect();
    neighbours.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let lines: Vec<Line> = neighbours
        .iter()
        .map(|&(_, j)| half_plane(a, &agents[j], s, i < j))
        .collect();
    if lines.is_empty() {
        return preferred.limit(s.max_speed);
    }
    let (sin, cos) = (-s.keep_right).sin_cos();
    let right = V2::new(
        preferred.x * cos - preferred.y * sin,
        preferred.x * sin + preferred.y * cos,
    );
    solve(&lines, s.max_speed, right)
}

/// The velocity within `max_speed` nearest `preferred` that satisfies every half-plane,
/// or, if none does, the one whose largest violation is least.
pub fn solve(lines: &[Line], max_speed: f64, preferred: V2) -> V2 {
    let (failed, v) = linear_program2(lines, max_speed, preferred, false);
    if failed < lines.len() {
        linear_program3(lines, failed, max_speed, v)
    } else {
        v
    }
}

/// The 1-D program on the boundary of line `no`: the point of it within the circle of
/// `radius` and the half-planes `lines[..no]` nearest `opt` (or farthest along the unit
/// vector `opt`, with `direction_opt`); `None` if there is none.
fn linear_program1(
    lines: &[Line],
    no: usize,
    radius: f64,
    opt: V2,
    direction_opt: bool,
) -> Option<V2> {
    let line = lines[no];
    let dot = line.point.dot(line.direction);
    let discriminant = dot * dot + radius * radius - line.point.abs_sq();
    if discriminant < 0.0 {
        // The speed circle lies wholly outside this half-plane.
        return None;
    }
    let sqrt_d = discriminant.sqrt();
    let (mut t_left, mut t_right) = (-dot - sqrt_d, -dot + sqrt_d);
    for other in &lines[..no] {
        let denominator = line.direction.det(other.direction);
        let numerator = other.direction.det(line.point - other.point);
        if denominator.abs() <= EPSILON {
            // (Nearly) parallel: all of this line is in the other half-plane, or none.
            if numerator < 0.0 {
                return None;
            }
            continue;
        }
        let t = numerator / denominator;
        if denominator >= 0.0 {
            t_right = t_right.min(t);
        } else {
            t_left = t_left.max(t);
        }
        if t_left > t_right {
            return None;
        }
    }
    let at = |t: f64| line.point + line.direction * t;
    Some(if direction_opt {
        if opt.dot(line.direction) > 0.0 {
            at(t_right)
        } else {
            at(t_left)
        }
    } else {
        // Not f64::clamp: the bounds are NaN when the inputs overflowed (the caller then
        // refuses the result), and clamp panics on those.
        let t = line.direction.dot(opt - line.point);
        at(if t < t_left {
            t_left
        } else if t > t_right {
            t_right
        } else {
            t
        })
    })
}

/// The 2-D program (§5.2): the velocity within the circle of `radius` and every
/// half-plane nearest `opt` (with `direction_opt`: farthest along the unit vector `opt`),
/// adding the half-planes one at a time. Returns how many were satisfied — `lines.len()`
/// on success, else the one that failed — and the result so far.
fn linear_program2(lines: &[Line], radius: f64, opt: V2, direction_opt: bool) -> (usize, V2) {
    let mut result = if direction_opt {
        opt * radius
    } else {
        opt.limit(radius)
    };
    for i in 0..lines.len() {
        if lines[i].violation(result) > 0.0 {
            // The optimum so far is outside half-plane i: the new one lies on its boundary.
            match linear_program1(lines, i, radius, opt, direction_opt) {
                Some(v) => result = v,
                None => return (i, result),
            }
        }
    }
    (lines.len(), result)
}

/// The 3-D program (§5.3) from the half-plane `begin`, where the 2-D one failed: the
/// velocity minimising the largest violation d of any half-plane, found as a 2-D program
/// on the boundary of each half-plane that the current result violates by more than d,
/// the others projected onto it.
fn linear_program3(lines: &[Line], begin: usize, radius: f64, mut result: V2) -> V2 {
    let mut distance = 0.0;
    for i in begin..lines.len() {
        if lines[i].violation(result) <= distance {
            continue;
        }
        let li = lines[i];
        // Half-planes j < i projected onto line i: where violating j equals violating i.
        let projected: Vec<Line> = lines[..i]
            .iter()
            .filter_map(|lj| {
                let determinant = li.direction.det(lj.direction);
                let point = if determinant.abs() <= EPSILON {
                    if li.direction.dot(lj.direction) > 0.0 {
                        // Parallel, same way: j is no tighter than i here.
                        return None;
                    }
                    (li.point + lj.point) * 0.5
                } else {
                    li.point + li.direction * (lj.direction.det(li.point - lj.point) / determinant)
                };
                let d = lj.direction - li.direction;
                Some(Line {
                    point,
                    direction: d * (1.0 / d.abs()),
                })
            })
            .collect();
        let before = result;
        let outward = V2::new(-li.direction.y, li.direction.x);
        let (done, v) = linear_program2(&projected, radius, outward, true);
        // It cannot fail in exact arithmetic (the result so far is feasible): if rounding
        // says otherwise, keep the result so far.
        result = if done < projected.len() { before } else { v };
        distance = li.violation(result);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: Settings = Settings {
        time_horizon: 2.0,
        time_step: 0.01,
        neighbor_dist: 5.0,
        max_speed: 1.0,
        keep_right: KEEP_RIGHT,
    };

    fn agent(x: f64, y: f64, vx: f64, vy: f64, radius: f64) -> Agent {
        Agent {
            position: V2::new(x, y),
            velocity: V2::new(vx, vy),
            radius,
        }
    }

    fn close(a: V2, b: V2) -> bool {
        (a - b).abs() < 1e-12
    }

    /// Head-on at (0,0) → and (4,0) ←, 1 m/s each, radii 0.5 (r = 1), τ = 4: w = v_rel −
    /// p_rel/τ = (2,0) − (1,0) = (1,0) is nearer the legs than the cut-off disc
    /// (w·p_rel = 4 > 0); on the axis, det(p, w) = 0 takes the right leg, direction
    /// −(4·√15, −4)/16 = (−√15/4, 1/4). Projecting v_rel = (2,0) on it: (2·(−√15/4))·d =
    /// (15/8, −√15/8), so u = (−1/8, −√15/8), |u| = 1/2 and the half-plane's boundary
    /// passes v_A + u/2 = (15/16, −√15/16), permitted side along n = u/|u|.
    #[test]
    fn the_half_plane_of_a_head_on_pair_by_hand() {
        let s = Settings {
            time_horizon: 4.0,
            ..S
        };
        let (a, b) = (
            agent(0.0, 0.0, 1.0, 0.0, 0.5),
            agent(4.0, 0.0, -1.0, 0.0, 0.5),
        );
        let line = half_plane(&a, &b, &s, true);
        let r15 = 15f64.sqrt();
        assert!(
            close(line.point, V2::new(15.0 / 16.0, -r15 / 16.0)),
            "{line:?}"
        );
        assert!(close(line.direction, V2::new(-r15 / 4.0, 0.25)), "{line:?}");
        // The permitted side is along n = u/|u| = (−1/4, −√15/4): A's own velocity is
        // outside (it leads into the obstacle), the boundary point itself is on the line.
        let n = V2::new(-0.25, -r15 / 4.0);
        assert!(line.violation(a.velocity) > 0.0);
        assert!(line.violation(line.point + n * 0.1) < 0.0);
        // B's half-plane is A's mirrored: they swerve to opposite sides (each to its right).
        let other = half_plane(&b, &a, &s, false);
        assert!(
            close(other.point, V2::new(-15.0 / 16.0, r15 / 16.0)),
            "{other:?}"
        );
    }

    /// A at 0.5 m/s towards B resting 2 m ahead, r = 1, τ = 1: w = (0.5,0) − (2,0) =
    /// (−1.5,0), with w·p_rel = −3 < 0 and (w·p_rel)² = 9 > r²|w|² = 2.25, is nearest the
    /// cut-off disc (centre (2,0), radius 1), at its rim (1,0): u = (1 − 1.5)·(−1,0) =
    /// (1/2,0) (v_rel is outside the obstacle, u points into it). A may go up to 0.5 + 1/4
    /// = 0.75 m/s: the line x = 3/4, upwards, permitted on its left (x ≤ 3/4).
    #[test]
    fn the_half_plane_on_the_cut_off_disc_by_hand() {
        let s = Settings {
            time_horizon: 1.0,
            ..S
        };
        let (a, b) = (
            agent(0.0, 0.0, 0.5, 0.0, 0.5),
            agent(2.0, 0.0, 0.0, 0.0, 0.5),
        );
        let line = half_plane(&a, &b, &s, true);
        assert!(close(line.point, V2::new(0.75, 0.0)), "{line:?}");
        assert!(close(line.direction, V2::new(0.0, 1.0)), "{line:?}");
        assert!(line.violation(V2::new(0.7, 3.0)) < 0.0);
        assert!(line.violation(V2::new(0.8, -3.0)) > 0.0);
    }

    #[test]
    fn an_agent_alone_gets_its_preferred_velocity_exactly() {
        let agents = [
            agent(0.0, 0.0, 0.3, -0.1, 0.55),
            agent(9.0, 0.0, 0.0, 0.0, 0.55),
        ];
        for preferred in [V2::new(0.6, 0.7), V2::new(-0.2, 0.0), V2::ZERO] {
            // The other agent is beyond neighbor_dist: no half-planes at all.
            assert_eq!(new_velocity(&agents, 0, preferred, &S), preferred);
        }
        // Faster than the limit: the preferred direction at max_speed.
        let v = new_velocity(&agents, 0, V2::new(3.0, 4.0), &S);
        assert!(close(v, V2::new(0.6, 0.8)), "{v:?}");
    }

    /// Single integrators: each agent takes its ORCA velocity for `dt`. Returns the
    /// smallest distance between any two centres and the final positions.
    fn simulate(starts: &[V2], goals: &[V2], radius: f64, dt: f64, seconds: f64) -> (f64, Vec<V2>) {
        let s = Settings { time_step: dt, ..S };
        let mut agents: Vec<Agent> = starts
            .iter()
            .map(|&p| Agent {
                position: p,
                velocity: V2::ZERO,
                radius,
            })
            .collect();
        let mut nearest = f64::INFINITY;
        for _ in 0..(seconds / dt).round() as usize {
            let new: Vec<V2> = (0..agents.len())
                .map(|i| {
                    let e = goals[i] - agents[i].position;
                    let preferred = crate::preferred(e, s.max_speed, 1.0, dt);
                    new_velocity(&agents, i, preferred, &s)
                })
                .collect();
            for (a, v) in agents.iter_mut().zip(new) {
                a.velocity = v;
                a.position = a.position + v * dt;
            }
            for i in 0..agents.len() {
                for j in i + 1..agents.len() {
                    nearest = nearest.min((agents[i].position - agents[j].position).abs());
                }
            }
        }
        (nearest, agents.iter().map(|a| a.position).collect())
    }

    #[test]
    fn two_agents_head_on_keep_apart_and_both_pass() {
        let r = 0.55;
        let starts = [V2::new(-4.0, 0.0), V2::new(4.0, 0.0)];
        let goals = [V2::new(4.0, 0.0), V2::new(-4.0, 0.0)];
        let (nearest, ends) = simulate(&starts, &goals, r, 0.01, 20.0);
        assert!(
            nearest >= 2.0 * r,
            "closest approach {nearest} < {}",
            2.0 * r
        );
        for (end, goal) in ends.iter().zip(goals) {
            assert!((*end - goal).abs() < 0.05, "{end:?} short of {goal:?}");
        }
    }

    /// Eight agents on a circle of radius 4 each fly to the opposite point: all meet at the
    /// centre, and turn there as a roundabout ([`KEEP_RIGHT`]). ORCA keeps them 2r apart
    /// exactly while each agent's half-planes have a common point within its speed limit
    /// (when they do not, in a dense crowd, the 3-D program lets the least violation
    /// through; eight agents at 1 m/s never need it here): the tolerance is for rounding
    /// only. The closest approach is 2r + 3e-8 m.
    #[test]
    fn eight_agents_swap_across_a_circle_without_collision() {
        let (r, n) = (0.55, 8);
        let starts: Vec<V2> = (0..n)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                V2::new(4.0 * a.cos(), 4.0 * a.sin())
            })
            .collect();
        let goals: Vec<V2> = starts.iter().map(|&p| -p).collect();
        let (nearest, ends) = simulate(&starts, &goals, r, 0.01, 40.0);
        println!("closest approach {nearest:.9} m (2r = {})", 2.0 * r);
        assert!(nearest >= 2.0 * r - 1e-6, "closest approach {nearest}");
        for (k, (end, goal)) in ends.iter().zip(&goals).enumerate() {
            assert!(
                (*end - *goal).abs() < 0.05,
                "agent {k} at {end:?}, not {goal:?}"
            );
        }
    }

    #[test]
    fn limit_keeps_the_direction_of_huge_vectors() {
        assert_eq!(V2::new(3.0, 4.0).limit(10.0), V2::new(3.0, 4.0));
        assert!(close(V2::new(3.0, 4.0).limit(1.0), V2::new(0.6, 0.8)));
        let v = V2::new(f64::MAX, f64::MAX).limit(2f64.sqrt());
        assert!(close(v, V2::new(1.0, 1.0)), "{v:?}");
        let v = V2::new(f64::INFINITY, 1.0).limit(2.0);
        assert_eq!(v, V2::new(2.0, 0.0));
    }
}
