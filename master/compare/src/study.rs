//! What a study compares: controllers (FMUs by model name), trajectories (presets of the
//! Trajectory FMU) and plant conditions (changes to the Quadrotor's parameters only, so
//! the controllers keep their nominal constants and the table shows robustness).

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};

/// The components of every study's system, as `--set` names them.
pub const INSTANCES: [&str; 3] = ["trajectory", "controller", "plant"];
/// The World's instance in a study with a course, and the Avoidance filter's with `--avoid`.
pub const WORLD: &str = "world";
pub const AVOIDANCE: &str = "avoidance";

/// Every drop-in controller quadfmu ships (models.toml), in the order the tables list them.
pub fn built_in() -> Vec<&'static str> {
    registry::drop_in_controllers()
        .map(|m| m.name.as_str())
        .collect()
}

#[derive(Debug, Clone)]
pub struct Study {
    /// The controllers' names, in the tables' order: quadfmu's by model name, then those
    /// given by path by their file name.
    pub controllers: Vec<String>,
    /// The controllers given by path (`--controller PATH.fmu`): name, FMU.
    pub given: Vec<(String, PathBuf)>,
    pub trajectories: Vec<TrajectoryKind>,
    pub conditions: Vec<Condition>,
    pub stop: f64,
    pub step: f64,
    /// The folder with Quadrotor.fmu, Trajectory.fmu and the controllers' FMUs.
    pub fmus: PathBuf,
    /// Start values for every run, after the trajectory's preset and the condition's:
    /// (instance, variable, value), the instance `trajectory`, `controller` or `plant`.
    pub sets: Vec<(String, String, String)>,
    /// What a user should know about how the lists were read (an old name taken).
    pub notes: Vec<String>,
    /// The obstacle course every run flies through (`--world`), if any.
    pub world: Option<Course>,
}

/// An obstacle course: a World description file (docs/world.md), read by World.fmu.
#[derive(Debug, Clone)]
pub struct Course {
    /// The file, absolute: the World resolves a relative one in its resources folder.
    pub file: PathBuf,
    pub obstacles: Vec<world::Obstacle>,
    /// Avoidance.fmu between the trajectory and the controller (`--avoid`).
    pub avoid: bool,
}

impl Course {
    /// Reads and parses `file` with the World's own reader, so a course the World would
    /// refuse is refused before any run.
    pub fn read(file: &Path, avoid: bool) -> Result<Course> {
        let named = |e: &dyn std::fmt::Display| anyhow!("--world {}: {e}", file.display());
        let absolute = std::fs::canonicalize(file).map_err(|e| named(&e))?;
        let text = absolute
            .to_str()
            .ok_or_else(|| named(&"the World takes a UTF-8 path"))
            .and_then(|path| world::description("", path, None).map_err(|e| named(&e)))?;
        let obstacles = world::obstacles::parse(&text).map_err(|e| named(&e))?;
        Ok(Course {
            file: absolute,
            obstacles,
            avoid,
        })
    }
}

