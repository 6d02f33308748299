//! Instances for tests and benchmarks, made through the FMI 2.0 functions as a master
//! calls them: the layer's own tests, the FMUs' benchmarks and the conformance checks
//! share these instead of each spelling out `fmi2Instantiate` and its arguments. Hidden
//! from the documentation: masters load the FMU and call its C API.

use std::ffi::CString;

use crate::sys::*;
use crate::{Model, fmi2};

/// Callbacks without a logger, an allocator or an environment (FMI 2.0 allocates through
/// the layer's own allocator when there is none): for checks that read statuses only.
pub const SILENT: fmi2CallbackFunctions = fmi2CallbackFunctions {
    logger: None,
    allocateMemory: None,
    freeMemory: None,
    stepFinished: None,
    componentEnvironment: std::ptr::null_mut(),
};

/// A new Co-Simulation instance of `M` named `name`, with its built-in start values, or a
/// panic naming the model. The callbacks live as long as the instance, as FMI 2.0 asks of
/// a master. The caller frees the instance once, with `fmi2::free_instance`.
pub fn instantiate<M: Model>(
    name: &str,
    callbacks: &'static fmi2CallbackFunctions,
) -> fmi2Component {
    let instance = CString::new(name).expect("an instance name without NUL");
    let guid =
        CString::new(crate::guid::<M>().expect("the model's GUID")).expect("a GUID without NUL");
    // SAFETY: NUL-terminated strings valid for the call; the callbacks outlive the instance.
    let c = unsafe {
        fmi2::instantiate::<M>(
            instance.as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        )
    };
    assert!(
        !c.is_null(),
        "fmi2Instantiate of {} ({name}) failed",
        M::INFO.model_name
    );
    c
}

/// [`instantiate`], then set up at t = 0 without a stop time and in Initialization Mode,
/// where start values may still be set before `fmi2::exit_initialization_mode`.
pub fn initializing<M: Model>(
    name: &str,
    callbacks: &'static fmi2CallbackFunctions,
) -> fmi2Component {
    let c = instantiate::<M>(name, callbacks);
    // SAFETY: a live instance, just made.
    unsafe {
        assert_eq!(
            fmi2::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0),
            fmi2Status_fmi2OK,
            "fmi2SetupExperiment of {name}"
        );
        assert_eq!(
            fmi2::enter_initialization_mode::<M>(c),
            fmi2Status_fmi2OK,
            "fmi2EnterInitializationMode of {name}"
        );
    }
    c
}
