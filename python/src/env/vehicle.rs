//! One environment: a vehicle's FMUs, its task, its random draws; reset and step as
//! docs/python.md describes them (observation, action, reward, termination).

use anyhow::{Result, anyhow};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use super::chain::{Chain, Fmus};
use super::config::{ActionMode, Config, TaskKind};

/// The observation: position and velocity error against the reference (inertial, 3 + 3),
/// the attitude as the rotation matrix body → inertial (row-major, 9), the body rates (3).
pub const OBS: usize = 18;
pub const ACT: usize = 4;

/// The state read from a component (the plant's true one, or the Ekf's estimate).
#[derive(Clone, Copy)]
struct StatePorts {
    position: [usize; 3],
    velocity: [usize; 3],
    quaternion: [usize; 4],
    rates: [usize; 3],
}

#[derive(Clone, Copy, Default)]
struct State {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    rotation: Matrix3<f64>,
    rates: Vector3<f64>,
}

impl StatePorts {
    fn of(chain: &Chain, c: usize) -> Result<StatePorts> {
        let o = |n: &str| chain.output(c, n);
        Ok(StatePorts {
            position: [o("x")?, o("y")?, o("z")?],
            velocity: [o("vx")?, o("vy")?, o("vz")?],
            quaternion: [o("q_w")?, o("q_x")?, o("q_y")?, o("q_z")?],
            rates: [o("p")?, o("q")?, o("r")?],
        })
    }

    #[inline]
    fn read(&self, v: &[f64]) -> State {
        let [w, x, y, z] = self.quaternion.map(|i| v[i]);
        // The rotation of q/|q| (an estimate's quaternion may be off unit length by
        // rounding), without a square root: R = I + s·(…) with s = 2/|q|².
        let s = 2.0 / (w * w + x * x + y * y + z * z);
        let rotation = Matrix3::new(
            1.0 - s * (y * y + z * z),
            s * (x * y - w * z),
            s * (x * z + w * y),
            s * (x * y + w * z),
            1.0 - s * (x * x + z * z),
            s * (y * z - w * x),
            s * (x * z - w * y),
            s * (y * z + w * x),
            1.0 - s * (x * x + y * y),
        );
        State {
            position: Vector3::new(
                v[self.position[0]],
                v[self.position[1]],
                v[self.position[2]],
            ),
            velocity: Vector3::new(
                v[self.velocity[0]],
                v[self.velocity[1]],
                v[self.velocity[2]],
            ),
            rotation,
            rates: Vector3::new(v[self.rates[0]], v[self.rates[1]], v[self.rates[2]]),
        }
    }
}

