//! The functions and states the layer's messages name, in each FMI version's own words.
//!
//! Both versions run one core (the FMI 2.0 bodies in `fmi2`, wrapped by `fmi3`); a
//! message names the function being called by its [`Call`], which the instance's
//! [`Version`] spells, so an FMI 3.0 master reads `fmi3GetFloat64` where an FMI 2.0 one
//! reads `fmi2GetReal`, and nothing the user wrote (a path, a value) is rewritten.

/// The FMI version an instance was made through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Version {
    Fmi2,
    Fmi3,
}

impl Version {
    /// "FMI 2.0" or "FMI 3.0".
    pub fn label(self) -> &'static str {
        match self {
            Version::Fmi2 => "FMI 2.0",
            Version::Fmi3 => "FMI 3.0",
        }
    }

    /// How the standard writes "FMU state" in identifiers: `FMUstate` (2.0), `FMUState`
    /// (3.0).
    pub fn fmu_state(self) -> &'static str {
        match self {
            Version::Fmi2 => "FMUstate",
            Version::Fmi3 => "FMUState",
        }
    }
}

macro_rules! calls {
    ($($call:ident => $fmi2:literal, $fmi3:literal;)*) => {
        /// A function of the core, whichever version's C function was called.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Call {
            $($call),*
        }

        impl Call {
            /// The C function's name in `version` (where FMI 3.0 folds an FMI 2.0
            /// function into another, that one's).
            pub fn name(self, version: Version) -> &'static str {
                match (self, version) {
                    $(
                        (Call::$call, Version::Fmi2) => $fmi2,
                        (Call::$call, Version::Fmi3) => $fmi3,
                    )*
                }
            }
        }
    };
}

calls! {
    Instantiate => "fmi2Instantiate", "fmi3Instantiate";
    FreeInstance => "fmi2FreeInstance", "fmi3FreeInstance";
    SetDebugLogging => "fmi2SetDebugLogging", "fmi3SetDebugLogging";
    // FMI 3.0 passes the experiment to fmi3EnterInitializationMode.
    SetupExperiment => "fmi2SetupExperiment", "fmi3EnterInitializationMode";
    EnterInitializationMode => "fmi2EnterInitializationMode", "fmi3EnterInitializationMode";
    ExitInitializationMode => "fmi2ExitInitializationMode", "fmi3ExitInitializationMode";
    Terminate => "fmi2Terminate", "fmi3Terminate";
    Reset => "fmi2Reset", "fmi3Reset";
    GetReal => "fmi2GetReal", "fmi3GetFloat64";
    GetInteger => "fmi2GetInteger", "fmi3GetInt32";
    GetBoolean => "fmi2GetBoolean", "fmi3GetBoolean";
    GetString => "fmi2GetString", "fmi3GetString";
    SetReal => "fmi2SetReal", "fmi3SetFloat64";
    SetInteger => "fmi2SetInteger", "fmi3SetInt32";
    SetBoolean => "fmi2SetBoolean", "fmi3SetBoolean";
    SetString => "fmi2SetString", "fmi3SetString";
    GetFmuState => "fmi2GetFMUstate", "fmi3GetFMUState";
    SetFmuState => "fmi2SetFMUstate", "fmi3SetFMUState";
    FreeFmuState => "fmi2FreeFMUstate", "fmi3FreeFMUState";
    SerializedFmuStateSize => "fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize";
    SerializeFmuState => "fmi2SerializeFMUstate", "fmi3SerializeFMUState";
    DeserializeFmuState => "fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState";
    GetDirectionalDerivative => "fmi2GetDirectionalDerivative", "fmi3GetDirectionalDerivative";
    SetRealInputDerivatives => "fmi2SetRealInputDerivatives", "fmi3SetInputDerivatives";
    GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives";
    DoStep => "fmi2DoStep", "fmi3DoStep";
    CancelStep => "fmi2CancelStep", "fmi3CancelStep";
    GetStatus => "fmi2GetStatus", "fmi3GetStatus";
    GetRealStatus => "fmi2GetRealStatus", "fmi3GetRealStatus";
    GetIntegerStatus => "fmi2GetIntegerStatus", "fmi3GetIntegerStatus";
    GetBooleanStatus => "fmi2GetBooleanStatus", "fmi3GetBooleanStatus";
    GetStringStatus => "fmi2GetStringStatus", "fmi3GetStringStatus";
    EnterEventMode => "fmi2EnterEventMode", "fmi3EnterEventMode";
    NewDiscreteStates => "fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates";
    EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode";
    CompletedIntegratorStep => "fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep";
    SetTime => "fmi2SetTime", "fmi3SetTime";
    SetContinuousStates => "fmi2SetContinuousStates", "fmi3SetContinuousStates";
    GetContinuousStates => "fmi2GetContinuousStates", "fmi3GetContinuousStates";
    GetDerivatives => "fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives";
    GetEventIndicators => "fmi2GetEventIndicators", "fmi3GetEventIndicators";
    GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates", "fmi3GetNominalsOfContinuousStates";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_version_names_its_own_function() {
        assert_eq!(Call::GetReal.name(Version::Fmi2), "fmi2GetReal");
        assert_eq!(Call::GetReal.name(Version::Fmi3), "fmi3GetFloat64");
        assert_eq!(
            Call::DeserializeFmuState.name(Version::Fmi3),
            "fmi3DeserializeFMUState"
        );
        assert_eq!(
            Call::NewDiscreteStates.name(Version::Fmi3),
            "fmi3UpdateDiscreteStates"
        );
    }
}
