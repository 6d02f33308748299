//! A results CSV (from `quadfmu run`, fmpy, or any tool) as the columns the viewer plays.

use std::path::Path;

use anyhow::{Result, anyhow};

/// The most rows sent to the page: enough for 60 fps replay of a 10-minute run.
pub const MAX_ROWS: usize = 50_000;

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

/// Reads `path`: `time`, the pose (required), rotor speeds and reference (when present),
/// thinned evenly to at most MAX_ROWS rows (first and last kept).
pub fn load(path: &Path) -> Result<Vec<(String, Vec<f64>)>> {
    if matches!(
        path.extension().and_then(|e| e.to_str()),
        Some("parquet" | "pq")
    ) {
        return Err(anyhow!(
            "{}: the viewer replays CSV result files; write one with quadfmu run --out run.csv",
            path.display()
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|h| h.trim().trim_matches('"'))
        .collect();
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

    let rows: Vec<&str> = lines.filter(|l| !l.trim().is_empty()).collect();
    let stride = rows.len().div_ceil(MAX_ROWS).max(1);
    let mut columns: Vec<(String, Vec<f64>)> = wanted
        .iter()
        .map(|(n, _)| (n.clone(), Vec::new()))
        .collect();
    for (k, row) in rows.iter().enumerate() {
        if k % stride != 0 && k + 1 != rows.len() {
            continue;
        }
        let fields: Vec<&str> = row.split(',').collect();
        for ((_, c), (_, values)) in wanted.iter().zip(columns.iter_mut()) {
            let v = fields
                .get(*c)
                .and_then(|f| f.trim().parse::<f64>().ok())
                .ok_or_else(|| {
                    anyhow!(
                        "{}: line {}: column {} is not a number",
                        path.display(),
                        k + 2,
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
