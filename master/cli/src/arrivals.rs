//! When each vehicle of a `Swarm` reached its goal: the first time the Swarm's
//! `arrived_k` rose, for each slot some component feeds (the vehicle is the component
//! that feeds its `x_k`).

use anyhow::Result;
use serde::Serialize;

use cosim::run::Observer;
use cosim::simulation::Simulation;
use cosim::ssp::System;

/// A vehicle of a swarm and when it arrived (`None`: not by the end of the run).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Arrival {
    pub slot: usize,
    pub vehicle: String,
    pub time: Option<f64>,
}

/// Watches one Swarm through a run.
pub struct Arrivals {
    pub instance: String,
    columns: Vec<usize>,
    pub arrivals: Vec<Arrival>,
}

impl Arrivals {
    /// One per Swarm FMU of `sim`, for the slots some component feeds.
    pub fn of(sim: &Simulation, system: &System) -> Vec<Arrivals> {
        let mut out = Vec::new();
        for slave in &sim.slaves {
            if slave.description.model_name != "Swarm" {
                continue;
            }
            let name = slave.name.clone();
            let mut columns = Vec::new();
            let mut arrivals = Vec::new();
            for k in 1.. {
                let Some(column) = sim.column(&format!("{name}.arrived_{k}")) else {
                    break;
                };
                let Some(vehicle) = collisions::vehicle_in(system, &name, k) else {
                    continue;
                };
                columns.push(column);
                arrivals.push(Arrival {
                    slot: k,
                    vehicle,
                    time: None,
                });
            }
            if !arrivals.is_empty() {
                out.push(Arrivals {
                    instance: name,
                    columns,
                    arrivals,
                });
            }
        }
        out
    }

    /// The arrivals as a Markdown table.
    pub fn table(&self) -> String {
        let mut t = String::from("| vehicle | arrived at [s] |\n|---|---|\n");
        for a in &self.arrivals {
            let at = a.time.map_or("(not)".to_string(), |t| format!("{t:.3}"));
            t.push_str(&format!("| {} | {at} |\n", a.vehicle));
        }
        t
    }

    /// The last arrival, if all arrived.
    pub fn all_arrived(&self) -> Option<f64> {
        self.arrivals
            .iter()
            .map(|a| a.time)
            .collect::<Option<Vec<f64>>>()
            .map(|t| t.into_iter().fold(f64::NEG_INFINITY, f64::max))
    }
}

impl Observer for Arrivals {
    fn observe(&mut self, t: f64, row: &[f64]) -> Result<()> {
        for (a, &c) in self.arrivals.iter_mut().zip(&self.columns) {
            if a.time.is_none() && row[c] != 0.0 {
                a.time = Some(t);
            }
        }
        Ok(())
    }
}
