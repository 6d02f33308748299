//! A results CSV (from `quadfmu run`, fmpy, or any tool) as the columns the viewer plays.

use std::path::Path;

use anyhow::{Result, anyhow};

/// The most rows sent to the page: enough for 60 fps replay of a 10-minute run.
pub const MAX_ROWS: usize = 50_000;
/// The most values sent (rows × columns): systems of many vehicles are thinned further.
pub const MAX_VALUES: usize = 2_000_000;

/// A vehicle's columns, sent as `v<i>.<name>` for the i-th vehicle (0-based).
const VEHICLE: [&str; 6] = REQUIRED;
const VEHICLE_REFERENCE: [&str; 3] = ["x_ref", "y_ref", "z_ref"];
/// What an Avoidance filter does to the reference: it passes the positions on and corrects
/// the acceleration (docs/avoidance.md); sent as `v<i>.correction_x`, …, `v<i>.avoiding`.
const AVOIDED: [&str; 4] = ["correction_x", "correction_y", "correction_z", "avoiding"];
/// A World's per-slot outputs sent as `v<i>.<name>`; its rays `ray_j_k` as `v<i>.ray<j>`.
const WORLD: [&str; 3] = ["collision", "clearance", "crashed"];
/// The rays in use without a World file to say: ArduPilot's six, the World's default.
pub const DEFAULT_RAYS: usize = 6;

const REQUIRED: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];
const OPTIONAL: [(&str, &str); 8] = [
    ("omega1", "omega[1]"),
    ("omega2", "omega[2]"),
    ("omega3", "omega[3]"),
    ("omega4", "omega[4]"),
    ("x_ref", "x_ref"),
    ("y_ref", "y_ref"),
    ("z_ref", "z_ref"),
    ("psi_ref", "psi_ref"),
];

/// The propulsion model's outputs (docs/viewer.md): each rotor's thrust and the battery,
/// sent under the page's names; the detailed vehicle's in a system of several.
const PROPULSION: [(&str, &str); 8] = [
    ("thrust1", "thrust[1]"),
    ("thrust2", "thrust[2]"),
    ("thrust3", "thrust[3]"),
    ("thrust4", "thrust[4]"),
    ("battery_voltage", "battery_voltage"),
    ("battery_current", "battery_current"),
    ("battery_soc", "battery_soc"),
    ("battery_power", "battery_power"),
];

/// An estimate's pose (an Ekf beside the plant), sent as `est_<name>`, and the wind at the
/// vehicle (`wind_x`, … of any instance).
const ESTIMATED: [&str; 6] = REQUIRED;
const WIND: [&str; 3] = ["wind_x", "wind_y", "wind_z"];

/// The column named `name`, `plant.<name>`, or else `<instance>.<name>` of the first
/// instance that has it.
fn find(header: &[&str], name: &str) -> Option<usize> {
    let plant = format!("plant.{name}");
    header
        .iter()
        .position(|h| *h == name)
        .or_else(|| header.iter().position(|h| *h == plant))
        .or_else(|| {
            let suffix = format!(".{name}");
            header.iter().position(|h| h.ends_with(&suffix))
        })
}

/// The columns of an instance other than the one the pose came from that has a whole pose
/// of its own and no rotor speeds: a state estimate flown beside the truth (another
/// vehicle of a formation has rotors).
fn estimate(header: &[&str], pose: &[Option<usize>]) -> Option<Vec<usize>> {
    let truth: Option<&str> = pose
        .first()
        .copied()
        .flatten()
        .and_then(|c| header[c].rsplit_once('.'))
        .map(|(instance, _)| instance);
    let instances: Vec<&str> = header
        .iter()
        .filter_map(|h| h.rsplit_once('.').map(|(i, _)| i))
        .filter(|i| Some(*i) != truth)
        .collect();
    instances.iter().find_map(|instance| {
        let rotors = format!("{instance}.omega[1]");
        if header.contains(&rotors.as_str()) {
            return None;
        }
        ESTIMATED
            .iter()
            .map(|n| {
                let full = format!("{instance}.{n}");
                header.iter().position(|h| *h == full)
            })
            .collect::<Option<Vec<usize>>>()
    })
}

