//! `Swarm`: one shared component that flies up to [`MAX_VEHICLES`] vehicles to their goals
//! in formation, each on a reference kept clear of the others' by ORCA, optimal reciprocal
//! collision avoidance ([`orca`]: van den Berg, Guy, Lin, Manocha, "Reciprocal n-Body
//! Collision Avoidance", ISRR 2011).
//!
//! Inputs per vehicle k: its measured `x_k, y_k, z_k, vx_k, vy_k, vz_k` (its Quadrotor's
//! outputs). Outputs per vehicle: the reference its controller tracks, `x_ref_k … psi_ref_k`
//! (the controller's reference inputs with `_k`), and `arrived_k`.
//!
//! Each vehicle has a *reference agent* (position, velocity) that starts at the vehicle's
//! measured position at the first step. Every step, each agent's preferred horizontal
//! velocity points at its goal, `v_pref = min(max_speed, goal_gain·|e|)·e/|e|` (reached at
//! most `max_accel` per second), ORCA picks the velocity nearest it that keeps the agents
//! `2·radius` apart, and the reference position integrates that. ORCA runs on the
//! reference agents, not on the measured vehicles: its guarantee holds for agents that fly
//! the velocities it picks, which the reference agents do exactly, while the vehicles lag
//! them and a Jacobi master hands the Swarm their states one step late. The vehicles are
//! as far apart as their references, give or take their tracking errors, which `radius`'s
//! margin over the vehicles' size covers.
//!
//! Planar: ORCA works in the horizontal plane (the vehicles fly at their goals'
//! altitudes, and vehicles at different heights are still kept apart). The vertical
//! reference approaches the goal's altitude with the same gain law, from the take-off
//! height, from the start; before `start_time` the references hold the vehicles'
//! measured x, y.

pub mod orca;
mod variables;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};

use orca::V2;

/// How many vehicles one Swarm flies: FMI 2.0 fixes the variables in the modelDescription,
/// so the Swarm has this many slots and `vehicles` says how many are in use (as the World).
pub const MAX_VEHICLES: usize = fmu::model_description::VEHICLE_SLOTS;

/// ORCA's time step for vehicles that overlap already (they are to be apart one step
/// later) is the master's step, but not below this: shorter, the half-plane asks for a
/// speed the limit refuses anyway, and at 1e-300 s its arithmetic overflows.
const MIN_ORCA_STEP: f64 = 1e-3;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub vehicles: i32,
    /// "x y z; x y z; …": one goal per vehicle in use.
    pub goals: String,
    pub start_time: f64,
    pub max_speed: f64,
    pub max_accel: f64,
    pub radius: f64,
    pub time_horizon: f64,
    pub neighbor_dist: f64,
    pub goal_gain: f64,
    pub arrival_tolerance: f64,
    pub yaw: f64,
    /// The clockwise turn of a preferred velocity among neighbours (rad).
    pub keep_right: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            vehicles: 1,
            goals: "0 0 1".into(),
            start_time: 2.0,
            max_speed: 1.0,
            max_accel: 2.0,
            // The World's vehicle_radius (0.45 m) plus 0.1 m for each vehicle's tracking
            // error.
            radius: 0.55,
            time_horizon: 2.0,
            neighbor_dist: 5.0,
            goal_gain: 1.0,
            keep_right: orca::KEEP_RIGHT,
            arrival_tolerance: 0.1,
            yaw: 0.0,
        }
    }
}

/// One vehicle: its measured state (inputs) and its reference agent (the outputs).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Slot {
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    pub p_ref: [f64; 3],
    pub v_ref: [f64; 3],
    pub a_ref: [f64; 3],
    pub psi_ref: f64,
    pub arrived: bool,
    /// The preferred horizontal velocity ORCA starts from: it follows the goal's at most
    /// `max_accel` per second (its own state, not the ORCA velocity's: an agent slowed
    /// by its neighbours keeps wanting its goal, and slides along their half-planes).
    pub preferred: [f64; 2],
}

impl Slot {
    fn p(&self) -> V2 {
        V2::new(self.p_ref[0], self.p_ref[1])
    }

