//! Heap held by one live instance, counted per thread by the allocator every binary that
//! links this crate uses: a test counts only its own thread's allocations, so the memory
//! checks run beside the others in one test binary.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fmu::sys::*;
use fmu::{Model, fmi2};

struct Counting;

thread_local! {
    // Const-initialised and without a destructor: reading it allocates nothing and works
    // while a thread is torn down.
    static BYTES: Cell<isize> = const { Cell::new(0) };
}

fn count(delta: isize) {
    let _ = BYTES.try_with(|b| b.set(b.get() + delta));
}

/// Bytes this thread holds on the heap now (allocated minus freed since it started).
pub fn held() -> isize {
    BYTES.try_with(Cell::get).unwrap_or(0)
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counter is a
// thread-local cell and allocates nothing.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size() as isize);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        count(-(layout.size() as isize));
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size as isize - layout.size() as isize);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Bytes held by an initialized instance of `M` after one step (the shared variable
/// table, built once per process, not counted); panics if `fmi2FreeInstance` leaves any
/// behind, FMU states the master did not free included.
pub fn live_bytes<M: Model>() -> isize {
    let make = || {
        let c = crate::instantiate::<M>();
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
    let before = held();
    let c = make();
    let live = held() - before;
    for _ in 0..10 {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a live instance and a NULL state variable to fill.
        let status = unsafe { fmi2::get_fmu_state::<M>(c, &mut state) };
        assert_eq!(status, fmi2Status_fmi2OK);
    }
    // SAFETY: as above.
    unsafe { fmi2::free_instance::<M>(c) };
    let left = held() - before;
    assert_eq!(
        left,
        0,
        "{}: {left} bytes left after fmi2FreeInstance",
        M::INFO.model_name
    );
    live
}