/// The vehicles of a system of several: every instance with a whole pose and rotor
/// speeds, in the order of the columns; none when there is only one.
fn vehicles(header: &[&str]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for h in header {
        let Some((instance, "x")) = h.rsplit_once('.') else {
            continue;
        };
        let has = |n: &str| header.contains(&format!("{instance}.{n}").as_str());
        if REQUIRED.iter().all(|n| has(n)) && has("omega[1]") && !out.iter().any(|o| o == instance)
        {
            out.push(instance.to_string());
        }
    }
    if out.len() < 2 { Vec::new() } else { out }
}

/// The number after the last `_` of an instance name (`plant_3`: 3).
fn number(instance: &str) -> Option<&str> {
    instance
        .rsplit_once('_')
        .map(|(_, k)| k)
        .filter(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
}

/// Whether `instance` is an Avoidance filter (it says when it is `avoiding`).
fn is_avoidance(header: &[&str], instance: &str) -> bool {
    header.contains(&format!("{instance}.avoiding").as_str())
}

/// The columns `names` of the first instance numbered `k` that `accept`s, in the order
/// of the columns.
fn numbered(
    header: &[&str],
    k: &str,
    names: &[&str],
    accept: impl Fn(&str) -> bool,
) -> Option<Vec<usize>> {
    header.iter().find_map(|h| {
        let (instance, _) = h.rsplit_once('.')?;
        if number(instance) != Some(k) || !accept(instance) {
            return None;
        }
        names
            .iter()
            .map(|n| {
                let full = format!("{instance}.{n}");
                header.iter().position(|h| *h == full)
            })
            .collect()
    })
}

/// Vehicle k's own reference: `x_ref, y_ref, z_ref` of its trajectory (an instance
/// numbered k), not the Avoidance's pass-through of it.
fn numbered_reference(header: &[&str], k: &str) -> Option<Vec<usize>> {
    numbered(header, k, &VEHICLE_REFERENCE, |i| !is_avoidance(header, i))
}

/// Vehicle k's Avoidance filter's acceleration correction and `avoiding` flag.
fn avoidance_of(header: &[&str], k: &str) -> Option<Vec<usize>> {
    numbered(header, k, &AVOIDED, |i| is_avoidance(header, i))
}

/// The reference a shared component (a Swarm) gives the vehicle in `slot`:
/// `x_ref_<slot>`, … of one instance.
fn shared_reference(header: &[&str], slot: &str) -> Option<Vec<usize>> {
    header.iter().find_map(|h| {
        let instance = h.strip_suffix(&format!(".x_ref_{slot}"))?;
        VEHICLE_REFERENCE
            .iter()
            .map(|n| {
                let full = format!("{instance}.{n}_{slot}");
                header.iter().position(|h| *h == full)
            })
            .collect()
    })
}

/// A replay: the columns the page plays, and the vehicles among them (`v<i>.*`).
pub struct Replay {
    pub columns: Vec<(String, Vec<f64>)>,
    pub vehicles: Vec<String>,
}

/// Reads `path`: `time`, the pose (required), rotor speeds, reference, rotor thrusts and
/// battery (when present),
/// the estimate and the wind (when there are), thinned evenly (first and last row kept) to
/// at most MAX_ROWS rows and MAX_VALUES values; and every vehicle of a system of several as `v<i>.x`,
/// … (pose; its reference: the trajectory's with its number, or a shared component's
/// `x_ref_<slot>`; its Avoidance's acceleration correction; its World collision and crash flags,
/// clearance and its first `rays` rays: the slot `slots` gives it, else its number). The detailed vehicle's
/// reference is the first vehicle's when it has one.
pub fn load_all(path: &Path, slots: &[(usize, String)], rays: usize) -> Result<Replay> {
    let (header, text) = read(path)?;
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut wanted = wanted(path, &header)?;
    let vehicles = vehicles(&header);
    let exact = |name: String| header.iter().position(|h| *h == name);
    let ending = |name: String| {
        let suffix = format!(".{name}");
        header.iter().position(|h| h.ends_with(&suffix))
    };
    if let Some(first) = vehicles.first() {
        // The pose shown in detail is the first vehicle's, and so are its thrusts and battery.
        for (n, c) in wanted.iter_mut() {
            if let Some(col) = VEHICLE
                .contains(&n.as_str())
                .then(|| exact(format!("{first}.{n}")))
                .flatten()
            {
                *c = col;
            }
            if let Some(col) = PROPULSION
                .iter()
                .find(|(key, _)| key == n)
                .and_then(|(_, name)| exact(format!("{first}.{name}")))
            {
                *c = col;
            }
        }
    }
    for (i, v) in vehicles.iter().enumerate() {
        for n in VEHICLE {
            wanted.push((format!("v{i}.{n}"), exact(format!("{v}.{n}")).unwrap_or(0)));
        }
        let k = number(v);
        let slot = slots
            .iter()
            .find(|(_, name)| name == v)
            .map(|(s, _)| s.to_string())
            .or(k.map(str::to_string));
        let send = |wanted: &mut Vec<(String, usize)>, names: &[&str], cols: Vec<usize>| {
            wanted.extend(
                names
                    .iter()
                    .zip(cols)
                    .map(|(n, c)| (format!("v{i}.{n}"), c)),
            );
        };
        let avoidance = k.and_then(|k| avoidance_of(&header, k));
        let reference = k
            .and_then(|k| numbered_reference(&header, k))
            .or_else(|| slot.as_deref().and_then(|s| shared_reference(&header, s)));
        if let Some(cols) = reference {
            send(&mut wanted, &VEHICLE_REFERENCE, cols);
        }
        if let Some(cols) = avoidance {
            send(&mut wanted, &AVOIDED, cols);
        }
        if let Some(slot) = slot {
            for n in WORLD {
                if let Some(c) = ending(format!("{n}_{slot}")) {
                    wanted.push((format!("v{i}.{n}"), c));
                }
            }
            // Only the rays in use: the others always read the maximum range.
            for j in 1..=rays {
                if let Some(c) = ending(format!("ray_{j}_{slot}")) {
                    wanted.push((format!("v{i}.ray{j}"), c));
                }
            }
        }
    }
    // The plots' reference is the detailed (first) vehicle's, wherever it comes from.
    for n in VEHICLE_REFERENCE {
        let Some(c) = wanted
            .iter()
            .find(|(w, _)| *w == format!("v0.{n}"))
            .map(|w| w.1)
        else {
            continue;
        };
        match wanted.iter_mut().find(|(w, _)| w == n) {
            Some(w) => w.1 = c,
            None => wanted.push((n.to_string(), c)),
        }
    }
    let max_rows = (MAX_VALUES / wanted.len().max(1)).clamp(1000, MAX_ROWS);
    let columns = take(path, &header, &text, &wanted, max_rows)?;
    Ok(Replay { columns, vehicles })
}

/// The header and the text of a CSV results file.
fn read(path: &Path) -> Result<(Vec<String>, Vec<u8>)> {
    if matches!(
        path.extension().and_then(|e| e.to_str()),
        Some("parquet" | "pq")
    ) {
        return Err(anyhow!(
            "{}: the viewer replays CSV result files; write one with quadfmu run --out run.csv",
            path.display()
        ));
    }
    let text = std::fs::read(path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let mut first = csv::StringRecord::new();
    reader(&text)
        .read_record(&mut first)
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    // A name quoted after a space (`a, "b"`) is not a quoted field to CSV: drop its quotes.
    let header = first
        .iter()
        .map(|h| h.trim_matches('"').to_string())
        .collect();
    Ok((header, text))
}

/// A reader of a results file: RFC 4180 (fmpy quotes its header, quadfmu does not),
/// fields trimmed; a short row is named by its missing column (in `take`), not refused.
fn reader(text: &[u8]) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text)
}

