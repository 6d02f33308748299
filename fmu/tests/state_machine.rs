//! The export layer's FMI 2.0 behaviour through its C API, with a tiny model: the call
//! sequence, the Error state, fresh outputs, time checks, FMU states, logging, panics.

mod common;

use std::ffi::CString;

use common::*;
use fmu::sys::*;
use fmu::{Model, fmi2};

#[test]
fn outputs_after_a_step_are_those_of_the_new_state() {
    let c = initialized("fresh", None);
    assert_eq!(set(c, U, 1.0), OK);
    assert_eq!(get(c, Y), Some(2.0)); // k·u + x = 2·1 + 0
    assert_eq!(step(c, 0.0, 0.5), OK);
    // x = 0.5 now: y must say so without the input being set again.
    assert_eq!(get(c, X), Some(0.5));
    assert_eq!(get(c, Y), Some(2.5));
    assert_eq!(set(c, U, 1.0), OK);
    assert_eq!(get(c, Y), Some(2.5));
    free(c);
}

#[test]
fn a_step_must_be_positive_and_stay_within_the_stop_time() {
    let c = initialized("time", Some(1.0));
    assert_eq!(step(c, 0.0, 0.0), ERROR);
    assert!(
        log_of("time").contains("communicationStepSize 0 must be > 0"),
        "{}",
        log_of("time")
    );
    free(c);
    let c = initialized("time2", Some(1.0));
    assert_eq!(step(c, 0.0, -0.1), ERROR);
    free(c);
    let c = initialized("time3", Some(1.0));
    assert_eq!(step(c, 0.0, 0.5), OK);
    assert_eq!(step(c, 0.5, 0.5), OK);
    assert_eq!(step(c, 1.0, 0.1), ERROR);
    assert!(
        log_of("time3").contains("would go past stopTime 1"),
        "{}",
        log_of("time3")
    );
    free(c);
    let c = instantiate("time4");
    assert_eq!(
        // SAFETY: live instances and valid pointers, as a master must pass them.
        unsafe { fmi2::setup_experiment::<Integrator>(c, 0, 0.0, 2.0, 1, 1.0) },
        ERROR
    );
    assert!(log_of("time4").contains("stopTime 1 is before startTime 2"));
    free(c);
}

#[test]
fn after_an_error_only_getters_states_reset_and_free_work() {
    let c = initialized("error", None);
    assert_eq!(set(c, 9999, 1.0), ERROR);
    let log = log_of("error");
    assert!(
        log.contains("there is no variable with value reference 9999"),
        "{log}"
    );
    assert!(
        log.contains("the instance is now in the Error state"),
        "{log}"
    );
    assert_eq!(step(c, 0.0, 0.1), ERROR);
    assert_eq!(set(c, U, 1.0), ERROR);
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(fmi2::terminate::<Integrator>(c), ERROR);
        assert_eq!(fmi2::enter_initialization_mode::<Integrator>(c), ERROR);
        assert_eq!(fmi2::exit_initialization_mode::<Integrator>(c), ERROR);
        assert_eq!(
            fmi2::setup_experiment::<Integrator>(c, 0, 0.0, 0.0, 0, 0.0),
            ERROR
        );
    }
    assert!(log_of("error").contains("fmi2DoStep is not allowed in state Error"));
    assert_eq!(get(c, X), Some(0.0));
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(fmi2::get_fmu_state::<Integrator>(c, &mut state), OK);
        assert_eq!(fmi2::free_fmu_state::<Integrator>(c, &mut state), OK);
        assert_eq!(fmi2::reset::<Integrator>(c), OK);
        assert_eq!(fmi2::enter_initialization_mode::<Integrator>(c), OK);
        assert_eq!(fmi2::exit_initialization_mode::<Integrator>(c), OK);
    }
    assert_eq!(step(c, 0.0, 0.1), OK);
    free(c);
}

#[test]
fn a_state_taken_before_an_error_restores_the_instance() {
    let c = initialized("restore", None);
    set(c, U, 1.0);
    step(c, 0.0, 0.1);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(fmi2::get_fmu_state::<Integrator>(c, &mut state), OK);
        assert_eq!(step(c, 5.0, 0.1), ERROR); // wrong time
        assert_eq!(step(c, 0.1, 0.1), ERROR); // Error state
        assert_eq!(fmi2::set_fmu_state::<Integrator>(c, state), OK);
        assert_eq!(step(c, 0.1, 0.1), OK);
        assert_eq!(get(c, X), Some(0.2));
        assert_eq!(fmi2::free_fmu_state::<Integrator>(c, &mut state), OK);
    }
    free(c);
}

