//! The tracking metrics of a quadrotor flight (docs/conventions.md; the same definitions
//! as evaluation/metrics.py), computed as the run goes, and the table `quadfmu run` prints.
//!
//! Nothing is kept per sample: sums over the window, the extremes of z, and for the
//! settling time two monotonic stacks that keep only the samples the answer can still
//! depend on (those above, or below, every later sample) — a few per oscillation, a few
//! hundred for the 10 s seed scenario.

/// The window the RMS and max errors are taken over, seconds.
pub const WINDOW: (f64, f64) = (3.0, 10.0);
/// The settling band, as a share of the climb.
pub const BAND: f64 = 0.02;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    pub rms: [f64; 3],
    pub max_yaw: f64,
    pub overshoot_pct: f64,
    pub settling_s: f64,
}

impl Metrics {
    /// The metrics in their table order: RMS x, y, z, max yaw error, overshoot, settling.
    pub fn values(&self) -> [f64; 6] {
        let [x, y, z] = self.rms;
        [x, y, z, self.max_yaw, self.overshoot_pct, self.settling_s]
    }
}

/// The seed's Table 3 and the claims of its text.
pub const SEED: Metrics = Metrics {
    rms: [0.032, 0.028, 0.008],
    max_yaw: 0.046,
    overshoot_pct: 15.0,
    settling_s: 3.0,
};

/// Accumulates the metrics sample by sample.
#[derive(Debug, Clone, Default)]
pub struct Tracker {
    in_window: u64,
    squares: [f64; 3],
    max_yaw: f64,
    first_z: Option<f64>,
    first_t: f64,
    last_t: f64,
    last_z_ref: f64,
    max_z: f64,
    min_z: f64,
    /// Samples (t, z, time of the next sample) with z strictly greater than every later z:
    /// the last sample above a level is the last entry above it.
    above: Vec<(f64, f64, f64)>,
    /// Samples with z strictly smaller than every later z.
    below: Vec<(f64, f64, f64)>,
}

impl Tracker {
    pub fn new() -> Self {
        Self::default()
    }

    /// One sample: the time, the reference (x, y, z, psi) and the pose (x, y, z, psi).
    pub fn sample(&mut self, t: f64, reference: [f64; 4], actual: [f64; 4]) {
        if t >= WINDOW.0 - 1e-9 && t <= WINDOW.1 + 1e-9 {
            self.in_window += 1;
            for i in 0..3 {
                let e = reference[i] - actual[i];
                self.squares[i] += e * e;
            }
            self.max_yaw = self.max_yaw.max((reference[3] - actual[3]).abs());
        }
        let z = actual[2];
        if self.first_z.is_none() {
            self.first_z = Some(z);
            self.first_t = t;
            self.max_z = z;
            self.min_z = z;
        }
        self.max_z = self.max_z.max(z);
        self.min_z = self.min_z.min(z);
        self.last_t = t;
        self.last_z_ref = reference[2];
        // The previous sample is on top of both stacks: it learns when its successor came.
        for stack in [&mut self.above, &mut self.below] {
            if let Some(top) = stack.last_mut() {
                top.2 = t;
            }
        }
        while self.above.last().is_some_and(|&(_, v, _)| v <= z) {
            self.above.pop();
        }
        self.above.push((t, z, f64::INFINITY));
        while self.below.last().is_some_and(|&(_, v, _)| v >= z) {
            self.below.pop();
        }
        self.below.push((t, z, f64::INFINITY));
    }

    /// Samples kept for the settling time (the memory the tracker holds beyond its sums).
    pub fn kept(&self) -> usize {
        self.above.len() + self.below.len()
    }

    /// The metrics so far; `None` before any sample in the window.
    pub fn metrics(&self) -> Option<Metrics> {
        if self.in_window == 0 {
            return None;
        }
        let n = self.in_window as f64;
        let rms = self.squares.map(|s| (s / n).sqrt());
        let z0 = self.first_z?;
        let target = self.last_z_ref;
        let climb = target - z0;
        let (overshoot_pct, settling_s) = if climb.abs() < 1e-12 {
            (0.0, 0.0)
        } else {
            let beyond = if climb > 0.0 {
                self.max_z - target
            } else {
                target - self.min_z
            };
            let band = BAND * climb.abs();
            // The last sample outside [target − band, target + band] is the last above the
            // top or the last below the bottom; settled from the sample after it.
            // (Compared as |z − target| > band is, bit for bit: v − target is monotone in v.)
            let last_above = self
                .above
                .iter()
                .rev()
                .find(|&&(_, v, _)| v - target > band);
            let last_below = self
                .below
                .iter()
                .rev()
                .find(|&&(_, v, _)| target - v > band);
            let last_out = match (last_above, last_below) {
                (Some(a), Some(b)) => Some(if a.0 > b.0 { a } else { b }),
                (a, b) => a.or(b),
            };
            let settling = match last_out {
                None => self.first_t,
                Some(&(_, _, next)) => next,
            };
            ((beyond / climb.abs() * 100.0).max(0.0), settling)
        };
        Some(Metrics {
            rms,
            max_yaw: self.max_yaw,
            overshoot_pct,
            settling_s,
        })
    }
}