/// The data rows of `text`, after its header: a line of blanks is none (an empty line is
/// none to the reader already).
fn rows<'a>(path: &'a Path, text: &'a [u8]) -> impl Iterator<Item = Result<csv::ByteRecord>> {
    reader(text)
        .into_byte_records()
        .skip(1)
        .filter(|r| !r.as_ref().is_ok_and(|r| r.len() == 1 && r[0].is_empty()))
        .map(move |r| r.map_err(|e| anyhow!("{}: {e}", path.display())))
}

/// The line of `text` on which `record` starts (from 1).
fn line(text: &[u8], record: &csv::ByteRecord) -> usize {
    let start = record.position().map_or(0, |p| p.byte() as usize);
    // The reader's position is where it began to read: before the empty lines it skipped.
    let start = start
        + text[start..]
            .iter()
            .take_while(|b| matches!(b, b'\r' | b'\n'))
            .count();
    1 + text[..start].iter().filter(|&&b| b == b'\n').count()
}

/// The columns the page plays: (name sent, column in the file).
fn wanted(path: &Path, header: &[&str]) -> Result<Vec<(String, usize)>> {
    let header = header.to_vec();
    let time = find(&header, "time");
    let required: Vec<Option<usize>> = REQUIRED.iter().map(|n| find(&header, n)).collect();
    let missing: Vec<&str> = std::iter::once(("time", time))
        .chain(REQUIRED.iter().copied().zip(required.iter().copied()))
        .filter(|(_, c)| c.is_none())
        .map(|(n, _)| n)
        .collect();
    if !missing.is_empty() {
        return Err(anyhow!(
            "{}: the viewer needs the columns time, x, y, z, phi, theta, psi (or instance.x …); missing: {}",
            path.display(),
            missing.join(", ")
        ));
    }
    let mut wanted: Vec<(String, usize)> = vec![("time".into(), time.unwrap_or(0))];
    wanted.extend(
        REQUIRED
            .iter()
            .zip(&required)
            .map(|(n, c)| (n.to_string(), c.unwrap_or(0))),
    );
    wanted.extend(
        OPTIONAL
            .iter()
            .chain(&PROPULSION)
            .filter_map(|(key, name)| find(&header, name).map(|c| (key.to_string(), c))),
    );
    if let Some(columns) = estimate(&header, &required) {
        wanted.extend(
            ESTIMATED
                .iter()
                .zip(columns)
                .map(|(n, c)| (format!("est_{n}"), c)),
        );
    }
    let wind: Option<Vec<usize>> = WIND.iter().map(|n| find(&header, n)).collect();
    if let Some(columns) = wind {
        wanted.extend(WIND.iter().zip(columns).map(|(n, c)| (n.to_string(), c)));
    }
    Ok(wanted)
}

