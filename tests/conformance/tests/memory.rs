//! Heap held by one live instance of each model, counted by this test binary's allocator
//! (the shared variable table is built once per process and not counted). One test, so
//! that nothing else allocates meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::ffi::CString;
use std::sync::atomic::{AtomicIsize, Ordering};

use fmu::sys::*;
use fmu::{Model, api};

struct Counting;

static BYTES: AtomicIsize = AtomicIsize::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator; the counter is
// an atomic and allocates nothing.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        BYTES.fetch_add(layout.size() as isize, Ordering::SeqCst);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        BYTES.fetch_sub(layout.size() as isize, Ordering::SeqCst);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Bytes held by an initialized instance of `M`; and none left after it is freed.
fn live_bytes<M: Model>() -> isize {
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let name = CString::new("memory").unwrap();
    let guid = CString::new(fmu::guid::<M>().unwrap()).unwrap();
    let make = || {
        // SAFETY: valid arguments; the callbacks outlive the instance.
        let c = unsafe {
            api::instantiate::<M>(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(api::enter_initialization_mode::<M>(c), fmi2Status_fmi2OK);
            assert_eq!(api::exit_initialization_mode::<M>(c), fmi2Status_fmi2OK);
            assert_eq!(api::do_step::<M>(c, 0.0, 1e-3, 1), fmi2Status_fmi2OK);
        }
        c
    };
    // SAFETY: a live instance, freed once.
    unsafe { api::free_instance::<M>(make()) }; // builds the shared table
    let before = BYTES.load(Ordering::SeqCst);
    let c = make();
    let live = BYTES.load(Ordering::SeqCst) - before;
    // SAFETY: as above.
    unsafe { api::free_instance::<M>(c) };
    assert_eq!(
        BYTES.load(Ordering::SeqCst),
        before,
        "{} leaks",
        M::INFO.model_name
    );
    live
}

#[test]
fn a_live_instance_holds_at_most_4_kib() {
    for (name, bytes) in [
        ("Quadrotor", live_bytes::<quadrotor_plant::Quadrotor>()),
        ("CascadedPid", live_bytes::<cascaded_pid::CascadedPid>()),
        ("Trajectory", live_bytes::<trajectory::Trajectory>()),
    ] {
        println!("{name}: {bytes} bytes per live instance");
        assert!(bytes <= 4096, "{name}: {bytes} bytes per live instance");
    }
}
