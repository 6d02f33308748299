//! What `quadfmu run` reports of a flight beside the tracking metrics, as `quadfmu
//! compare` does: the peak tilt and the time a rotor command spent at a limit; and the
//! metrics written as JSON and CSV beside the results.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use cosim::{Observer, Simulation};

/// The peak tilt of the vehicle (`phi`, `theta`) and the time with a rotor command
/// (`omega_cmd[1..4]`) at 0 or at its FMU's `omega_max`, over the whole run.
pub struct Rotors {
    attitude: [usize; 2],
    commands: Option<[usize; 4]>,
    omega_max: f64,
    last: Option<(f64, bool)>,
    /// Largest angle of the thrust axis from the vertical (rad).
    pub max_tilt: f64,
    /// Time with a command at a limit (s); `None` without rotor commands.
    pub saturated: Option<f64>,
}

/// The columns of `names` on the component `preferred` when it has them all, else on the
/// first that does.
fn columns<const N: usize>(
    sim: &Simulation,
    preferred: &str,
    names: [&str; N],
) -> Option<(usize, [usize; N])> {
    let on = |s: usize| -> Option<[usize; N]> {
        let name = &sim.slaves[s].name;
        let cols: Option<Vec<usize>> = names
            .iter()
            .map(|n| sim.column(&format!("{name}.{n}")))
            .collect();
        cols?.try_into().ok()
    };
    sim.slave_index(preferred)
        .and_then(|s| Some((s, on(s)?)))
        .or_else(|| {
            let (s, _) = sim.columns_of(&names)?;
            Some((s, on(s)?))
        })
}

impl Rotors {
    /// For a system with a vehicle's attitude (`plant` first); `None` without one. Reads
    /// `omega_max` from the FMU with the commands (`controller` first) after
    /// initialization.
    pub fn of(sim: &mut Simulation) -> Result<Option<Self>> {
        let Some((_, attitude)) = columns(sim, "plant", ["phi", "theta"]) else {
            return Ok(None);
        };
        let names = [
            "omega_cmd[1]",
            "omega_cmd[2]",
            "omega_cmd[3]",
            "omega_cmd[4]",
        ];
        let found = columns(sim, "controller", names);
        let mut omega_max = f64::INFINITY;
        if let Some((s, _)) = found {
            let slave = &mut sim.slaves[s];
            if let Some(vr) = slave.variable("omega_max").map(|v| v.value_reference) {
                let mut value = [0.0];
                slave.get_real(&[vr], &mut value)?;
                omega_max = value[0];
            }
        }
        Ok(Some(Rotors {
            attitude,
            commands: found.map(|(_, c)| c),
            omega_max,
            last: None,
            max_tilt: 0.0,
            saturated: found.map(|_| 0.0),
        }))
    }
}

impl Observer for Rotors {
    fn observe(&mut self, t: f64, row: &[f64]) -> Result<()> {
        let [phi, theta] = self.attitude.map(|i| row[i]);
        self.max_tilt = self
            .max_tilt
            .max((phi.cos() * theta.cos()).clamp(-1.0, 1.0).acos());
        if let Some(c) = self.commands {
            // A command holds over the step that follows its point.
            if let (Some((t0, true)), Some(s)) = (self.last, self.saturated.as_mut()) {
                *s += t - t0;
            }
            let limit = c
                .iter()
                .any(|&i| row[i] <= 0.0 || row[i] >= self.omega_max * (1.0 - 1e-12));
            self.last = Some((t, limit));
        }
        Ok(())
    }
}

/// The metrics of one vehicle (the pose's component) as they are written.
pub struct Written<'a> {
    pub vehicle: &'a str,
    pub metrics: &'a metrics::Metrics,
    pub rotors: Option<&'a Rotors>,
}

/// `NAME.metrics.json` and `NAME.metrics.csv` for results `NAME.csv` (or `.parquet`).
pub fn metrics_files(results: &Path) -> [PathBuf; 2] {
    [
        results.with_extension("metrics.json"),
        results.with_extension("metrics.csv"),
    ]
}

const COLUMNS: &str =
    "vehicle,rms_x,rms_y,rms_z,max_yaw,overshoot_pct,settling_s,max_tilt_deg,saturated_s";

/// Writes the metrics of every vehicle: JSON (a settling time of never is `null`, a
/// missing figure absent) and CSV (`inf`, empty), in the printed table's units.
pub fn write_metrics(results: &Path, system: &str, rows: &[Written]) -> Result<[PathBuf; 2]> {
    let [json_path, csv_path] = metrics_files(results);
    let mut csv = format!("{COLUMNS}\n");
    let mut vehicles = Vec::new();
    for r in rows {
        let m = r.metrics;
        let tilt = r.rotors.map(|x| x.max_tilt.to_degrees());
        let saturated = r.rotors.and_then(|x| x.saturated);
        let text = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
        let values = m.values().map(|v| v.to_string()).join(",");
        let _ = writeln!(
            csv,
            "{},{values},{},{}",
            r.vehicle,
            text(tilt),
            text(saturated)
        );
        let mut v = serde_json::json!({
            "vehicle": r.vehicle,
            "rms_x": m.rms[0],
            "rms_y": m.rms[1],
            "rms_z": m.rms[2],
            "max_yaw": m.max_yaw,
            "overshoot_pct": m.overshoot_pct,
            "settling_s": m.settling_s.is_finite().then_some(m.settling_s),
        });
        if let Some(t) = tilt {
            v["max_tilt_deg"] = t.into();
        }
        if let Some(s) = saturated {
            v["saturated_s"] = s.into();
        }
        vehicles.push(v);
    }
    let json = serde_json::json!({
        "system": system,
        "units": {
            "rms_x": "m", "rms_y": "m", "rms_z": "m", "max_yaw": "rad", "overshoot_pct": "%",
            "settling_s": "s (null: never settled)", "max_tilt_deg": "deg", "saturated_s": "s",
        },
        "vehicles": vehicles,
    });
    let text = serde_json::to_string_pretty(&json).context("metrics JSON")?;
    std::fs::write(&json_path, text + "\n").with_context(|| json_path.display().to_string())?;
    std::fs::write(&csv_path, csv).with_context(|| csv_path.display().to_string())?;
    Ok([json_path, csv_path])
}