#[test]
fn a_refused_set_writes_nothing_and_cross_checks_run_in_every_state() {
    let c = instantiate("atomic");
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        let vrs = [X0, K];
        assert_eq!(
            fmi2::set_real::<Integrator>(c, vrs.as_ptr(), 2, [5.0, -1.0].as_ptr()),
            ERROR
        );
        assert!(log_of("atomic").contains("k = -1 must be > 0"));
        assert_eq!(fmi2::reset::<Integrator>(c), OK);
        assert_eq!(fmi2::enter_initialization_mode::<Integrator>(c), OK);
        assert_eq!(get(c, X), Some(0.0)); // x0 was not written
        assert_eq!(fmi2::exit_initialization_mode::<Integrator>(c), OK);
        // Tunable, after initialization: the cross-parameter check still applies.
        assert_eq!(set(c, K, 20.0), ERROR);
        assert!(log_of("atomic").contains("k = 20 must stay below limit = 10; none of the values"));
        assert_eq!(get(c, Y), Some(0.0));
        assert_eq!(fmi2::reset::<Integrator>(c), OK);
        assert_eq!(fmi2::enter_initialization_mode::<Integrator>(c), OK);
        // Together in one call the pair is consistent.
        let vrs = [LIMIT, K];
        assert_eq!(
            fmi2::set_real::<Integrator>(c, vrs.as_ptr(), 2, [30.0, 20.0].as_ptr()),
            OK
        );
    }
    free(c);
}

#[test]
fn states_are_checked_before_they_are_used() {
    let a = initialized("states_a", None);
    let b = initialized("states_b", None);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(fmi2::get_fmu_state::<Integrator>(a, &mut state), OK);
        // Another instance's state, a made-up pointer: refused, never dereferenced.
        assert_eq!(fmi2::set_fmu_state::<Integrator>(b, state), ERROR);
        assert!(log_of("states_b").contains("is not an FMU state of this instance"));
        let mut bogus = 0x1234usize as fmi2FMUstate;
        assert_eq!(fmi2::free_fmu_state::<Integrator>(a, &mut bogus), ERROR);
        let stale = state;
        assert_eq!(fmi2::free_fmu_state::<Integrator>(a, &mut state), OK);
        assert!(state.is_null());
        assert_eq!(fmi2::reset::<Integrator>(a), OK);
        assert_eq!(fmi2::set_fmu_state::<Integrator>(a, stale), ERROR);
        let mut size = 0usize;
        assert_eq!(
            fmi2::serialized_fmu_state_size::<Integrator>(b, stale, &mut size),
            ERROR
        );
    }
    free(a);
    free(b);
}

#[test]
fn serialization_accepts_a_larger_buffer_and_checks_guid_and_layout() {
    let c = initialized("serial", None);
    set(c, U, 3.0);
    step(c, 0.0, 1.0);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(fmi2::get_fmu_state::<Integrator>(c, &mut state), OK);
        let mut size = 0usize;
        assert_eq!(
            fmi2::serialized_fmu_state_size::<Integrator>(c, state, &mut size),
            OK
        );
        let mut bytes = vec![0xAAu8; size + 32];
        let p = bytes.as_mut_ptr().cast::<fmi2Byte>();
        assert_eq!(
            fmi2::serialize_fmu_state::<Integrator>(c, state, p, size - 1),
            ERROR
        );
        assert_eq!(fmi2::reset::<Integrator>(c), OK);
        assert_eq!(
            fmi2::serialize_fmu_state::<Integrator>(c, state, p, size + 32),
            OK
        );
        assert!(bytes[size..].iter().all(|&b| b == 0xAA));
        // The whole larger vector reads back: the bytes carry their length.
        let mut restored: fmi2FMUstate = std::ptr::null_mut();
        let q = bytes.as_ptr().cast::<fmi2Byte>();
        assert_eq!(
            fmi2::deserialize_fmu_state::<Integrator>(c, q, size + 32, &mut restored),
            OK
        );
        assert_eq!(fmi2::set_fmu_state::<Integrator>(c, restored), OK);
        assert_eq!(get(c, X), Some(3.0));
        // A different data layout behind the same GUID is refused by name.
        let other = initialized_other("serial_other");
        let mut into: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmi2::deserialize_fmu_state::<Wider>(other, q, size, &mut into),
            ERROR
        );
        let log = log_of("serial_other");
        assert!(
            log.contains("data layout") && log.contains("differs from this binary's"),
            "{log}"
        );
        fmi2::free_instance::<Wider>(other);
        assert_eq!(fmi2::free_fmu_state::<Integrator>(c, &mut restored), OK);
        assert_eq!(fmi2::free_fmu_state::<Integrator>(c, &mut state), OK);
    }
    free(c);
}

