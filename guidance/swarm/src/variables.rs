//! The Swarm's variable table: the parameters, then for each vehicle slot k (1-based in
//! the names) its measured state in and its reference out.
//!
//! Dependencies: no output depends directly on an input. The references are the reference
//! agents' states, advanced in `do_step` (the inputs are read there, at the first step
//! and for `arrived_k`), so an output changes only at a step. In Initialization Mode the
//! reference starts at the vehicle's own measured state, which each output lists.

use std::sync::OnceLock;

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Field, Variable};

use crate::{MAX_VEHICLES, Swarm};

type V = Variable<Swarm>;

/// Each slot's Initialization Mode dependencies (dependencies are `'static`).
struct Initial {
    x: &'static [&'static str],
    y: &'static [&'static str],
    z: &'static [&'static str],
    vxy: &'static [&'static str],
    vz: &'static [&'static str],
    arrived: &'static [&'static str],
}

fn initial() -> &'static [Initial] {
    static INITIAL: OnceLock<Vec<Initial>> = OnceLock::new();
    INITIAL.get_or_init(|| {
        let leak = |v: &[String]| -> &'static [&'static str] {
            Vec::leak(v.iter().map(|s| &*String::leak(s.clone())).collect())
        };
        (1..=MAX_VEHICLES)
            .map(|k| {
                let own = |a: &str| format!("{a}_{k}");
                let with = |names: &[String], parameters: &[&str]| {
                    let mut v = names.to_vec();
                    v.extend(parameters.iter().map(|p| p.to_string()));
                    leak(&v)
                };
                Initial {
                    x: with(&[own("x")], &["vehicles"]),
                    y: with(&[own("y")], &["vehicles"]),
                    z: with(&[own("z")], &["vehicles"]),
                    vxy: with(
                        &[own("vx"), own("vy")],
                        &["vehicles", "start_time", "max_speed"],
                    ),
                    vz: with(&[own("vz")], &["vehicles", "max_speed"]),
                    arrived: with(
                        &[own("x"), own("y"), own("z")],
                        &["vehicles", "goals", "arrival_tolerance"],
                    ),
                }
            })
            .collect()
    })
}

