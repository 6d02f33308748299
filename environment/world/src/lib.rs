//! `World`: the obstacles around the vehicles, what each vehicle perceives of them and of
//! the others, and whether it collides or crashes.
//!
//! Inputs: each vehicle's position `x_k, y_k, z_k`, velocity `vx_k, vy_k, vz_k` and
//! attitude `phi_k, theta_k, psi_k` (k = 1 … `vehicles`, at most [`MAX_VEHICLES`]; the
//! Quadrotor's outputs of those names). A vehicle is a sphere of `vehicle_radius` around
//! its centre of mass. Outputs per vehicle:
//!
//! - obstacle clearance: `min_j d_j(p_k) − R` (d_j the exact signed distance to obstacle j),
//!   with the vector from the vehicle to the nearest obstacle point and the obstacle's
//!   outward normal there,
//! - vehicle clearance: `min_{i≠k} |p_k − p_i| − 2R`, with the nearest other vehicle's
//!   position and velocity relative to this one,
//! - `collision_k`: the smaller clearance is ≤ 0; `crashed_k` (with `contact` on): a
//!   collision, or a touch of the ground, faster than `crash_speed`, latched,
//! - range-finder rays in the body frame ([`perception`]): the distance to the first
//!   obstacle, the ground or other vehicle along each, capped at `ray_max_range`.
//!
//! Clearances are capped at `range` (nothing nearer: `range`), which is also what the
//! slots above `vehicles` read. The obstacles come from a TOML or JSON description
//! ([`obstacles`]), inline in `world` or in the file `world_file` (in the FMU's resources
//! folder, or an absolute path). The ground is not an obstacle (vehicles take off from
//! it), but the rays see it and, with `contact`, a hard landing is a crash.

pub mod forest;
pub mod obstacles;
pub mod perception;
mod variables;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;

pub use obstacles::{Obstacle, Shape};
pub use perception::MAX_RAYS;

/// How many vehicles one World takes: FMI 2.0 fixes the variables in the
/// modelDescription, so the World has this many slots and `vehicles` says how many are in
/// use.
pub const MAX_VEHICLES: usize = fmu::model_description::VEHICLE_SLOTS;

/// The text of a world description: `inline` unless empty, else the file `file` (in
/// `resources` unless absolute), else none. What the World reads, and what a master
/// reads to name the obstacles it reports.
pub fn description(inline: &str, file: &str, resources: Option<&Path>) -> Result<String, String> {
    if !inline.trim().is_empty() {
        return Ok(inline.to_string());
    }
    if file.trim().is_empty() {
        return Ok(String::new());
    }
    let path = match (resources, Path::new(file).is_absolute()) {
        (_, true) => PathBuf::from(file),
        (Some(dir), false) => dir.join(file),
        (None, false) => {
            return Err(format!(
                "world_file = \"{file}\" cannot be read: the master gave no resources folder \
                 (give an absolute path, or the world inline)"
            ));
        }
    };
    std::fs::read_to_string(&path).map_err(|e| format!("world_file {}: {e}", path.display()))
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub vehicles: i32,
    pub vehicle_radius: f64,
    pub range: f64,
    /// The world description inline (TOML or JSON); empty: read `world_file`.
    pub world: String,
    /// A world description file, in the resources folder unless absolute; empty: no
    /// obstacles.
    pub world_file: String,
    /// The rays, "x y z; …" in the body frame.
    pub ray_directions: String,
    pub ray_max_range: f64,
    /// Standard deviation of the Gaussian noise on each range.
    pub ray_noise: f64,
    pub seed: i32,
    /// Collisions faster than `crash_speed` are crashes.
    pub contact: bool,
    pub crash_speed: f64,
    /// A random forest beside the description's obstacles ([`forest::Forest`]).
    pub forest_density: f64,
    pub forest_seed: i32,
    pub forest_half_width: f64,
    pub forest_radius: f64,
    pub forest_height: f64,
    pub forest_clearing: f64,
}

