//! `World`: the obstacles around the vehicles and how close each vehicle comes to them
//! and to the others.
//!
//! Inputs: each vehicle's position `x_k, y_k, z_k` (k = 1 … `vehicles`, at most
//! [`MAX_VEHICLES`]; the Quadrotor's `x, y, z`). Outputs per vehicle: the clearance to
//! the nearest obstacle and to the nearest other vehicle, their minimum, which obstacle
//! and vehicle are nearest, and a collision flag. A vehicle is a sphere of
//! `vehicle_radius` around its centre of mass:
//!
//! - obstacle clearance: `min_j d_j(p_k) − R` (d_j the exact signed distance to obstacle j),
//! - vehicle clearance: `min_{i≠k} |p_k − p_i| − 2R`,
//! - `collision_k`: the smaller of the two is ≤ 0.
//!
//! Clearances are capped at `range` (nothing nearer: `range`), which is also what the
//! slots above `vehicles` read. The obstacles come from a TOML or JSON description
//! ([`obstacles`]), inline in `world` or in the file `world_file` (in the FMU's resources
//! folder, or an absolute path). The ground is not an obstacle: vehicles take off from it.

pub mod obstacles;
mod variables;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};

pub use obstacles::{Obstacle, Shape};

/// How many vehicles one World takes: FMI 2.0 fixes the variables in the
/// modelDescription, so the World has this many slots and `vehicles` says how many are in
/// use.
pub const MAX_VEHICLES: usize = 32;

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
        }
    }
}

/// One vehicle's place in the World: its position (inputs) and what the World says of it.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Slot {
    pub position: [f64; 3],
    pub clearance: f64,
    pub obstacle_clearance: f64,
    pub vehicle_clearance: f64,
    pub collision: bool,
    /// 1-based; 0: none.
    pub nearest_obstacle: i32,
    pub nearest_vehicle: i32,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct World {
    pub params: Parameters,
    pub slots: [Slot; MAX_VEHICLES],
    /// The obstacles, read from the description at initialization.
    pub obstacles: Vec<Obstacle>,
    pub resources: Option<PathBuf>,
    pub time: f64,
    /// Which vehicles were in collision at the last step (to log when one begins).
    colliding: [bool; MAX_VEHICLES],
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
                      each vehicle's clearance to the nearest obstacle and to the nearest other \
                      vehicle, with a collision flag",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    // Collisions are logged as they begin, from the outputs at the step's start.
    const STEPS_FROM_OUTPUTS: bool = true;

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let mut w = World {
            params: Parameters::default(),
            slots: [Slot::default(); MAX_VEHICLES],
            obstacles: Vec::new(),
            resources: None,
            time: 0.0,
            colliding: [false; MAX_VEHICLES],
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
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, log: &Logger) -> Result<(), ModelError> {
        self.time = start_time;
        self.obstacles = obstacles::parse(&self.description()?)?;
        self.colliding = [false; MAX_VEHICLES];
        self.calculate_outputs()?;
        log.event(&format!(
            "{} obstacles, {} vehicles of radius {} m",
            self.obstacles.len(),
            self.active(),
            self.params.vehicle_radius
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
        self.time = time + step;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        let (n, radius, range) = (self.active(), self.params.vehicle_radius, self.params.range);
        let positions: Vec<[f64; 3]> = self.slots[..n].iter().map(|s| s.position).collect();
        for (k, slot) in self.slots.iter_mut().enumerate() {
            *slot = Slot {
                position: slot.position,
                clearance: range,
                obstacle_clearance: range,
                vehicle_clearance: range,
                ..Slot::default()
            };
            if k >= n {
                continue;
            }
            let p = slot.position;
            let nearest = |d: &mut dyn Iterator<Item = (usize, f64)>| {
                d.min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(j, d)| (j as i32 + 1, d.min(range)))
                    .unwrap_or((0, range))
            };
            (slot.nearest_obstacle, slot.obstacle_clearance) = nearest(
                &mut self
                    .obstacles
                    .iter()
                    .enumerate()
                    .map(|(j, o)| (j, o.shape.distance(p) - radius)),
            );
            (slot.nearest_vehicle, slot.vehicle_clearance) = nearest(
                &mut positions
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(i, q)| {
                        let d: f64 = (0..3).map(|a| (p[a] - q[a]).powi(2)).sum();
                        (i, d.sqrt() - 2.0 * radius)
                    }),
            );
            slot.clearance = slot.obstacle_clearance.min(slot.vehicle_clearance);
            slot.collision = slot.clearance <= 0.0;
        }
        self.check()
    }
}

impl World {
    /// Every clearance a number — or why not: positions or sizes so large that a
    /// distance overflows.
    fn check(&self) -> Result<(), ModelError> {
        for (k, slot) in self.slots.iter().enumerate() {
            let named = [
                ("clearance", slot.clearance),
                ("obstacle_clearance", slot.obstacle_clearance),
                ("vehicle_clearance", slot.vehicle_clearance),
            ];
            if let Some((name, x)) = named.iter().find(|(_, x)| !x.is_finite()) {
                return Err(format!(
                    "{name}_{} = {x} at t = {}: the positions or sizes (vehicle_radius = {}) are \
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
        assert!(w.validate().unwrap_err().0.contains("1 to 32"));
    }
}