/// Slot `K`'s variables (the field accessors must be plain functions, hence the const).
#[rustfmt::skip]
fn slot<const K: usize>() -> Vec<V> {
    let (n, i) = (K + 1, &initial()[K]);
    let out = |v: V, initially: &'static [&'static str]| v.discrete().initially_depends_on(initially);
    vec![
        V::input(format!("x_{n}"), METER, "Measured position x of vehicle k (k in the name; its Quadrotor's x)", Field::new(|m: &mut Swarm| &mut m.slots[K].position[0])),
        V::input(format!("y_{n}"), METER, "Measured position y of vehicle k", Field::new(|m: &mut Swarm| &mut m.slots[K].position[1])),
        V::input(format!("z_{n}"), METER, "Measured position z (up) of vehicle k", Field::new(|m: &mut Swarm| &mut m.slots[K].position[2])),
        V::input(format!("vx_{n}"), METER_PER_SECOND, "Measured velocity x of vehicle k", Field::new(|m: &mut Swarm| &mut m.slots[K].velocity[0])),
        V::input(format!("vy_{n}"), METER_PER_SECOND, "Measured velocity y of vehicle k", Field::new(|m: &mut Swarm| &mut m.slots[K].velocity[1])),
        V::input(format!("vz_{n}"), METER_PER_SECOND, "Measured velocity z (up) of vehicle k", Field::new(|m: &mut Swarm| &mut m.slots[K].velocity[2])),
        out(V::output(format!("x_ref_{n}"), METER, "Reference position x of vehicle k (its controller's x_ref)", Field::new(|m: &mut Swarm| &mut m.slots[K].p_ref[0])), i.x),
        out(V::output(format!("y_ref_{n}"), METER, "Reference position y of vehicle k", Field::new(|m: &mut Swarm| &mut m.slots[K].p_ref[1])), i.y),
        out(V::output(format!("z_ref_{n}"), METER, "Reference position z of vehicle k: from its take-off height to its goal's", Field::new(|m: &mut Swarm| &mut m.slots[K].p_ref[2])), i.z),
        out(V::output(format!("vx_ref_{n}"), METER_PER_SECOND, "Reference velocity x of vehicle k: its ORCA velocity", Field::new(|m: &mut Swarm| &mut m.slots[K].v_ref[0])), i.vxy),
        out(V::output(format!("vy_ref_{n}"), METER_PER_SECOND, "Reference velocity y of vehicle k: its ORCA velocity", Field::new(|m: &mut Swarm| &mut m.slots[K].v_ref[1])), i.vxy),
        out(V::output(format!("vz_ref_{n}"), METER_PER_SECOND, "Reference velocity z of vehicle k", Field::new(|m: &mut Swarm| &mut m.slots[K].v_ref[2])), i.vz),
        out(V::output(format!("ax_ref_{n}"), METER_PER_SECOND2, "Reference acceleration x of vehicle k: the velocity's change over the step, at most max_accel", Field::new(|m: &mut Swarm| &mut m.slots[K].a_ref[0])), &[]),
        out(V::output(format!("ay_ref_{n}"), METER_PER_SECOND2, "Reference acceleration y of vehicle k", Field::new(|m: &mut Swarm| &mut m.slots[K].a_ref[1])), &[]),
        out(V::output(format!("az_ref_{n}"), METER_PER_SECOND2, "Reference acceleration z of vehicle k", Field::new(|m: &mut Swarm| &mut m.slots[K].a_ref[2])), &[]),
        out(V::output(format!("psi_ref_{n}"), RADIAN, "Reference yaw angle of vehicle k: yaw (0 in the slots not in use)", Field::new(|m: &mut Swarm| &mut m.slots[K].psi_ref)), &["vehicles", "yaw"]),
        V::boolean_output(format!("arrived_{n}"), "Vehicle k was within arrival_tolerance of its goal (3-D) at the start of the last step", Field::new(|m: &mut Swarm| &mut m.slots[K].arrived)).initially_depends_on(i.arrived),
    ]
}

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut table = vec![
        V::integer_parameter("vehicles", Range(1.0, MAX_VEHICLES as f64), "How many vehicles the swarm flies: slots 1 to vehicles (at most 16; the packager sets it)", field!(params.vehicles)),
        V::string_parameter("goals", "One goal per vehicle in use, \"x y z; x y z; ...\" (inertial frame, z up, metres), in the vehicles' order", field!(params.goals)),
        V::parameter("start_time", unit(SECOND), Finite, "When the vehicles leave for their goals; before it each holds its first measured x, y and climbs to its goal's altitude", field!(params.start_time)),
        V::parameter("max_speed", unit(METER_PER_SECOND), Positive, "Preferred (and greatest) horizontal speed; also the greatest climb rate", field!(params.max_speed)),
        V::parameter("keep_right", unit(RADIAN), Range(0.0, 1.5), "ORCA stalls in perfect symmetry: a vehicle with neighbours turns its preferred velocity this far clockwise, so vehicles meeting head-on pass on the right and a crowd at a crossing turns as a roundabout", field!(params.keep_right)).display_unit("deg"),
        V::parameter("max_accel", unit(METER_PER_SECOND2), Positive, "How fast the preferred velocity may change, and the bound on the reference acceleration", field!(params.max_accel)),
        V::parameter("radius", unit(METER), Positive, "Safety radius of each vehicle in ORCA: two references keep 2 radius apart (default: the World's vehicle_radius 0.45 m plus a 0.1 m margin for tracking)", field!(params.radius)),
        V::parameter("time_horizon", unit(SECOND), Positive, "ORCA's time horizon tau: the velocities chosen keep the references apart for this long", field!(params.time_horizon)),
        V::parameter("neighbor_dist", unit(METER), Positive, "Only vehicles nearer than this are avoided", field!(params.neighbor_dist)),
        V::parameter("goal_gain", unit(PER_SECOND), Positive, "Slows near the goal: preferred speed min(max_speed, goal_gain * distance)", field!(params.goal_gain)),
        V::parameter("arrival_tolerance", unit(METER), NonNegative, "A vehicle has arrived within this distance of its goal", field!(params.arrival_tolerance)),
        V::parameter("yaw", unit(RADIAN), Finite, "Reference yaw angle psi_ref of every vehicle", field!(params.yaw)),
    ];
    let slots = fmu::model_description::vehicle_slots!(slot);
    table.extend(slots.into_iter().flatten());
    table
}