impl Parameters {
    pub fn forest(&self) -> forest::Forest {
        forest::Forest {
            density: self.forest_density,
            seed: self.forest_seed,
            half_width: self.forest_half_width,
            radius: self.forest_radius,
            height: self.forest_height,
            clearing: self.forest_clearing,
        }
    }
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            vehicles: 1,
            // The hub at l·√2 = 0.354 m from the centre for the default l = 0.25 m, plus a
            // 0.1 m rotor.
            vehicle_radius: 0.45,
            range: 100.0,
            world: String::new(),
            world_file: String::new(),
            ray_directions: perception::ARDUPILOT_RAYS.to_string(),
            ray_max_range: 10.0,
            ray_noise: 0.0,
            seed: 1,
            contact: false,
            crash_speed: 1.0,
            forest_density: 0.0,
            forest_seed: 1,
            forest_half_width: 3.0,
            forest_radius: 0.1,
            forest_height: 3.0,
            // The vehicle's sphere (0.45 m) and a margin, about a vehicle at the origin.
            forest_clearing: 0.6,
        }
    }
}

/// One vehicle's place in the World: its state (inputs) and what the World says of it.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Slot {
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    /// ZYX Euler angles φ, θ, ψ.
    pub attitude: [f64; 3],
    pub clearance: f64,
    pub obstacle_clearance: f64,
    pub vehicle_clearance: f64,
    pub collision: bool,
    /// 1-based; 0: none.
    pub nearest_obstacle: i32,
    pub nearest_vehicle: i32,
    /// From the vehicle's centre to the nearest obstacle point (0 without obstacles).
    pub obstacle_vector: [f64; 3],
    /// The nearest obstacle's outward unit normal there.
    pub obstacle_normal: [f64; 3],
    /// The nearest other vehicle's position and velocity minus this one's.
    pub neighbor_position: [f64; 3],
    pub neighbor_velocity: [f64; 3],
    pub rays: [f64; MAX_RAYS],
    pub crashed: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct World {
    pub params: Parameters,
    pub slots: [Slot; MAX_VEHICLES],
    /// The obstacles, read from the description at initialization.
    pub obstacles: Vec<Obstacle>,
    /// The rays, read from `ray_directions` at initialization.
    pub rays: Vec<[f64; 3]>,
    pub resources: Option<PathBuf>,
    pub time: f64,
    /// Which vehicles were in collision at the last step (to log when one begins).
    colliding: [bool; MAX_VEHICLES],
    /// Each vehicle's velocity at the last step: a landing is judged by the speed
    /// before the ground stopped it.
    last_velocity: [[f64; 3]; MAX_VEHICLES],
    /// This step's range noise, drawn once per step.
    noise: Vec<[f64; MAX_RAYS]>,
    rng: Pcg64Mcg,
}

impl World {
    /// The world description's text: inline, else the file, else none.
    pub fn description(&self) -> Result<String, String> {
        description(
            &self.params.world,
            &self.params.world_file,
            self.resources.as_deref(),
        )
    }

    fn active(&self) -> usize {
        (self.params.vehicles.max(0) as usize).min(MAX_VEHICLES)
    }

    /// What collision `k` (0-based) is with, in words.
    fn collision_with(&self, k: usize) -> String {
        let s = &self.slots[k];
        if s.obstacle_clearance <= s.vehicle_clearance {
            let o = &self.obstacles[s.nearest_obstacle as usize - 1];
            format!("obstacle \"{}\"", o.name)
        } else {
            format!("vehicle {}", s.nearest_vehicle)
        }
    }
}

