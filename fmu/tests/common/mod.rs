//! A tiny model for the export layer's own tests, and helpers to drive it through the C
//! API exactly as a master would.
#![allow(dead_code)]

use std::ffi::CString;
use std::sync::Mutex;
use std::sync::atomic::{AtomicIsize, Ordering};

use fmu::model_description::units::ONE;
use fmu::model_description::{Check, DefaultExperiment, ModelInfo, Variable};
use fmu::sys::*;
use fmu::{Logger, Model, ModelError, field, fmi2};
use serde::{Deserialize, Serialize};

/// Live copies of the model (instances, defaults, FMU states): tells whether the layer
/// frees what it made.
pub static LIVE: AtomicIsize = AtomicIsize::new(0);

#[derive(Serialize, Deserialize)]
pub struct Counted;

impl Counted {
    pub fn new() -> Self {
        LIVE.fetch_add(1, Ordering::SeqCst);
        Counted
    }
}

impl Clone for Counted {
    fn clone(&self) -> Self {
        Counted::new()
    }
}

impl Drop for Counted {
    fn drop(&mut self) {
        LIVE.fetch_sub(1, Ordering::SeqCst);
    }
}

/// `x' = u`; outputs `y = k·u + x` (feed-through) and `x`. Panics when `u < -100`.
#[derive(Clone, Serialize, Deserialize)]
pub struct Integrator {
    pub u: f64,
    pub y: f64,
    pub x_out: f64,
    pub k: f64,
    pub limit: f64,
    pub x0: f64,
    pub x: f64,
    #[serde(skip, default = "Counted::new")]
    pub counted: Counted,
}

impl Model for Integrator {
    const INFO: ModelInfo = ModelInfo {
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: None,
        model_name: "Integrator",
        model_identifier: "Integrator",
        description: "x' = u, y = k u + x",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
        },
    };

    fn variables() -> Vec<Variable<Self>> {
        type V = Variable<Integrator>;
        vec![
            V::input("u", ONE, "input", field!(u)),
            V::output("y", ONE, "k u + x", field!(y))
                .depends_on(&["u"])
                .initially_depends_on(&["k", "x0"]),
            V::output("x", ONE, "the state", field!(x_out)).initially_depends_on(&["x0"]),
            V::parameter("k", None, Check::Positive, "gain", field!(k)).tunable(),
            V::parameter(
                "limit",
                None,
                Check::Positive,
                "must stay above k",
                field!(limit),
            )
            .tunable(),
            V::parameter("x0", None, Check::Finite, "initial state", field!(x0)),
        ]
    }

    fn new() -> Self {
        Integrator {
            u: 0.0,
            y: 0.0,
            x_out: 0.0,
            k: 2.0,
            limit: 10.0,
            x0: 0.0,
            x: 0.0,
            counted: Counted::new(),
        }
    }

    fn validate(&self) -> Result<(), ModelError> {
        if self.k >= self.limit {
            return Err(format!("k = {} must stay below limit = {}", self.k, self.limit).into());
        }
        Ok(())
    }

    fn initialize(&mut self, _: f64, _: &Logger) -> Result<(), ModelError> {
        self.x = self.x0;
        Ok(())
    }

    fn do_step(&mut self, _: f64, h: f64, _: &Logger) -> Result<(), ModelError> {
        if self.u < -100.0 {
            panic!("negative input reached the model");
        }
        self.x += self.u * h;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.y = self.k * self.u + self.x;
        self.x_out = self.x;
        Ok(())
    }
}

pub const U: u32 = 0;
pub const Y: u32 = 1;
pub const X: u32 = 2;
pub const K: u32 = 3;
pub const LIMIT: u32 = 4;
pub const X0: u32 = 5;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;

/// Every message the FMUs log, as "LEVEL instance: message" (fmi-sys' C handler formats
/// the message and forwards it to the `log` crate).
struct Capture;

static MESSAGES: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        MESSAGES.lock().unwrap().push((
            record.target().to_string(),
            format!("{}: {}", record.level(), record.args()),
        ));
    }
    fn flush(&self) {}
}

static CAPTURE: Capture = Capture;

/// What the instance named `name` logged so far, one message per line.
pub fn log_of(name: &str) -> String {
    MESSAGES
        .lock()
        .unwrap()
        .iter()
        .filter(|(who, _)| who == name)
        .map(|(_, m)| m.as_str())
        .collect::<Vec<_>>()
        .join("\n")
}

pub fn callbacks() -> fmi2CallbackFunctions {
    let _ = log::set_logger(&CAPTURE);
    log::set_max_level(log::LevelFilter::Trace);
    fmi2CallbackFunctions {
        logger: Some(fmu::sys::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

pub fn guid() -> CString {
    CString::new(fmu::guid::<Integrator>().unwrap()).unwrap()
}

/// The callbacks every instance of these tests gets (they must outlive the instances).
struct Shared(fmi2CallbackFunctions);

// SAFETY: the struct holds function pointers and a NULL environment, never written.
unsafe impl Sync for Shared {}
// SAFETY: as above.
unsafe impl Send for Shared {}

static SHARED: std::sync::LazyLock<Shared> = std::sync::LazyLock::new(|| Shared(callbacks()));

/// The callbacks every instance of these tests gets: its messages to [`log_of`].
pub fn shared() -> &'static fmi2CallbackFunctions {
    &SHARED.0
}

/// A new instance named `name` (each test its own name, so logs do not mix); a failure
/// shows what the instance logged.
pub fn instantiate(name: &str) -> fmi2Component {
    let callbacks = &SHARED.0;
    let name = CString::new(name).unwrap();
    let guid = guid();
    // SAFETY: all arguments are valid for the call; the callbacks live forever.
    let c = unsafe {
        fmi2::instantiate::<Integrator>(
            name.as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        )
    };
    assert!(!c.is_null(), "{}", log_of(name.to_str().unwrap()));
    c
}

/// An instance in StepComplete at t = 0 (stop time `stop` if given).
pub fn initialized(name: &str, stop: Option<f64>) -> fmi2Component {
    let c = instantiate(name);
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(
            fmi2::setup_experiment::<Integrator>(
                c,
                0,
                0.0,
                0.0,
                stop.is_some() as i32,
                stop.unwrap_or(0.0)
            ),
            OK
        );
        assert_eq!(fmi2::enter_initialization_mode::<Integrator>(c), OK);
        assert_eq!(fmi2::exit_initialization_mode::<Integrator>(c), OK);
    }
    c
}

pub fn set(c: fmi2Component, vr: u32, value: f64) -> fmi2Status {
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe { fmi2::set_real::<Integrator>(c, &vr, 1, &value) }
}

pub fn get(c: fmi2Component, vr: u32) -> Option<f64> {
    let mut v = f64::NAN;
    // SAFETY: live instances and valid pointers, as a master must pass them.
    let status = unsafe { fmi2::get_real::<Integrator>(c, &vr, 1, &mut v) };
    (status == OK).then_some(v)
}

pub fn step(c: fmi2Component, t: f64, h: f64) -> fmi2Status {
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe { fmi2::do_step::<Integrator>(c, t, h, 1) }
}

pub fn free(c: fmi2Component) {
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe { fmi2::free_instance::<Integrator>(c) }
}
