//! Collision reports from a system's `World` FMUs: when a vehicle's collision flag rises,
//! which vehicle (the component that feeds the World its position), with what (the
//! obstacle by name, or the other vehicle) and how deep, until the flag falls again;
//! each vehicle's smallest clearance over the run; and when a vehicle crashed (the
//! World's `crashed_k`, with its `contact` on), which may end the run.
//!
//! The obstacles are named as the World names them: its `world` and `world_file`
//! parameters, read back from the instance, parsed by the World's own reader. It is a
//! crate of its own, not part of the co-simulation library, so that the library does not
//! carry a model crate (and the export layer with it): it is an `Observer` like any
//! other, which `quadfmu run`, `sweep` and `compare` add.

use anyhow::{Context, Result};
use serde::Serialize;

use cosim::run::Observer;
use cosim::simulation::Simulation;
use cosim::ssp::System;

/// One collision: from `start` until `end` (`None`: still at the end of the run).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    pub start: f64,
    pub end: Option<f64>,
    /// The World's slot (1-based) and the component in it.
    pub slot: usize,
    pub vehicle: String,
    /// `obstacle "NAME"` or `vehicle INSTANCE`.
    pub with: String,
    /// The most negative clearance while it lasted (m).
    pub deepest: f64,
}

/// A vehicle that crashed (its World's `crashed_k` rose).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Crash {
    pub time: f64,
    pub slot: usize,
    pub vehicle: String,
}

/// A vehicle's smallest clearance over the run, and when.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Closest {
    pub slot: usize,
    pub vehicle: String,
    pub clearance: f64,
    pub time: f64,
}

/// A World as the viewer draws it: its obstacles, the vehicles in its slots.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    pub instance: String,
    pub vehicle_radius: f64,
    pub obstacles: Vec<world::Obstacle>,
    /// `(slot, instance)` of every slot in use.
    pub vehicles: Vec<(usize, String)>,
    /// The range finders' directions (body frame, unit) and maximum range, for the
    /// viewer to draw `ray_j_k` along; empty for a World without rays.
    pub rays: Vec<[f64; 3]>,
    pub ray_max_range: f64,
}

struct Slot {
    number: usize,
    vehicle: String,
    /// Columns: collision, clearance, obstacle clearance, vehicle clearance, nearest
    /// obstacle, nearest vehicle.
    columns: [usize; 6],
    /// `crashed_k`, where the World has it.
    crashed: Option<usize>,
    open: Option<usize>,
    closest: (f64, f64),
}

/// The vehicle in slot `k` of the shared component `instance` (a World, a Swarm): the
/// component that feeds its `x_k`, if any does.
pub fn vehicle_in(system: &System, instance: &str, k: usize) -> Option<String> {
    system.connections.iter().find_map(|c| {
        (c.to.element.as_deref() == Some(instance) && c.to.connector == format!("x_{k}"))
            .then(|| c.from.element.clone().unwrap_or(c.from.connector.clone()))
    })
}

/// The per-slot outputs a report reads: collision, clearance, obstacle clearance, vehicle
/// clearance, nearest obstacle, nearest vehicle.
const SLOT_OUTPUTS: [&str; 6] = [
    "collision",
    "clearance",
    "obstacle_clearance",
    "vehicle_clearance",
    "nearest_obstacle",
    "nearest_vehicle",
];

/// The instances of `sim`'s World FMUs.
fn worlds(sim: &Simulation) -> impl Iterator<Item = usize> + '_ {
    (0..sim.slaves.len()).filter(|&s| {
        let slave = &sim.slaves[s];
        slave.description.model_name == "World" && slave.variable("collision_1").is_some()
    })
}

/// The slots of World `name` some component feeds, each with its vehicle, as the
/// `instance.variable` names of [`SLOT_OUTPUTS`] and of `crashed_k`.
fn fed_slots(system: &System, name: &str) -> Vec<(usize, String, [String; 6], String)> {
    (1..=world::MAX_VEHICLES)
        .filter_map(|k| {
            let vehicle = vehicle_in(system, name, k)?;
            let column = |v: &str| format!("{name}.{v}_{k}");
            Some((k, vehicle, SLOT_OUTPUTS.map(column), column("crashed")))
        })
        .collect()
}