impl Model for World {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "World",
        model_identifier: "World",
        description: "Obstacles (boxes, cylinders, spheres from a TOML or JSON description) and \
                      what each vehicle perceives: clearance, direction and normal of the nearest \
                      obstacle, the nearest other vehicle, range-finder rays; collision and \
                      crash flags",
        // Alone (fmusim, OMSimulator with its defaults) a World has nothing to move it:
        // 10 ms steps, since a tool records its ~430 outputs at every one. In a system
        // the system's step holds.
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-2,
        },
    };

    // Collisions are logged as they begin, from the outputs at the step's start.
    const STEPS_FROM_OUTPUTS: bool = true;

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let params = Parameters::default();
        let mut w = World {
            rays: perception::directions(&params.ray_directions).expect("default rays"),
            rng: Pcg64Mcg::seed_from_u64(params.seed as u64),
            params,
            slots: [Slot::default(); MAX_VEHICLES],
            obstacles: Vec::new(),
            resources: None,
            time: 0.0,
            colliding: [false; MAX_VEHICLES],
            last_velocity: [[0.0; 3]; MAX_VEHICLES],
            noise: vec![[0.0; MAX_RAYS]; MAX_VEHICLES],
        };
        w.calculate_outputs().expect("default outputs");
        w
    }

    fn set_resources(&mut self, dir: &std::path::Path) {
        self.resources = Some(dir.to_path_buf());
    }

    fn validate(&self) -> Result<(), ModelError> {
        let p = &self.params;
        if !(1..=MAX_VEHICLES as i32).contains(&p.vehicles) {
            return Err(format!(
                "vehicles = {} must be 1 to {MAX_VEHICLES} (the World's slots)",
                p.vehicles
            )
            .into());
        }
        if !(p.vehicle_radius.is_finite() && p.vehicle_radius >= 0.0) {
            return Err(format!("vehicle_radius = {} must be ≥ 0", p.vehicle_radius).into());
        }
        if !(p.range.is_finite() && p.range > 0.0) {
            return Err(format!("range = {} must be positive", p.range).into());
        }
        if !(p.ray_max_range.is_finite() && p.ray_max_range > 0.0) {
            return Err(format!("ray_max_range = {} must be positive", p.ray_max_range).into());
        }
        if !(p.ray_noise.is_finite() && p.ray_noise >= 0.0) {
            return Err(format!("ray_noise = {} must be ≥ 0", p.ray_noise).into());
        }
        if !(p.crash_speed.is_finite() && p.crash_speed >= 0.0) {
            return Err(format!("crash_speed = {} must be ≥ 0", p.crash_speed).into());
        }
        perception::directions(&p.ray_directions)?;
        if !(p.forest_density.is_finite() && p.forest_density >= 0.0) {
            return Err(format!("forest_density = {} must be ≥ 0", p.forest_density).into());
        }
        for (name, v) in [
            ("forest_half_width", p.forest_half_width),
            ("forest_radius", p.forest_radius),
            ("forest_height", p.forest_height),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be positive").into());
            }
        }
        if !(p.forest_clearing.is_finite() && p.forest_clearing >= 0.0) {
            return Err(format!("forest_clearing = {} must be ≥ 0", p.forest_clearing).into());
        }
        if p.forest().count() > 10_000 {
            return Err(format!(
                "forest_density = {} makes {} trees: at most 10000",
                p.forest_density,
                p.forest().count()
            )
            .into());
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, log: &Logger) -> Result<(), ModelError> {
        self.time = start_time;
        self.obstacles = obstacles::parse(&self.description()?)?;
        self.obstacles.extend(self.params.forest().trees()?);
        self.rays = perception::directions(&self.params.ray_directions)?;
        self.colliding = [false; MAX_VEHICLES];
        self.rng = Pcg64Mcg::seed_from_u64(self.params.seed as u64);
        self.draw_noise();
        for slot in &mut self.slots {
            slot.crashed = false;
        }
        self.calculate_outputs()?;
        self.last_velocity = std::array::from_fn(|k| self.slots[k].velocity);
        log.event(&format!(
            "{} obstacles, {} vehicles of radius {} m, {} rays each{}",
            self.obstacles.len(),
            self.active(),
            self.params.vehicle_radius,
            self.rays.len(),
            if self.params.contact {
                format!(", crashes above {} m/s", self.params.crash_speed)
            } else {
                String::new()
            }
        ));
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, log: &Logger) -> Result<(), ModelError> {
        for k in 0..self.active() {
            let now = self.slots[k].collision;
            if now && !self.colliding[k] {
                log.warning(&format!(
                    "t = {time} s: vehicle {} collides with {} (clearance {:.3} m)",
                    k + 1,
                    self.collision_with(k),
                    self.slots[k].clearance
                ));
            }
            self.colliding[k] = now;
        }
        if self.params.contact {
            self.judge_crashes(time, log);
        }
        self.last_velocity = std::array::from_fn(|k| self.slots[k].velocity);
        self.draw_noise();
        self.time = time + step;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        let (n, radius, range) = (self.active(), self.params.vehicle_radius, self.params.range);
        let max_range = self.params.ray_max_range;
        let positions: Vec<[f64; 3]> = self.slots[..n].iter().map(|s| s.position).collect();
        let velocities: Vec<[f64; 3]> = self.slots[..n].iter().map(|s| s.velocity).collect();
        for (k, slot) in self.slots.iter_mut().enumerate() {
            *slot = Slot {
                position: slot.position,
                velocity: slot.velocity,
                attitude: slot.attitude,
                crashed: slot.crashed,
                clearance: range,
                obstacle_clearance: range,
                vehicle_clearance: range,
                rays: [max_range; MAX_RAYS],
                ..Slot::default()
            };
            if k >= n {
                continue;
            }
            let p = slot.position;
            // The nearest obstacle: its clearance, where it is and which way is out.
            let nearest = self
                .obstacles
                .iter()
                .map(|o| o.shape.nearest(p))
                .enumerate()
                .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance));
            if let Some((j, near)) = nearest {
                slot.nearest_obstacle = j as i32 + 1;
                slot.obstacle_clearance = (near.distance - radius).min(range);
                slot.obstacle_vector = std::array::from_fn(|a| near.point[a] - p[a]);
                slot.obstacle_normal = near.normal;
            }
            // The nearest other vehicle, by the distance between centres.
            let other = positions
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(i, q)| (i, (0..3).map(|a| (p[a] - q[a]).powi(2)).sum::<f64>().sqrt()))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((i, d)) = other {
                slot.nearest_vehicle = i as i32 + 1;
                slot.vehicle_clearance = (d - 2.0 * radius).min(range);
                slot.neighbor_position = std::array::from_fn(|a| positions[i][a] - p[a]);
                slot.neighbor_velocity =
                    std::array::from_fn(|a| velocities[i][a] - slot.velocity[a]);
            }
            slot.clearance = slot.obstacle_clearance.min(slot.vehicle_clearance);
            slot.collision = slot.clearance <= 0.0;
            // The rays, from the centre, against the obstacles, the ground and the others.
            let others: Vec<[f64; 3]> = positions
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, q)| *q)
                .collect();
            for (j, dir) in self.rays.iter().enumerate() {
                let d = perception::to_inertial(slot.attitude, *dir);
                let t = perception::cast(p, d, &self.obstacles, &others, radius);
                slot.rays[j] = (t.min(max_range) + self.noise[k][j]).clamp(0.0, max_range);
            }
        }
        self.check()
    }
}

