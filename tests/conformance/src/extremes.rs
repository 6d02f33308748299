//! [`check_extremes`]: a model driven with extreme but legal values — every input and
//! parameter at the edges of what its variable accepts (±1e308, tiny, zero), alone and all
//! at once, and steps from 5e-324 s to 1e300 s — either keeps every Real output finite or
//! refuses the call with a message. A non-finite output with an OK status is what a
//! fuzzer over the C API once found (CascadedPid with `z_ref = 1e308`).

use fmu::model_description::{Causality, Check, Kind, Variable};
use fmu::{Logger, Model, ModelError};

use crate::{Random, Sample, configured, get, set};

/// Extreme values of a variable with `check`, both signs, those it accepts.
fn extreme_values(check: Check) -> Vec<f64> {
    const MAGNITUDES: [f64; 9] = [
        f64::MAX,
        1e308,
        1e154,
        1e20,
        1e6,
        1e-6,
        1e-300,
        f64::MIN_POSITIVE,
        5e-324,
    ];
    let mut out: Vec<f64> = MAGNITUDES
        .iter()
        .flat_map(|&x| [x, -x])
        .chain([0.0])
        .filter(|&x| check.accepts(x))
        .collect();
    // A range's own ends are as extreme as it gets.
    if let Check::Range(lo, hi) = check {
        out.extend([lo, hi]);
    }
    out
}

/// Integer extremes a check accepts.
fn extreme_integers(check: Check) -> Vec<f64> {
    [i32::MIN, -1_000_000, -1, 0, 1, 1_000_000, i32::MAX]
        .map(f64::from)
        .into_iter()
        .filter(|&x| check.accepts(x))
        .collect()
}

/// Steps from the smallest subnormal to 1e300 s.
pub const STEPS: [f64; 7] = [5e-324, 1e-300, 1e-9, 1e-3, 10.0, 1e6, 1e300];

/// What a model did with a call: carried on (outputs to check) or refused.
fn refused(what: &str, result: Result<(), ModelError>) -> bool {
    match result {
        Ok(()) => false,
        Err(e) => {
            assert!(!e.0.trim().is_empty(), "{what}: refused without a message");
            true
        }
    }
}

struct Checker<M: Model> {
    variables: Vec<Variable<M>>,
    outputs: Vec<usize>,
    log: Logger,
}

impl<M: Model> Checker<M> {
    fn new() -> Self {
        let variables = M::variables();
        let outputs = (0..variables.len())
            .filter(|&i| {
                variables[i].causality == Causality::Output
                    && matches!(variables[i].kind, Kind::Real { .. })
            })
            .collect();
        Checker {
            variables,
            outputs,
            log: Logger::silent(),
        }
    }

    /// Reads the outputs as a master would: `false` when the model refused (the instance
    /// would now be in the Error state), else every one is finite.
    fn read(&self, m: &mut M, what: &str) -> bool {
        if refused(what, m.calculate_outputs()) {
            return false;
        }
        for &i in &self.outputs {
            let x = get(m, &self.variables[i]);
            assert!(
                x.is_finite(),
                "{what}: {} = {x}, and the model said nothing",
                self.variables[i].name
            );
        }
        true
    }

    /// Reads, then `steps` steps of `h` from `t`, reading after each; stops at a refusal.
    fn fly(&self, mut m: M, t: f64, h: f64, steps: usize, what: &str) {
        if !self.read(&mut m, what) {
            return;
        }
        let mut t = t;
        for k in 0..steps {
            let what = format!("{what}, step {k} of {h:e} s at t = {t:e}");
            if refused(&what, m.do_step(t, h, &self.log)) || !self.read(&mut m, &what) {
                return;
            }
            t += h;
        }
    }

    fn by_causality(&self, causality: Causality) -> Vec<usize> {
        (0..self.variables.len())
            .filter(|&i| self.variables[i].causality == causality)
            .filter(|&i| {
                matches!(
                    self.variables[i].kind,
                    Kind::Real { .. } | Kind::Integer { .. }
                )
            })
            .collect()
    }

    fn extremes_of(&self, i: usize) -> Vec<f64> {
        match self.variables[i].kind {
            Kind::Real { check, .. } => extreme_values(check),
            Kind::Integer { check, .. } => extreme_integers(check),
            _ => Vec::new(),
        }
    }
}

/// Drives `M` at `sample` with extreme inputs (each alone at every extreme and every step
/// of [`STEPS`], then `mixes` random mixtures of them) and extreme parameters (each alone,
/// refused by `validate` or `initialize`, or flown): every call either refuses with a
/// message or leaves every Real output finite. Panics naming the first that does not.
/// The parameters in `skip` keep their sample values (ones that pace the run to the wall
/// clock or open a port: at their extremes a step waits, by design).
pub fn check_extremes<M: Model>(sample: &Sample, mixes: usize, skip: &[&str]) {
    let c = Checker::<M>::new();
    let name = M::INFO.model_name;
    let mut base = configured::<M>(&c.variables, sample);
    if refused(name, base.initialize(sample.start, &c.log)) {
        panic!("{name}: the sample does not initialize");
    }
    let inputs = c.by_causality(Causality::Input);
    for &i in &inputs {
        for x in c.extremes_of(i) {
            for h in STEPS {
                let mut m = base.clone();
                set(&mut m, &c.variables[i], x);
                let what = format!("{name}: {} = {x:e}", c.variables[i].name);
                c.fly(m, sample.start, h, 3, &what);
            }
        }
    }
    let mut random = Random::new(0xe7 ^ mixes as u64);
    let mut pick = |n: usize| ((random.uniform() * n as f64) as usize).min(n - 1);
    for k in 0..mixes {
        let mut m = base.clone();
        let mut set_to = Vec::new();
        for &i in &inputs {
            let values = c.extremes_of(i);
            if values.is_empty() || pick(4) == 0 {
                continue;
            }
            let x = values[pick(values.len())];
            set(&mut m, &c.variables[i], x);
            set_to.push(format!("{} = {x:e}", c.variables[i].name));
        }
        let h = STEPS[pick(STEPS.len())];
        let what = format!("{name}: mixture {k} ({})", set_to.join(", "));
        c.fly(m, sample.start, h, 4, &what);
    }
    let parameters = c.by_causality(Causality::Parameter);
    for &p in parameters
        .iter()
        .filter(|&&p| !skip.contains(&c.variables[p].name.as_str()))
    {
        for x in c.extremes_of(p) {
            let mut m = configured::<M>(&c.variables, sample);
            set(&mut m, &c.variables[p], x);
            let what = format!("{name}: parameter {} = {x:e}", c.variables[p].name);
            if refused(&what, m.validate()) || refused(&what, m.initialize(sample.start, &c.log)) {
                continue;
            }
            for h in [1e-3, 0.5] {
                c.fly(m.clone(), sample.start, h, 3, &what);
            }
        }
    }
}
