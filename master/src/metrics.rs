//! The tracking metrics of docs/conventions.md (the same definitions as evaluation/metrics.py),
//! and the table `quadfmu run` prints for a tracking system.

/// The signals the metrics need, sampled at every communication point.
#[derive(Default)]
pub struct Trace {
    pub time: Vec<f64>,
    /// x_ref, y_ref, z_ref, psi_ref
    pub reference: [Vec<f64>; 4],
    /// x, y, z, psi
    pub actual: [Vec<f64>; 4],
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    pub rms: [f64; 3],
    pub max_yaw: f64,
    pub overshoot_pct: f64,
    pub settling_s: f64,
}

/// The seed's Table 3 and the claims of its text.
pub const SEED: Metrics = Metrics {
    rms: [0.032, 0.028, 0.008],
    max_yaw: 0.046,
    overshoot_pct: 15.0,
    settling_s: 3.0,
};

const WINDOW: (f64, f64) = (3.0, 10.0);

impl Trace {
    pub fn metrics(&self) -> Option<Metrics> {
        let inside: Vec<usize> = (0..self.time.len())
            .filter(|&k| self.time[k] >= WINDOW.0 - 1e-9 && self.time[k] <= WINDOW.1 + 1e-9)
            .collect();
        if inside.is_empty() {
            return None;
        }
        let error = |i: usize, k: usize| self.reference[i][k] - self.actual[i][k];
        let rms = |i: usize| {
            (inside.iter().map(|&k| error(i, k).powi(2)).sum::<f64>() / inside.len() as f64).sqrt()
        };
        let max_yaw = inside
            .iter()
            .map(|&k| error(3, k).abs())
            .fold(0.0, f64::max);
        let target = *self.reference[2].last()?;
        let (overshoot_pct, settling_s) = climb_response(&self.time, &self.actual[2], target, 0.02);
        Some(Metrics {
            rms: [rms(0), rms(1), rms(2)],
            max_yaw,
            overshoot_pct,
            settling_s,
        })
    }
}

/// Overshoot (% of the climb from the first sample to `target`) and the time after which
/// z stays within `band` × climb of the target.
pub fn climb_response(t: &[f64], z: &[f64], target: f64, band: f64) -> (f64, f64) {
    let climb = target - z[0];
    if climb.abs() < 1e-12 {
        return (0.0, 0.0);
    }
    let beyond = z
        .iter()
        .map(|v| (v - target) * climb.signum())
        .fold(f64::MIN, f64::max);
    let overshoot = (beyond / climb.abs() * 100.0).max(0.0);
    let settling = match z
        .iter()
        .rposition(|v| (v - target).abs() > band * climb.abs())
    {
        None => t[0],
        Some(k) if k + 1 < t.len() => t[k + 1],
        Some(_) => f64::INFINITY,
    };
    (overshoot, settling)
}

fn fmt(v: f64) -> String {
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
    let header = [
        "metric".to_string(),
        "seed Table 3".to_string(),
        label.to_string(),
    ];
    let mut body: Vec<[String; 3]> = vec![header];
    body.extend(
        rows.iter()
            .map(|(n, s, o)| [n.to_string(), fmt(*s), fmt(*o)]),
    );
    let w: Vec<usize> = (0..3)
        .map(|i| body.iter().map(|r| r[i].len()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for (k, r) in body.iter().enumerate() {
        out += &format!(
            "| {:<a$} | {:<b$} | {:<c$} |\n",
            r[0],
            r[1],
            r[2],
            a = w[0],
            b = w[1],
            c = w[2]
        );
        if k == 0 {
            out += &format!(
                "|{}|{}|{}|\n",
                "-".repeat(w[0] + 2),
                "-".repeat(w[1] + 2),
                "-".repeat(w[2] + 2)
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let (overshoot, settling) = climb_response(&t, &z, 1.0, 0.02);
        assert!((overshoot - 10.0).abs() < 1e-9);
        // |z − 1| ≤ 0.02 once 1.1 − 0.05 (t − 1) ≤ 1.02, i.e. from t = 2.6 on.
        assert!((settling - 2.7).abs() < 1e-9, "{settling}");
    }

    #[test]
    fn rms_over_the_window() {
        let mut trace = Trace::default();
        for k in 0..=1000 {
            let t = k as f64 * 0.01;
            trace.time.push(t);
            for i in 0..4 {
                trace.reference[i].push(1.0);
                trace.actual[i].push(if i == 0 {
                    1.0 + 0.1 * (t * 7.0).sin().signum()
                } else {
                    1.0
                });
            }
        }
        let m = trace.metrics().unwrap();
        assert!((m.rms[0] - 0.1).abs() < 1e-9, "{:?}", m.rms);
        assert_eq!(m.rms[1], 0.0);
    }
}
