//! `Trajectory`: the reference the vehicle tracks, with analytic velocity, acceleration,
//! jerk and snap. The default is the seed's circle `x = cos t, y = sin t, z = 1, psi = 0`.

pub mod min_snap;
mod variables;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};

pub use variables::SHAPE;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Hover = 1,
    Step = 2,
    Circle = 3,
    Lissajous = 4,
    FigureEight = 5,
    Helix = 6,
    MinSnap = 7,
}

/// The waypoint file `waypoints_file` names by default; a copy is built in for when the
/// FMU's resources cannot be reached (the model used in-process).
pub const DEFAULT_WAYPOINTS_FILE: &str = "waypoints.csv";
pub const BUILT_IN_WAYPOINTS: &str = include_str!("../resources/waypoints.csv");

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub shape: i32,
    pub shape_override: i32,
    pub center: [f64; 2],
    pub altitude: f64,
    pub yaw: f64,
    pub radius: f64,
    pub angular_rate: f64,
    pub phase: f64,
    pub step_time: f64,
    pub step: [f64; 3],
    pub amplitude: [f64; 2],
    pub frequency_ratio: f64,
    pub climb_rate: f64,
    /// Inline waypoints (`t x y z; …`); empty: read `waypoints_file`.
    pub waypoints: String,
    /// A waypoint file, relative to the FMU's resources folder.
    pub waypoints_file: String,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            shape: Shape::Circle as i32,
            shape_override: 0,
            center: [0.0, 0.0],
            altitude: 1.0,
            yaw: 0.0,
            radius: 1.0,
            angular_rate: 1.0,
            phase: 0.0,
            step_time: 1.0,
            step: [1.0, 0.0, 0.0],
            amplitude: [1.0, 0.5],
            frequency_ratio: 2.0,
            climb_rate: 0.1,
            waypoints: String::new(),
            waypoints_file: DEFAULT_WAYPOINTS_FILE.into(),
        }
    }
}

impl Parameters {
    pub fn shape(&self) -> Shape {
        let chosen = if self.shape_override != 0 {
            self.shape_override
        } else {
            self.shape
        };
        match chosen {
            1 => Shape::Hover,
            2 => Shape::Step,
            4 => Shape::Lissajous,
            5 => Shape::FigureEight,
            6 => Shape::Helix,
            7 => Shape::MinSnap,
            _ => Shape::Circle,
        }
    }
}

/// Position and its derivatives up to snap, and the yaw: the bus's message.
pub use bus::Reference;

/// Every output a number — or why not: parameters so large that a derivative (a
/// circle's `radius·angular_rate⁴`, say) overflows.
fn check(r: &Reference, time: f64) -> Result<(), ModelError> {
    // In the order of the bus's names below.
    const FIELDS: [&str; 6] = [
        "position",
        "velocity",
        "acceleration",
        "jerk",
        "snap",
        "psi",
    ];
    let values = r
        .position
        .iter()
        .chain(&r.velocity)
        .chain(&r.acceleration)
        .chain(&r.jerk)
        .chain(&r.snap)
        .chain([&r.psi]);
    let Some((i, x)) = values.enumerate().find(|(_, x)| !x.is_finite()) else {
        return Ok(());
    };
    let names = bus::names::<Reference>(&FIELDS);
    let name = names.get(i).copied().unwrap_or("an output");
    Err(format!(
        "{name} = {x} at t = {time}: the shape's parameters are too large for its \
         derivatives to be numbers"
    )
    .into())
}

/// One sinusoidal axis `c + a·sin(w·t + phase)` and its first four derivatives.
fn sine(c: f64, a: f64, w: f64, t: f64, phase: f64) -> [f64; 5] {
    let (s, co) = (w * t + phase).sin_cos();
    let w2 = w * w;
    [
        c + a * s,
        a * w * co,
        -a * w2 * s,
        -a * w2 * w * co,
        a * w2 * w2 * s,
    ]
}

