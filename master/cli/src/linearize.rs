//! `quadfmu linearize`: a thin layer over the `linearize` library.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, anyhow};
use model_description::read;

use crate::{LinearizeArgs, Outcome, say};

/// The hover of `--at hover`: airborne at z0 = 1 m, each rotor at √(m·g / (4·kb)) with the
/// FMU's own (or the given) m, g and kb; every other value the FMU's own (ideal motors
/// unless `--set motor_time_constant=…`).
fn hover(
    fmu: &std::path::Path,
    given: &[(String, String)],
) -> anyhow::Result<Vec<(String, String)>> {
    let md =
        read::parse(&read::text_of_fmu(fmu).map_err(|e| anyhow!(e))?).map_err(|e| anyhow!(e))?;
    let value = |name: &str| -> anyhow::Result<f64> {
        let text = given
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.clone())
            .or_else(|| {
                md.variables
                    .iter()
                    .find(|v| v.name == name)
                    .and_then(|v| v.start.clone())
            })
            .ok_or_else(|| {
                anyhow!("--at hover needs the parameter {name}, which the FMU does not have")
            })?;
        text.parse()
            .map_err(|_| anyhow!("{name} = {text}: not a number"))
    };
    let w = (value("m")? * value("g")? / (4.0 * value("kb")?)).sqrt();
    let mut out: Vec<(String, String)> = vec![("z0".into(), "1".into())];
    out.extend((1..=4).map(|i| (format!("omega_cmd[{i}]"), format!("{w:?}"))));
    Ok(out)
}

/// Equal eigenvalues grouped: "0 (x13), -50 (x4)".
fn grouped(values: &[(f64, f64)]) -> String {
    let mut groups: Vec<((f64, f64), usize)> = Vec::new();
    for &(re, im) in values {
        match groups.iter_mut().find(|((r, i), _)| {
            (r - re).abs() <= 1e-6 * re.abs().max(1.0) && (i - im).abs() <= 1e-6
        }) {
            Some((_, n)) => *n += 1,
            None => groups.push(((re, im), 1)),
        }
    }
    groups
        .iter()
        .map(|((re, im), n)| {
            let z = if *im == 0.0 {
                format!("{re:.6}")
            } else {
                format!("{re:.6}{im:+.6}i")
            };
            if *n > 1 { format!("{z} (x{n})") } else { z }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

pub fn command(args: LinearizeArgs) -> Outcome {
    let mut values: Vec<(String, String)> = Vec::new();
    for text in &args.set {
        let (name, value) = text
            .split_once('=')
            .ok_or_else(|| anyhow!("--set {text}: expected NAME=VALUE"))?;
        values.push((name.to_string(), value.to_string()));
    }
    if args.at.as_deref() == Some("hover") {
        let mut point = hover(&args.fmu, &values)?;
        point.extend(values);
        values = point;
    } else if let Some(other) = &args.at {
        return Err(anyhow!("--at {other}: the operating points are: hover").into());
    }
    // Names and values checked as `quadfmu run` checks them (exit 2, the names meant).
    let md = read::parse(&read::text_of_fmu(&args.fmu).map_err(|e| anyhow!(e))?)
        .map_err(|e| anyhow!(e))?;
    let stated: Vec<(String, String, String)> = values
        .iter()
        .map(|(n, v)| (String::new(), n.clone(), v.clone()))
        .collect();
    // Named after its model, as `quadfmu run` names an FMU run alone.
    sweep::check::start_values(&[(md.model_name.as_str(), &md)], &stated)
        .map_err(anyhow::Error::from)?;
    // The FMU's own words on a refusal (the library's instance is named "linearize").
    cosim::fmu_log::install(true);
    let lin = linearize::linearize(
        &args.fmu,
        &linearize::Point {
            values: values.clone(),
        },
    )
    .map_err(|e| anyhow!("{e:#}{}", cosim::fmu_log::last_error("linearize")))?;
    let shown: Vec<String> = values.iter().map(|(n, v)| format!("{n} = {v}")).collect();
    say!(
        "{}: linearized at {} ({} states, {} inputs, {} outputs; Jacobians by {})",
        args.fmu.display(),
        if shown.is_empty() {
            "its start values".to_string()
        } else {
            shown.join(", ")
        },
        lin.states.len(),
        lin.inputs.len(),
        lin.outputs.len(),
        lin.method
    );
    let moving = lin.dx0.iter().map(|v| v.abs()).fold(0.0, f64::max);
    say!("largest derivative at the point: {moving:.3e} (an equilibrium has 0)");
    say!("eigenvalues of A: {}", grouped(&lin.eigenvalues));
    say!(
        "controllability: rank {} of {} ([B, AB, ..., A^(n-1)B])",
        lin.controllable_rank,
        lin.states.len()
    );
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .fmu
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        PathBuf::from(format!("results/linearize_{stem}.json"))
    });
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    }
    std::fs::write(
        &out,
        serde_json::to_string_pretty(&lin).map_err(anyhow::Error::from)?,
    )
    .with_context(|| out.display().to_string())?;
    say!(
        "A, B, C, D with their row and column names: {}",
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}
