//! Heap held by one live instance of each model but the drop-in controllers (each checks
//! itself: `conformance::drop_in_tests!`), counted per thread by this crate's allocator
//! (the shared variable table is built once per process and not counted), and that
//! fmi2FreeInstance gives it all back, FMU states the master left behind included.

use conformance::memory::live_bytes;

#[test]
fn a_live_instance_holds_at_most_4_kib() {
    for (name, bytes) in [
        ("Quadrotor", live_bytes::<plant::Quadrotor>()),
        ("Trajectory", live_bytes::<trajectory::Trajectory>()),
        ("Avoidance", live_bytes::<avoidance::Avoidance>()),
    ] {
        println!("{name}: {bytes} bytes per live instance");
        assert!(bytes <= 4096, "{name}: {bytes} bytes per live instance");
    }
}

#[test]
fn a_world_holds_at_most_32_kib() {
    // The World holds 32 vehicle slots (state, perception and 8 rays each: 0.3 KiB),
    // each slot's range noise for the step, and the layer's copy of its ~1200 variables
    // (24 KiB measured when the rays came in).
    let bytes = live_bytes::<world::World>();
    println!("World: {bytes} bytes per live instance (32 slots)");
    assert!(bytes <= 32 * 1024, "World: {bytes} bytes per live instance");
}
