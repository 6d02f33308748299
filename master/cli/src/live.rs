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
    pose: [usize; 6],
    omega: Option<[usize; 4]>,
    reference: Option<[usize; 4]>,
    limiter: RateLimiter,
}

fn four(sim: &Simulation, names: [&str; 4]) -> Option<[usize; 4]> {
    sim.columns_of(&names).and_then(|(_, c)| c.try_into().ok())
}

impl LiveView {
    /// The columns to show, and the look of the vehicle (from the plant's FMU, with the
    /// arm and thrust coefficient this run uses).
    pub fn new(
        sim: &mut Simulation,
        plant_fmu: Option<&std::path::Path>,
    ) -> Result<(LiveView, viewer::Look)> {
        let (plant, pose) = sim
            .columns_of(&["x", "y", "z", "phi", "theta", "psi"])
            .ok_or_else(|| {
                anyhow!("--view needs a component with outputs x, y, z, phi, theta, psi")
            })?;
        let pose: [usize; 6] = pose.try_into().map_err(|_| anyhow!("pose columns"))?;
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
            pose,
            omega: four(sim, ["omega[1]", "omega[2]", "omega[3]", "omega[4]"]),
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
            },
            reference: self.reference.map(|c| c.map(|i| row[i])),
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