/// The Integrator with one more private field: the same modelDescription (so the same
/// GUID), another layout of its data.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
struct Wider {
    inner: Integrator,
    extra: f64,
}

impl Model for Wider {
    const INFO: fmu::model_description::ModelInfo = Integrator::INFO;
    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        use fmu::field;
        use fmu::model_description::units::ONE;
        use fmu::model_description::{Check, Variable};
        type V = Variable<Wider>;
        vec![
            V::input("u", ONE, "input", field!(inner.u)),
            V::output("y", ONE, "k u + x", field!(inner.y))
                .depends_on(&["u"])
                .initially_depends_on(&["k", "x0"]),
            V::output("x", ONE, "the state", field!(inner.x_out)).initially_depends_on(&["x0"]),
            V::parameter("k", None, Check::Positive, "gain", field!(inner.k)).tunable(),
            V::parameter(
                "limit",
                None,
                Check::Positive,
                "must stay above k",
                field!(inner.limit),
            )
            .tunable(),
            V::parameter("x0", None, Check::Finite, "initial state", field!(inner.x0)),
        ]
    }
    fn new() -> Self {
        Wider {
            inner: Integrator::new(),
            extra: 0.0,
        }
    }
    fn initialize(&mut self, t: f64, l: &fmu::Logger) -> Result<(), fmu::ModelError> {
        self.inner.initialize(t, l)
    }
    fn do_step(&mut self, t: f64, h: f64, l: &fmu::Logger) -> Result<(), fmu::ModelError> {
        self.inner.do_step(t, h, l)
    }
    fn calculate_outputs(&mut self) -> Result<(), fmu::ModelError> {
        self.inner.calculate_outputs()
    }
}

fn initialized_other(name: &str) -> fmi2Component {
    assert_eq!(fmu::guid::<Wider>(), fmu::guid::<Integrator>());
    let callbacks = Box::leak(Box::new(callbacks()));
    let name = CString::new(name).unwrap();
    // SAFETY: valid arguments; the callbacks are leaked, so they outlive the instance.
    let c = unsafe {
        fmi2::instantiate::<Wider>(
            name.as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid().as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        )
    };
    assert!(!c.is_null());
    c
}

#[test]
fn status_queries_and_unsupported_functions_check_the_state_first() {
    let c = instantiate("status");
    let mut t = 0.0;
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(
            fmi2::get_real_status::<Integrator>(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t),
            ERROR
        );
        assert!(
            log_of("status").contains("fmi2GetRealStatus is not allowed in state Instantiated")
        );
    }
    free(c);
    let c = initialized("status2", None);
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        step(c, 0.0, 0.25);
        assert_eq!(
            fmi2::get_real_status::<Integrator>(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t),
            OK
        );
        assert_eq!(t, 0.25);
        let mut i = 0;
        assert_eq!(
            fmi2::get_integer_status::<Integrator>(c, 0, &mut i),
            DISCARD
        );
        // A discard changes nothing: the instance steps on.
        assert_eq!(step(c, 0.25, 0.25), OK);
        let (vr, mut dv) = (Y, 0.0);
        assert_eq!(
            fmi2::get_directional_derivative::<Integrator>(c, &vr, 1, &U, 1, &1.0, &mut dv),
            ERROR
        );
        assert!(log_of("status2").contains("does not provide directional derivatives"));
        assert_eq!(fmi2::cancel_step::<Integrator>(c), ERROR);
    }
    free(c);
}

#[test]
fn instantiation_refuses_an_empty_name_and_a_foreign_resource_uri() {
    let callbacks = callbacks();
    let guid = guid();
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        let c = fmi2::instantiate::<Integrator>(
            c"".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(log_of("").contains("instanceName is empty"));
        let c = fmi2::instantiate::<Integrator>(
            c"web".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            c"http://example.com/r".as_ptr(),
            &callbacks,
            0,
            0,
        );
        assert!(c.is_null());
        let log = log_of("web");
        assert!(
            log.contains("fmuResourceLocation http://example.com/r is not a file: URI"),
            "{log}"
        );
        assert!(!log.contains("GUID"), "{log}");
    }
}

