//! What a study compares: controllers (FMUs by model name), trajectories (presets of the
//! Trajectory FMU) and plant conditions (changes to the Quadrotor's parameters only, so
//! the controllers keep their nominal constants and the table shows robustness).

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};

/// Every drop-in controller quadfmu ships, in the order the tables list them.
pub const CONTROLLERS: [&str; 6] = [
    "CascadedPid",
    "Se3Geometric",
    "Lqr",
    "SlidingMode",
    "Backstepping",
    "Mpc",
];

#[derive(Debug, Clone)]
pub struct Study {
    pub controllers: Vec<String>,
    pub trajectories: Vec<TrajectoryKind>,
    pub conditions: Vec<Condition>,
    pub stop: f64,
    pub step: f64,
    /// The folder with Quadrotor.fmu, Trajectory.fmu and the controllers' FMUs.
    pub fmus: PathBuf,
}

impl Study {
    /// A study from the command line's lists (`all` or comma-separated names).
    pub fn parse(
        controllers: &str,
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
        let controllers = if controllers.trim() == "all" {
            CONTROLLERS.iter().map(|s| s.to_string()).collect()
        } else {
            list(controllers)
        };
        let trajectories = if trajectories.trim() == "all" {
            TrajectoryKind::ALL.to_vec()
        } else {
            list(trajectories)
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
            trajectories,
            conditions,
            stop,
            step,
            fmus,
        })
    }

    pub fn runs(&self) -> usize {
        self.controllers.len() * self.trajectories.len() * self.conditions.len()
    }

    /// The FMUs the study flies are in its folder: Trajectory, Quadrotor and each
    /// controller (one it lacks is named with the controllers it has).
    pub fn check_fmus(&self) -> Result<()> {
        for fmu in ["Trajectory", "Quadrotor"] {
            let path = self.fmus.join(format!("{fmu}.fmu"));
            if !path.is_file() {
                bail!(
                    "{} is missing: `quadfmu compare` flies the FMUs of {} (run `make fmus`, or give --fmus DIR)",
                    path.display(),
                    self.fmus.display()
                );
            }
        }
        let found = controllers_in(&self.fmus);
        for name in &self.controllers {
            if found.contains(name) {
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
        Ok(())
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
    let rank = |n: &String| {
        CONTROLLERS
            .iter()
            .position(|c| c == n)
            .unwrap_or(CONTROLLERS.len())
    };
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
            TrajectoryKind::Figure8 => "figure8",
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

    pub fn parse(name: &str) -> Result<TrajectoryKind> {
        let all = TrajectoryKind::ALL;
        all.iter()
            .copied()
            .find(|t| t.name() == name || (name == "figure-eight" && *t == TrajectoryKind::Figure8))
            .ok_or_else(|| {
                let names: Vec<&str> = all.iter().map(|t| t.name()).collect();
                anyhow!(
                    "unknown trajectory \"{name}\"; choose from {}",
                    names.join(", ")
                )
            })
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
}

/// A plant condition: `nominal`, or changes joined by `&`:
/// `mass+30%`, `inertia-20%`, `thrust-10%` (kb), `motor-lag-40ms`, `NAME=VALUE`.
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
        if let Some((name, value)) = term.split_once('=') {
            let v: f64 = value
                .parse()
                .map_err(|_| anyhow!("\"{term}\": {value} is not a number"))?;
            return Ok(vec![Change::Set(name.to_string(), v)]);
        }
        bail!(
            "\"{term}\": expected nominal, mass±N%, inertia±N%, thrust±N%, motor-lag-Nms or PARAMETER=VALUE (joined by &)"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            "circle,figure8,waypoints,step",
            "nominal,mass+30%",
            10.0,
            1e-3,
            "f".into(),
        )
        .unwrap();
        assert_eq!(s.controllers.len(), 6);
        assert_eq!(s.runs(), 6 * 4 * 2);
        assert!(
            Study::parse("Lqr", "spiral", "nominal", 10.0, 1e-3, "f".into())
                .unwrap_err()
                .to_string()
                .contains("choose from")
        );
    }
}
