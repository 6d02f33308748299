//! Checks that hold for every model, written once, generic over [`fmu::Model`]:
//!
//! - [`check_dependencies`]: nudging each known (input or parameter) of the model moves
//!   exactly the outputs whose declared dependencies name it, computed on the model itself
//!   (not through the layer, whose staleness tracking trusts the declarations);
//! - [`check_against_the_model`]: through the C API, after every call of a long sequence,
//!   every output equals what the model computes for the same calls.
//!
//! - [`check_extremes`]: extreme but legal inputs, parameters and steps give finite
//!   outputs or a refusal with a message.
//!
//! - [`memory::live_bytes`]: the heap one live instance holds, all given back when freed.
//!
//! Each model crate's tests call them with samples of its parameter space; every drop-in
//! controller runs the same set on itself, flights included: [`drop_in_tests!`].

pub mod drop_in;
mod extremes;
pub mod memory;
/// The in-process closed loop the drop-in flights use, for a law's own further flights.
pub use closed_loop;
pub use extremes::{STEPS, check_extremes};

use std::collections::{BTreeMap, BTreeSet};
use std::ffi::CString;

use fmu::model_description::{Causality, Dependencies, Kind, Variable};
use fmu::sys::*;
use fmu::{Logger, Model, fmi2};

/// A point to check at: start values (by name; Integer, Enumeration and Boolean values as
/// numbers), a start time, and how many steps of `step` to take before the inputs are
/// nudged (so that integrators and states are not at their start).
pub struct Sample {
    pub values: Vec<(&'static str, f64)>,
    /// String parameters (a World's description).
    pub texts: Vec<(&'static str, &'static str)>,
    pub start: f64,
    pub steps: usize,
    pub step: f64,
}

impl Sample {
    pub fn new(values: &[(&'static str, f64)]) -> Self {
        Sample {
            values: values.to_vec(),
            texts: Vec::new(),
            start: 0.0,
            steps: 0,
            step: 1e-3,
        }
    }

    pub fn text(mut self, name: &'static str, value: &'static str) -> Self {
        self.texts.push((name, value));
        self
    }

    pub fn at(mut self, start: f64) -> Self {
        self.start = start;
        self
    }

    pub fn after(mut self, steps: usize, step: f64) -> Self {
        self.steps = steps;
        self.step = step;
        self
    }
}

fn set<M>(model: &mut M, v: &Variable<M>, x: f64) {
    match &v.kind {
        Kind::Real { field, .. } => *(field.access)(model) = x,
        Kind::Integer { field, .. } | Kind::Enumeration { field, .. } => {
            *(field.access)(model) = x as i32
        }
        Kind::Boolean { field } => *(field.access)(model) = x != 0.0,
        Kind::String { .. } => panic!("{}: samples cannot set strings", v.name),
    }
}

fn get<M>(model: &mut M, v: &Variable<M>) -> f64 {
    match &v.kind {
        Kind::Real { field, .. } => *(field.access)(model),
        Kind::Integer { field, .. } | Kind::Enumeration { field, .. } => {
            f64::from(*(field.access)(model))
        }
        Kind::Boolean { field } => f64::from(u8::from(*(field.access)(model))),
        Kind::String { .. } => f64::NAN,
    }
}

/// Other values of a known, each valid on its own: a small step for a Real (up, or down
/// at the top of its range), the neighbours of an Integer, every other enumeration item,
/// the other Boolean.
fn nudges<M>(v: &Variable<M>, x: f64) -> Vec<f64> {
    match &v.kind {
        Kind::Real { check, .. } => {
            let d = 1e-3 * x.abs().max(1.0);
            [x + d, x - d]
                .into_iter()
                .find(|&y| check.accepts(y))
                .into_iter()
                .collect()
        }
        Kind::Integer { check, .. } => [x + 1.0, x - 1.0]
            .into_iter()
            .filter(|&y| check.accepts(y))
            .collect(),
        Kind::Enumeration { ty, .. } => ty
            .items
            .iter()
            .map(|i| f64::from(i.value))
            .filter(|&y| y != x)
            .collect(),
        Kind::Boolean { .. } => vec![1.0 - x],
        Kind::String { .. } => Vec::new(),
    }
}

fn outputs<M: Model>(model: &mut M, variables: &[Variable<M>], out: &[usize]) -> Vec<f64> {
    model.calculate_outputs().expect("calculate_outputs");
    out.iter().map(|&i| get(model, &variables[i])).collect()
}

/// `M` at `sample`, before initialization.
fn configured<M: Model>(variables: &[Variable<M>], sample: &Sample) -> M {
    let mut m = M::new();
    for (name, x) in &sample.values {
        let v = variables
            .iter()
            .find(|v| v.name == *name)
            .unwrap_or_else(|| panic!("sample sets {name}, which is not a variable"));
        set(&mut m, v, *x);
    }
    for (name, text) in &sample.texts {
        match variables.iter().find(|v| v.name == *name).map(|v| &v.kind) {
            Some(Kind::String { field }) => *(field.access)(&mut m) = text.to_string(),
            _ => panic!("sample sets {name}, which is not a String variable"),
        }
    }
    m.validate().expect("the sample's values are valid");
    m
}

fn moved(before: &[f64], after: &[f64]) -> Vec<bool> {
    before
        .iter()
        .zip(after)
        .map(|(a, b)| a.to_bits() != b.to_bits())
        .collect()
}

/// Checks the declared dependencies of `M` at every sample: an output that moves when a
/// known is nudged must declare it (in Initialization Mode: as an initial unknown; after
/// initialization: inputs, as an output), and every input an output declares must move
/// it at some sample. Panics with the first disagreement.
pub fn check_dependencies<M: Model>(samples: &[Sample]) {
    dependencies::<M>(samples, true)
}

/// The sound half of [`check_dependencies`]: every output that moves when a known is
/// nudged declares it; a declared dependency no nudge shows is allowed (outputs that change
/// at thresholds — a collision flag, which obstacle is nearest — rarely move for a nudge).
pub fn check_declared_dependencies<M: Model>(samples: &[Sample]) {
    dependencies::<M>(samples, false)
}

fn dependencies<M: Model>(samples: &[Sample], exact: bool) {
    let variables = M::variables();
    let deps = Dependencies::of(&variables).expect("consistent dependencies");
    let out: Vec<usize> = deps.outputs.iter().map(|(i, _)| *i).collect();
    let declared = |list: &[(usize, Vec<usize>)], o: usize, k: usize| list[o].1.contains(&k);
    let knowns: Vec<usize> = (0..variables.len())
        .filter(|&i| {
            matches!(
                variables[i].causality,
                Causality::Input | Causality::Parameter
            ) && !matches!(variables[i].kind, Kind::String { .. })
        })
        .collect();
    // (output, input) pairs seen moving, for exactness.
    let mut seen: BTreeSet<(usize, usize)> = BTreeSet::new();
    let log = Logger::silent();
    for (n, sample) in samples.iter().enumerate() {
        let base = configured::<M>(&variables, sample);
        // Initialization Mode: every known.
        let mut init = base.clone();
        init.initialize(sample.start, &log).expect("initialize");
        let reference = outputs(&mut init, &variables, &out);
        for &k in &knowns {
            let x = get(&mut base.clone(), &variables[k]);
            for y in nudges(&variables[k], x) {
                let mut m = base.clone();
                set(&mut m, &variables[k], y);
                if m.validate().is_err() || m.initialize(sample.start, &log).is_err() {
                    continue;
                }
                let now = outputs(&mut m, &variables, &out);
                for (o, hit) in moved(&reference, &now).into_iter().enumerate() {
                    if hit {
                        assert!(
                            declared(&deps.initial, o, k),
                            "sample {n}: in Initialization Mode {} moves when {} goes {x} -> {y}, \
                             but does not declare it",
                            variables[out[o]].name,
                            variables[k].name
                        );
                        if variables[k].causality == Causality::Input {
                            seen.insert((o, k));
                        }
                    }
                }
            }
        }
        // After initialization and some steps: the inputs.
        let mut stepped = base.clone();
        stepped.initialize(sample.start, &log).expect("initialize");
        for s in 0..sample.steps {
            let t = sample.start + s as f64 * sample.step;
            stepped.do_step(t, sample.step, &log).expect("step");
        }
        let reference = outputs(&mut stepped, &variables, &out);
        for &k in knowns
            .iter()
            .filter(|&&k| variables[k].causality == Causality::Input)
        {
            let x = get(&mut stepped, &variables[k]);
            for y in nudges(&variables[k], x) {
                let mut m = stepped.clone();
                set(&mut m, &variables[k], y);
                let now = outputs(&mut m, &variables, &out);
                for (o, hit) in moved(&reference, &now).into_iter().enumerate() {
                    if hit {
                        assert!(
                            declared(&deps.outputs, o, k),
                            "sample {n}: {} moves when the input {} goes {x} -> {y}, but does \
                             not declare it",
                            variables[out[o]].name,
                            variables[k].name
                        );
                        seen.insert((o, k));
                    }
                }
            }
        }
    }
    for (n, sample) in samples.iter().enumerate() {
        exchange_dependencies::<M>(&variables, sample, &deps, &out, &knowns, &mut seen, n);
    }
    for (o, (_, inputs)) in deps.outputs.iter().enumerate().filter(|_| exact) {
        for &k in inputs {
            assert!(
                seen.contains(&(o, k)),
                "{} declares a dependency on {} that no sample shows",
                variables[out[o]].name,
                variables[k].name
            );
        }
    }
}

/// A model with continuous states as Model Exchange computes its outputs from the states
/// and the inputs of the instant (a sampled model's outputs are its Co-Simulation ones):
/// the outputs that move when an input is nudged at the initialized states must declare
/// it, and count as seen for exactness — one ModelStructure serves both interfaces, so it
/// declares the union of theirs.
fn exchange_dependencies<M: Model>(
    variables: &[Variable<M>],
    sample: &Sample,
    deps: &Dependencies,
    out: &[usize],
    knowns: &[usize],
    seen: &mut BTreeSet<(usize, usize)>,
    n: usize,
) {
    if M::INFO.model_exchange.is_none_or(|m| m.sampled) {
        return;
    }
    let log = Logger::silent();
    let mut base = configured::<M>(variables, sample);
    base.set_model_exchange(true);
    // A sample Model Exchange refuses (its derivatives say why) has nothing to check.
    if base.initialize(sample.start, &log).is_err() || base.derivatives().is_err() {
        return;
    }
    let reference = outputs(&mut base, variables, out);
    for &k in knowns
        .iter()
        .filter(|&&k| variables[k].causality == Causality::Input)
    {
        let x = get(&mut base, &variables[k]);
        for y in nudges(&variables[k], x) {
            let mut m = base.clone();
            set(&mut m, &variables[k], y);
            let now = outputs(&mut m, variables, out);
            for (o, hit) in moved(&reference, &now).into_iter().enumerate() {
                if hit {
                    assert!(
                        deps.outputs[o].1.contains(&k),
                        "sample {n}: as Model Exchange {} moves when the input {} goes {x} -> \
                         {y}, but does not declare it",
                        variables[out[o]].name,
                        variables[k].name
                    );
                    seen.insert((o, k));
                }
            }
        }
    }
}

/// A new Co-Simulation instance of `M` with its built-in start values, without a logger
/// (the checks read statuses, not messages); the caller frees it with
/// `fmi2::free_instance`.
pub fn instantiate<M: Model>() -> fmi2Component {
    fmu::testing::instantiate::<M>("conformance", &fmu::testing::SILENT)
}

/// A small deterministic random number generator (xorshift64*): the checks must repeat
/// exactly, and need nothing more than uniform numbers.
pub struct Random(u64);

impl Random {
    pub fn new(seed: u64) -> Self {
        Random(seed.max(1))
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn status(what: &str, s: fmi2Status) {
    assert_eq!(s, fmi2Status_fmi2OK, "{what} failed");
}

/// Drives one instance of `M` through the C API and the same model directly, with the
/// same calls: random inputs (each in `ranges`, by name), random steps, reads in between.
/// After every call the outputs read through the C API equal the model's, bit for bit.
pub fn check_against_the_model<M: Model>(
    sample: &Sample,
    ranges: &[(&str, f64, f64)],
    calls: usize,
) {
    let variables = M::variables();
    let index = |name: &str| {
        variables
            .iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
    };
    let out: Vec<u32> = (0..variables.len() as u32)
        .filter(|&i| {
            variables[i as usize].causality == Causality::Output
                && matches!(variables[i as usize].kind, Kind::Real { .. })
        })
        .collect();
    let log = Logger::silent();
    let mut shadow = configured::<M>(&variables, sample);
    shadow.initialize(sample.start, &log).unwrap();

    let c = instantiate::<M>();
    let set_api = |vr: u32, v: &Variable<M>, x: f64| -> fmi2Status {
        // SAFETY: `c` is a live instance; one value reference and one value.
        unsafe {
            match v.kind {
                Kind::Real { .. } => fmi2::set_real::<M>(c, &vr, 1, &x),
                Kind::Boolean { .. } => fmi2::set_boolean::<M>(c, &vr, 1, &i32::from(x != 0.0)),
                _ => fmi2::set_integer::<M>(c, &vr, 1, &(x as i32)),
            }
        }
    };
    let read = |c: fmi2Component| -> Vec<f64> {
        let mut values = vec![0.0; out.len()];
        // SAFETY: `c` is a live instance; arrays of out.len() elements.
        status("fmi2GetReal", unsafe {
            fmi2::get_real::<M>(c, out.as_ptr(), out.len(), values.as_mut_ptr())
        });
        values
    };
    let direct = |m: &mut M| -> Vec<f64> {
        m.calculate_outputs().unwrap();
        out.iter()
            .map(|&i| get(m, &variables[i as usize]))
            .collect()
    };
    // SAFETY: `c` is a live instance.
    unsafe {
        status(
            "setup",
            fmi2::setup_experiment::<M>(c, 0, 0.0, sample.start, 0, 0.0),
        );
        status("enter", fmi2::enter_initialization_mode::<M>(c));
    }
    for (n, x) in &sample.values {
        let i = index(n);
        status(n, set_api(i as u32, &variables[i], *x));
    }
    for (n, text) in &sample.texts {
        let (vr, text) = (index(n) as u32, CString::new(*text).unwrap());
        // SAFETY: `c` is a live instance; one value reference and one string.
        status(n, unsafe {
            fmi2::set_string::<M>(c, &vr, 1, &text.as_ptr())
        });
    }
    // SAFETY: `c` is a live instance.
    status("exit", unsafe { fmi2::exit_initialization_mode::<M>(c) });
    assert_eq!(read(c), direct(&mut shadow), "after initialization");

    let mut random = Random::new(0x5eed ^ calls as u64);
    let mut t = sample.start;
    for call in 0..calls {
        let r = random.uniform();
        if r < 0.5 && !ranges.is_empty() {
            let (n, lo, hi) = ranges[(random.uniform() * ranges.len() as f64) as usize];
            let x = lo + (hi - lo) * random.uniform();
            let i = index(n);
            status(n, set_api(i as u32, &variables[i], x));
            set(&mut shadow, &variables[i], x);
            // Half the time the master steps without reading first.
            if random.uniform() < 0.5 {
                continue;
            }
        } else if r < 0.8 {
            let h = sample.step * (1.0 + (random.uniform() * 3.0).floor());
            // SAFETY: `c` is a live instance.
            status("fmi2DoStep", unsafe { fmi2::do_step::<M>(c, t, h, 1) });
            // What the layer promises such a model (`Model::STEPS_FROM_OUTPUTS`).
            if M::STEPS_FROM_OUTPUTS {
                shadow.calculate_outputs().unwrap();
            }
            shadow.do_step(t, h, &log).unwrap();
            t += h;
        }
        let (via_api, by_model) = (read(c), direct(&mut shadow));
        let names: BTreeMap<&str, (f64, f64)> = out
            .iter()
            .zip(via_api.iter().zip(&by_model))
            .filter(|(_, (a, b))| a.to_bits() != b.to_bits())
            .map(|(&i, (a, b))| (variables[i as usize].name.as_str(), (*a, *b)))
            .collect();
        assert!(
            names.is_empty(),
            "call {call} (t = {t}): C API vs model: {names:?}"
        );
    }
    // SAFETY: `c` is a live instance, freed once.
    unsafe { fmi2::free_instance::<M>(c) };
}