/// Sets axis `i` of `r` from its derivatives 0..=4.
fn set_axis(r: &mut Reference, i: usize, d: [f64; 5]) {
    r.position[i] = d[0];
    r.velocity[i] = d[1];
    r.acceleration[i] = d[2];
    r.jerk[i] = d[3];
    r.snap[i] = d[4];
}

impl Parameters {
    /// The waypoints of the `min_snap` shape: inline, else the file in `resources`, else
    /// (default file name, no resources folder known) the built-in tour.
    pub fn waypoint_text(&self, resources: Option<&std::path::Path>) -> Result<String, String> {
        if !self.waypoints.trim().is_empty() {
            return Ok(self.waypoints.clone());
        }
        match resources {
            Some(dir) => {
                let path = dir.join(&self.waypoints_file);
                std::fs::read_to_string(&path)
                    .map_err(|e| format!("waypoints_file {}: {e}", path.display()))
            }
            None if self.waypoints_file == DEFAULT_WAYPOINTS_FILE => {
                Ok(BUILT_IN_WAYPOINTS.to_string())
            }
            None => Err(format!(
                "waypoints_file = \"{}\" cannot be read: the master gave no resources folder \
                 (set waypoints inline instead)",
                self.waypoints_file
            )),
        }
    }

    /// The reference at time `t`; `spline` is the minimum-snap trajectory of the
    /// waypoints (used by the `min_snap` shape only).
    pub fn at(&self, t: f64, spline: Option<&min_snap::MinSnap>) -> Reference {
        let [cx, cy] = self.center;
        let hold = [cx, cy, self.altitude];
        let mut r = Reference {
            position: hold,
            psi: self.yaw,
            ..Default::default()
        };
        match self.shape() {
            Shape::Hover => {}
            Shape::Step => {
                if t >= self.step_time {
                    for i in 0..3 {
                        r.position[i] += self.step[i];
                    }
                }
            }
            Shape::Circle => {
                // cos(θ) = sin(θ + π/2): the x axis is a sine a quarter turn ahead.
                let quarter = std::f64::consts::FRAC_PI_2;
                let (w, p) = (self.angular_rate, self.phase);
                set_axis(&mut r, 0, sine(cx, self.radius, w, t, p + quarter));
                set_axis(&mut r, 1, sine(cy, self.radius, w, t, p));
            }
            Shape::Helix => {
                let quarter = std::f64::consts::FRAC_PI_2;
                let (w, p) = (self.angular_rate, self.phase);
                set_axis(&mut r, 0, sine(cx, self.radius, w, t, p + quarter));
                set_axis(&mut r, 1, sine(cy, self.radius, w, t, p));
                set_axis(
                    &mut r,
                    2,
                    [
                        self.altitude + self.climb_rate * t,
                        self.climb_rate,
                        0.0,
                        0.0,
                        0.0,
                    ],
                );
            }
            Shape::Lissajous | Shape::FigureEight => {
                let w = self.angular_rate;
                let ratio = if self.shape() == Shape::FigureEight {
                    2.0
                } else {
                    self.frequency_ratio
                };
                set_axis(&mut r, 0, sine(cx, self.amplitude[0], w, t, self.phase));
                set_axis(&mut r, 1, sine(cy, self.amplitude[1], w * ratio, t, 0.0));
            }
            Shape::MinSnap => {
                if let Some(spline) = spline {
                    let d = spline.at(t);
                    for i in 0..3 {
                        set_axis(&mut r, i, d.map(|derivative| derivative[i]));
                    }
                }
            }
        }
        r
    }
}

/// Inline waypoints, waypoint file name, resources folder.
type SplineKey = (String, String, Option<PathBuf>);

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Trajectory {
    pub params: Parameters,
    pub out: Reference,
    /// The time the outputs are for.
    pub time: f64,
    /// The FMU's resources folder, where `waypoints_file` is looked up.
    pub resources: Option<PathBuf>,
    /// The minimum-snap trajectory and what it was built from.
    spline: Option<(SplineKey, min_snap::MinSnap)>,
}