impl Study {
    /// A study from the command line's lists (`all` or comma-separated names; `none` for
    /// no controller of quadfmu's) and the controller FMUs `given` by path, each named by
    /// its file name and flown after quadfmu's.
    pub fn parse(
        controllers: &str,
        given: &[PathBuf],
        trajectories: &str,
        conditions: &str,
        stop: f64,
        step: f64,
        fmus: PathBuf,
    ) -> Result<Study> {
        let list = |s: &str| -> Vec<String> {
            s.split(',')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect()
        };
        let mut controllers = match controllers.trim() {
            "all" => built_in().into_iter().map(String::from).collect(),
            "none" => Vec::new(),
            names => list(names),
        };
        let mut named = Vec::new();
        for path in given {
            if !path.is_file() {
                bail!("--controller {}: no such file", path.display());
            }
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .filter(|s| !s.is_empty())
                .ok_or_else(|| {
                    anyhow!(
                        "--controller {}: a file name is needed to name it in the tables",
                        path.display()
                    )
                })?
                .to_string();
            if controllers.contains(&name) {
                bail!(
                    "--controller {}: the study already has a controller named {name} (the tables name each by its file name: rename the file)",
                    path.display()
                );
            }
            controllers.push(name.clone());
            named.push((name, path.clone()));
        }
        let mut notes = Vec::new();
        let trajectories = if trajectories.trim() == "all" {
            TrajectoryKind::ALL.to_vec()
        } else {
            let names = list(trajectories);
            for name in &names {
                if let Some(t) = TrajectoryKind::alias(name) {
                    notes.push(format!(
                        "trajectory {name} is {} (the Trajectory FMU's name for it; {name} is kept as an alias)",
                        t.name()
                    ));
                }
            }
            names
                .iter()
                .map(|t| TrajectoryKind::parse(t))
                .collect::<Result<_>>()?
        };
        let conditions = list(conditions)
            .iter()
            .map(|c| Condition::parse(c))
            .collect::<Result<Vec<_>>>()?;
        if controllers.is_empty() || trajectories.is_empty() || conditions.is_empty() {
            bail!("a study needs at least one controller, one trajectory and one condition");
        }
        if !(stop.is_finite() && stop > 0.0 && step.is_finite() && step > 0.0) {
            bail!("--stop and --step must be positive and finite");
        }
        Ok(Study {
            controllers,
            given: named,
            trajectories,
            conditions,
            stop,
            step,
            fmus,
            sets: Vec::new(),
            notes,
            world: None,
        })
    }

    /// Every run flies through the course in `file` (see [`Course::read`]).
    pub fn with_world(mut self, file: &Path, avoid: bool) -> Result<Study> {
        self.world = Some(Course::read(file, avoid)?);
        Ok(self)
    }