#[test]
fn logging_categories_do_what_they_say() {
    let c = initialized("logging", None);
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        let off = [c"logStatusError".as_ptr()];
        assert_eq!(
            fmi2::set_debug_logging::<Integrator>(c, 0, 1, off.as_ptr()),
            OK
        );
        assert_eq!(set(c, 9999, 1.0), ERROR);
        assert!(!log_of("logging").contains("9999"), "{}", log_of("logging"));
        // An unknown name changes nothing, not even the names before it.
        let on = [c"logStatusError".as_ptr(), c"bogus".as_ptr()];
        assert_eq!(
            fmi2::set_debug_logging::<Integrator>(c, 1, 2, on.as_ptr()),
            ERROR
        );
        assert_eq!(set(c, 9998, 1.0), ERROR);
        assert!(!log_of("logging").contains("9998"));
        let refusals = || {
            log_of("logging")
                .matches("not allowed in state Error")
                .count()
        };
        assert_eq!(refusals(), 0);
        assert_eq!(
            fmi2::set_debug_logging::<Integrator>(c, 1, 0, std::ptr::null()),
            OK
        );
        assert_eq!(set(c, 9997, 1.0), ERROR);
        assert_eq!(refusals(), 1, "{}", log_of("logging"));
    }
    free(c);
}

#[test]
fn a_panic_in_the_model_becomes_fmi2error_and_reset_recovers() {
    let c = initialized("fragile", None);
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    set(c, U, -1000.0);
    let status = step(c, 0.0, 0.1);
    std::panic::set_hook(previous);
    assert_eq!(status, ERROR);
    let log = log_of("fragile");
    assert!(
        log.contains("fmi2DoStep: internal error: negative input reached the model"),
        "{log}"
    );
    assert_eq!(step(c, 0.0, 0.1), ERROR);
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(fmi2::reset::<Integrator>(c), OK);
        assert_eq!(fmi2::enter_initialization_mode::<Integrator>(c), OK);
        assert_eq!(fmi2::exit_initialization_mode::<Integrator>(c), OK);
    }
    assert_eq!(step(c, 0.0, 0.1), OK);
    free(c);
}

/// With the hook an FMU library installs, a panic reaches the master's logger with its
/// location, and nothing reaches stderr. Checked in a child process, whose stderr is ours
/// to read.
#[test]
fn a_panic_prints_nothing_on_stderr_in_an_fmu_library() {
    if std::env::var_os("QUADFMU_PANIC_CHILD").is_some() {
        fmu::panic::quiet();
        let c = initialized("quiet", None);
        set(c, U, -1000.0);
        assert_eq!(step(c, 0.0, 0.1), ERROR);
        let log = log_of("quiet");
        assert!(
            log.contains("negative input reached the model (at fmu/tests/common/mod.rs:"),
            "{log}"
        );
        println!("child done");
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_panic_prints_nothing_on_stderr_in_an_fmu_library",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env("QUADFMU_PANIC_CHILD", "1")
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("child done"), "{stdout}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// A model whose constructor panics: the description functions say so in their text.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
struct Broken;

impl Model for Broken {
    const INFO: fmu::model_description::ModelInfo = Integrator::INFO;
    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        Vec::new()
    }
    fn new() -> Self {
        panic!("no defaults")
    }
    fn initialize(&mut self, _: f64, _: &fmu::Logger) -> Result<(), fmu::ModelError> {
        Ok(())
    }
    fn do_step(&mut self, _: f64, _: f64, _: &fmu::Logger) -> Result<(), fmu::ModelError> {
        Ok(())
    }
    fn calculate_outputs(&mut self) -> Result<(), fmu::ModelError> {
        Ok(())
    }
}

#[test]
fn the_description_functions_never_unwind() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut buffer = vec![0u8; 256];
    // SAFETY: live instances and valid pointers, as a master must pass them.
    let n = unsafe {
        fmi2::describe::<Broken>(
            fmi2::Text::ModelDescription,
            std::ptr::null(),
            buffer.as_mut_ptr().cast(),
            buffer.len(),
        )
    };
    std::panic::set_hook(previous);
    let text = String::from_utf8_lossy(&buffer[..n.min(255)]).to_string();
    assert!(
        text.starts_with("error: internal error: no defaults"),
        "{text}"
    );
}

#[test]
fn null_pointers_are_refused() {
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(
            fmi2::do_step::<Integrator>(std::ptr::null_mut(), 0.0, 0.1, 1),
            ERROR
        );
        let guid = guid();
        let c = fmi2::instantiate::<Integrator>(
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
    let c = initialized("nulls", None);
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        assert_eq!(
            fmi2::get_real::<Integrator>(c, std::ptr::null(), 2, std::ptr::null_mut()),
            ERROR
        );
        assert!(log_of("nulls").contains("vr is NULL but 2 values were announced"));
    }
    free(c);
}