/// The forest a World instance draws, from its `forest_*` parameters read back; `None`
/// for a World without them.
fn forest_of(slave: &mut cosim::slave::Slave) -> Result<Option<world::forest::Forest>> {
    let names = [
        "forest_density",
        "forest_half_width",
        "forest_radius",
        "forest_height",
        "forest_clearing",
    ];
    let vrs: Option<Vec<u32>> = names
        .iter()
        .map(|n| slave.variable(n).map(|v| v.value_reference))
        .collect();
    let (Some(vrs), Some(seed)) = (
        vrs,
        slave.variable("forest_seed").map(|v| v.value_reference),
    ) else {
        return Ok(None);
    };
    let mut v = [0.0; 5];
    slave.get_real(&vrs, &mut v)?;
    let seed = slave.get_integer(&[seed])?[0];
    Ok(Some(world::forest::Forest {
        density: v[0],
        seed: i32::try_from(seed).unwrap_or_default(),
        half_width: v[1],
        radius: v[2],
        height: v[3],
        clearing: v[4],
    }))
}

/// The columns the reports of `sim`'s Worlds read (`instance.variable`): what a run that
/// records only some outputs must read for them.
pub fn columns(sim: &Simulation, system: &System) -> Vec<String> {
    worlds(sim)
        .flat_map(|s| fed_slots(system, &sim.slaves[s].name))
        .flat_map(|(_, _, outputs, crashed)| outputs.into_iter().chain([crashed]))
        .filter(|c| sim.column(c).is_some())
        .collect()
}

/// A run's figures from its Worlds: collisions, the smallest clearance, crashes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub collisions: usize,
    /// Of any vehicle over the run (m; infinite without vehicles).
    pub min_clearance: f64,
    pub crashes: usize,
}

/// The figures of `worlds` together; `None` without a World.
pub fn summary(worlds: &[Collisions]) -> Option<Summary> {
    (!worlds.is_empty()).then(|| Summary {
        collisions: worlds.iter().map(|w| w.events.len()).sum(),
        min_clearance: worlds
            .iter()
            .map(Collisions::min_clearance)
            .fold(f64::INFINITY, f64::min),
        crashes: worlds.iter().map(|w| w.crashes.len()).sum(),
    })
}

/// Watches one World through a run.
pub struct Collisions {
    pub scene: Scene,
    slots: Vec<Slot>,
    pub events: Vec<Event>,
    pub crashes: Vec<Crash>,
    /// End the run at the first crash.
    pub stop_on_crash: bool,
}

impl Collisions {
    /// One per World FMU of `sim` (initialized: its parameters are read back), for the
    /// slots that some component feeds; none without a World or without its columns.
    pub fn of(sim: &mut Simulation, system: &System) -> Result<Vec<Collisions>> {
        let mut out = Vec::new();
        for s in worlds(sim).collect::<Vec<_>>() {
            let slave = &sim.slaves[s];
            let name = slave.name.clone();
            let vr = |n: &str| {
                slave
                    .variable(n)
                    .map(|v| v.value_reference)
                    .with_context(|| format!("{name} has no {n}"))
            };
            let vrs = [vr("world")?, vr("world_file")?];
            let radius_vr = vr("vehicle_radius")?;
            let resources = slave.resources();
            // Older Worlds have no rays: none to draw.
            let rays_vrs = slave
                .variable("ray_directions")
                .zip(slave.variable("ray_max_range"))
                .map(|(d, m)| (d.value_reference, m.value_reference));
            let slave = &mut sim.slaves[s];
            let text = slave.get_string(&vrs)?;
            let mut radius = [0.0];
            slave.get_real(&[radius_vr], &mut radius)?;
            let (rays, ray_max_range) = match rays_vrs {
                Some((d, m)) => {
                    let mut max = [0.0];
                    slave.get_real(&[m], &mut max)?;
                    let text = slave.get_string(&[d])?;
                    let rays = world::perception::directions(&text[0])
                        .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
                    (rays, max[0])
                }
                None => (Vec::new(), 0.0),
            };
            let mut obstacles = world::description(&text[0], &text[1], Some(&resources))
                .and_then(|t| world::obstacles::parse(&t))
                .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            // The random forest, drawn as the World draws it (a World without one: none).
            if let Some(forest) = forest_of(&mut sim.slaves[s])? {
                obstacles.extend(forest.trees().map_err(|e| anyhow::anyhow!("{name}: {e}"))?);
            }
            let mut slots = Vec::new();
            for (number, vehicle, outputs, crashed) in fed_slots(system, &name) {
                let columns: Option<Vec<usize>> = outputs.iter().map(|c| sim.column(c)).collect();
                let Some(columns) = columns else { continue };
                slots.push(Slot {
                    number,
                    vehicle,
                    columns: columns.try_into().expect("six columns"),
                    crashed: sim.column(&crashed),
                    open: None,
                    closest: (f64::INFINITY, 0.0),
                });
            }
            out.push(Collisions {
                scene: Scene {
                    instance: name,
                    vehicle_radius: radius[0],
                    obstacles,
                    vehicles: slots
                        .iter()
                        .map(|s| (s.number, s.vehicle.clone()))
                        .collect(),
                    rays,
                    ray_max_range,
                },
                slots,
                events: Vec::new(),
                crashes: Vec::new(),
                stop_on_crash: false,
            });
        }
        Ok(out)
    }

