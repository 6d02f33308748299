//! `quadfmu propeller`: a propeller file's performance by blade-element momentum theory
//! (the `propulsion` library): C_T, C_P and efficiency against advance ratio at a rotor
//! speed, as propeller tables list them, and the hover `kb`, `kd` the plant's ideal rotor
//! map would need to match it.

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::{Context, anyhow};
use propulsion::Propeller;

use crate::{Failure, Outcome, PropellerArgs, say};

pub fn command(args: PropellerArgs) -> Outcome {
    let prop = Propeller::load(&args.file).map_err(|e| Failure::usage(anyhow!(e)))?;
    if !(args.rpm.is_finite() && args.rpm > 0.0) {
        return Err(Failure::usage(anyhow!(
            "--rpm {}: it must be > 0",
            args.rpm
        )));
    }
    if !(args.rho.is_finite() && args.rho > 0.0) {
        return Err(Failure::usage(anyhow!(
            "--rho {}: it must be > 0",
            args.rho
        )));
    }
    if args.annuli == 0 {
        return Err(Failure::usage(anyhow!(
            "--annuli 0: the sums need at least one"
        )));
    }
    let ratios = advance_ratios(&args.advance_ratio).map_err(|e| Failure::usage(anyhow!(e)))?;
    let omega = args.rpm * std::f64::consts::PI / 30.0;
    let (kb, kd) = prop
        .hover_coefficients_in(omega, args.rho, args.annuli)
        .map_err(|e| anyhow!(e))?;
    say!(
        "{} ({} blades, D = {:.4} m)",
        prop.name,
        prop.blades,
        prop.diameter()
    );
    say!("source: {}", prop.source);
    say!(
        "hover at {} rpm, rho = {} kg/m^3: kb = {kb:.4e} N/(rad/s)^2, kd = {kd:.4e} N m/(rad/s)^2",
        args.rpm,
        args.rho
    );
    let mut csv = String::from("J,CT,CP,eta,thrust_N,torque_Nm,power_W\n");
    say!(
        "{:>6} {:>9} {:>9} {:>7} {:>9} {:>9} {:>8}",
        "J",
        "CT",
        "CP",
        "eta",
        "T [N]",
        "Q [N m]",
        "P [W]"
    );
    for j in ratios {
        let (ct, cp) = prop
            .coefficients_in(args.rpm, j, args.rho, args.annuli)
            .map_err(|e| anyhow!(e))
            .with_context(|| format!("at J = {j}"))?;
        let n = args.rpm / 60.0;
        let d = prop.diameter();
        let (t, p) = (
            ct * args.rho * n * n * d.powi(4),
            cp * args.rho * n.powi(3) * d.powi(5),
        );
        let q = p / omega;
        let eta = if cp > 0.0 { j * ct / cp } else { f64::NAN };
        say!("{j:>6.3} {ct:>9.5} {cp:>9.5} {eta:>7.3} {t:>9.4} {q:>9.5} {p:>8.2}");
        let _ = writeln!(csv, "{j:?},{ct:?},{cp:?},{eta:?},{t:?},{q:?},{p:?}");
    }
    if let Some(out) = &args.csv {
        std::fs::write(out, csv).with_context(|| format!("cannot write {}", out.display()))?;
        say!("wrote {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `START:STOP:STEP` (inclusive, as far as STEP reaches) or a comma list.
fn advance_ratios(text: &str) -> Result<Vec<f64>, String> {
    let number = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("--advance-ratio {text}: {s:?} is not a number"))
    };
    let values: Vec<f64> = if let [a, b, h] = text.split(':').collect::<Vec<_>>()[..] {
        let (a, b, h) = (number(a)?, number(b)?, number(h)?);
        if h <= 0.0 || b < a {
            return Err(format!(
                "--advance-ratio {text}: need START <= STOP and STEP > 0"
            ));
        }
        let n = ((b - a) / h + 1e-9).floor() as usize;
        (0..=n).map(|k| a + k as f64 * h).collect()
    } else {
        text.split(',').map(number).collect::<Result<_, _>>()?
    };
    if values.iter().any(|&j| j < 0.0) {
        return Err(format!("--advance-ratio {text}: advance ratios are >= 0"));
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advance_ratios_read_as_ranges_or_lists() {
        assert_eq!(advance_ratios("0:0.2:0.1").unwrap().len(), 3);
        assert_eq!(advance_ratios("0.1, 0.3").unwrap(), vec![0.1, 0.3]);
        assert!(advance_ratios("0:1:0").is_err());
        assert!(advance_ratios("x").unwrap_err().contains("not a number"));
    }
}
