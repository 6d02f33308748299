//! What an environment is made of, as quadfmu/gym.py sends it (JSON): the FMUs, the
//! action and the task, the randomization. Every field is checked here, and an unknown
//! one is an error (`deny_unknown_fields`), so nothing asked is silently ignored.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Result, anyhow, bail};
use serde::Deserialize;
use sweep::campaign::{Axis, Sampler};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// Four rotor speeds, each `(a + 1)/2 · omega_max`.
    Rotors,
    /// Collective thrust `m g (1 + a0)` and body rates `a1..3 · max_rates`, through the
    /// rate loop and the mixer.
    ThrustRates,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    Hover,
    Circle,
    Waypoints,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    pub kind: TaskKind,
    /// Hover: the point held.
    #[serde(default = "hover_point")]
    pub target: [f64; 3],
    /// Circle: the seed's circle (radius, angular rate, altitude), centred at the origin.
    #[serde(default = "one")]
    pub radius: f64,
    #[serde(default = "one")]
    pub angular_rate: f64,
    #[serde(default = "one")]
    pub altitude: f64,
    /// Waypoints: visited in order; the next one counts as reached within `reach` m.
    #[serde(default)]
    pub waypoints: Vec<[f64; 3]>,
    #[serde(default = "reach")]
    pub reach: f64,
}

fn hover_point() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
fn one() -> f64 {
    1.0
}
fn reach() -> f64 {
    0.2
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reward {
    pub alive: f64,
    pub position: f64,
    pub velocity: f64,
    pub rates: f64,
    pub action_change: f64,
    pub crash: f64,
    pub waypoint: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Terminated beyond this distance from the reference (m).
    pub distance: f64,
    /// Terminated below this altitude (m): on the ground.
    pub floor: f64,
    /// Terminated at a tilt beyond this (rad).
    pub tilt: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartNoise {
    /// Uniform on ±this about the reference's start (m, m/s, rad, rad/s).
    pub position: f64,
    pub velocity: f64,
    pub attitude: f64,
    pub rates: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub plant: PathBuf,
    pub wind: Option<PathBuf>,
    pub sensors: Option<PathBuf>,
    pub ekf: Option<PathBuf>,
    pub num_envs: usize,
    pub threads: usize,
    /// The physics (communication) step, s.
    pub dt: f64,
    /// Physics steps per environment step (the action held over them).
    pub substeps: usize,
    pub episode_steps: u64,
    pub action: ActionMode,
    pub task: Task,
    pub reward: Reward,
    pub limits: Limits,
    pub start_noise: StartNoise,
    /// The rate loop's bandwidth (1/s) and the largest body rates commanded (rad/s).
    pub rate_gain: [f64; 3],
    pub max_rates: [f64; 3],
    /// Start values: `instance.variable` → text (instances plant, wind, sensors, ekf).
    pub set: BTreeMap<String, String>,
    /// Drawn at every reset: `instance.variable` (or `inertia_scale`) → distribution.
    pub randomize: BTreeMap<String, Distribution>,
}

/// `{"uniform": [a, b]}`, `{"normal": [mean, sd]}` or `{"lognormal": [mu, sigma]}`: a
/// campaign's distributions.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum Distribution {
    Uniform([f64; 2]),
    Normal([f64; 2]),
    Lognormal([f64; 2]),
}

impl Distribution {
    pub fn sampler(&self, name: &str) -> Result<Sampler> {
        let axis = match *self {
            Distribution::Uniform([a, b]) => Axis::Uniform(a, b),
            Distribution::Normal([a, b]) => Axis::Normal(a, b),
            Distribution::Lognormal([a, b]) => Axis::LogNormal(a, b),
        };
        Sampler::of(&axis)
            .map_err(|e| anyhow!("randomize {name}: {e}"))?
            .ok_or_else(|| anyhow!("randomize {name}: not a distribution"))
    }
}

impl Config {
    pub fn parse(text: &str) -> Result<Config> {
        let c: Config = serde_json::from_str(text).map_err(|e| anyhow!("{e}"))?;
        c.check()?;
        Ok(c)
    }

    fn check(&self) -> Result<()> {
        if self.num_envs == 0 {
            bail!("num_envs must be at least 1");
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            bail!("dt must be a positive number of seconds (got {})", self.dt);
        }
        if self.substeps == 0 {
            bail!("substeps must be at least 1");
        }
        if self.episode_steps == 0 {
            bail!("max_episode_steps must be at least 1");
        }
        if self.ekf.is_some() && self.sensors.is_none() {
            bail!("an Ekf needs Sensors to feed it");
        }
        if self.task.kind == TaskKind::Waypoints && self.task.waypoints.is_empty() {
            bail!("the waypoints task needs at least one waypoint");
        }
        // Every number finite (and those that are sizes, ≥ 0): a draw from ±inf, a limit
        // of NaN would otherwise fail deep inside, or pass silently.
        let n = &self.start_noise;
        let l = &self.limits;
        let t = &self.task;
        let sizes = [
            ("start_noise position", n.position),
            ("start_noise velocity", n.velocity),
            ("start_noise attitude", n.attitude),
            ("start_noise rates", n.rates),
            ("limits distance", l.distance),
            ("limits tilt", l.tilt),
            ("reach", t.reach),
            ("radius", t.radius),
        ];
        for (what, x) in sizes {
            if !(x.is_finite() && (0.0..=1e6).contains(&x)) {
                bail!("{what} must be a number from 0 to 1e6 (got {x})");
            }
        }
        let numbers = [self.rate_gain, self.max_rates]
            .into_iter()
            .flatten()
            .chain(t.target)
            .chain(t.waypoints.iter().flatten().copied())
            .chain([l.floor, t.angular_rate, t.altitude]);
        if let Some(x) = numbers.into_iter().find(|x| !x.is_finite()) {
            bail!("every number of the environment must be finite (got {x})");
        }
        if self
            .rate_gain
            .iter()
            .chain(&self.max_rates)
            .any(|&x| x < 0.0)
        {
            bail!("rate_gain and max_rates must be ≥ 0");
        }
        let r = &self.reward;
        let weights = [
            r.alive,
            r.position,
            r.velocity,
            r.rates,
            r.action_change,
            r.crash,
            r.waypoint,
        ];
        if let Some(x) = weights.iter().find(|x| !x.is_finite()) {
            bail!("every reward weight must be finite (got {x})");
        }
        for (name, d) in &self.randomize {
            d.sampler(name)?;
            if name != "inertia_scale" && !name.contains('.') {
                bail!(
                    "randomize {name}: name it INSTANCE.VARIABLE (plant.m, wind.w20, …) or inertia_scale"
                );
            }
        }
        for name in self.set.keys() {
            if !name.contains('.') {
                bail!("set {name}: name it INSTANCE.VARIABLE (plant.m, wind.w20, …)");
            }
        }
        Ok(())
    }
}