    /// The instances `--set` may name: those of [`INSTANCES`], and the World and the
    /// Avoidance filter where the study has them.
    pub fn instances(&self) -> Vec<&'static str> {
        let mut all = INSTANCES.to_vec();
        if let Some(course) = &self.world {
            all.push(WORLD);
            if course.avoid {
                all.push(AVOIDANCE);
            }
        }
        all
    }

    /// The FMUs every system of the study has besides its controller: (model, instance).
    pub fn shared_fmus(&self) -> Vec<(&'static str, &'static str)> {
        let mut all = vec![("Trajectory", "trajectory"), ("Quadrotor", "plant")];
        if let Some(course) = &self.world {
            all.push(("World", WORLD));
            if course.avoid {
                all.push(("Avoidance", AVOIDANCE));
            }
        }
        all
    }

    /// Adds start values for every run, each `INSTANCE.VARIABLE=VALUE` with the instance
    /// `trajectory`, `controller` (every controller) or `plant` (or `world`, `avoidance`
    /// where the study has them: give the course first); checked against the FMUs by
    /// [`Study::check_fmus`].
    pub fn with_sets(mut self, sets: &[String]) -> Result<Study> {
        for text in sets {
            let parsed = text.split_once('=').and_then(|(target, value)| {
                let (instance, variable) = target.split_once('.')?;
                Some((
                    instance.to_string(),
                    variable.to_string(),
                    value.to_string(),
                ))
            });
            let Some((instance, variable, value)) = parsed.filter(|(_, v, _)| !v.is_empty()) else {
                bail!("--set {text}: expected INSTANCE.VARIABLE=VALUE");
            };
            let instances = self.instances();
            if !instances.contains(&instance.as_str()) {
                bail!(
                    "--set {text}: a study's instances are {}",
                    instances.join(", ")
                );
            }
            self.sets.push((instance, variable, value));
        }
        Ok(self)
    }

    /// The FMU of controller `name`: the one given by path, else `NAME.fmu` in the folder.
    pub fn controller_fmu(&self, name: &str) -> PathBuf {
        self.given
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| p.clone())
            .unwrap_or_else(|| self.fmus.join(format!("{name}.fmu")))
    }

    pub fn runs(&self) -> usize {
        self.controllers.len() * self.trajectories.len() * self.conditions.len()
    }

    /// The FMUs the study flies are in its folder: Trajectory, Quadrotor (World and
    /// Avoidance with a course) and each controller (one it lacks is named with the
    /// controllers it has).
    pub fn check_fmus(&self) -> Result<()> {
        for (fmu, _) in self.shared_fmus() {
            let path = self.fmus.join(format!("{fmu}.fmu"));
            if !path.is_file() {
                bail!(
                    "{} is missing: `quadfmu compare` flies the FMUs of {} (run `make fmus`, or give --fmus DIR)",
                    path.display(),
                    self.fmus.display()
                );
            }
        }
        let read = |name: &str| {
            let path = self.fmus.join(format!("{name}.fmu"));
            model_description::read::from_fmu(&path).map_err(|e| anyhow!("{}: {e}", path.display()))
        };
        if !self.given.is_empty() {
            let (trajectory, plant) = (read("Trajectory")?, read("Quadrotor")?);
            for (_, path) in &self.given {
                crate::dropin::check(path, &trajectory, &plant)?;
            }
        }
        let found = controllers_in(&self.fmus);
        for name in &self.controllers {
            if found.contains(name) || self.given.iter().any(|(n, _)| n == name) {
                continue;
            }
            let close: Vec<&String> = found
                .iter()
                .filter(|f| {
                    strsim::damerau_levenshtein(&f.to_lowercase(), &name.to_lowercase()) <= 2
                })
                .collect();
            let meant = match close.as_slice() {
                [] => String::new(),
                [one, ..] => format!(" (did you mean {one}?)"),
            };
            let file = self.fmus.join(format!("{name}.fmu"));
            let why = if file.is_file() {
                "is not a drop-in controller (it has no outputs omega_cmd[1] … omega_cmd[4])"
            } else {
                "is not in the folder"
            };
            bail!(
                "controller {name}{meant}: {} {why}; the controllers in {}: {}",
                file.display(),
                self.fmus.display(),
                if found.is_empty() {
                    "none (run `make fmus`, or give --fmus DIR)".to_string()
                } else {
                    found.join(", ")
                }
            );
        }
        self.check_sets()
    }

    /// Every `--set` names a parameter or input of its FMU (of each controller's, for
    /// `controller.`): all that do not, in one error.
    fn check_sets(&self) -> Result<()> {
        let mut wrong = Vec::new();
        for (instance, variable, value) in &self.sets {
            let shared = self.shared_fmus();
            let fmus: Vec<(String, PathBuf)> = match shared.iter().find(|(_, i)| i == instance) {
                Some((model, _)) => {
                    vec![(model.to_string(), self.fmus.join(format!("{model}.fmu")))]
                }
                None => self
                    .controllers
                    .iter()
                    .map(|c| (c.clone(), self.controller_fmu(c)))
                    .collect(),
            };
            for (name, path) in fmus {
                let md = model_description::read::from_fmu(&path)
                    .map_err(|e| anyhow!("{}: {e}", path.display()))?;
                let settable = md.variable(variable).is_some_and(|v| {
                    v.causality == model_description::Causality::Parameter
                        || v.causality == model_description::Causality::Input
                });
                if !settable {
                    wrong.push(format!(
                        "--set {instance}.{variable}={value}: {name} has no parameter or input {variable}"
                    ));
                }
            }
        }
        if wrong.is_empty() {
            Ok(())
        } else {
            bail!("{}", wrong.join("; "))
        }
    }
}

/// The drop-in controllers among the FMUs in `dir` (by file name, without `.fmu`): those
/// that command the plant's four rotors. Shipped ones first, in the tables' order.
pub fn controllers_in(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut found: Vec<String> = entries
        .filter_map(|e| {
            let path = e.ok()?.path();
            let stem = path.file_stem()?.to_str()?.to_string();
            (path.extension()? == "fmu").then_some((stem, path))
        })
        .filter(|(_, path)| {
            model_description::read::from_fmu(path).is_ok_and(|md| {
                (1..=4).all(|i| {
                    md.variable(&format!("omega_cmd[{i}]"))
                        .is_some_and(|v| v.causality == model_description::Causality::Output)
                })
            })
        })
        .map(|(stem, _)| stem)
        .collect();
    let ours = built_in();
    let rank = |n: &String| ours.iter().position(|c| c == n).unwrap_or(ours.len());
    found.sort_by(|a, b| rank(a).cmp(&rank(b)).then(a.cmp(b)));
    found
}