    fn vehicle_in(&self, slot: usize) -> String {
        self.slots
            .iter()
            .find(|s| s.number == slot)
            .map_or_else(|| format!("slot {slot}"), |s| s.vehicle.clone())
    }

    /// Each vehicle's smallest clearance (to an obstacle or another vehicle) and when.
    pub fn closest(&self) -> Vec<Closest> {
        self.slots
            .iter()
            .map(|s| Closest {
                slot: s.number,
                vehicle: s.vehicle.clone(),
                clearance: s.closest.0,
                time: s.closest.1,
            })
            .collect()
    }

    /// The smallest clearance of any vehicle over the run (infinite without vehicles).
    pub fn min_clearance(&self) -> f64 {
        self.slots
            .iter()
            .map(|s| s.closest.0)
            .fold(f64::INFINITY, f64::min)
    }

    /// Per vehicle: its smallest clearance, its collisions and its crash, in Markdown.
    pub fn vehicles_table(&self) -> String {
        let mut t = String::from(
            "| vehicle | min clearance [m] | at [s] | collisions | crashed at [s] |\n|---|---|---|---|---|\n",
        );
        for s in &self.slots {
            let hits = self.events.iter().filter(|e| e.slot == s.number).count();
            let crash = self
                .crashes
                .iter()
                .find(|c| c.slot == s.number)
                .map_or("-".to_string(), |c| format!("{:.3}", c.time));
            t.push_str(&format!(
                "| {} | {:.3} | {:.3} | {hits} | {crash} |\n",
                s.vehicle, s.closest.0, s.closest.1
            ));
        }
        t
    }

    /// The events as a Markdown table (empty when there were none).
    pub fn table(&self) -> String {
        let mut t = String::from(
            "| from [s] | until [s] | vehicle | with | deepest [m] |\n|---|---|---|---|---|\n",
        );
        for e in &self.events {
            let end = e.end.map_or("(end)".to_string(), |t| format!("{t:.3}"));
            t.push_str(&format!(
                "| {:.3} | {end} | {} | {} | {:.3} |\n",
                e.start, e.vehicle, e.with, e.deepest
            ));
        }
        t
    }
}

impl Observer for Collisions {
    fn observe(&mut self, t: f64, row: &[f64]) -> Result<()> {
        for i in 0..self.slots.len() {
            let [
                hit,
                clearance,
                obstacle,
                vehicle,
                nearest_obstacle,
                nearest_vehicle,
            ] = self.slots[i].columns.map(|c| row[c]);
            if clearance < self.slots[i].closest.0 {
                self.slots[i].closest = (clearance, t);
            }
            let number = self.slots[i].number;
            if let Some(c) = self.slots[i].crashed
                && row[c] != 0.0
                && !self.crashes.iter().any(|k| k.slot == number)
            {
                self.crashes.push(Crash {
                    time: t,
                    slot: number,
                    vehicle: self.slots[i].vehicle.clone(),
                });
            }
            match (hit != 0.0, self.slots[i].open) {
                (true, None) => {
                    let with = if obstacle <= vehicle {
                        let o = self.scene.obstacles.get(nearest_obstacle as usize - 1);
                        o.map_or("an obstacle".to_string(), |o| {
                            format!("obstacle \"{}\"", o.name)
                        })
                    } else {
                        format!("vehicle {}", self.vehicle_in(nearest_vehicle as usize))
                    };
                    self.events.push(Event {
                        start: t,
                        end: None,
                        slot: self.slots[i].number,
                        vehicle: self.slots[i].vehicle.clone(),
                        with,
                        deepest: clearance,
                    });
                    self.slots[i].open = Some(self.events.len() - 1);
                }
                (true, Some(e)) => {
                    let e = &mut self.events[e];
                    e.deepest = e.deepest.min(clearance);
                }
                (false, Some(e)) => {
                    self.events[e].end = Some(t);
                    self.slots[i].open = None;
                }
                (false, None) => {}
            }
        }
        Ok(())
    }

    fn ends_run(&self) -> Option<String> {
        let first = self.crashes.first().filter(|_| self.stop_on_crash)?;
        Some(format!(
            "{} crashed at t = {} s (--stop-on-crash)",
            first.vehicle,
            cosim::run::seconds(first.time)
        ))
    }
}