impl World {
    /// This step's noise on every ray of every vehicle in use, in that order.
    fn draw_noise(&mut self) {
        let (sigma, n, rays) = (self.params.ray_noise, self.active(), self.rays.len());
        for k in 0..MAX_VEHICLES {
            for j in 0..MAX_RAYS {
                self.noise[k][j] = if sigma > 0.0 && k < n && j < rays {
                    let z: f64 = StandardNormal.sample(&mut self.rng);
                    sigma * z
                } else {
                    0.0
                };
            }
        }
    }

    /// With `contact`: a vehicle in collision whose speed into what it hit exceeds
    /// `crash_speed`, or one on the ground (z ≤ 0) that came down faster, has crashed.
    fn judge_crashes(&mut self, time: f64, log: &Logger) {
        let limit = self.params.crash_speed;
        for k in 0..self.active() {
            let s = self.slots[k];
            if s.crashed {
                continue;
            }
            let dot = |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| a[i] * b[i]).sum::<f64>();
            let mut crash = None;
            if s.collision && s.obstacle_clearance <= s.vehicle_clearance {
                // Speed into the obstacle: against its outward normal.
                let speed = -dot(s.velocity, s.obstacle_normal);
                if speed > limit {
                    crash = Some((self.collision_with(k), speed));
                }
            } else if s.collision {
                // Closing speed: the other's velocity relative to this one, towards it.
                let d = dot(s.neighbor_position, s.neighbor_position).sqrt();
                let speed = if d > 0.0 {
                    -dot(s.neighbor_velocity, s.neighbor_position) / d
                } else {
                    dot(s.neighbor_velocity, s.neighbor_velocity).sqrt()
                };
                if speed > limit {
                    crash = Some((self.collision_with(k), speed));
                }
            }
            let descent = -s.velocity[2].min(self.last_velocity[k][2]);
            if crash.is_none() && s.position[2] <= 0.0 && descent > limit {
                crash = Some(("the ground".to_string(), descent));
            }
            if let Some((what, speed)) = crash {
                self.slots[k].crashed = true;
                log.warning(&format!(
                    "t = {time} s: vehicle {} crashed into {what} at {speed:.2} m/s (crash_speed {limit} m/s)",
                    k + 1
                ));
            }
        }
    }
}

