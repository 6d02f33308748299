//! Where the layer reads and writes a value: at a fixed place in the model only for a
//! `field!` path; an accessor through an enum is called on every get and set, so a value
//! whose place moves with the enum's variant is still the one the accessor names.
//!
//! Before, the layer took every accessor's place from two fresh instances: both in the
//! same variant, it found one place and kept writing there after the variant changed.

mod common;

use fmu::model_description::units::ONE;
use fmu::model_description::{DefaultExperiment, Field, ModelInfo, Variable};
use fmu::{Logger, Model, ModelError, field, fmi2};
use serde::{Deserialize, Serialize};

/// The gain lives in a different place in each variant.
#[derive(Clone, Serialize, Deserialize)]
enum Stage {
    Ground { gain: f64, spare: f64 },
    Flight { spare: f64, gain: f64 },
}

/// `y = gain`; the first step moves the model from `Ground` to `Flight`.
#[derive(Clone, Serialize, Deserialize)]
struct Staged {
    stage: Stage,
    y: f64,
}

impl Model for Staged {
    const INFO: ModelInfo = ModelInfo {
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: None,
        model_name: "Staged",
        model_identifier: "Staged",
        description: "an input held in an enum",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
        },
    };

    fn variables() -> Vec<Variable<Self>> {
        type V = Variable<Staged>;
        let gain = Field::new(|m: &mut Staged| match &mut m.stage {
            Stage::Ground { gain, .. } | Stage::Flight { gain, .. } => gain,
        });
        vec![
            V::input("gain", ONE, "the gain, wherever the stage keeps it", gain),
            V::output("y", ONE, "the gain", field!(y)).depends_on(&["gain"]),
        ]
    }

    fn new() -> Self {
        Staged {
            stage: Stage::Ground {
                gain: 1.0,
                spare: 0.0,
            },
            y: 0.0,
        }
    }

    fn initialize(&mut self, _: f64, _: &Logger) -> Result<(), ModelError> {
        Ok(())
    }

    fn do_step(&mut self, _: f64, _: f64, _: &Logger) -> Result<(), ModelError> {
        if let Stage::Ground { gain, .. } = self.stage {
            self.stage = Stage::Flight { spare: -1.0, gain };
        }
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.y = match self.stage {
            Stage::Ground { gain, .. } | Stage::Flight { gain, .. } => gain,
        };
        Ok(())
    }
}

#[test]
fn a_value_inside_an_enum_is_set_where_the_variant_keeps_it() {
    let c = fmu::testing::initializing::<Staged>("staged", common::shared());
    let (gain, y) = (0u32, 1u32);
    // SAFETY: valid arguments, as a master passes them; the instance is freed at the end.
    unsafe {
        assert_eq!(fmi2::exit_initialization_mode::<Staged>(c), common::OK);
        assert_eq!(fmi2::do_step::<Staged>(c, 0.0, 0.1, 1), common::OK);
        // Now in Flight: the gain is the variant's second field.
        assert_eq!(fmi2::set_real::<Staged>(c, &gain, 1, &3.0), common::OK);
        let mut out = [0.0; 2];
        let vrs = [gain, y];
        assert_eq!(
            fmi2::get_real::<Staged>(c, vrs.as_ptr(), 2, out.as_mut_ptr()),
            common::OK
        );
        assert_eq!(out, [3.0, 3.0]);
        fmi2::free_instance::<Staged>(c);
    }
}