impl Trajectory {
    /// Builds the minimum-snap trajectory when the shape needs it and its waypoints
    /// (inline text, file name or resources folder) changed since it was built.
    fn refresh_spline(&mut self) -> Result<(), String> {
        if self.params.shape() != Shape::MinSnap {
            return Ok(());
        }
        // Compared in place: this runs before every output of the shape.
        let p = &self.params;
        if self
            .spline
            .as_ref()
            .is_some_and(|((waypoints, file, dir), _)| {
                *waypoints == p.waypoints && *file == p.waypoints_file && *dir == self.resources
            })
        {
            return Ok(());
        }
        let key = (
            p.waypoints.clone(),
            p.waypoints_file.clone(),
            self.resources.clone(),
        );
        let text = self.params.waypoint_text(self.resources.as_deref())?;
        let spline = min_snap::MinSnap::through(&min_snap::parse(&text)?)?;
        self.spline = Some((key, spline));
        Ok(())
    }
}

impl Model for Trajectory {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: no states, no events; the outputs follow the time.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange {
            event_indicators: 0,
            sampled: false,
        }),
        model_name: "Trajectory",
        model_identifier: "Trajectory",
        description: "Reference trajectory for the quadrotor: hover, step, circle (default: the seed's \
                      unit circle at 1 m, 1 rad/s), Lissajous, figure-eight, helix, or \
                      minimum-snap through waypoints, with analytic velocity, acceleration, \
                      jerk and snap",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let params = Parameters::default();
        let out = params.at(0.0, None);
        Trajectory {
            params,
            out,
            time: 0.0,
            resources: None,
            spline: None,
        }
    }

    fn set_resources(&mut self, dir: &std::path::Path) {
        self.resources = Some(dir.to_path_buf());
    }

    fn validate(&self) -> Result<(), ModelError> {
        if self.params.shape() == Shape::MinSnap {
            let text = self.params.waypoint_text(self.resources.as_deref())?;
            min_snap::parse(&text)?;
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.time = start_time;
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, _log: &Logger) -> Result<(), ModelError> {
        self.time = time + step;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.refresh_spline()?;
        let spline = self.spline.as_ref().map(|(_, s)| s);
        self.out = self.params.at(self.time, spline);
        check(&self.out, self.time)
    }

    // Model Exchange: no states; the reference is a function of the time the master sets.
    fn set_time(&mut self, time: f64) {
        self.time = time;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The modelDescription's description names every shape (it once missed helix and
    /// minimum-snap): a new shape must be added here, and so to the description.
    #[test]
    fn the_description_names_every_shape() {
        let named = |shape: Shape| match shape {
            Shape::Hover => "hover",
            Shape::Step => "step",
            Shape::Circle => "circle",
            Shape::Lissajous => "Lissajous",
            Shape::FigureEight => "figure-eight",
            Shape::Helix => "helix",
            Shape::MinSnap => "minimum-snap",
        };
        let description = <Trajectory as Model>::INFO.description;
        let mut p = Parameters::default();
        for value in 1..=7 {
            p.shape = value;
            let word = named(p.shape());
            assert!(description.contains(word), "{word}: {description}");
        }
        assert!(description.contains("jerk and snap"), "{description}");
    }

    /// Velocity and acceleration are the derivatives of position (central differences).
    #[test]
    fn derivatives_are_consistent() {
        let mut p = Parameters::default();
        for shape in [
            Shape::Circle,
            Shape::Lissajous,
            Shape::FigureEight,
            Shape::Helix,
        ] {
            p.shape = shape as i32;
            p.center = [0.3, -0.2];
            p.phase = 0.4;
            let h = 1e-5;
            for &t in &[0.0, 0.7, 3.1, 9.0] {
                let (a, b, c) = (p.at(t - h, None), p.at(t, None), p.at(t + h, None));
                let d = |r: &Reference| [r.position, r.velocity, r.acceleration, r.jerk, r.snap];
                let (da, db, dc) = (d(&a), d(&b), d(&c));
                for k in 1..5 {
                    for i in 0..3 {
                        let fd = (dc[k - 1][i] - da[k - 1][i]) / (2.0 * h);
                        assert!(
                            (fd - db[k][i]).abs() < 1e-7,
                            "{shape:?} d{k}/dt{k} axis {i} at {t}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn default_is_the_seed_circle() {
        let p = Parameters::default();
        for &t in &[0.0, 1.0, 2.5, 10.0] {
            let r = p.at(t, None);
            assert!((r.position[0] - t.cos()).abs() < 1e-15);
            assert!((r.position[1] - t.sin()).abs() < 1e-15);
            assert_eq!(r.position[2], 1.0);
            assert_eq!(r.psi, 0.0);
            assert!((r.acceleration[0] + t.cos()).abs() < 1e-15);
        }
    }

    #[test]
    fn figure_eight_helix_and_min_snap() {
        let mut p = Parameters {
            shape: Shape::FigureEight as i32,
            frequency_ratio: 3.0,
            ..Default::default()
        };
        // The figure-eight is the Lissajous with ratio 2 whatever frequency_ratio says.
        let r = p.at(0.4, None);
        assert!((r.position[1] - 0.5 * (2.0f64 * 0.4).sin()).abs() < 1e-15);
        p.shape = Shape::Helix as i32;
        let r = p.at(5.0, None);
        assert!((r.position[2] - 1.5).abs() < 1e-12 && r.velocity[2] == 0.1);
        assert!((r.position[0] - 5.0f64.cos()).abs() < 1e-12);

        let mut t = Trajectory::new();
        t.params.shape = Shape::MinSnap as i32;
        t.validate().unwrap();
        t.time = 2.5;
        t.calculate_outputs().unwrap();
        assert!((t.out.position[0] - 1.0).abs() < 1e-9 && (t.out.position[2] - 1.2).abs() < 1e-9);
        t.params.waypoints = "0 0 0 1; 4 2 0 1".into();
        t.time = 2.0;
        t.calculate_outputs().unwrap();
        assert!(
            (t.out.position[0] - 1.0).abs() < 1e-9,
            "the new waypoints are used: {:?}",
            t.out
        );
        t.params.waypoints = "0 0 0 1".into();
        assert!(t.validate().is_err());
        t.params.waypoints.clear();
        t.params.waypoints_file = "mine.csv".into();
        assert!(t.validate().unwrap_err().0.contains("no resources folder"));
        let dir = std::env::temp_dir().join(format!("quadfmu-waypoints-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("mine.csv"), "0,0,0,2\n1,0,0,3\n").unwrap();
        t.set_resources(&dir);
        t.validate().unwrap();
        t.time = 1.0;
        t.calculate_outputs().unwrap();
        assert!((t.out.position[2] - 3.0).abs() < 1e-9);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn shape_override_wins_when_set() {
        let mut p = Parameters {
            shape_override: Shape::Hover as i32,
            ..Default::default()
        };
        assert_eq!(p.shape(), Shape::Hover);
        p.shape_override = 0;
        assert_eq!(p.shape(), Shape::Circle);
    }

    #[test]
    fn step_and_hover() {
        let mut p = Parameters {
            shape: Shape::Step as i32,
            ..Default::default()
        };
        assert_eq!(p.at(0.99, None).position, [0.0, 0.0, 1.0]);
        assert_eq!(p.at(1.0, None).position, [1.0, 0.0, 1.0]);
        p.shape = Shape::Hover as i32;
        assert_eq!(p.at(5.0, None).position, [0.0, 0.0, 1.0]);
        assert_eq!(p.at(5.0, None).velocity, [0.0; 3]);
    }
}