/// The `wanted` columns of the rows of `text`, thinned evenly to at most `max_rows` (first
/// and last kept). Two passes over the text, the first to count the rows: only the rows
/// kept are held, and only they need to be numbers.
fn take(
    path: &Path,
    header: &[&str],
    text: &[u8],
    wanted: &[(String, usize)],
    max_rows: usize,
) -> Result<Vec<(String, Vec<f64>)>> {
    let mut count: usize = 0;
    for row in rows(path, text) {
        row?;
        count += 1;
    }
    let stride = count.div_ceil(max_rows).max(1);
    let mut columns: Vec<(String, Vec<f64>)> = wanted
        .iter()
        .map(|(n, _)| (n.clone(), Vec::new()))
        .collect();
    for (k, row) in rows(path, text).enumerate() {
        if k % stride != 0 && k + 1 != count {
            continue;
        }
        let row = row?;
        for ((_, c), (_, values)) in wanted.iter().zip(columns.iter_mut()) {
            let v = row
                .get(*c)
                .and_then(|f| std::str::from_utf8(f).ok())
                .and_then(|f| f.parse::<f64>().ok())
                .ok_or_else(|| {
                    anyhow!(
                        "{}: line {}: column {} is not a number",
                        path.display(),
                        line(text, &row),
                        header[*c]
                    )
                })?;
            values.push(v);
        }
    }
    if columns[0].1.is_empty() {
        return Err(anyhow!("{}: no data rows", path.display()));
    }
    Ok(columns)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(path: &Path) -> Result<Vec<(String, Vec<f64>)>> {
        Ok(load_all(path, &[], DEFAULT_RAYS)?.columns)
    }

    fn write(text: &str) -> tempfile::NamedTempFile {
        let f = tempfile::NamedTempFile::new().unwrap();
        std::fs::write(f.path(), text).unwrap();
        f
    }

    #[test]
    fn reads_instance_prefixed_columns() {
        let f = write(
            "time,plant.x,plant.y,plant.z,plant.phi,plant.theta,plant.psi,plant.omega[1],trajectory.x_ref\n0,1,2,3,0,0,0,400,1\n0.5,1.5,2,3,0,0,0,410,0.9\n",
        );
        let cols = load(f.path()).unwrap();
        let get = |n: &str| &cols.iter().find(|(k, _)| k == n).unwrap().1;
        assert_eq!(get("x"), &vec![1.0, 1.5]);
        assert_eq!(get("omega1"), &vec![400.0, 410.0]);
        assert_eq!(get("x_ref"), &vec![1.0, 0.9]);
        assert!(!cols.iter().any(|(k, _)| k == "y_ref"));
    }

    /// The propulsion model's thrusts and battery, under the page's names; none of them
    /// for results without them.
    #[test]
    fn sends_thrust_and_battery_when_the_plant_has_them() {
        let f = write(
            "time,plant.x,plant.y,plant.z,plant.phi,plant.theta,plant.psi,plant.omega[1],\
             plant.thrust[1],plant.thrust[2],plant.thrust[3],plant.thrust[4],\
             plant.battery_voltage,plant.battery_current,plant.battery_soc,plant.battery_power\n\
             0,0,0,0,0,0,0,400,2.9,3.0,3.1,3.2,16.8,10.5,0.99,176.4\n",
        );
        let cols = load(f.path()).unwrap();
        let get = |n: &str| cols.iter().find(|(k, _)| k == n).map(|(_, v)| v[0]);
        assert_eq!(get("thrust1"), Some(2.9));
        assert_eq!(get("thrust4"), Some(3.2));
        assert_eq!(get("battery_voltage"), Some(16.8));
        assert_eq!(get("battery_current"), Some(10.5));
        assert_eq!(get("battery_soc"), Some(0.99));
        assert_eq!(get("battery_power"), Some(176.4));
        // Bare names (another tool's CSV) too.
        let f = write("time,x,y,z,phi,theta,psi,thrust[2],battery_soc\n0,0,0,0,0,0,0,1.5,0.5\n");
        let cols = load(f.path()).unwrap();
        let get = |n: &str| cols.iter().find(|(k, _)| k == n).map(|(_, v)| v[0]);
        assert_eq!(get("thrust2"), Some(1.5));
        assert_eq!(get("battery_soc"), Some(0.5));
        // Without them: exactly the columns sent before.
        let f = write("time,x,y,z,phi,theta,psi,omega[1]\n0,0,0,0,0,0,0,400\n");
        let names: Vec<String> = load(f.path())
            .unwrap()
            .into_iter()
            .map(|(k, _)| k)
            .collect();
        assert_eq!(
            names,
            ["time", "x", "y", "z", "phi", "theta", "psi", "omega1"]
        );
        // A system of several: the detailed (first) vehicle's, wherever its columns are.
        let mut header = vec!["time".to_string()];
        let mut row = vec!["0".to_string()];
        for k in [2, 1] {
            for n in [
                "x",
                "y",
                "z",
                "phi",
                "theta",
                "psi",
                "omega[1]",
                "thrust[1]",
                "battery_voltage",
            ] {
                header.push(format!("plant_{k}.{n}"));
                row.push(format!("{k}"));
            }
        }
        let f = write(&format!("{}\n{}\n", header.join(","), row.join(",")));
        let r = load_all(f.path(), &[], DEFAULT_RAYS).unwrap();
        let get = |n: &str| r.columns.iter().find(|(k, _)| k == n).map(|(_, v)| v[0]);
        assert_eq!(r.vehicles[0], "plant_2");
        assert_eq!(get("x"), Some(2.0));
        assert_eq!(get("thrust1"), Some(2.0));
        assert_eq!(get("battery_voltage"), Some(2.0));
    }

    #[test]
    fn finds_the_estimate_and_the_wind_beside_the_plant() {
        let f = write(
            "time,controller.x,plant.x,plant.y,plant.z,plant.phi,plant.theta,plant.psi,wind.wind_x,wind.wind_y,wind.wind_z,\
             ekf.x,ekf.y,ekf.z,ekf.phi,ekf.theta,ekf.psi\n0,9,1,2,3,0.1,0.2,0.3,4,5,6,1.1,2.1,3.1,0.11,0.21,0.31\n",
        );
        let cols = load(f.path()).unwrap();
        let get = |n: &str| cols.iter().find(|(k, _)| k == n).map(|(_, v)| v[0]);
        // The plant's pose, not the first column that ends in .x.
        assert_eq!(get("x"), Some(1.0));
        assert_eq!(get("est_x"), Some(1.1));
        assert_eq!(get("est_psi"), Some(0.31));
        assert_eq!(get("wind_z"), Some(6.0));
        // Another vehicle (it has rotors) is not an estimate.
        let f = write(
            "time,plant_1.x,plant_1.y,plant_1.z,plant_1.phi,plant_1.theta,plant_1.psi,plant_1.omega[1],\
             plant_2.x,plant_2.y,plant_2.z,plant_2.phi,plant_2.theta,plant_2.psi,plant_2.omega[1]\n0,1,2,3,0,0,0,400,5,6,7,0,0,0,400\n",
        );
        let cols = load(f.path()).unwrap();
        assert!(!cols.iter().any(|(k, _)| k.starts_with("est_")));
        // Without an estimate or wind: neither is sent.
        let f = write("time,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n");
        let cols = load(f.path()).unwrap();
        assert!(
            !cols
                .iter()
                .any(|(k, _)| k.starts_with("est_") || k.starts_with("wind"))
        );
    }

    /// Each vehicle of a formation as `v<i>.*`, with its own reference and its World slot.
    #[test]
    fn a_formation_sends_every_vehicle() {
        let mut header = vec!["time".to_string()];
        let mut row = vec!["0".to_string()];
        for k in 1..=3 {
            header.extend(["x_ref", "y_ref", "z_ref"].map(|n| format!("trajectory_{k}.{n}")));
            row.extend(["10", "20", "30"].map(|v| format!("{v}{k}")));
            for n in ["x", "y", "z", "phi", "theta", "psi", "omega[1]"] {
                header.push(format!("plant_{k}.{n}"));
                row.push(format!("{k}"));
            }
            header.extend([
                format!("world.collision_{k}"),
                format!("world.clearance_{k}"),
            ]);
            row.extend([format!("{}", (k == 2) as i32), format!("0.{k}")]);
        }
        let f = write(&format!("{}\n{}\n", header.join(","), row.join(",")));
        let r = load_all(f.path(), &[], DEFAULT_RAYS).unwrap();
        let get = |n: &str| r.columns.iter().find(|(k, _)| k == n).map(|(_, v)| v[0]);
        assert_eq!(r.vehicles, ["plant_1", "plant_2", "plant_3"]);
        assert_eq!(get("v2.x"), Some(3.0));
        assert_eq!(get("v1.x_ref"), Some(102.0));
        assert_eq!(get("v1.collision"), Some(1.0));
        assert_eq!(get("v2.clearance"), Some(0.3));
        // The detailed pose is the first vehicle's.
        assert_eq!(get("x"), Some(1.0));
        // The World's own mapping wins over the numbers.
        let r = load_all(f.path(), &[(3, "plant_1".into())], DEFAULT_RAYS).unwrap();
        let get = |n: &str| r.columns.iter().find(|(k, _)| k == n).map(|(_, v)| v[0]);
        assert_eq!(get("v0.clearance"), Some(0.3));
        // One vehicle: no v-columns.
        let f = write("time,x,y,z,phi,theta,psi,omega[1]\n0,0,0,0,0,0,0,1\n");
        assert!(
            load_all(f.path(), &[], DEFAULT_RAYS)
                .unwrap()
                .vehicles
                .is_empty()
        );
    }

    /// The Avoidance's correction beside the trajectory's reference, the World's crash flag
    /// and rays per slot; a Swarm's `x_ref_k` as the reference of the vehicle in slot k.
    #[test]
    fn sends_avoidance_rays_crashes_and_shared_references() {
        let mut header = vec!["time".to_string()];
        let mut row = vec!["0".to_string()];
        for k in 1..=2 {
            for n in ["x", "y", "z", "phi", "theta", "psi", "omega[1]"] {
                header.push(format!("plant_{k}.{n}"));
                row.push(format!("{k}"));
            }
            // The Avoidance comes first (its x_ref 9 would be a pass-through): the
            // trajectory's reference is the one sent.
            let avoidance = [
                "x_ref",
                "y_ref",
                "z_ref",
                "correction_x",
                "correction_y",
                "correction_z",
                "avoiding",
            ];
            header.extend(avoidance.map(|n| format!("avoidance_{k}.{n}")));
            row.extend(["9", "9", "9", "0.5", "0.6", "0.7", "1"].map(String::from));
            header.extend(["x_ref", "y_ref", "z_ref"].map(|n| format!("trajectory_{k}.{n}")));
            row.extend(["1", "2", "3"].map(String::from));
            header.extend([
                format!("world.crashed_{k}"),
                format!("world.ray_1_{k}"),
                format!("world.ray_8_{k}"),
            ]);
            row.extend([format!("{}", k - 1), format!("{k}.5"), "10".into()]);
        }
        let f = write(&format!("{}\n{}\n", header.join(","), row.join(",")));
        let r = load_all(f.path(), &[], DEFAULT_RAYS).unwrap();
        let get = |n: &str| r.columns.iter().find(|(k, _)| k == n).map(|(_, v)| v[0]);
        assert_eq!(get("v0.x_ref"), Some(1.0));
        assert_eq!(get("v0.correction_x"), Some(0.5));
        assert_eq!(get("v1.correction_z"), Some(0.7));
        assert_eq!(get("v1.avoiding"), Some(1.0));
        assert_eq!(get("v0.crashed"), Some(0.0));
        assert_eq!(get("v1.crashed"), Some(1.0));
        assert_eq!(get("v1.ray1"), Some(2.5));
        assert_eq!(get("v1.ray2"), None);
        // Six rays in use (without a World file, ArduPilot's): ray 8 is not sent; with 8, it is.
        assert_eq!(get("v1.ray8"), None);
        let eight = load_all(f.path(), &[], 8).unwrap();
        assert!(
            eight
                .columns
                .iter()
                .any(|(k, v)| k == "v1.ray8" && v[0] == 10.0)
        );
        // The plots' reference is the first vehicle's original one.
        assert_eq!(get("x_ref"), Some(1.0));

        // A Swarm: no reference of a vehicle's own, one output per slot.
        let mut header = vec!["time".to_string()];
        let mut row = vec!["0".to_string()];
        for k in 1..=2 {
            for n in ["x", "y", "z", "phi", "theta", "psi", "omega[1]"] {
                header.push(format!("plant_{k}.{n}"));
                row.push("0".into());
            }
        }
        for k in 1..=2 {
            header.extend(["x_ref", "y_ref", "z_ref"].map(|n| format!("swarm.{n}_{k}")));
            row.extend(["1", "2", "3"].map(|v| format!("{v}{k}")));
        }
        let f = write(&format!("{}\n{}\n", header.join(","), row.join(",")));
        // The World's slots win over the numbers.
        let r = load_all(
            f.path(),
            &[(2, "plant_1".into()), (1, "plant_2".into())],
            DEFAULT_RAYS,
        )
        .unwrap();
        let get = |n: &str| r.columns.iter().find(|(k, _)| k == n).map(|(_, v)| v[0]);
        assert_eq!(get("v0.x_ref"), Some(12.0));
        assert_eq!(get("v1.z_ref"), Some(31.0));
        assert_eq!(get("y_ref"), Some(22.0));
        assert_eq!(get("v0.avoiding"), None);
    }

    /// RFC 4180: fmpy's quoted header, and a text column whose comma and quotes do not
    /// shift the columns after it.
    #[test]
    fn reads_quoted_fields() {
        let f = write(
            "\"note\",\"time\",\"x\",\"y\",\"z\",\"phi\",\"theta\",\"psi\"\n\
             \"a, \"\"b\"\"\",0, 1 ,2,3,0,0,0\n\n\"c\",0.5,1.5,2,3,0,0,0\n",
        );
        let cols = load(f.path()).unwrap();
        let get = |n: &str| &cols.iter().find(|(k, _)| k == n).unwrap().1;
        assert_eq!(get("time"), &vec![0.0, 0.5]);
        assert_eq!(get("x"), &vec![1.0, 1.5]);
    }

    #[test]
    fn names_the_file_and_line_of_a_bad_value() {
        let f = write("time,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n\n0.1,0,\"a,b\",0,0,0,0\n");
        let err = load(f.path()).unwrap_err().to_string();
        let expected = format!("{}: line 4: column y is not a number", f.path().display());
        assert_eq!(err, expected);
    }

    #[test]
    fn names_the_missing_columns() {
        let f = write("time,x,y,z\n0,0,0,0\n");
        let err = load(f.path()).unwrap_err().to_string();
        assert!(err.ends_with("missing: phi, theta, psi"), "{err}");
    }

    #[test]
    fn thins_long_runs() {
        let mut text = String::from("time,x,y,z,phi,theta,psi\n");
        for k in 0..(3 * MAX_ROWS + 7) {
            text += &format!("{k},0,0,0,0,0,0\n");
        }
        let cols = load(write(&text).path()).unwrap();
        assert!(cols[0].1.len() <= MAX_ROWS + 1);
        assert_eq!(*cols[0].1.last().unwrap(), (3 * MAX_ROWS + 6) as f64);
    }
}
