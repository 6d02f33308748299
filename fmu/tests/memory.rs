//! Heap use of the export layer, counted by this test binary's allocator: what a live
//! instance holds, and that fmi2FreeInstance frees everything, FMU states the master
//! left behind included. One test, so that nothing else allocates meanwhile.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

use common::*;
use fmu::api;
use fmu::sys::fmi2FMUstate;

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

#[test]
fn an_instance_is_small_and_frees_everything() {
    // The shared variable table and the logger's first use allocate once per process.
    let warm = initialized("warm", None);
    free(warm);
    let before = BYTES.load(Ordering::SeqCst);
    let c = initialized("memory", None);
    let live = BYTES.load(Ordering::SeqCst) - before;
    assert!(live <= 4096, "a live instance holds {live} bytes");
    // SAFETY: live instances and valid pointers, as a master must pass them.
    unsafe {
        for _ in 0..10 {
            let mut state: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(api::get_fmu_state::<Integrator>(c, &mut state), OK);
        }
    }
    assert!(BYTES.load(Ordering::SeqCst) > before + live);
    free(c);
    let after = BYTES.load(Ordering::SeqCst);
    assert_eq!(
        after,
        before,
        "{} bytes left after fmi2FreeInstance",
        after - before
    );
    assert_eq!(LIVE.load(Ordering::SeqCst), 0);
}
