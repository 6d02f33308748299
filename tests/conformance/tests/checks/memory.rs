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
fn a_world_holds_at_most_16_kib() {
    // The World holds 16 vehicle slots (state, perception and 8 rays each: 0.3 KiB),
    // each slot's range noise for the step, and the layer's copy of its ~600 variables
    // (12.6 KiB measured with 16 slots; 24 KiB with the 32 it had before).
    let bytes = live_bytes::<world::World>();
    println!("World: {bytes} bytes per live instance (16 slots)");
    assert!(bytes <= 16 * 1024, "World: {bytes} bytes per live instance");
}

#[test]
fn a_downwash_holds_at_most_8_kib() {
    // As the World: 16 vehicle slots (position, wind and force each, 0.9 KiB) and the export
    // layer's per-variable buffers for 125 variables (2.2 KiB measured in all).
    let bytes = live_bytes::<downwash::Downwash>();
    println!("Downwash: {bytes} bytes per live instance (16 slots)");
    assert!(
        bytes <= 8 * 1024,
        "Downwash: {bytes} bytes per live instance"
    );
}

#[test]
fn a_swarm_holds_at_most_12_kib() {
    // The Swarm holds 16 vehicle slots (measured state and reference agent each).
    let bytes = live_bytes::<swarm::Swarm>();
    println!("Swarm: {bytes} bytes per live instance (16 slots)");
    assert!(bytes <= 12 * 1024, "Swarm: {bytes} bytes per live instance");
}
