//! `quadfmu linearize`: the linear model ẋ = A·δx + B·δu, δy = C·δx + D·δu of a Model
//! Exchange FMU at an operating point, its eigenvalues and its controllability.
//!
//! The Jacobians are the FMU's own exact directional derivatives
//! (`fmi2GetDirectionalDerivative`, one seed per state and input) when its
//! `<ModelExchange>` provides them, else central differences of its
//! `fmi2GetDerivatives` and outputs with steps of 1e-6·max(1, |value|) — errors of order
//! 1e-10 relative for smooth equations.
//! The FMU is instantiated for Model Exchange with the `fmi` crate, initialized with the
//! values given, and left in Continuous-Time Mode at the start time.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, Instance, ModelExchange};
use fmi::{EventFlags, ME};
use model_description::Causality;
use model_description::read::{self, VarType};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The linear model and what it says.
#[derive(Debug, Clone, Serialize)]
pub struct Linearization {
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    /// Row-major: `a[i][j]` = ∂ẋᵢ/∂xⱼ.
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
    /// The operating point: states, inputs, and the derivatives there.
    pub x0: Vec<f64>,
    pub u0: Vec<f64>,
    pub dx0: Vec<f64>,
    /// Eigenvalues of A (re, im), by real part then imaginary part.
    pub eigenvalues: Vec<(f64, f64)>,
    /// Rank of [B, AB, …, Aⁿ⁻¹B] (singular values above 1e-9 of the largest).
    pub controllable_rank: usize,
    /// How the Jacobians were had: "directional derivatives" or "central differences".
    pub method: String,
}

/// What to linearize at: start values (`name`, value as text) set before initialization.
pub struct Point {
    pub values: Vec<(String, String)>,
}

struct Fmu {
    instance: Instance<ME>,
    states: usize,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    /// Value references of the states and of their derivatives, in state order.
    state_vrs: Vec<u32>,
    derivative_vrs: Vec<u32>,
}

impl Fmu {
    /// ∂(ẋ, y)/∂known by the FMU's exact directional derivative along that known. One
    /// unknown per call: rust-fmi 0.8 asserts that there are as many knowns as unknowns
    /// (it compares the knowns with the result's length where the seed's is meant).
    fn exact(&self, known: u32) -> Result<(DVector<f64>, DVector<f64>)> {
        let unknowns: Vec<u32> = self
            .derivative_vrs
            .iter()
            .chain(&self.outputs)
            .copied()
            .collect();
        let mut out = vec![0.0; unknowns.len()];
        for (slot, unknown) in out.iter_mut().zip(&unknowns) {
            self.instance
                .get_directional_derivative(
                    &[*unknown],
                    &[known],
                    &[1.0],
                    std::slice::from_mut(slot),
                )
                .map_err(|e| anyhow!("fmi2GetDirectionalDerivative failed: {e}"))?;
        }
        let (dx, y) = out.split_at(self.states);
        Ok((
            DVector::from_column_slice(dx),
            DVector::from_column_slice(y),
        ))
    }

    fn derivatives(&mut self, x: &[f64], u: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let ok = |r: std::result::Result<fmi::fmi2::Fmi2Res, fmi::fmi2::Fmi2Error>, what: &str| {
            r.map(|_| ()).map_err(|e| anyhow!("{what} failed: {e}"))
        };
        ok(
            self.instance.set_continuous_states(x),
            "fmi2SetContinuousStates",
        )?;
        ok(self.instance.set_real(&self.inputs, u), "fmi2SetReal")?;
        let mut dx = vec![0.0; self.states];
        ok(self.instance.get_derivatives(&mut dx), "fmi2GetDerivatives")?;
        let mut y = vec![0.0; self.outputs.len()];
        ok(self.instance.get_real(&self.outputs, &mut y), "fmi2GetReal")?;
        Ok((dx, y))
    }
}

