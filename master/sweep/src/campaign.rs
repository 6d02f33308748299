//! A campaign file (TOML) and the runs it stands for.
//!
//! ```toml
//! name = "mass"                          # default: the file's stem
//! system = "target/fmu/CircleTracking.ssp"  # relative to the file; default: the seed system
//! stop = 10.0                            # start, stop, step: default the system's experiment
//! samples = 20                           # Monte Carlo samples per grid point (default 1)
//! seed = 1                               # seeds the samples (default 1)
//! time_series = false                    # each run's outputs as a CSV too
//!
//! [set]                                  # the same in every run
//! "plant.motor_time_constant" = 0.02
//!
//! [grid]                                 # every combination (the first key slowest)
//! "plant.m" = [1.0, 1.2, 1.4]
//! "controller.kp_x" = { linspace = [1.0, 3.0, 5] }
//! "controller.ki_x" = { logspace = [-3.0, -1.0, 3] }   # 10^-3 … 10^-1
//!
//! [random]                               # drawn for each run
//! "plant.Jx" = { uniform = [0.02, 0.026] }
//! "plant.kb" = { normal = [1.5e-5, 1e-6] }
//! "wind.w20" = { lognormal = [0.0, 0.5] }   # exp(N(μ, σ²))
//! "wind.seed" = { integers = [0, 1000000] }  # a whole number, 0 ≤ k < 1000000
//! ```
//!
//! Runs are numbered: grid points in order, each with `samples` draws. Run k's draws come
//! from a PCG64 stream of its own (`seed`, stream k), so a run's values depend on nothing
//! but the file and k — not on how many workers there are or which ran first.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use rand_distr::{Distribution, LogNormal, Normal, Uniform};
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    system: Option<PathBuf>,
    start: Option<f64>,
    stop: Option<f64>,
    step: Option<f64>,
    samples: Option<u64>,
    seed: Option<u64>,
    #[serde(default)]
    time_series: bool,
    output_interval: Option<f64>,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    grid: toml::Table,
    #[serde(default)]
    random: toml::Table,
}

/// How a parameter varies over the runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Axis {
    /// Grid values, in order.
    Values(Vec<Value>),
    Uniform(f64, f64),
    Normal(f64, f64),
    LogNormal(f64, f64),
    /// Whole numbers, each of low ≤ k < high equally likely (numpy's `integers`).
    Integers(i64, i64),
}

/// A random axis ready to draw from (the Python package's domain randomization draws
/// from the same distributions).
pub enum Sampler {
    Uniform(Uniform<f64>),
    Normal(Normal<f64>),
    LogNormal(LogNormal<f64>),
    Integers(Uniform<i64>),
}

impl Sampler {
    /// The distribution of a random axis (`None` for grid values), or why it has none:
    /// parameters that are not finite, or whose draws would not be.
    pub fn of(axis: &Axis) -> Result<Option<Sampler>> {
        let finite = |xs: [f64; 2]| xs.iter().all(|x| x.is_finite());
        Ok(Some(match *axis {
            Axis::Values(_) => return Ok(None),
            Axis::Uniform(a, b) if finite([a, b]) && a < b => Sampler::Uniform(
                Uniform::new(a, b).map_err(|e| anyhow!("uniform on [{a:?}, {b:?}]: {e}"))?,
            ),
            Axis::Uniform(a, b) => bail!("uniform needs finite a < b (got {a:?}, {b:?})"),
            Axis::Normal(m, s) if finite([m, s]) && s >= 0.0 => {
                Sampler::Normal(Normal::new(m, s).map_err(|e| anyhow!("normal: {e}"))?)
            }
            // The median exp(μ) must be a number: beyond about μ = 709 every draw is inf.
            Axis::LogNormal(m, s) if finite([m, s]) && s >= 0.0 && m.exp().is_finite() => {
                Sampler::LogNormal(LogNormal::new(m, s).map_err(|e| anyhow!("lognormal: {e}"))?)
            }
            Axis::Normal(m, s) | Axis::LogNormal(m, s) => {
                let kind = if matches!(axis, Axis::Normal(..)) {
                    "normal"
                } else {
                    "lognormal"
                };
                bail!(
                    "{kind} needs a finite centre and a finite spread ≥ 0{} (got {m:?}, {s:?})",
                    if kind == "lognormal" {
                        ", exp(μ) a number"
                    } else {
                        ""
                    }
                )
            }
            Axis::Integers(low, high) if low < high => {
                Sampler::Integers(Uniform::new(low, high).map_err(|e| anyhow!("integers: {e}"))?)
            }
            Axis::Integers(low, high) => {
                bail!("integers needs low < high (high is excluded; got {low}, {high})")
            }
        }))
    }