impl World {
    /// Every clearance, vector and range a number — or why not: positions, velocities or
    /// sizes so large that a distance overflows.
    fn check(&self) -> Result<(), ModelError> {
        for (k, slot) in self.slots.iter().enumerate() {
            let named = [
                ("clearance", slot.clearance),
                ("obstacle_clearance", slot.obstacle_clearance),
                ("vehicle_clearance", slot.vehicle_clearance),
            ];
            let vectors = [
                ("obstacle_d", slot.obstacle_vector),
                ("obstacle_n", slot.obstacle_normal),
                ("neighbor_d", slot.neighbor_position),
                ("neighbor_dv", slot.neighbor_velocity),
            ];
            let vectors = vectors.iter().flat_map(|(name, x)| {
                ["x", "y", "z"]
                    .iter()
                    .zip(x)
                    .map(move |(a, x)| (format!("{name}{a}"), *x))
            });
            let rays = slot
                .rays
                .iter()
                .enumerate()
                .map(|(j, x)| (format!("ray_{}", j + 1), *x));
            let mut all = named
                .iter()
                .map(|(n, x)| (n.to_string(), *x))
                .chain(vectors)
                .chain(rays);
            if let Some((name, x)) = all.find(|(_, x)| !x.is_finite()) {
                return Err(format!(
                    "{name}_{} = {x} at t = {}: the positions, velocities or sizes (vehicle_radius = {}) are \
                     too large for the distance to be a number",
                    k + 1,
                    self.time,
                    self.params.vehicle_radius
                )
                .into());
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(text: &str, vehicles: &[[f64; 3]]) -> World {
        let mut w = World::new();
        w.params.world = text.into();
        w.params.vehicles = vehicles.len() as i32;
        w.validate().unwrap();
        for (s, p) in w.slots.iter_mut().zip(vehicles) {
            s.position = *p;
        }
        w.initialize(0.0, &Logger::silent()).unwrap();
        w
    }

    const POLE: &str = "[[obstacle]]\nname = \"pole\"\nshape = \"cylinder\"\ncenter = [0, 0]\nradius = 0.1\ntop = 3";

    #[test]
    fn clearances_to_obstacles_and_vehicles() {
        let w = world(POLE, &[[1.0, 0.0, 1.0], [1.0, 3.0, 1.0], [0.3, 0.0, 1.0]]);
        let r = 0.45;
        let s = &w.slots;
        assert!((s[0].obstacle_clearance - (0.9 - r)).abs() < 1e-12);
        assert_eq!((s[0].nearest_obstacle, s[0].nearest_vehicle), (1, 3));
        assert!((s[0].vehicle_clearance - (0.7 - 2.0 * r)).abs() < 1e-12);
        assert!(
            s[0].collision,
            "vehicles 1 and 3 are 0.7 m apart, within 2R"
        );
        assert!((s[1].clearance - (3.0 - 2.0 * r)).abs() < 1e-12);
        assert_eq!(s[1].nearest_vehicle, 1);
        assert!(!s[1].collision);
        assert!(s[2].collision && s[2].obstacle_clearance < 0.0);
        // Slots not in use read the range.
        assert_eq!(s[3].clearance, 100.0);
        assert!(!s[3].collision && s[3].nearest_obstacle == 0);
    }

    #[test]
    fn each_vehicle_perceives_the_nearest_obstacle_the_others_and_its_rays() {
        let mut w = world(POLE, &[[1.0, 0.0, 1.0], [1.0, 3.0, 1.0]]);
        w.slots[1].velocity = [0.5, -1.0, 0.0];
        w.calculate_outputs().unwrap();
        let s = &w.slots[0];
        assert_eq!(s.obstacle_vector, [-0.9, 0.0, 0.0]);
        assert_eq!(s.obstacle_normal, [1.0, 0.0, 0.0]);
        assert_eq!(s.neighbor_position, [0.0, 3.0, 0.0]);
        assert_eq!(s.neighbor_velocity, [0.5, -1.0, 0.0]);
        // Forward (+x) nothing, right (−y) nothing, back the pole, left vehicle 2's
        // sphere, up nothing, down the ground; the two spare rays not in use.
        let r = s.rays;
        assert_eq!([r[0], r[1], r[4]], [10.0; 3]);
        assert!((r[2] - 0.9).abs() < 1e-12);
        assert!((r[3] - 2.55).abs() < 1e-12);
        assert!((r[5] - 1.0).abs() < 1e-12);
        assert_eq!([r[6], r[7]], [10.0; 2]);
        // Turned 90° left, its forward ray looks along +y, at vehicle 2.
        w.slots[0].attitude = [0.0, 0.0, std::f64::consts::FRAC_PI_2];
        w.calculate_outputs().unwrap();
        assert!((w.slots[0].rays[0] - 2.55).abs() < 1e-12);
        assert!((w.slots[0].rays[3] - 0.9).abs() < 1e-12, "left is now -x");
    }

    /// Every signal of the bus's Perception is an output `NAME_k` of each slot, in the
    /// bus's unit: what guidance reads is what the World writes.
    #[test]
    fn the_perception_outputs_are_the_bus_message_per_vehicle() {
        use bus::{Message, Perception, Whole};
        use fmu::model_description::Kind;
        let table = World::variables();
        for s in Perception::signals::<Perception, Whole<Perception>>() {
            for k in [1, MAX_VEHICLES] {
                let name = format!("{}_{k}", s.name);
                let v = table.iter().find(|v| v.name == name).expect(&name);
                let Kind::Real { unit, .. } = &v.kind else {
                    panic!("{name} is not Real")
                };
                assert_eq!(unit.map(|u| u.name), s.unit().map(|u| u.name), "{name}");
            }
        }
    }

    #[test]
    fn range_noise_is_seeded_and_within_the_range() {
        let mut w = world(POLE, &[[1.0, 0.0, 1.0]]);
        w.params.ray_noise = 0.05;
        w.initialize(0.0, &Logger::silent()).unwrap();
        let first = w.slots[0].rays;
        assert!((first[2] - 0.9).abs() < 0.3 && first[2] != 0.9);
        assert!(first.iter().all(|r| (0.0..=10.0).contains(r)));
        w.do_step(0.0, 0.01, &Logger::silent()).unwrap();
        w.calculate_outputs().unwrap();
        assert_ne!(w.slots[0].rays[2], first[2], "a new draw each step");
        w.initialize(0.0, &Logger::silent()).unwrap();
        assert_eq!(w.slots[0].rays, first, "the same seed, the same noise");
    }

    #[test]
    fn with_contact_a_hard_hit_is_a_crash_and_a_soft_one_is_not() {
        let mut w = world(POLE, &[[0.3, 0.0, 1.0], [5.0, 0.0, 1.0], [9.0, 0.0, 0.0]]);
        w.params.contact = true;
        w.initialize(0.0, &Logger::silent()).unwrap();
        // Vehicle 1 inside the pole's clearance, flying into it at 2 m/s; vehicle 3 on
        // the ground after coming down at 3 m/s; vehicle 2 touching down softly.
        w.slots[0].velocity = [-2.0, 0.0, 0.0];
        w.last_velocity[2] = [0.0, 0.0, -3.0];
        w.calculate_outputs().unwrap();
        w.do_step(0.0, 0.01, &Logger::silent()).unwrap();
        assert!(w.slots[0].crashed && w.slots[2].crashed && !w.slots[1].crashed);
        // Latched, and nothing without contact.
        w.calculate_outputs().unwrap();
        assert!(w.slots[0].crashed);
        let mut w = world(POLE, &[[0.3, 0.0, 1.0]]);
        w.slots[0].velocity = [-0.5, 0.0, 0.0];
        w.params.contact = true;
        w.calculate_outputs().unwrap();
        w.do_step(0.0, 0.01, &Logger::silent()).unwrap();
        assert!(
            w.slots[0].collision && !w.slots[0].crashed,
            "0.5 m/s is a bump"
        );
    }

    #[test]
    fn an_empty_world_has_only_the_other_vehicles() {
        let w = world("", &[[0.0; 3]]);
        assert_eq!(w.slots[0].clearance, 100.0);
        assert_eq!(
            (w.slots[0].nearest_obstacle, w.slots[0].nearest_vehicle),
            (0, 0)
        );
    }

    #[test]
    fn a_missing_world_file_is_an_error_with_its_name() {
        let mut w = World::new();
        w.params.world_file = "course.toml".into();
        let e = w.initialize(0.0, &Logger::silent()).unwrap_err();
        assert!(e.0.contains("course.toml"), "{e}");
        w.resources = Some(PathBuf::from("/nonexistent"));
        let e = w.initialize(0.0, &Logger::silent()).unwrap_err();
        assert!(e.0.contains("/nonexistent/course.toml"), "{e}");
    }

    #[test]
    fn too_many_vehicles_are_refused() {
        let mut w = World::new();
        w.params.vehicles = MAX_VEHICLES as i32 + 1;
        assert!(w.validate().unwrap_err().0.contains("1 to 16"));
    }
}
