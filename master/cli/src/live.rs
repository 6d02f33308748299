//! Watching a run as it goes: the live viewer (`--view`) and wall-clock pacing
//! (`--realtime`), as observers of the run.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Result, anyhow};
use cosim::{Observer, Simulation};
use telemetry::{INTERVAL, Pacer, RateLimiter};

/// Paces the run: `factor` simulated seconds per wall-clock second.
pub struct Pacing {
    pacer: Pacer,
    factor: f64,
}

impl Pacing {
    pub fn new(factor: f64) -> Self {
        Pacing {
            pacer: Pacer::new(),
            factor,
        }
    }
}

impl Observer for Pacing {
    fn observe(&mut self, t: f64, _: &[f64]) -> Result<()> {
        self.pacer.wait(t, self.factor).map_err(|e| anyhow!(e))
    }
}

/// Frames to the viewer page at ~60 Hz of wall clock (the rest are dropped, so an
/// unpaced run is never slowed).
pub struct LiveView {
    pub hub: Arc<viewer::Hub>,
    /// The vehicles of a system of several (none for one): their names and pose columns.
    pub names: Vec<String>,
    fleet: Vec<[usize; 6]>,
    pose: [usize; 6],
    omega: Option<[usize; 4]>,
    /// The propulsion model's outputs, when the plant has them: each rotor's thrust, and
    /// the battery's voltage, current and state of charge.
    thrust: Option<[usize; 4]>,
    battery: Option<[usize; 3]>,
    reference: Option<[usize; 4]>,
    limiter: RateLimiter,
}

fn four(sim: &Simulation, names: [&str; 4]) -> Option<[usize; 4]> {
    sim.columns_of(&names).and_then(|(_, c)| c.try_into().ok())
}

/// The columns `names` of the FMU `instance`, when it has every one.
fn of<const N: usize>(sim: &Simulation, instance: &str, names: [&str; N]) -> Option<[usize; N]> {
    names
        .iter()
        .map(|n| sim.column(&format!("{instance}.{n}")))
        .collect::<Option<Vec<usize>>>()
        .and_then(|c| c.try_into().ok())
}

const POSE: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];
const OMEGA: [&str; 4] = ["omega[1]", "omega[2]", "omega[3]", "omega[4]"];
const THRUST: [&str; 4] = ["thrust[1]", "thrust[2]", "thrust[3]", "thrust[4]"];
const BATTERY: [&str; 3] = ["battery_voltage", "battery_current", "battery_soc"];

/// The vehicles of a system of several, as the replay finds them: every FMU with a whole
/// pose and rotor speeds, in the order of the FMUs; none when there is only one.
fn fleet(sim: &Simulation) -> Vec<(String, [usize; 6])> {
    let found: Vec<(String, [usize; 6])> = sim
        .slaves
        .iter()
        .filter(|s| sim.column(&format!("{}.omega[1]", s.name)).is_some())
        .filter_map(|s| {
            let cols: Option<Vec<usize>> = POSE
                .iter()
                .map(|n| sim.column(&format!("{}.{n}", s.name)))
                .collect();
            Some((s.name.clone(), cols?.try_into().ok()?))
        })
        .collect();
    if found.len() < 2 { Vec::new() } else { found }
}

impl LiveView {
    /// The columns to show, and the look of the vehicle (from the plant's FMU, with the
    /// arm and thrust coefficient this run uses).
    pub fn new(
        sim: &mut Simulation,
        plant_fmu: Option<&std::path::Path>,
    ) -> Result<(LiveView, viewer::Look)> {
        let (plant, pose) = sim.columns_of(&POSE).ok_or_else(|| {
            anyhow!("--view needs a component with outputs x, y, z, phi, theta, psi")
        })?;
        let mut pose: [usize; 6] = pose.try_into().map_err(|_| anyhow!("pose columns"))?;
        let (names, fleet): (Vec<String>, Vec<[usize; 6]>) = fleet(sim).into_iter().unzip();
        let mut omega = four(sim, OMEGA);
        let mut thrust = four(sim, THRUST);
        let mut battery = sim
            .columns_of(&BATTERY)
            .and_then(|(_, c)| c.try_into().ok());
        // The detailed vehicle is the first of a fleet, as in a replay.
        if let (Some(first), Some(cols)) = (names.first(), fleet.first()) {
            pose = *cols;
            omega = of(sim, first, OMEGA);
            thrust = of(sim, first, THRUST);
            battery = of(sim, first, BATTERY);
        }
        let mut look = match plant_fmu {
            Some(f) => viewer::look_from_fmu(f)?,
            None => viewer::Look::default(),
        };
        let slave = &mut sim.slaves[plant];
        for (name, slot) in [("l", &mut look.l), ("kb", &mut look.kb)] {
            if let Some(v) = slave
                .variable(name)
                .filter(|v| v.ty == cosim::VarType::Real)
                .cloned()
            {
                let mut x = [0.0];
                if slave.get_real(&[v.value_reference], &mut x).is_ok() {
                    *slot = x[0];
                }
            }
        }
        let view = LiveView {
            hub: Arc::new(viewer::Hub::default()),
            names,
            fleet,
            pose,
            omega,
            thrust,
            battery,
            reference: four(sim, ["x_ref", "y_ref", "z_ref", "psi_ref"]),
            limiter: RateLimiter::new(INTERVAL),
        };
        Ok((view, look))
    }
}

impl LiveView {
    fn publish(&self, t: f64, row: &[f64]) {
        let p = self.pose;
        self.hub.publish(&viewer::Frame {
            pose: telemetry::Frame {
                time: t,
                position: [row[p[0]], row[p[1]], row[p[2]]],
                attitude: [row[p[3]], row[p[4]], row[p[5]]],
                omega: self.omega.map(|c| c.map(|i| row[i])).unwrap_or([0.0; 4]),
                // Zeros, "not given", when the plant has no propulsion model.
                thrust: self.thrust.map(|c| c.map(|i| row[i])).unwrap_or([0.0; 4]),
                battery: self.battery.map(|c| c.map(|i| row[i])).unwrap_or([0.0; 3]),
            },
            reference: self.reference.map(|c| c.map(|i| row[i])),
            vehicles: self.fleet.iter().map(|c| c.map(|i| row[i])).collect(),
        });
    }
}

impl Observer for LiveView {
    fn observe(&mut self, t: f64, row: &[f64]) -> Result<()> {
        if self.limiter.ready(Instant::now()) {
            self.publish(t, row);
        }
        Ok(())
    }

    /// The last point always shows, however fast the run went.
    fn finish(&mut self, t: f64, row: &[f64]) -> Result<()> {
        self.publish(t, row);
        Ok(())
    }
}