/// The distance from `p` to the segment from `a` to `b`.
fn segment_distance(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let length2 = ab.norm_squared();
    let s = if length2 > 0.0 {
        ((p - a).dot(&ab) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).norm()
}

/// The component indices of a chain built from a [`Config`].
pub struct Layout {
    pub names: Vec<&'static str>,
    pub plant: usize,
    pub ekf: Option<usize>,
}

impl Layout {
    pub fn of(c: &Config) -> Layout {
        let mut names = Vec::new();
        if c.wind.is_some() {
            names.push("wind");
        }
        names.push("plant");
        if c.sensors.is_some() {
            names.push("sensors");
        }
        if c.ekf.is_some() {
            names.push("ekf");
        }
        let at = |n: &str| names.iter().position(|m| *m == n);
        Layout {
            plant: at("plant").expect("the plant is always there"),
            ekf: at("ekf"),
            names,
        }
    }

    pub fn components(&self, c: &Config) -> Vec<(String, std::path::PathBuf)> {
        self.names
            .iter()
            .map(|&n| {
                let path = match n {
                    "wind" => c.wind.clone(),
                    "sensors" => c.sensors.clone(),
                    "ekf" => c.ekf.clone(),
                    _ => Some(c.plant.clone()),
                };
                (n.to_string(), path.expect("named only when given"))
            })
            .collect()
    }

    fn component(&self, instance: &str) -> Option<usize> {
        self.names.iter().position(|n| *n == instance)
    }
}

/// The vehicle constants the rate loop and the action scaling use: the plant's start
/// values with the configuration's `set` (not the random draws: a controller knows
/// the nominal vehicle).
#[derive(Clone, Copy)]
pub struct Nominal {
    pub airframe: airframe::Airframe,
    pub omega_max: f64,
}

/// Everything every environment of a vector shares.
pub struct Shared {
    pub config: Config,
    pub layout: Layout,
    /// The cosine of the tilt limit.
    cos_tilt: f64,
    /// The circle task's reference (made once: its defaults allocate).
    circle: trajectory::Parameters,
    samplers: Vec<(String, sweep::campaign::Sampler)>,
}

impl Shared {
    pub fn new(config: Config) -> Result<Shared> {
        let samplers = config
            .randomize
            .iter()
            .map(|(n, d)| Ok((n.clone(), d.sampler(n)?)))
            .collect::<Result<Vec<_>>>()?;
        let layout = Layout::of(&config);
        for name in config.set.keys().chain(config.randomize.keys()) {
            if let Some((instance, _)) = name.split_once('.')
                && layout.component(instance).is_none()
            {
                return Err(anyhow!(
                    "{name}: no component {instance} (this environment has {})",
                    layout.names.join(", ")
                ));
            }
        }
        let task = &config.task;
        let circle = trajectory::Parameters {
            shape: trajectory::Shape::Circle as i32,
            radius: task.radius,
            angular_rate: task.angular_rate,
            altitude: task.altitude,
            ..Default::default()
        };
        Ok(Shared {
            cos_tilt: config.limits.tilt.cos(),
            circle,
            config,
            layout,
            samplers,
        })
    }
}

pub struct Vehicle {
    chain: Chain,
    plant: usize,
    omega_cmd: [usize; 4],
    truth: StatePorts,
    seen: StatePorts,
    /// Observed through the Ekf (else the true state).
    estimated: bool,
    nominal: Nominal,
    rng: Pcg64,
    t: f64,
    /// Physics steps taken this episode.
    ticks: u64,
    /// Environment steps taken this episode.
    steps: u64,
    waypoint: usize,
    last_action: [f64; ACT],
    pub needs_reset: bool,
}

/// What one step gives back.
#[derive(Clone, Copy, Default)]
pub struct Outcome {
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
}

fn parameter(chain: &Chain, c: usize, name: &str, set: &Config) -> Result<f64> {
    let key = format!("plant.{name}");
    if let Some(text) = set.set.get(&key) {
        return text
            .trim()
            .parse()
            .map_err(|_| anyhow!("set {key}: {text:?} is not a number"));
    }
    chain
        .start(c, name)
        .ok_or_else(|| anyhow!("the plant FMU has no start value for {name}"))
}

impl Vehicle {
    pub fn new(shared: &Shared, fmus: &Fmus, index: usize) -> Result<Vehicle> {
        let c = &shared.config;
        let plant = shared.layout.plant;
        let omega_names = [
            "omega_cmd[1]",
            "omega_cmd[2]",
            "omega_cmd[3]",
            "omega_cmd[4]",
        ];
        let driven: Vec<(usize, &str)> = omega_names.iter().map(|n| (plant, *n)).collect();
        let state = [
            "x", "y", "z", "vx", "vy", "vz", "q_w", "q_x", "q_y", "q_z", "p", "q", "r",
        ];
        let seen_at = shared.layout.ekf.unwrap_or(plant);
        let needed: Vec<(usize, &str)> = state
            .iter()
            .flat_map(|n| [(plant, *n), (seen_at, *n)])
            .collect();
        let chain = Chain::new(fmus, &driven, &needed)?;
        let omega_cmd = [
            chain.input(plant, omega_names[0])?,
            chain.input(plant, omega_names[1])?,
            chain.input(plant, omega_names[2])?,
            chain.input(plant, omega_names[3])?,
        ];
        let p = |n: &str| parameter(&chain, plant, n, c);
        let airframe = airframe::Airframe {
            m: p("m")?,
            jx: p("Jx")?,
            jy: p("Jy")?,
            jz: p("Jz")?,
            kb: p("kb")?,
            kd: p("kd")?,
            l: p("l")?,
            g: p("g")?,
        };
        let nominal = Nominal {
            airframe,
            omega_max: p("omega_max")?,
        };
        // Every name set or drawn exists where it is meant, and is not an input another
        // component feeds (its value would be overwritten at the first step).
        for name in c.set.keys().chain(c.randomize.keys()) {
            let Some((instance, variable)) = name.split_once('.') else {
                continue;
            };
            let k = shared
                .layout
                .component(instance)
                .expect("checked by Shared::new");
            if !chain.has(k, variable) {
                return Err(::sweep::Refused(format!(
                    "{name}: {instance} has no variable {variable}"
                ))
                .into());
            }
            if chain.is_fed(k, variable) {
                return Err(::sweep::Refused(format!(
                    "{name}: an input fed by another component's output; set or draw it there"
                ))
                .into());
            }
        }
        let truth = StatePorts::of(&chain, plant)?;
        let seen = StatePorts::of(&chain, seen_at)?;
        Ok(Vehicle {
            chain,
            plant,
            omega_cmd,
            truth,
            seen,
            estimated: seen_at != plant,
            nominal,
            rng: Pcg64::seed_from_u64(index as u64),
            t: 0.0,
            ticks: 0,
            steps: 0,
            waypoint: 0,
            last_action: [0.0; ACT],
            needs_reset: true,
        })
    }

    pub fn nominal(&self) -> Nominal {
        self.nominal
    }

    /// The action that hovers the nominal vehicle.
    pub fn hover_action(&self, mode: ActionMode) -> [f64; ACT] {
        match mode {
            ActionMode::Rotors => {
                let a = 2.0 * self.nominal.airframe.hover_speed() / self.nominal.omega_max - 1.0;
                [a; ACT]
            }
            ActionMode::ThrustRates => [0.0; ACT],
        }
    }

    /// The reference at `t`: position and velocity.
    fn reference(&self, shared: &Shared, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let task = &shared.config.task;
        match task.kind {
            TaskKind::Hover => (Vector3::from(task.target), Vector3::zeros()),
            TaskKind::Waypoints => {
                let k = self.waypoint.min(task.waypoints.len() - 1);
                (Vector3::from(task.waypoints[k]), Vector3::zeros())
            }
            TaskKind::Circle => {
                let r = shared.circle.at(t, None);
                (Vector3::from(r.position), Vector3::from(r.velocity))
            }
        }
    }

    /// A new episode: fresh draws, a start about the reference, the FMUs reset and
    /// initialized. `seed` restarts the environment's random numbers.
    pub fn reset(&mut self, shared: &Shared, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        if let Some(s) = seed {
            self.rng = Pcg64::seed_from_u64(s);
        }
        let c = &shared.config;
        let names = &shared.layout.names;
        let mut values: Vec<Vec<(String, String)>> = vec![Vec::new(); names.len()];
        let mut put = |instance: &str, variable: &str, value: String| {
            if let Some(k) = names.iter().position(|n| *n == instance) {
                values[k].retain(|(v, _)| v != variable);
                values[k].push((variable.to_string(), value));
            }
        };
        for (name, text) in &c.set {
            let (instance, variable) = name.split_once('.').expect("checked");
            put(instance, variable, text.clone());
        }
        // Noise seeds of the stochastic FMUs, from this environment's numbers (unless set).
        for instance in ["wind", "sensors"] {
            let key = format!("{instance}.seed");
            if names.contains(&instance) && !c.set.contains_key(&key) {
                put(
                    instance,
                    "seed",
                    (self.rng.random::<u32>() % 2_000_000_000).to_string(),
                );
            }
        }
        for (name, sampler) in &shared.samplers {
            let x = sampler.number(&mut self.rng);
            if name == "inertia_scale" {
                // The scale multiplies the nominal moments (the FMU's, or as set).
                let f = &self.nominal.airframe;
                for (axis, j) in ["Jx", "Jy", "Jz"].into_iter().zip([f.jx, f.jy, f.jz]) {
                    put("plant", axis, format!("{:?}", j * x));
                }
            } else {
                let (instance, variable) = name.split_once('.').expect("checked");
                put(instance, variable, format!("{x:?}"));
            }
        }
        // The start: about the reference's (for waypoints, `target`, whence the first is
        // flown to), within the noise.
        self.waypoint = 0;
        let (p0, v0) = match c.task.kind {
            TaskKind::Waypoints => (Vector3::from(c.task.target), Vector3::zeros()),
            _ => self.reference(shared, 0.0),
        };
        let n = &c.start_noise;
        let mut around = |x: f64, half: f64| {
            if half > 0.0 {
                x + self.rng.random_range(-half..=half)
            } else {
                x
            }
        };
        let start = [
            ("x0", around(p0.x, n.position)),
            ("y0", around(p0.y, n.position)),
            ("z0", around(p0.z, n.position)),
            ("vx0", around(v0.x, n.velocity)),
            ("vy0", around(v0.y, n.velocity)),
            ("vz0", around(v0.z, n.velocity)),
            ("phi0", around(0.0, n.attitude)),
            ("theta0", around(0.0, n.attitude)),
            ("psi0", around(0.0, n.attitude)),
            ("p0", around(0.0, n.rates)),
            ("q0", around(0.0, n.rates)),
            ("r0", around(0.0, n.rates)),
        ];
        for (name, x) in start {
            put("plant", name, format!("{x:?}"));
            // The estimator starts from the true state (a known take-off point): position,
            // velocity, attitude (it has no initial rates).
            if !matches!(name, "p0" | "q0" | "r0") {
                put("ekf", name, format!("{x:?}"));
            }
        }
        // The rotors start at the nominal hover speed (with a motor lag they take the
        // command of the initialization as their speed), not at the last command.
        let hover = self.nominal.airframe.hover_speed();
        for &i in &self.omega_cmd {
            self.chain.set_input(self.plant, i, hover);
        }
        self.chain.restart(0.0, &values)?;
        self.t = 0.0;
        self.ticks = 0;
        self.steps = 0;
        self.waypoint = 0;
        self.last_action = self.hover_action(c.action);
        self.needs_reset = false;
        self.observe(shared, obs);
        Ok(())
    }

    /// The rotor speeds for `action`.
    #[inline]
    fn rotor_speeds(&self, shared: &Shared, action: &[f64; ACT]) -> [f64; 4] {
        let n = &self.nominal;
        let c = &shared.config;
        match c.action {
            ActionMode::Rotors => action.map(|a| (a.clamp(-1.0, 1.0) + 1.0) * 0.5 * n.omega_max),
            ActionMode::ThrustRates => {
                let f = &n.airframe;
                let a = action.map(|a| a.clamp(-1.0, 1.0));
                let thrust = f.m * f.g * (1.0 + a[0]);
                let v = &self.chain.reals;
                let [i, j, k] = self.seen.rates;
                let rates = Vector3::new(v[i], v[j], v[k]);
                let wanted = Vector3::new(
                    a[1] * c.max_rates[0],
                    a[2] * c.max_rates[1],
                    a[3] * c.max_rates[2],
                );
                let j = Matrix3::from_diagonal(&Vector3::new(f.jx, f.jy, f.jz));
                let error = wanted - rates;
                let gain = Vector3::from(c.rate_gain);
                // τ = J k (ω* − ω) + ω × Jω: first-order rate response, gyroscopic
                // coupling cancelled.
                let tau = j * gain.component_mul(&error) + rates.cross(&(j * rates));
                let w2 = f.inverse_map([thrust, tau.x, tau.y, tau.z]);
                let max2 = n.omega_max * n.omega_max;
                w2.map(|x| x.clamp(0.0, max2).sqrt())
            }
        }
    }

    /// One environment step: the action held over the substeps.
    pub fn step(
        &mut self,
        shared: &Shared,
        action: &[f64; ACT],
        obs: &mut [f32],
    ) -> Result<Outcome> {
        let c = &shared.config;
        for _ in 0..c.substeps {
            let w = self.rotor_speeds(shared, action);
            for (k, &i) in self.omega_cmd.iter().enumerate() {
                self.chain.set_input(self.plant, i, w[k]);
            }
            self.chain.step(self.t, c.dt)?;
            // Time as whole steps times dt: no drift over long episodes.
            self.ticks += 1;
            self.t = self.ticks as f64 * c.dt;
        }
        self.steps += 1;
        let truth = self.truth.read(&self.chain.reals);
        let (p_ref, v_ref) = self.reference(shared, self.t);
        let e_p = truth.position - p_ref;
        let e_v = truth.velocity - v_ref;
        let r = &c.reward;
        let change: f64 = action
            .iter()
            .zip(self.last_action)
            .map(|(a, b)| (a - b).abs())
            .sum();
        self.last_action = *action;
        let mut reward = r.alive
            - r.position * e_p.norm()
            - r.velocity * e_v.norm()
            - r.rates * truth.rates.norm()
            - r.action_change * change;
        let mut success = false;
        if c.task.kind == TaskKind::Waypoints && e_p.norm() <= c.task.reach {
            reward += r.waypoint;
            self.waypoint += 1;
            success = self.waypoint >= c.task.waypoints.len();
        }
        let l = &c.limits;
        // The tilt is the angle between the body's z axis and the vertical: R33 = cos(tilt).
        let upright = truth.rotation[(2, 2)] >= shared.cos_tilt;
        // How far off: from the reference; for waypoints, from the leg being flown (the
        // previous waypoint, or the start, to the next).
        let off = match c.task.kind {
            TaskKind::Waypoints if !success => {
                let k = self.waypoint.min(c.task.waypoints.len() - 1);
                let from = match k {
                    0 => Vector3::from(c.task.target),
                    _ => Vector3::from(c.task.waypoints[k - 1]),
                };
                segment_distance(&truth.position, &from, &Vector3::from(c.task.waypoints[k]))
            }
            _ => e_p.norm(),
        };
        let lost = !(off <= l.distance && truth.position.z >= l.floor && upright);
        if lost {
            reward -= r.crash;
        }
        let terminated = lost || success;
        let truncated = !terminated && self.steps >= c.episode_steps;
        self.needs_reset = terminated || truncated;
        // The reference of the observation is the one the reward measured against (after
        // a waypoint is reached: the next one).
        if self.estimated {
            self.observe(shared, obs);
        } else {
            let (p_ref, v_ref) = if success || c.task.kind != TaskKind::Waypoints {
                (p_ref, v_ref)
            } else {
                self.reference(shared, self.t)
            };
            Self::write_obs(&truth, &p_ref, &v_ref, obs);
        }
        Ok(Outcome {
            reward,
            terminated,
            truncated,
        })
    }

    /// The observation (see [`OBS`]) of state `s` against the reference `(p_ref, v_ref)`.
    #[inline]
    fn write_obs(s: &State, p_ref: &Vector3<f64>, v_ref: &Vector3<f64>, obs: &mut [f32]) {
        let e_p = s.position - p_ref;
        let e_v = s.velocity - v_ref;
        let r = &s.rotation;
        let values = [
            e_p.x,
            e_p.y,
            e_p.z,
            e_v.x,
            e_v.y,
            e_v.z,
            r[(0, 0)],
            r[(0, 1)],
            r[(0, 2)],
            r[(1, 0)],
            r[(1, 1)],
            r[(1, 2)],
            r[(2, 0)],
            r[(2, 1)],
            r[(2, 2)],
            s.rates.x,
            s.rates.y,
            s.rates.z,
        ];
        for (o, x) in obs.iter_mut().zip(values) {
            *o = x as f32;
        }
    }

    /// The observation now, from the Ekf's estimate where there is one.
    fn observe(&self, shared: &Shared, obs: &mut [f32]) {
        let s = self.seen.read(&self.chain.reals);
        let (p_ref, v_ref) = self.reference(shared, self.t);
        Self::write_obs(&s, &p_ref, &v_ref, obs);
    }

    /// The true state: x, y, z, vx, vy, vz, q_w, q_x, q_y, q_z, p, q, r, and the time.
    pub fn state(&self, out: &mut [f64]) {
        let v = &self.chain.reals;
        let t = &self.truth;
        let idx = t
            .position
            .iter()
            .chain(&t.velocity)
            .chain(&t.quaternion)
            .chain(&t.rates);
        for (o, &i) in out.iter_mut().zip(idx) {
            *o = v[i];
        }
        out[13] = self.t;
    }
}