/// ∂(ẋ, y)/∂v_j by central differences, v_j moved by ±1e-6·max(1, |v_j|).
fn central(
    v: &[f64],
    j: usize,
    mut at: impl FnMut(&[f64]) -> Result<(Vec<f64>, Vec<f64>)>,
) -> Result<(DVector<f64>, DVector<f64>)> {
    let h = 1e-6 * v[j].abs().max(1.0);
    let (mut up, mut down) = (v.to_vec(), v.to_vec());
    up[j] += h;
    down[j] -= h;
    let ((xu, yu), (xd, yd)) = (at(&up)?, at(&down)?);
    let slope =
        |u: Vec<f64>, d: Vec<f64>| (DVector::from_vec(u) - DVector::from_vec(d)) / (2.0 * h);
    Ok((slope(xu, xd), slope(yu, yd)))
}

/// Linearizes the Model Exchange FMU at `fmu` at the point `at`.
pub fn linearize(fmu: &Path, at: &Point) -> Result<Linearization> {
    let xml = read::text_of_fmu(fmu).map_err(|e| anyhow!(e))?;
    let md = read::parse(&xml).map_err(|e| anyhow!("{}: {e}", fmu.display()))?;
    if md.fmi_version != "2.0" {
        bail!(
            "{}: an FMI {} FMU; linearize takes FMI 2.0 Model Exchange FMUs (quadfmu's \
             target/fmu/ holds the FMI 2.0 twin of each target/fmu3/ FMU)",
            fmu.display(),
            md.fmi_version
        );
    }
    if md.model_exchange.is_none() {
        bail!(
            "{}: not a Model Exchange FMU (its modelDescription has no <ModelExchange>)",
            fmu.display()
        );
    }
    // The state vector is the order of the derivatives in the table.
    let order: Vec<String> = md
        .variables
        .iter()
        .filter_map(|v| v.derivative.map(|s| md.variables[s].name.clone()))
        .collect();
    if order.is_empty() {
        bail!(
            "{}: no continuous states to linearize (a sampled-data model steps at time events)",
            fmu.display()
        );
    }
    let real = |causality: Causality| -> Vec<(u32, String)> {
        md.variables
            .iter()
            .filter(|v| v.causality == causality && v.ty == VarType::Real)
            .map(|v| (v.value_reference, v.name.clone()))
            .collect()
    };
    let (inputs, outputs) = (real(Causality::Input), real(Causality::Output));
    let import: Fmi2Import =
        fmi::import::from_path(fmu).map_err(|e| anyhow!("{}: {e}", fmu.display()))?;
    let mut instance = import
        .instantiate_me("linearize", false, true)
        .map_err(|e| anyhow!("{}: fmi2Instantiate failed: {e}", fmu.display()))?;
    let check = |r: std::result::Result<fmi::fmi2::Fmi2Res, fmi::fmi2::Fmi2Error>,
                 what: &str|
     -> Result<()> { r.map(|_| ()).map_err(|e| anyhow!("{what} failed: {e}")) };
    check(
        instance.setup_experiment(None, 0.0, None),
        "fmi2SetupExperiment",
    )?;
    check(
        instance.enter_initialization_mode(),
        "fmi2EnterInitializationMode",
    )?;
    for (name, text) in &at.values {
        let v = md
            .variables
            .iter()
            .find(|v| v.name == *name)
            .ok_or_else(|| anyhow!("--set {name}: the FMU has no such variable"))?;
        let vr = [v.value_reference];
        let bad = || anyhow!("--set {name}={text}: not a {} value", v.ty.name());
        let item = || {
            v.items
                .iter()
                .find(|(n, _)| n == text)
                .and_then(|(_, x)| i32::try_from(*x).ok())
        };
        match v.ty {
            VarType::Real => check(
                instance.set_real(&vr, &[text.parse().map_err(|_| bad())?]),
                &format!("setting {name}"),
            )?,
            VarType::Integer | VarType::Enumeration => check(
                instance.set_integer(&vr, &[text.parse().ok().or_else(item).ok_or_else(bad)?]),
                &format!("setting {name}"),
            )?,
            VarType::Boolean => {
                let b = match text.as_str() {
                    "true" | "1" => 1,
                    "false" | "0" => 0,
                    _ => return Err(bad()),
                };
                check(instance.set_boolean(&vr, &[b]), &format!("setting {name}"))?
            }
            // An FMI 2.0 FMU (the only version linearized) has neither Binary nor Clock.
            VarType::String | VarType::Binary | VarType::Clock => bail!(
                "--set {name}: {} parameters are not supported here",
                v.ty.name()
            ),
        }
    }
    check(
        instance.exit_initialization_mode(),
        "fmi2ExitInitializationMode",
    )
    .context("initializing at the operating point")?;
    let mut flags = EventFlags::default();
    check(
        instance.new_discrete_states(&mut flags),
        "fmi2NewDiscreteStates",
    )?;
    check(
        instance.enter_continuous_time_mode(),
        "fmi2EnterContinuousTimeMode",
    )?;
    let n = order.len();
    let mut x0 = vec![0.0; n];
    check(
        instance.get_continuous_states(&mut x0),
        "fmi2GetContinuousStates",
    )?;
    let mut u0 = vec![0.0; inputs.len()];
    let input_vrs: Vec<u32> = inputs.iter().map(|(vr, _)| *vr).collect();
    check(
        instance.get_real(&input_vrs, &mut u0),
        "fmi2GetReal (inputs)",
    )?;
    let derivatives: Vec<&read::ScalarVariable> = md
        .variables
        .iter()
        .filter(|v| v.derivative.is_some())
        .collect();
    let mut f = Fmu {
        instance,
        states: n,
        inputs: input_vrs,
        outputs: outputs.iter().map(|(vr, _)| *vr).collect(),
        state_vrs: derivatives
            .iter()
            .filter_map(|v| v.derivative.map(|s| md.variables[s].value_reference))
            .collect(),
        derivative_vrs: derivatives.iter().map(|v| v.value_reference).collect(),
    };
    let exact = md.model_exchange_directional_derivatives;
    let (dx0, _) = f.derivatives(&x0, &u0)?;
    let (p, m) = (outputs.len(), inputs.len());
    let (mut a, mut c) = (DMatrix::zeros(n, n), DMatrix::zeros(p, n));
    let (mut b, mut d) = (DMatrix::zeros(n, m), DMatrix::zeros(p, m));
    for j in 0..n {
        let (fx, fy) = if exact {
            f.exact(f.state_vrs[j])?
        } else {
            central(&x0, j, |x| f.derivatives(x, &u0))?
        };
        a.set_column(j, &fx);
        c.set_column(j, &fy);
    }
    for j in 0..m {
        let (fx, fy) = if exact {
            f.exact(f.inputs[j])?
        } else {
            central(&u0, j, |u| f.derivatives(&x0, u))?
        };
        b.set_column(j, &fx);
        d.set_column(j, &fy);
    }
    let mut eigenvalues: Vec<(f64, f64)> = a
        .clone()
        .complex_eigenvalues()
        .iter()
        .map(|z| (clean(z.re), clean(z.im)))
        .collect();
    eigenvalues.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    let rows = |mat: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..mat.nrows())
            .map(|i| mat.row(i).iter().copied().collect())
            .collect()
    };
    Ok(Linearization {
        states: order,
        inputs: inputs.into_iter().map(|(_, n)| n).collect(),
        outputs: outputs.into_iter().map(|(_, n)| n).collect(),
        controllable_rank: controllable_rank(&a, &b),
        method: if exact {
            "directional derivatives"
        } else {
            "central differences"
        }
        .into(),
        a: rows(&a),
        b: rows(&b),
        c: rows(&c),
        d: rows(&d),
        x0,
        u0,
        dx0,
        eigenvalues,
    })
}

/// Rounding noise of the differences (below 1e-9) shown as 0.
fn clean(v: f64) -> f64 {
    if v.abs() < 1e-9 { 0.0 } else { v }
}

/// Rank of the controllability matrix [B, AB, …, Aⁿ⁻¹B], by its singular values, each
/// column block scaled to its largest entry (A's powers grow as λⁿ).
pub fn controllable_rank(a: &DMatrix<f64>, b: &DMatrix<f64>) -> usize {
    let (n, m) = (a.nrows(), b.ncols());
    let mut k = DMatrix::zeros(n, n * m);
    let mut block = b.clone();
    for i in 0..n {
        let scale = block.amax().max(f64::MIN_POSITIVE);
        k.columns_mut(i * m, m).copy_from(&(&block / scale));
        block = a * block;
    }
    let sv: DVector<f64> = k.svd(false, false).singular_values;
    let largest = sv.max();
    sv.iter().filter(|&&s| s > 1e-9 * largest).count()
}