/// A reference preset: the Trajectory FMU's `shape` and the parameters it needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TrajectoryKind {
    /// The seed's unit circle at 1 m, 1 rad/s.
    Circle,
    /// The figure-eight: x = sin t, y = 0.5 sin 2t at 1 m.
    Figure8,
    /// The circle climbing at 0.1 m/s.
    Helix,
    /// Minimum-snap through the waypoints the Trajectory FMU carries.
    Waypoints,
    /// Hover at (0, 0, 1), then a 1 m step in x at t = 1 s.
    Step,
}

impl TrajectoryKind {
    pub const ALL: [TrajectoryKind; 5] = [
        TrajectoryKind::Circle,
        TrajectoryKind::Figure8,
        TrajectoryKind::Helix,
        TrajectoryKind::Waypoints,
        TrajectoryKind::Step,
    ];

    pub fn name(self) -> &'static str {
        match self {
            TrajectoryKind::Circle => "circle",
            TrajectoryKind::Figure8 => "figure_eight",
            TrajectoryKind::Helix => "helix",
            TrajectoryKind::Waypoints => "waypoints",
            TrajectoryKind::Step => "step",
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            TrajectoryKind::Circle => "the seed's circle: x = cos t, y = sin t, z = 1 m",
            TrajectoryKind::Figure8 => "figure-eight: x = sin t, y = 0.5 sin 2t, z = 1 m",
            TrajectoryKind::Helix => "helix: the circle, climbing from 1 m at 0.1 m/s",
            TrajectoryKind::Waypoints => {
                "minimum-snap through the Trajectory FMU's waypoints (resources/waypoints.csv)"
            }
            TrajectoryKind::Step => "hover at (0, 0, 1) m, a 1 m step in x at t = 1 s",
        }
    }

    /// Names compare took before it took the Trajectory FMU's (`shape`'s item names).
    pub const ALIASES: [(&'static str, TrajectoryKind); 2] = [
        ("figure8", TrajectoryKind::Figure8),
        ("figure-eight", TrajectoryKind::Figure8),
    ];

    pub fn parse(name: &str) -> Result<TrajectoryKind> {
        let all = TrajectoryKind::ALL;
        all.iter()
            .copied()
            .find(|t| t.name() == name)
            .or_else(|| Self::alias(name))
            .ok_or_else(|| {
                let names: Vec<&str> = all.iter().map(|t| t.name()).collect();
                anyhow!(
                    "unknown trajectory \"{name}\"; choose from {}",
                    names.join(", ")
                )
            })
    }

    /// The trajectory an old name means.
    pub fn alias(name: &str) -> Option<TrajectoryKind> {
        Self::ALIASES
            .iter()
            .find(|(a, _)| *a == name)
            .map(|(_, t)| *t)
    }

    /// Start values of the Trajectory FMU (variable, value).
    pub fn start_values(self) -> Vec<(&'static str, &'static str)> {
        // shape_override too: the Integer twin masters without Enumerations use.
        let shape = |v: &'static str| vec![("shape", v), ("shape_override", v)];
        match self {
            TrajectoryKind::Circle => shape("3"),
            TrajectoryKind::Figure8 => shape("5"),
            TrajectoryKind::Helix => shape("6"),
            TrajectoryKind::Waypoints => shape("7"),
            TrajectoryKind::Step => {
                let mut v = shape("2");
                v.extend([
                    ("step_time", "1"),
                    ("step_x", "1"),
                    ("step_y", "0"),
                    ("step_z", "0"),
                ]);
                v
            }
        }
    }
}

/// A change to one plant parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// Scale the plant's start value by a factor.
    Scale(&'static str, f64),
    /// Set it.
    Set(String, f64),
    /// Set a non-Real parameter (a Boolean's `true`) to this text.
    Text(String, String),
}