    /// A draw as a number (an integer axis's as a whole number).
    pub fn number(&self, rng: &mut rand_pcg::Pcg64) -> f64 {
        match self {
            Sampler::Uniform(d) => d.sample(rng),
            Sampler::Normal(d) => d.sample(rng),
            Sampler::LogNormal(d) => d.sample(rng),
            Sampler::Integers(d) => d.sample(rng) as f64,
        }
    }

    fn draw(&self, rng: &mut rand_pcg::Pcg64) -> Value {
        match self {
            Sampler::Uniform(d) => Value::real(d.sample(rng)),
            Sampler::Normal(d) => Value::real(d.sample(rng)),
            Sampler::LogNormal(d) => Value::real(d.sample(rng)),
            Sampler::Integers(d) => {
                let k = d.sample(rng);
                Value {
                    text: k.to_string(),
                    number: Some(k as f64),
                }
            }
        }
    }
}

/// A start value as the command line gives it: the text `--set` would take, and its
/// number when it has one (for the table and the plots).
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    pub text: String,
    pub number: Option<f64>,
}

impl Value {
    fn real(x: f64) -> Value {
        // Rust's shortest round-trip form: `quadfmu run --set` parses it to the same bits.
        Value {
            text: format!("{x:?}"),
            number: Some(x),
        }
    }

