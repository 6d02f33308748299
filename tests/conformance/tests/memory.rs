//! Heap held by one live instance of each model, counted by this test binary's allocator
//! (the shared variable table is built once per process and not counted), and that
//! fmi2FreeInstance gives it all back, FMU states the master left behind included. One
//! test, so that nothing else allocates meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

use fmu::sys::*;
use fmu::{Model, fmi2};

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

/// Bytes held by an initialized instance of `M`; and none left after it is freed, with
/// FMU states the master did not free.
fn live_bytes<M: Model>() -> isize {
    let make = || {
        let c = conformance::instantiate::<M>();
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(fmi2::enter_initialization_mode::<M>(c), fmi2Status_fmi2OK);
            assert_eq!(fmi2::exit_initialization_mode::<M>(c), fmi2Status_fmi2OK);
            assert_eq!(fmi2::do_step::<M>(c, 0.0, 1e-3, 1), fmi2Status_fmi2OK);
        }
        c
    };
    // SAFETY: a live instance, freed once.
    unsafe { fmi2::free_instance::<M>(make()) }; // builds the shared table
    let before = BYTES.load(Ordering::SeqCst);
    let c = make();
    let live = BYTES.load(Ordering::SeqCst) - before;
    for _ in 0..10 {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a live instance and a NULL state variable to fill.
        let status = unsafe { fmi2::get_fmu_state::<M>(c, &mut state) };
        assert_eq!(status, fmi2Status_fmi2OK);
    }
    // SAFETY: as above.
    unsafe { fmi2::free_instance::<M>(c) };
    let left = BYTES.load(Ordering::SeqCst) - before;
    assert_eq!(
        left,
        0,
        "{}: {left} bytes left after fmi2FreeInstance",
        M::INFO.model_name
    );
    live
}

#[test]
fn a_live_instance_holds_at_most_4_kib() {
    for (name, bytes) in [
        ("Quadrotor", live_bytes::<plant::Quadrotor>()),
        ("CascadedPid", live_bytes::<cascaded_pid::CascadedPid>()),
        ("Trajectory", live_bytes::<trajectory::Trajectory>()),
        ("Se3Geometric", live_bytes::<se3_geometric::Se3Geometric>()),
        ("Lqr", live_bytes::<lqr::Lqr>()),
        ("SlidingMode", live_bytes::<sliding_mode::SlidingMode>()),
        ("Backstepping", live_bytes::<backstepping::Backstepping>()),
    ] {
        println!("{name}: {bytes} bytes per live instance");
        assert!(bytes <= 4096, "{name}: {bytes} bytes per live instance");
    }
    // In the same test: the allocation counter is global, tests run in parallel.
    // The World holds 32 vehicle slots (position and six outputs each).
    let bytes = live_bytes::<world::World>();
    println!("World: {bytes} bytes per live instance (32 slots)");
    assert!(bytes <= 8 * 1024, "World: {bytes} bytes per live instance");
    // The Mpc also keeps its QP's data and two warm starts (N = 20: 60 variables, 100
    // constraints); OSQP's own workspace is allocated by its C code and not counted here.
    let bytes = live_bytes::<mpc::Mpc>();
    println!("Mpc: {bytes} bytes per live instance (without OSQP's C workspace)");
    assert!(bytes <= 32 * 1024, "Mpc: {bytes} bytes per live instance");
}
