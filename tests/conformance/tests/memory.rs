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
    ] {
        println!("{name}: {bytes} bytes per live instance");
        assert!(bytes <= 4096, "{name}: {bytes} bytes per live instance");
    }
}

#[test]
fn a_world_holds_at_most_8_kib() {
    // The World holds 32 vehicle slots (position and six outputs each).
    let bytes = live_bytes::<world::World>();
    println!("World: {bytes} bytes per live instance (32 slots)");
    assert!(bytes <= 8 * 1024, "World: {bytes} bytes per live instance");
}

#[test]
fn a_swarm_holds_at_most_12_kib() {
    // The Swarm holds 32 vehicle slots (measured state and reference agent each).
    let bytes = live_bytes::<swarm::Swarm>();
    println!("Swarm: {bytes} bytes per live instance (32 slots)");
    assert!(bytes <= 12 * 1024, "Swarm: {bytes} bytes per live instance");
}