/// A metric as the tables show it: "never" for an infinite time, 2 decimals from 1 up
/// (and for 0), 4 below.
pub fn fmt(v: f64) -> String {
    if v.is_infinite() {
        "never".into()
    } else if v.abs() >= 1.0 || v == 0.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
    }
}

/// A Markdown table in the layout of the Python report: metric, seed, ours.
pub fn table(ours: &Metrics, label: &str) -> String {
    report(ours, &[], label, true)
}

/// The table of [`table`] with more rows after the metrics (name, value as shown; no
/// seed figure), and the seed's Table 3 column only with `seed` (a run of the seed
/// scenario: elsewhere its figures compare with nothing).
pub fn report(ours: &Metrics, more: &[(&str, String)], label: &str, seed: bool) -> String {
    let rows = [
        ("RMS x error, 3-10 s [m]", SEED.rms[0], ours.rms[0]),
        ("RMS y error, 3-10 s [m]", SEED.rms[1], ours.rms[1]),
        ("RMS z error, 3-10 s [m]", SEED.rms[2], ours.rms[2]),
        (
            "max abs yaw error, 3-10 s [rad]",
            SEED.max_yaw,
            ours.max_yaw,
        ),
        (
            "altitude overshoot [%]",
            SEED.overshoot_pct,
            ours.overshoot_pct,
        ),
        (
            "z settling time, 2 % band [s]",
            SEED.settling_s,
            ours.settling_s,
        ),
    ];
    let mut body: Vec<Vec<String>> =
        vec![vec!["metric".into(), "seed Table 3".into(), label.into()]];
    body.extend(
        rows.iter()
            .map(|(n, s, o)| vec![n.to_string(), fmt(*s), fmt(*o)]),
    );
    body.extend(
        more.iter()
            .map(|(n, o)| vec![n.to_string(), "-".into(), o.clone()]),
    );
    if !seed {
        for r in &mut body {
            r.remove(1);
        }
    }
    let columns = body[0].len();
    let w: Vec<usize> = (0..columns)
        .map(|i| body.iter().map(|r| r[i].chars().count()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for (k, r) in body.iter().enumerate() {
        for (cell, w) in r.iter().zip(&w) {
            out += &format!("| {cell:<w$} ");
        }
        out += "|\n";
        if k == 0 {
            for w in &w {
                out += &format!("|{}", "-".repeat(w + 2));
            }
            out += "|\n";
        }
    }
    out
}

/// The metrics of several vehicles, a row each (what `quadfmu run` prints for a system of
/// several).
pub fn vehicles_table(rows: &[(String, Metrics)]) -> String {
    let mut out = String::from(
        "| vehicle | RMS x [m] | RMS y [m] | RMS z [m] | max abs yaw [rad] | overshoot [%] | settling [s] |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for (name, m) in rows {
        out += &format!(
            "| {name} | {} | {} | {} | {} | {} | {} |\n",
            fmt(m.rms[0]),
            fmt(m.rms[1]),
            fmt(m.rms[2]),
            fmt(m.max_yaw),
            fmt(m.overshoot_pct),
            fmt(m.settling_s)
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definitions over whole series, as evaluation/metrics.py computes them.
    fn reference(t: &[f64], z: &[f64], target: f64) -> (f64, f64) {
        let climb = target - z[0];
        let beyond = z
            .iter()
            .map(|v| (v - target) * climb.signum())
            .fold(f64::MIN, f64::max);
        let settling = match z
            .iter()
            .rposition(|v| (v - target).abs() > BAND * climb.abs())
        {
            None => t[0],
            Some(k) if k + 1 < t.len() => t[k + 1],
            Some(_) => f64::INFINITY,
        };
        ((beyond / climb.abs() * 100.0).max(0.0), settling)
    }

    fn run(t: &[f64], z: &[f64], target: f64) -> Metrics {
        let mut m = Tracker::new();
        for (&t, &z) in t.iter().zip(z) {
            m.sample(t, [0.0, 0.0, target, 0.0], [0.0, 0.0, z, 0.0]);
        }
        m.metrics().unwrap()
    }

    #[test]
    fn climb_metrics_of_a_known_response() {
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
        // Rises to 1.1 at t = 1, then back to exactly 1 from t = 3 on.
        let z: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 1.0 {
                    1.1 * t
                } else if t < 3.0 {
                    1.1 - 0.05 * (t - 1.0)
                } else {
                    1.0
                }
            })
            .collect();
        let m = run(&t, &z, 1.0);
        assert!((m.overshoot_pct - 10.0).abs() < 1e-9);
        // |z − 1| ≤ 0.02 once 1.1 − 0.05 (t − 1) ≤ 1.02, i.e. from t = 2.6 on.
        assert!((m.settling_s - 2.7).abs() < 1e-9, "{}", m.settling_s);
    }

    #[test]
    fn streaming_equals_the_whole_series_definitions() {
        // Damped oscillations, descents, a late excursion, a signal that never settles.
        for (k, shape) in [0.3, 1.7, 4.0, 9.0].iter().enumerate() {
            let t: Vec<f64> = (0..=2000).map(|i| i as f64 * 0.005).collect();
            let z: Vec<f64> = t
                .iter()
                .map(|&t| {
                    1.0 - (-t / shape).exp() * (3.0 * t).cos()
                        + if k == 2 && (7.0..7.1).contains(&t) {
                            0.1
                        } else {
                            0.0
                        }
                })
                .collect();
            for target in [1.0, 0.5, -1.0] {
                let m = run(&t, &z, target);
                let (o, s) = reference(&t, &z, target);
                assert!(
                    (m.overshoot_pct - o).abs() < 1e-9,
                    "{k} {target}: {} vs {o}",
                    m.overshoot_pct
                );
                assert_eq!(m.settling_s, s, "{k} {target}");
            }
        }
    }

    /// A million samples of a slowly decaying oscillation keep a few per cent of them.
    #[test]
    fn memory_stays_small_over_a_long_oscillating_run() {
        let mut m = Tracker::new();
        for i in 0..1_000_000 {
            let t = i as f64 * 1e-3;
            let z =
                1.0 + 0.01 * (t * 1.3).sin() * (-t / 300.0).exp() * (1.0 + 0.1 * (t * 0.37).cos());
            m.sample(t, [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, z, 0.0]);
        }
        assert!(m.kept() < 50_000, "{}", m.kept());
    }

    #[test]
    fn the_seed_column_is_shown_only_when_asked() {
        let m = SEED;
        let with = report(&m, &[("max tilt [deg]", "10.7".into())], "ours", true);
        assert!(with.starts_with("| metric "), "{with}");
        assert!(with.contains("| seed Table 3 |"), "{with}");
        let cells = |table: &str, row: &str| -> Vec<String> {
            let line = table
                .lines()
                .find(|l| l.starts_with(&format!("| {row} ")))
                .unwrap();
            line.split('|')
                .map(|c| c.trim().to_string())
                .filter(|c| !c.is_empty())
                .collect()
        };
        assert_eq!(
            cells(&with, "max tilt [deg]"),
            ["max tilt [deg]", "-", "10.7"]
        );
        let without = report(&m, &[], "ours", false);
        assert!(!without.contains("seed Table 3"), "{without}");
        assert_eq!(
            cells(&without, "RMS x error, 3-10 s [m]"),
            ["RMS x error, 3-10 s [m]", "0.0320"]
        );
        assert_eq!(table(&m, "ours"), report(&m, &[], "ours", true));
    }

    #[test]
    fn rms_over_the_window() {
        let mut m = Tracker::new();
        for k in 0..=1000 {
            let t = k as f64 * 0.01;
            let x = 1.0 + 0.1 * (t * 7.0).sin().signum();
            m.sample(t, [1.0; 4], [x, 1.0, 1.0, 1.0]);
        }
        let m = m.metrics().unwrap();
        assert!((m.rms[0] - 0.1).abs() < 1e-9, "{:?}", m.rms);
        assert_eq!(m.rms[1], 0.0);
    }
}