/// A plant condition: `nominal`, or changes joined by `&`:
/// `mass+30%`, `inertia-20%`, `thrust-10%` (kb), `motor-lag-40ms`, `battery-15%` (the
/// propulsion models on, docs/propulsion.md, the battery at that charge), `NAME=VALUE`.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub name: String,
    pub changes: Vec<Change>,
}

impl Condition {
    pub fn nominal() -> Condition {
        Condition {
            name: "nominal".into(),
            changes: Vec::new(),
        }
    }

    pub fn parse(text: &str) -> Result<Condition> {
        if text == "nominal" {
            return Ok(Condition::nominal());
        }
        let mut changes = Vec::new();
        for term in text.split('&') {
            changes
                .extend(Self::term(term.trim()).map_err(|e| anyhow!("condition \"{text}\": {e}"))?);
        }
        Ok(Condition {
            name: text.to_string(),
            changes,
        })
    }

    fn term(term: &str) -> Result<Vec<Change>> {
        let percent = |rest: &str| -> Result<f64> {
            let number = rest
                .strip_suffix('%')
                .ok_or_else(|| anyhow!("\"{term}\": a change in percent ends with %"))?;
            let p: f64 = number
                .parse()
                .map_err(|_| anyhow!("\"{term}\": {number} is not a number"))?;
            if !(p.is_finite() && p > -100.0) {
                bail!("\"{term}\": the change must be above -100 %");
            }
            Ok(1.0 + p / 100.0)
        };
        let scaled = |prefix: &str| {
            term.strip_prefix(prefix)
                .filter(|r| r.starts_with(['+', '-']))
        };
        if let Some(rest) = scaled("mass") {
            return Ok(vec![Change::Scale("m", percent(rest)?)]);
        }
        if let Some(rest) = scaled("inertia") {
            let f = percent(rest)?;
            return Ok(["Jx", "Jy", "Jz"].map(|j| Change::Scale(j, f)).to_vec());
        }
        if let Some(rest) = scaled("thrust") {
            return Ok(vec![Change::Scale("kb", percent(rest)?)]);
        }
        if let Some(rest) = term.strip_prefix("motor-lag-") {
            let ms: f64 = rest
                .strip_suffix("ms")
                .and_then(|n| n.parse().ok())
                .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| anyhow!("\"{term}\": expected motor-lag-<milliseconds>ms"))?;
            return Ok(vec![Change::Set("motor_time_constant".into(), ms / 1000.0)]);
        }
        if let Some(rest) = term.strip_prefix("battery-") {
            let soc = rest
                .strip_suffix('%')
                .and_then(|n| n.parse::<f64>().ok())
                .filter(|v| (0.0..=100.0).contains(v))
                .ok_or_else(|| anyhow!("\"{term}\": expected battery-<charge in percent>%"))?;
            let on = |name: &str| Change::Text(name.into(), "true".into());
            return Ok(vec![
                on("bemt"),
                on("electric"),
                on("battery"),
                Change::Set("rotor_inertia".into(), 3e-5),
                Change::Set("motor_time_constant".into(), 0.02),
                Change::Set("battery_soc0".into(), soc / 100.0),
            ]);
        }
        if let Some((name, value)) = term.split_once('=') {
            let v: f64 = value
                .parse()
                .map_err(|_| anyhow!("\"{term}\": {value} is not a number"))?;
            return Ok(vec![Change::Set(name.to_string(), v)]);
        }
        bail!(
            "\"{term}\": expected nominal, mass±N%, inertia±N%, thrust±N%, motor-lag-Nms, battery-N% or PARAMETER=VALUE (joined by &)"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_battery_condition_turns_the_propulsion_on_at_its_charge() {
        let c = Condition::parse("battery-15%").unwrap();
        assert!(
            c.changes
                .contains(&Change::Text("electric".into(), "true".into()))
        );
        assert!(
            c.changes
                .contains(&Change::Set("battery_soc0".into(), 0.15))
        );
        assert!(Condition::parse("battery-150%").is_err());
    }

    #[test]
    fn conditions_parse() {
        assert_eq!(Condition::parse("nominal").unwrap().changes, vec![]);
        let c = Condition::parse("mass+30%&motor-lag-40ms").unwrap();
        assert_eq!(
            c.changes,
            vec![
                Change::Scale("m", 1.3),
                Change::Set("motor_time_constant".into(), 0.04)
            ]
        );
        assert_eq!(Condition::parse("inertia-20%").unwrap().changes.len(), 3);
        assert_eq!(
            Condition::parse("omega_max=800").unwrap().changes,
            vec![Change::Set("omega_max".into(), 800.0)]
        );
        for bad in ["mass30%", "mass+x%", "motor-lag-40", "mass-100%", "wind"] {
            assert!(Condition::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn studies_parse() {
        let s = Study::parse(
            "all",
            &[],
            "circle,figure_eight,waypoints,step",
            "nominal,mass+30%",
            10.0,
            1e-3,
            "f".into(),
        )
        .unwrap();
        assert_eq!(s.controllers.len(), 6);
        assert_eq!(s.runs(), 6 * 4 * 2);
        assert!(
            Study::parse("Lqr", &[], "spiral", "nominal", 10.0, 1e-3, "f".into())
                .unwrap_err()
                .to_string()
                .contains("choose from")
        );
    }

    #[test]
    fn the_old_trajectory_name_is_an_alias_with_a_note() {
        let s = Study::parse(
            "Lqr",
            &[],
            "figure8,circle",
            "nominal",
            10.0,
            1e-3,
            "f".into(),
        )
        .unwrap();
        assert_eq!(s.trajectories[0], TrajectoryKind::Figure8);
        assert_eq!(s.trajectories[0].name(), "figure_eight");
        assert_eq!(s.notes.len(), 1);
        assert!(
            s.notes[0].contains("figure8 is figure_eight"),
            "{}",
            s.notes[0]
        );
        let s = Study::parse(
            "Lqr",
            &[],
            "figure_eight",
            "nominal",
            10.0,
            1e-3,
            "f".into(),
        )
        .unwrap();
        assert!(s.notes.is_empty());
    }

    #[test]
    fn sets_name_an_instance_of_the_study() {
        let s = Study::parse("Lqr", &[], "circle", "nominal", 10.0, 1e-3, "f".into()).unwrap();
        let s = s
            .with_sets(&["controller.m=1.56".into(), "trajectory.radius=2".into()])
            .unwrap();
        assert_eq!(s.sets[0], ("controller".into(), "m".into(), "1.56".into()));
        for bad in ["wind.w20=1", "m=1", "controller.=1", "controller.m"] {
            assert!(s.clone().with_sets(&[bad.into()]).is_err(), "{bad}");
        }
        assert!(Study::parse("none", &[], "circle", "nominal", 10.0, 1e-3, "f".into()).is_err());
    }

    #[test]
    fn a_course_is_read_by_the_worlds_reader_before_any_run() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("course.toml");
        std::fs::write(
            &good,
            "[[obstacle]]\nname = \"pole\"\nshape = \"cylinder\"\ncenter = [0, 1]\nradius = 0.15\ntop = 3\n",
        )
        .unwrap();
        let s = Study::parse("Lqr", &[], "circle", "nominal", 10.0, 1e-3, "f".into()).unwrap();
        let s = s.with_world(&good, true).unwrap();
        let course = s.world.as_ref().unwrap();
        assert!(course.file.is_absolute());
        assert_eq!(course.obstacles[0].name, "pole");
        // The World and the filter take --set values once the study has them.
        assert!(
            s.clone()
                .with_sets(&["world.contact=true".into(), "avoidance.margin=0.2".into()])
                .is_ok()
        );
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, "[[obstacle]]\nshape = \"cone\"\n").unwrap();
        let missing = dir.path().join("missing.toml");
        for file in [&bad, &missing] {
            let e = s.clone().with_world(file, false).unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("--world {}: ", file.display())),
                "{e}"
            );
        }
        let plain = Study::parse("Lqr", &[], "circle", "nominal", 10.0, 1e-3, "f".into()).unwrap();
        assert!(plain.with_sets(&["world.contact=true".into()]).is_err());
    }
}
