//! The C boundary with a deliberately broken model: a panic inside the model must come
//! back as fmi2Error with a logged message, and leave the instance usable for reset.

use std::ffi::CString;
use std::sync::Mutex;

use fmu::model_description::units::METER;
use fmu::model_description::{DefaultExperiment, ModelInfo, Variable};
use fmu::sys::*;
use fmu::{Logger, Model, ModelError, api};
use serde::{Deserialize, Serialize};

#[derive(Clone, Serialize, Deserialize)]
struct Fragile {
    u: f64,
    y: f64,
}

impl Model for Fragile {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Fragile",
        model_identifier: "Fragile",
        description: "panics when its input is negative",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
        },
    };
    fn variables() -> Vec<Variable<Self>> {
        vec![
            Variable::input("u", METER, "input", |m: &mut Fragile| &mut m.u),
            Variable::output("y", METER, "output", |m: &mut Fragile| &mut m.y),
        ]
    }
    fn new() -> Self {
        Fragile { u: 0.0, y: 0.0 }
    }
    fn initialize(&mut self, _: f64, _: &Logger) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(&mut self, _: f64, _: f64, _: &Logger) -> Result<(), ModelError> {
        if self.u < 0.0 {
            panic!("negative input reached the model");
        }
        self.y += self.u;
        Ok(())
    }
}

/// Collects what the FMU logs. fmi-sys' C handler formats the printf-style message and
/// forwards it to the `log` crate, which lands here.
struct Capture;

static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        MESSAGES
            .lock()
            .unwrap()
            .push(format!("{}: {}", record.level(), record.args()));
    }
    fn flush(&self) {}
}

static CAPTURE: Capture = Capture;

#[test]
fn a_panic_in_the_model_becomes_fmi2error() {
    log::set_logger(&CAPTURE).unwrap();
    log::set_max_level(log::LevelFilter::Trace);
    let callbacks = fmi2CallbackFunctions {
        logger: Some(fmu::sys::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let name = CString::new("fragile").unwrap();
    let guid = CString::new(fmu::guid::<Fragile>()).unwrap();
    unsafe {
        let c = api::instantiate::<Fragile>(
            name.as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(
            api::enter_initialization_mode::<Fragile>(c),
            fmi2Status_fmi2OK
        );
        assert_eq!(
            api::exit_initialization_mode::<Fragile>(c),
            fmi2Status_fmi2OK
        );
        let vr = [0u32];
        assert_eq!(
            api::set_real::<Fragile>(c, vr.as_ptr(), 1, [-1.0].as_ptr()),
            fmi2Status_fmi2OK
        );
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let status = api::do_step::<Fragile>(c, 0.0, 0.1, 1);
        std::panic::set_hook(previous);
        assert_eq!(status, fmi2Status_fmi2Error);
        let log = MESSAGES.lock().unwrap().join("\n");
        assert!(
            log.contains("ERROR: fmi2DoStep: internal error: negative input reached the model"),
            "{log}"
        );
        // The instance is in the Error state: stepping is refused, reset recovers it.
        assert_eq!(
            api::do_step::<Fragile>(c, 0.0, 0.1, 1),
            fmi2Status_fmi2Error
        );
        assert_eq!(api::reset::<Fragile>(c), fmi2Status_fmi2OK);
        assert_eq!(
            api::enter_initialization_mode::<Fragile>(c),
            fmi2Status_fmi2OK
        );
        assert_eq!(
            api::exit_initialization_mode::<Fragile>(c),
            fmi2Status_fmi2OK
        );
        assert_eq!(api::do_step::<Fragile>(c, 0.0, 0.1, 1), fmi2Status_fmi2OK);
        api::free_instance::<Fragile>(c);
    }
}

#[test]
fn null_pointers_are_refused() {
    unsafe {
        assert_eq!(
            api::do_step::<Fragile>(std::ptr::null_mut(), 0.0, 0.1, 1),
            fmi2Status_fmi2Error
        );
        let guid = CString::new(fmu::guid::<Fragile>()).unwrap();
        let c = api::instantiate::<Fragile>(
            std::ptr::null(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
    }
}