    fn v(&self) -> V2 {
        V2::new(self.v_ref[0], self.v_ref[1])
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Swarm {
    pub params: Parameters,
    pub slots: [Slot; MAX_VEHICLES],
    /// The goals, read from `goals` at initialization.
    pub goals: Vec<[f64; 3]>,
    pub time: f64,
    /// Whether the first step has set the reference agents at the measured positions.
    pub started: bool,
    /// Whether the vehicles have left for their goals (`start_time` reached).
    pub left: bool,
}

/// Reads `goals`: "x y z" triples separated by `;` (numbers by spaces or commas; a
/// trailing `;` is allowed).
pub fn parse_goals(text: &str) -> Result<Vec<[f64; 3]>, String> {
    let mut goals = Vec::new();
    let parts: Vec<&str> = text.split(';').collect();
    for (i, part) in parts.iter().enumerate() {
        if part.trim().is_empty() {
            if i + 1 == parts.len() && i > 0 {
                continue; // "…; x y z;"
            }
            return Err(format!(
                "goals: goal {} is empty (give \"x y z; x y z; ...\", one per vehicle)",
                i + 1
            ));
        }
        let words: Vec<&str> = part
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|w| !w.is_empty())
            .collect();
        if words.len() != 3 {
            return Err(format!(
                "goals: goal {} (\"{}\") has {} numbers, not 3 (x y z)",
                i + 1,
                part.trim(),
                words.len()
            ));
        }
        let mut goal = [0.0; 3];
        for (g, w) in goal.iter_mut().zip(&words) {
            *g = w
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    format!(
                        "goals: goal {} (\"{}\"): \"{w}\" is not a finite number",
                        i + 1,
                        part.trim()
                    )
                })?;
        }
        goals.push(goal);
    }
    Ok(goals)
}

/// The preferred velocity towards a goal `e` away: `min(max_speed, gain·|e|)` along `e`,
/// and no faster than reaches it in one step `dt` (so it does not overshoot).
pub fn preferred(e: V2, max_speed: f64, gain: f64, dt: f64) -> V2 {
    let d = e.abs();
    if d == 0.0 {
        return V2::ZERO;
    }
    let speed = max_speed.min(gain * d).min(d / dt);
    let unit = if d.is_finite() {
        e * (1.0 / d)
    } else {
        e.limit(1.0)
    };
    unit * speed
}

/// [`preferred`] on one axis.
fn preferred_1d(e: f64, max_speed: f64, gain: f64, dt: f64) -> f64 {
    let d = e.abs();
    e.signum() * max_speed.min(gain * d).min(d / dt) * f64::from(u8::from(d > 0.0))
}

impl Swarm {
    fn active(&self) -> usize {
        (self.params.vehicles.max(0) as usize).min(MAX_VEHICLES)
    }

    /// Puts vehicle `k`'s reference agent at its measured state at `time`: its position,
    /// and its velocity within the limits (horizontally none before `start_time`).
    fn capture(&mut self, k: usize, time: f64) {
        let p = &self.params;
        let s = &mut self.slots[k];
        let leaving = time >= p.start_time;
        let v = if leaving {
            V2::new(s.velocity[0], s.velocity[1]).limit(p.max_speed)
        } else {
            V2::ZERO
        };
        s.p_ref = s.position;
        s.v_ref = [v.x, v.y, s.velocity[2].clamp(-p.max_speed, p.max_speed)];
        s.a_ref = [0.0; 3];
        s.psi_ref = p.yaw;
        s.preferred = [v.x, v.y];
    }

    /// Whether vehicle `k`'s measured position is within the tolerance of its goal.
    fn arrived(&self, k: usize) -> bool {
        let (s, g) = (&self.slots[k], self.goals[k]);
        let horizontal = V2::new(s.position[0] - g[0], s.position[1] - g[1]).abs();
        horizontal.hypot(s.position[2] - g[2]) <= self.params.arrival_tolerance
    }

    /// Every output a number — or why not.
    fn check(&self) -> Result<(), ModelError> {
        for (k, s) in self.slots.iter().enumerate() {
            let named = [
                ("x_ref", s.p_ref[0]),
                ("y_ref", s.p_ref[1]),
                ("z_ref", s.p_ref[2]),
                ("vx_ref", s.v_ref[0]),
                ("vy_ref", s.v_ref[1]),
                ("vz_ref", s.v_ref[2]),
                ("ax_ref", s.a_ref[0]),
                ("ay_ref", s.a_ref[1]),
                ("az_ref", s.a_ref[2]),
                ("psi_ref", s.psi_ref),
            ];
            if let Some((name, x)) = named.iter().find(|(_, x)| !x.is_finite()) {
                let p = &self.params;
                return Err(format!(
                    "{name}_{} = {x} at t = {}: the positions, the step or the parameters \
                     (max_speed = {}, radius = {}, time_horizon = {}) are too large or too \
                     small for the reference to be a number",
                    k + 1,
                    self.time,
                    p.max_speed,
                    p.radius,
                    p.time_horizon
                )
                .into());
            }
        }
        Ok(())
    }
}

