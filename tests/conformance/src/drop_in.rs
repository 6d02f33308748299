//! What every drop-in controller passes, whatever its law: run on itself by each law's
//! crate with [`drop_in_tests!`](crate::drop_in_tests), so that a law in the tree brings
//! its own checks and no list of laws is kept here.

use fmu::Model;
use fmu::model_description::Causality;
use shared::DropIn;

use crate::{Sample, check_against_the_model, check_dependencies, check_extremes};

/// The reference and measured-state inputs every drop-in controller has (the bus's).
pub const INPUTS: [&str; 22] = shared::ports::join(
    &shared::ports::REFERENCE_INPUTS,
    &shared::ports::MEASURED_INPUTS,
);
const JERK_INPUTS: [&str; 3] = shared::ports::JERK_INPUTS;

/// Random mixtures of extreme inputs, beside every input alone at each extreme.
pub const MIXES: usize = 300;

fn declares<M: Model>(name: &str, causality: Causality) -> bool {
    M::variables()
        .iter()
        .any(|v| v.name == name && v.causality == causality)
}

/// The inputs of `M`: the 22 every law has, and the jerk feed-forward where it takes it.
fn inputs<M: Model>() -> Vec<&'static str> {
    let jerk = declares::<M>("jx_ref", Causality::Input);
    INPUTS
        .iter()
        .chain(if jerk { &JERK_INPUTS[..] } else { &[] })
        .copied()
        .collect()
}

/// Small errors everywhere (no limit active), `psi_ref` away from 0 so both horizontal
/// channels reach both angles; unequal Jx, Jy in one sample (for a law that takes the
/// inertia) so the gyroscopic term of the yaw moment shows; `extra` values in every
/// sample.
pub fn samples<M: Model>(extra: &[(&'static str, f64)]) -> Vec<Sample> {
    let names = inputs::<M>();
    let inertia = declares::<M>("Jx", Causality::Parameter);
    let mut samples = Vec::new();
    for k in 0..3 {
        let mut values: Vec<(&'static str, f64)> = names
            .iter()
            .enumerate()
            .map(|(i, &n)| (n, 0.03 * (1.3 * i as f64 + k as f64).sin()))
            .collect();
        values.push(("psi_ref", 0.01 + 0.005 * k as f64));
        if inertia && k == 1 {
            values.push(("Jx", 0.025));
        }
        values.extend_from_slice(extra);
        samples.push(Sample::new(&values).after(5 * k, 1e-2));
    }
    samples
}

/// The ranges the C API sequence draws every input from.
pub fn ranges<M: Model>() -> Vec<(&'static str, f64, f64)> {
    inputs::<M>().into_iter().map(|n| (n, -0.2, 0.2)).collect()
}

/// Exactly the declared dependencies, at every sample.
pub fn dependencies<M: Model>(samples: &[Sample]) {
    check_dependencies::<M>(samples);
}

/// Through the C API, after every call of a sequence of `calls`, the outputs are the
/// model's.
pub fn api<M: Model>(samples: &[Sample], calls: usize) {
    for sample in samples {
        check_against_the_model::<M>(sample, &ranges::<M>(), calls);
    }
}

/// Finite outputs or a refusal with a message, under extreme inputs from `base`.
pub fn extremes<M: Model>(base: &Sample) {
    check_extremes::<M>(base, MIXES, &[]);
}

/// The seed circle with the rigid-body plant: RMS x, y, z ≤ `rms` over 3–10 s without
/// chattering; every other reference shape stable and close; stable with +30 % unmodelled
/// mass and a 40 ms motor lag.
pub fn flies<M: Model + DropIn>(rms: f64) {
    closed_loop::check_within::<M>(rms);
}

/// At most `max` bytes per live instance, all given back when it is freed.
pub fn memory<M: Model>(max: isize) {
    let bytes = crate::memory::live_bytes::<M>();
    println!("{}: {bytes} bytes per live instance", M::INFO.model_name);
    assert!(
        bytes <= max,
        "{}: {bytes} bytes per live instance, more than {max}",
        M::INFO.model_name
    );
}

/// The tests every drop-in controller passes, for the law `$model`, in the test file of
/// its own crate:
///
/// ```ignore
/// conformance::drop_in_tests!(lqr::Lqr);
/// ```
///
/// The defaults: the samples of [`samples`], 400 calls, extremes from the start values,
/// RMS ≤ 0.02 m on the seed circle, 4 KiB per instance. A law that needs other ones (its
/// own parameters, a sample where its constraints are active) names them all:
/// `drop_in_tests!(mpc::Mpc, samples: samples(), calls: 400, extremes: sample, rms: 0.02,
/// max_bytes: 32 * 1024)`.
#[macro_export]
macro_rules! drop_in_tests {
    ($model:ty) => {
        $crate::drop_in_tests!(
            $model,
            samples: $crate::drop_in::samples::<$model>(&[]),
            calls: 400,
            extremes: $crate::Sample::new(&[]),
            rms: 0.02,
            max_bytes: 4096
        );
    };
    (
        $model:ty,
        samples: $samples:expr,
        calls: $calls:expr,
        extremes: $extremes:expr,
        rms: $rms:expr,
        max_bytes: $max:expr
    ) => {
        #[test]
        fn flies_every_reference_within_bounds_and_robustly() {
            $crate::drop_in::flies::<$model>($rms);
        }

        #[test]
        fn declares_exactly_its_dependencies() {
            $crate::drop_in::dependencies::<$model>(&$samples);
        }

        #[test]
        fn outputs_through_the_c_api_are_the_models() {
            $crate::drop_in::api::<$model>(&$samples, $calls);
        }

        #[test]
        fn stays_finite_or_says_why() {
            $crate::drop_in::extremes::<$model>(&$extremes);
        }

        #[test]
        fn a_live_instance_holds_little_and_gives_it_all_back() {
            $crate::drop_in::memory::<$model>($max);
        }
    };
}