    fn of(v: &toml::Value, key: &str) -> Result<Value> {
        Ok(match v {
            toml::Value::Float(x) => Value::real(*x),
            toml::Value::Integer(i) => Value {
                text: i.to_string(),
                number: Some(*i as f64),
            },
            toml::Value::Boolean(b) => Value {
                text: b.to_string(),
                number: Some(f64::from(u8::from(*b))),
            },
            toml::Value::String(s) => Value {
                text: s.clone(),
                number: s.parse().ok(),
            },
            other => bail!("{key}: a value must be a number, a boolean or a string, not {other}"),
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Campaign {
    pub name: String,
    /// The system; `None`: the seed system (the caller knows where that is).
    pub system: Option<PathBuf>,
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
    pub samples: u64,
    pub seed: u64,
    pub time_series: bool,
    pub output_interval: Option<f64>,
    /// Fixed start values: (instance.variable, value).
    pub set: Vec<(String, Value)>,
    /// The varied parameters in file order: grid axes first, then random ones.
    pub axes: Vec<(String, Axis)>,
}

/// One run: its number and every start value it sets (the fixed ones first).
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub index: u64,
    pub values: Vec<(String, Value)>,
}

impl Run {
    /// As `quadfmu run --set` takes them: (instance, variable, text).
    pub fn start_values(&self) -> Vec<(String, String, String)> {
        self.values
            .iter()
            .map(|(key, v)| {
                let (instance, variable) = key.split_once('.').unwrap_or(("*", key));
                (instance.to_string(), variable.to_string(), v.text.clone())
            })
            .collect()
    }
}

fn check_key(key: &str) -> Result<()> {
    match key.split_once('.') {
        Some((i, v)) if !i.is_empty() && !v.is_empty() => Ok(()),
        _ => bail!("\"{key}\": parameters are named INSTANCE.VARIABLE (or *.VARIABLE)"),
    }
}

/// A number of a grid or distribution spec (TOML integers count).
fn number(x: &toml::Value, key: &str, what: &str) -> Result<f64> {
    x.as_float()
        .or_else(|| x.as_integer().map(|i| i as f64))
        .ok_or_else(|| anyhow!("{key}: {what} takes numbers"))
}

fn pair(v: &toml::Value, key: &str, what: &str) -> Result<(f64, f64)> {
    let list = v
        .as_array()
        .filter(|a| a.len() == 2)
        .ok_or_else(|| anyhow!("{key}: {what} takes [a, b]"))?;
    Ok((number(&list[0], key, what)?, number(&list[1], key, what)?))
}

fn grid_axis(key: &str, v: &toml::Value) -> Result<Axis> {
    if let Some(list) = v.as_array() {
        if list.is_empty() {
            bail!("{key}: an empty list of values");
        }
        return Ok(Axis::Values(
            list.iter()
                .map(|x| Value::of(x, key))
                .collect::<Result<_>>()?,
        ));
    }
    let table = v
        .as_table()
        .filter(|t| t.len() == 1)
        .ok_or_else(|| anyhow!("{key}: a grid axis is a list of values, {{ linspace = [a, b, n] }} or {{ logspace = [a, b, n] }}"))?;
    let (kind, spec) = table.iter().next().expect("one entry");
    let list = spec
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| anyhow!("{key}: {kind} takes [a, b, n]"))?;
    let (a, b) = (number(&list[0], key, kind)?, number(&list[1], key, kind)?);
    let n = list[2]
        .as_integer()
        .filter(|&n| n >= 1)
        .ok_or_else(|| anyhow!("{key}: {kind}'s n must be a whole number ≥ 1"))?
        as usize;
    // numpy's linspace: both ends included, the last exactly b.
    let at = |k: usize| {
        if n == 1 {
            a
        } else if k + 1 == n {
            b
        } else {
            a + (b - a) * k as f64 / (n - 1) as f64
        }
    };
    if !(a.is_finite() && b.is_finite()) {
        bail!("{key}: {kind} needs finite ends (got {a:?}, {b:?})");
    }
    let values: Vec<f64> = match kind.as_str() {
        "linspace" => (0..n).map(at).collect(),
        "logspace" => (0..n).map(|k| 10f64.powf(at(k))).collect(),
        other => bail!("{key}: unknown grid \"{other}\" (linspace or logspace)"),
    };
    if let Some(x) = values.iter().find(|x| !x.is_finite()) {
        bail!("{key}: {kind} [{a}, {b}, {n}] reaches {x}, which is not a finite number");
    }
    Ok(Axis::Values(values.into_iter().map(Value::real).collect()))
}

fn random_axis(key: &str, v: &toml::Value) -> Result<Axis> {
    let table = v
        .as_table()
        .filter(|t| t.len() == 1)
        .ok_or_else(|| anyhow!("{key}: a random parameter is {{ uniform = [a, b] }}, {{ normal = [mean, sd] }}, {{ lognormal = [mu, sigma] }} or {{ integers = [low, high] }}"))?;
    let (kind, spec) = table.iter().next().expect("one entry");
    let axis = if kind == "integers" {
        let whole = |x: &toml::Value| {
            x.as_integer()
                .ok_or_else(|| anyhow!("{key}: integers takes whole numbers [low, high], not {x}"))
        };
        let list = spec
            .as_array()
            .filter(|a| a.len() == 2)
            .ok_or_else(|| anyhow!("{key}: integers takes [low, high]"))?;
        Axis::Integers(whole(&list[0])?, whole(&list[1])?)
    } else {
        let (a, b) = pair(spec, key, kind)?;
        match kind.as_str() {
            "uniform" => Axis::Uniform(a, b),
            "normal" => Axis::Normal(a, b),
            "lognormal" => Axis::LogNormal(a, b),
            other => bail!(
                "{key}: unknown distribution \"{other}\" (uniform, normal, lognormal or integers)"
            ),
        }
    };
    Sampler::of(&axis).map_err(|e| anyhow!("{key}: {e}"))?;
    Ok(axis)
}

impl Campaign {
    pub fn read(path: &Path) -> Result<Campaign> {
        let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
        let mut c = Campaign::parse(&text).with_context(|| format!("{}", path.display()))?;
        if c.name.is_empty() {
            c.name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "campaign".into());
        }
        // The system is where the file says, relative to the file.
        if let Some(s) = &c.system
            && s.is_relative()
        {
            let base = path.parent().unwrap_or(Path::new("."));
            let beside = base.join(s);
            if beside.exists() || !s.exists() {
                c.system = Some(beside);
            }
        }
        Ok(c)
    }

    pub fn parse(text: &str) -> Result<Campaign> {
        let f: File = toml::from_str(text)?;
        let mut set = Vec::new();
        for (key, v) in &f.set {
            check_key(key)?;
            set.push((key.clone(), Value::of(v, key)?));
        }
        let mut axes = Vec::new();
        for (key, v) in &f.grid {
            check_key(key)?;
            axes.push((key.clone(), grid_axis(key, v)?));
        }
        for (key, v) in &f.random {
            check_key(key)?;
            if f.grid.contains_key(key) {
                bail!("{key}: both on the grid and random");
            }
            axes.push((key.clone(), random_axis(key, v)?));
        }
        let samples = f.samples.unwrap_or(1);
        if samples == 0 {
            bail!("samples must be ≥ 1");
        }
        if let Some(name) = &f.name
            && (name.is_empty() || name.contains(['/', '\\']))
        {
            bail!("name \"{name}\": a file name, without slashes");
        }
        Ok(Campaign {
            name: f.name.unwrap_or_default(),
            system: f.system,
            start: f.start,
            stop: f.stop,
            step: f.step,
            samples,
            seed: f.seed.unwrap_or(1),
            time_series: f.time_series,
            output_interval: f.output_interval,
            set,
            axes,
        })
    }

    /// The varied parameters' names, in table order.
    pub fn parameters(&self) -> Vec<&str> {
        self.axes.iter().map(|(k, _)| k.as_str()).collect()
    }

    /// How many runs: the grid's points times the samples.
    pub fn count(&self) -> u64 {
        let points: u64 = self
            .axes
            .iter()
            .map(|(_, a)| match a {
                Axis::Values(v) => v.len() as u64,
                _ => 1,
            })
            .product();
        points * self.samples
    }

    /// Run `index` (0 ≤ index < count).
    pub fn run(&self, index: u64) -> Run {
        let grid: Vec<&Vec<Value>> = self
            .axes
            .iter()
            .filter_map(|(_, a)| match a {
                Axis::Values(v) => Some(v),
                _ => None,
            })
            .collect();
        // Mixed radix, the last grid axis fastest; samples innermost.
        let mut point = index / self.samples;
        let mut chosen = vec![0usize; grid.len()];
        for (slot, values) in chosen.iter_mut().zip(&grid).rev() {
            *slot = (point % values.len() as u64) as usize;
            point /= values.len() as u64;
        }
        let mut rng = rand_pcg::Pcg64::new(u128::from(self.seed), u128::from(index));
        let mut values = self.set.clone();
        let mut g = 0;
        for (key, axis) in &self.axes {
            let v = match axis {
                Axis::Values(list) => {
                    g += 1;
                    list[chosen[g - 1]].clone()
                }
                // Parsing and `check::campaign` refuse an axis without a sampler before
                // any run; NaN is what the FMU would refuse, not a panic.
                random => match Sampler::of(random) {
                    Ok(Some(sampler)) => sampler.draw(&mut rng),
                    _ => Value::real(f64::NAN),
                },
            };
            values.push((key.clone(), v));
        }
        Run { index, values }
    }

    /// The varied values of run `index` by parameter, for the table.
    pub fn varied(&self, run: &Run) -> BTreeMap<String, Value> {
        run.values[self.set.len()..].iter().cloned().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = r#"
        name = "t"
        samples = 3
        seed = 9
        [set]
        "plant.motor_time_constant" = 0.02
        [grid]
        "plant.m" = [1.0, 1.2]
        "controller.kp_x" = { linspace = [1.0, 3.0, 3] }
        [random]
        "plant.Jx" = { uniform = [0.02, 0.026] }
    "#;

    #[test]
    fn expands_the_grid_times_the_samples() {
        let c = Campaign::parse(FILE).unwrap();
        assert_eq!(c.count(), 2 * 3 * 3);
        assert_eq!(c.parameters(), ["plant.m", "controller.kp_x", "plant.Jx"]);
        let r = c.run(4);
        // index 4 = grid point 1 (m = 1.0, kp_x = 2.0), sample 1.
        let text = |k: &str| {
            r.values
                .iter()
                .find(|(n, _)| n == k)
                .unwrap()
                .1
                .text
                .clone()
        };
        assert_eq!(text("plant.m"), "1.0");
        assert_eq!(text("controller.kp_x"), "2.0");
        assert_eq!(text("plant.motor_time_constant"), "0.02");
        let jx: f64 = text("plant.Jx").parse().unwrap();
        assert!((0.02..0.026).contains(&jx));
        assert_eq!(c.run(17).values[1].1.text, "1.2");
        // A run's draws depend on its index only.
        assert_eq!(c.run(4), Campaign::parse(FILE).unwrap().run(4));
        assert_ne!(c.run(4).values[3], c.run(5).values[3]);
        assert_eq!(
            r.start_values()[0],
            ("plant".into(), "motor_time_constant".into(), "0.02".into())
        );
    }

    #[test]
    fn linspace_and_logspace_end_exactly() {
        let c = Campaign::parse(
            "[grid]\n\"a.x\" = { logspace = [-3, -1, 3] }\n\"a.y\" = { linspace = [0.1, 0.3, 3] }",
        )
        .unwrap();
        let Axis::Values(v) = &c.axes[0].1 else {
            panic!()
        };
        assert_eq!(
            v.iter().map(|v| v.number.unwrap()).collect::<Vec<_>>(),
            [1e-3, 1e-2, 1e-1]
        );
        let Axis::Values(v) = &c.axes[1].1 else {
            panic!()
        };
        assert_eq!(v[2].number, Some(0.3));
    }

    #[test]
    fn the_sample_distributions_have_their_moments() {
        let c = Campaign::parse("samples = 20000\n[random]\n\"a.n\" = { normal = [2.0, 0.5] }\n\"a.l\" = { lognormal = [0.0, 0.25] }").unwrap();
        let draws: Vec<(f64, f64)> = (0..c.count())
            .map(|k| {
                let r = c.run(k);
                (r.values[0].1.number.unwrap(), r.values[1].1.number.unwrap())
            })
            .collect();
        let n = draws.len() as f64;
        let mean = draws.iter().map(|d| d.0).sum::<f64>() / n;
        let sd = (draws.iter().map(|d| (d.0 - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!(
            (mean - 2.0).abs() < 0.02 && (sd - 0.5).abs() < 0.02,
            "{mean} {sd}"
        );
        let log_mean = draws.iter().map(|d| d.1.ln()).sum::<f64>() / n;
        assert!(log_mean.abs() < 0.01);
    }

    #[test]
    fn says_what_is_wrong() {
        let err = |text: &str| Campaign::parse(text).unwrap_err().to_string();
        assert!(err("[grid]\nm = [1]").contains("INSTANCE.VARIABLE"));
        assert!(err("[grid]\n\"a.m\" = []").contains("empty"));
        assert!(err("[random]\n\"a.m\" = { uniform = [2, 1] }").contains("a < b"));
        assert!(err("[random]\n\"a.m\" = { beta = [2, 1] }").contains("unknown distribution"));
        assert!(err("samples = 0").contains("samples"));
        assert!(err("colour = 1").contains("unknown field"));
        // Bounds no draw can come from, refused when read (uniform on [0, inf] panicked
        // in the first run).
        let random = |spec: &str| err(&format!("[random]\n\"a.m\" = {{ {spec} }}"));
        assert_eq!(
            random("uniform = [0, inf]"),
            "a.m: uniform needs finite a < b (got 0.0, inf)"
        );
        assert_eq!(
            random("uniform = [-1e308, 1e308]"),
            "a.m: uniform on [-1e308, 1e308]: Non-finite range in uniform distribution"
        );
        assert!(random("normal = [nan, 1]").contains("finite centre"));
        assert!(random("normal = [0, inf]").contains("finite spread"));
        assert!(random("lognormal = [800, 1]").contains("exp(μ) a number"));
        assert!(random("integers = [5, 5]").contains("low < high (high is excluded"));
        assert!(random("integers = [0, 1.5]").contains("whole numbers"));
        let grid = |spec: &str| err(&format!("[grid]\n\"a.m\" = {{ {spec} }}"));
        assert!(grid("linspace = [0, inf, 3]").contains("finite ends"));
        assert_eq!(
            grid("logspace = [300, 400, 2]"),
            "a.m: logspace [300, 400, 2] reaches inf, which is not a finite number"
        );
    }

    #[test]
    fn integers_are_whole_numbers_with_the_high_end_excluded() {
        let c = Campaign::parse("samples = 6000\n[random]\n\"wind.seed\" = { integers = [1, 7] }")
            .unwrap();
        let mut counts = [0u32; 8];
        for k in 0..c.count() {
            let v = &c.run(k).values[0].1;
            let n: i64 = v.text.parse().expect("a whole number as text");
            assert_eq!(v.number, Some(n as f64));
            counts[n as usize] += 1;
        }
        assert_eq!((counts[0], counts[7]), (0, 0), "{counts:?}");
        // A fair die: each face 1000 ± 4 standard deviations (about 37).
        assert!(
            counts[1..7].iter().all(|&n| n.abs_diff(1000) < 150),
            "{counts:?}"
        );
        assert_eq!(c.run(42), c.run(42));
    }
}