impl Model for Swarm {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event (as the World).
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Swarm",
        model_identifier: "Swarm",
        description: "Formation keeping for up to 16 vehicles: each vehicle's reference flies \
                      to its goal, kept clear of the others' by ORCA (optimal reciprocal \
                      collision avoidance, van den Berg et al. 2011) in the horizontal plane",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    // The step reads the reference agents and the inputs, not the outputs.
    const STEPS_FROM_OUTPUTS: bool = false;

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let params = Parameters::default();
        let goals = parse_goals(&params.goals).expect("the default goals");
        let mut s = Swarm {
            params,
            slots: [Slot::default(); MAX_VEHICLES],
            goals,
            time: 0.0,
            started: false,
            left: false,
        };
        s.capture(0, 0.0);
        s
    }

    fn validate(&self) -> Result<(), ModelError> {
        let p = &self.params;
        if !(1..=MAX_VEHICLES as i32).contains(&p.vehicles) {
            return Err(format!(
                "vehicles = {} must be 1 to {MAX_VEHICLES} (the Swarm's slots)",
                p.vehicles
            )
            .into());
        }
        parse_goals(&p.goals)?;
        for (name, x) in [
            ("max_speed", p.max_speed),
            ("max_accel", p.max_accel),
            ("radius", p.radius),
            ("time_horizon", p.time_horizon),
            ("neighbor_dist", p.neighbor_dist),
            ("goal_gain", p.goal_gain),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(format!("{name} = {x} must be positive").into());
            }
        }
        if !(p.keep_right.is_finite() && (0.0..std::f64::consts::FRAC_PI_2).contains(&p.keep_right))
        {
            return Err(format!(
                "keep_right = {} must be within 0 and pi/2 (a clockwise turn in radians)",
                p.keep_right
            )
            .into());
        }
        if !(p.arrival_tolerance.is_finite() && p.arrival_tolerance >= 0.0) {
            return Err(format!("arrival_tolerance = {} must be ≥ 0", p.arrival_tolerance).into());
        }
        for (name, x) in [("start_time", p.start_time), ("yaw", p.yaw)] {
            if !x.is_finite() {
                return Err(format!("{name} = {x} must be a finite number").into());
            }
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.validate()?;
        let goals = parse_goals(&self.params.goals)?;
        let n = self.active();
        if goals.len() != n {
            return Err(format!(
                "goals gives {} goal(s) but vehicles = {n}: give one \"x y z\" per vehicle, \
                 separated by ';'",
                goals.len()
            )
            .into());
        }
        self.goals = goals;
        self.time = start_time;
        self.started = false;
        self.left = false;
        for k in 0..MAX_VEHICLES {
            if k < n {
                self.capture(k, start_time);
                self.slots[k].arrived = self.arrived(k);
            } else {
                let s = &mut self.slots[k];
                *s = Slot {
                    position: s.position,
                    velocity: s.velocity,
                    ..Slot::default()
                };
            }
        }
        self.check()
    }

    fn do_step(&mut self, time: f64, step: f64, log: &Logger) -> Result<(), ModelError> {
        let n = self.active();
        let p = self.params.clone();
        if !self.started {
            // The first step: the reference agents start where the vehicles are now (a
            // master may not have passed the vehicles' start to the Swarm before).
            for k in 0..n {
                self.capture(k, time);
            }
            self.started = true;
        }
        // Masters count time differently in the last bit (t0 + k·h, or h added up): a
        // step that starts within a millionth of a step of start_time is the one.
        let leaving = time + step * 1e-6 >= p.start_time;
        if leaving && !self.left {
            // They leave: from where they are, which may be too close.
            self.left = true;
            for k in 0..n {
                for j in k + 1..n {
                    let d = (V2::new(self.slots[k].position[0], self.slots[k].position[1])
                        - V2::new(self.slots[j].position[0], self.slots[j].position[1]))
                    .abs();
                    if d < 2.0 * p.radius {
                        log.warning(&format!(
                            "t = {time} s: vehicles {} and {} leave {d:.3} m apart, within \
                             2·radius = {} m; ORCA moves them apart",
                            k + 1,
                            j + 1,
                            2.0 * p.radius
                        ));
                    }
                }
            }
        }
        let settings = orca::Settings {
            time_horizon: p.time_horizon,
            time_step: step.max(MIN_ORCA_STEP),
            neighbor_dist: p.neighbor_dist,
            max_speed: p.max_speed,
            keep_right: p.keep_right,
        };
        let agents: Vec<orca::Agent> = self.slots[..n]
            .iter()
            .map(|s| orca::Agent {
                position: s.p(),
                velocity: s.v(),
                radius: p.radius,
            })
            .collect();
        if !leaving {
            // Until they leave, the references hold each vehicle where it is now, not
            // where the first step found it: a Jacobi master may give the Swarm its
            // inputs' start values (every vehicle at the origin) at the first step, as
            // fmpy.ssp does.
            for s in &mut self.slots[..n] {
                s.p_ref[0] = s.position[0];
                s.p_ref[1] = s.position[1];
            }
        }
        let dv = p.max_accel * step;
        let mut new = Vec::with_capacity(n);
        for k in 0..n {
            let (s, g) = (&self.slots[k], self.goals[k]);
            let (horizontal, wanted) = if leaving {
                let e = V2::new(g[0], g[1]) - s.p();
                let target = preferred(e, p.max_speed, p.goal_gain, step);
                let before = V2::new(s.preferred[0], s.preferred[1]);
                let wanted = before + (target - before).limit(dv);
                (orca::new_velocity(&agents, k, wanted, &settings), wanted)
            } else {
                (V2::ZERO, V2::ZERO)
            };
            let target = preferred_1d(g[2] - s.p_ref[2], p.max_speed, p.goal_gain, step);
            let vertical = s.v_ref[2] + (target - s.v_ref[2]).clamp(-dv, dv);
            new.push((horizontal, vertical, wanted));
        }
        for (k, (h, vz, wanted)) in new.into_iter().enumerate() {
            let arrived = self.arrived(k);
            let s = &mut self.slots[k];
            let a = ((h - s.v()) * (1.0 / step)).limit(p.max_accel);
            let az = ((vz - s.v_ref[2]) / step).clamp(-p.max_accel, p.max_accel);
            s.a_ref = [a.x, a.y, az];
            s.v_ref = [h.x, h.y, vz];
            for (x, v) in s.p_ref.iter_mut().zip(s.v_ref) {
                *x += v * step;
            }
            s.psi_ref = p.yaw;
            s.arrived = arrived;
            s.preferred = [wanted.x, wanted.y];
        }
        self.time = time + step;
        self.check()
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        // The outputs are the reference agents' states, advanced by the steps.
        self.check()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn swarm(goals: &str, starts: &[[f64; 3]]) -> Swarm {
        let mut s = Swarm::new();
        s.params.goals = goals.into();
        s.params.vehicles = starts.len() as i32;
        s.params.start_time = 0.5;
        s.validate().unwrap();
        for (slot, p) in s.slots.iter_mut().zip(starts) {
            slot.position = *p;
        }
        s.initialize(0.0, &Logger::silent()).unwrap();
        s
    }

    #[test]
    fn goals_are_read() {
        let g = parse_goals("1 2 3; -4.5, 0,1e1 ;0 0 0;").unwrap();
        assert_eq!(g, [[1.0, 2.0, 3.0], [-4.5, 0.0, 10.0], [0.0, 0.0, 0.0]]);
        assert_eq!(parse_goals(" 1 1 1 ").unwrap(), [[1.0; 3]]);
    }

    #[test]
    fn bad_goals_say_what_is_wrong() {
        let e = parse_goals("1 2 3; 4 5").unwrap_err();
        assert!(e.contains("goal 2 (\"4 5\") has 2 numbers, not 3"), "{e}");
        let e = parse_goals("1 2 x").unwrap_err();
        assert!(e.contains("\"x\" is not a finite number"), "{e}");
        let e = parse_goals("1 2 inf").unwrap_err();
        assert!(e.contains("\"inf\" is not a finite number"), "{e}");
        let e = parse_goals("1 2 3;; 4 5 6").unwrap_err();
        assert!(e.contains("goal 2 is empty"), "{e}");
        assert!(parse_goals("").unwrap_err().contains("goal 1 is empty"));
        // The count is checked against vehicles at initialization.
        let mut s = Swarm::new();
        s.params.vehicles = 3;
        s.params.goals = "1 2 3; 4 5 6".into();
        s.validate().unwrap();
        let e = s.initialize(0.0, &Logger::silent()).unwrap_err();
        assert!(e.0.contains("2 goal(s) but vehicles = 3"), "{e}");
        // A malformed goal is refused when it is set.
        s.params.goals = "1 2 3 4".into();
        assert!(s.validate().unwrap_err().0.contains("4 numbers"));
    }

    #[test]
    fn a_vehicle_alone_is_led_to_its_goal() {
        let mut s = swarm("3 -4 2", &[[0.0, 0.0, 0.1]]);
        let (log, h) = (Logger::silent(), 1e-3);
        // Before start_time: held at the first measured x, y, climbing.
        for i in 0..500 {
            s.do_step(i as f64 * h, h, &log).unwrap();
        }
        let r = s.slots[0];
        assert_eq!((r.p_ref[0], r.p_ref[1]), (0.0, 0.0));
        assert!(r.p_ref[2] > 0.1 && r.v_ref[2] > 0.0, "{r:?}");
        let mut fastest: f64 = 0.0;
        for i in 500..20_000 {
            s.do_step(i as f64 * h, h, &log).unwrap();
            let r = &s.slots[0];
            fastest = fastest.max(V2::new(r.v_ref[0], r.v_ref[1]).abs());
            assert!(V2::new(r.a_ref[0], r.a_ref[1]).abs() <= 2.0 + 1e-9);
            // The vehicle follows its reference exactly here.
            s.slots[0].position = s.slots[0].p_ref;
        }
        let r = s.slots[0];
        let miss = V2::new(r.p_ref[0] - 3.0, r.p_ref[1] + 4.0).abs();
        assert!(miss < 1e-3 && (r.p_ref[2] - 2.0).abs() < 1e-3, "{r:?}");
        assert!(
            (fastest - 1.0).abs() < 1e-9,
            "cruises at max_speed: {fastest}"
        );
        assert!(r.arrived);
        // The slots not in use read zeros.
        assert_eq!(s.slots[1].p_ref, [0.0; 3]);
        assert!(!s.slots[1].arrived);
    }

    /// Two vehicles swapping places: their references never come closer than 2·radius.
    #[test]
    fn two_references_swap_places_apart() {
        let mut s = swarm("4 0 1; -4 0 1", &[[-4.0, 0.0, 1.0], [4.0, 0.0, 1.0]]);
        let (log, h) = (Logger::silent(), 1e-2);
        let mut nearest = f64::INFINITY;
        for i in 0..2500 {
            s.do_step(i as f64 * h, h, &log).unwrap();
            nearest = nearest.min((s.slots[0].p() - s.slots[1].p()).abs());
        }
        assert!(nearest >= 2.0 * 0.55 - 1e-9, "{nearest}");
        assert!((s.slots[0].p() - V2::new(4.0, 0.0)).abs() < 0.01);
        assert!((s.slots[1].p() - V2::new(-4.0, 0.0)).abs() < 0.01);
    }

    /// The first step starts the references at the vehicles, wherever initialization
    /// saw them (a master that passes no start values).
    #[test]
    fn the_first_step_starts_from_the_measured_position() {
        let mut s = swarm("0 0 1", &[[0.0, 0.0, 0.0]]);
        s.slots[0].position = [2.0, 1.0, 0.2];
        s.do_step(0.0, 1e-3, &Logger::silent()).unwrap();
        assert_eq!((s.slots[0].p_ref[0], s.slots[0].p_ref[1]), (2.0, 1.0));
    }

    #[test]
    fn too_many_vehicles_are_refused() {
        let mut s = Swarm::new();
        s.params.vehicles = MAX_VEHICLES as i32 + 1;
        assert!(s.validate().unwrap_err().0.contains("1 to 16"));
        s.params.vehicles = 1;
        s.params.radius = 0.0;
        assert!(s.validate().unwrap_err().0.contains("radius = 0"));
    }
}
