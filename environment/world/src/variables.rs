//! The World's variable table: the parameters, then for each vehicle slot k (1-based in
//! the names) its position inputs and its outputs.

use std::sync::OnceLock;

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Field, Variable};

use crate::{MAX_RAYS, MAX_VEHICLES, World};

type V = Variable<World>;

const PARAMETERS: &[&str] = &[
    "vehicles",
    "vehicle_radius",
    "range",
    "world",
    "world_file",
    "ray_directions",
    "ray_max_range",
    "ray_noise",
    "seed",
];

/// Names the dependency lists need, made once (dependencies are `'static`).
struct Names {
    /// Every position input.
    all: &'static [&'static str],
    /// Every position and velocity input.
    all_moving: &'static [&'static str],
    /// Each slot's own position inputs.
    own: Vec<&'static [&'static str]>,
    /// Every position input, and each slot's own attitude inputs (what its rays see).
    seen: Vec<&'static [&'static str]>,
    /// Slot k's ray outputs' names, `ray_j_k`.
    rays: Vec<Vec<String>>,
}

fn names() -> &'static Names {
    static NAMES: OnceLock<Names> = OnceLock::new();
    NAMES.get_or_init(|| {
        let leak = |v: Vec<String>| -> &'static [&'static str] {
            Vec::leak(v.into_iter().map(|s| &*String::leak(s)).collect())
        };
        let named =
            |axes: &[&str], k: usize| axes.iter().map(|a| format!("{a}_{k}")).collect::<Vec<_>>();
        let all: Vec<String> = (1..=MAX_VEHICLES)
            .flat_map(|k| named(&["x", "y", "z"], k))
            .collect();
        Names {
            all: leak(all.clone()),
            all_moving: leak(
                (1..=MAX_VEHICLES)
                    .flat_map(|k| named(&["x", "y", "z", "vx", "vy", "vz"], k))
                    .collect(),
            ),
            own: (1..=MAX_VEHICLES)
                .map(|k| leak(named(&["x", "y", "z"], k)))
                .collect(),
            seen: (1..=MAX_VEHICLES)
                .map(|k| leak([all.clone(), named(&["phi", "theta", "psi"], k)].concat()))
                .collect(),
            rays: (1..=MAX_VEHICLES)
                .map(|k| (1..=MAX_RAYS).map(|j| format!("ray_{j}_{k}")).collect())
                .collect(),
        }
    })
}

/// Slot `K`'s variables (the field accessors must be plain functions, hence the const).
#[rustfmt::skip]
fn slot<const K: usize>() -> Vec<V> {
    let (n, own, all) = (K + 1, names().own[K], names().all);
    let (moving, seen) = (names().all_moving, names().seen[K]);
    let mut rows = vec![
        V::input(format!("x_{n}"), METER, "Position x of vehicle k (k in the name)", Field::new(|m: &mut World| &mut m.slots[K].position[0])),
        V::input(format!("y_{n}"), METER, "Position y of vehicle k", Field::new(|m: &mut World| &mut m.slots[K].position[1])),
        V::input(format!("z_{n}"), METER, "Position z (up) of vehicle k", Field::new(|m: &mut World| &mut m.slots[K].position[2])),
        V::input(format!("vx_{n}"), METER_PER_SECOND, "Velocity x of vehicle k (inertial)", Field::new(|m: &mut World| &mut m.slots[K].velocity[0])),
        V::input(format!("vy_{n}"), METER_PER_SECOND, "Velocity y of vehicle k", Field::new(|m: &mut World| &mut m.slots[K].velocity[1])),
        V::input(format!("vz_{n}"), METER_PER_SECOND, "Velocity z of vehicle k", Field::new(|m: &mut World| &mut m.slots[K].velocity[2])),
        V::input(format!("phi_{n}"), RADIAN, "Roll angle of vehicle k (ZYX Euler): turns its rays", Field::new(|m: &mut World| &mut m.slots[K].attitude[0])).display_unit("deg"),
        V::input(format!("theta_{n}"), RADIAN, "Pitch angle of vehicle k", Field::new(|m: &mut World| &mut m.slots[K].attitude[1])).display_unit("deg"),
        V::input(format!("psi_{n}"), RADIAN, "Yaw angle of vehicle k", Field::new(|m: &mut World| &mut m.slots[K].attitude[2])).display_unit("deg"),
        V::output(format!("clearance_{n}"), METER, "Clearance of vehicle k: the smaller of its obstacle and vehicle clearances (capped at range)", Field::new(|m: &mut World| &mut m.slots[K].clearance)).depends_on(all).initially_depends_on(PARAMETERS),
        V::output(format!("obstacle_clearance_{n}"), METER, "Distance from vehicle k's sphere to the nearest obstacle's surface; negative: inside it", Field::new(|m: &mut World| &mut m.slots[K].obstacle_clearance)).depends_on(own).initially_depends_on(PARAMETERS),
        V::output(format!("vehicle_clearance_{n}"), METER, "Distance between vehicle k's sphere and the nearest other vehicle's", Field::new(|m: &mut World| &mut m.slots[K].vehicle_clearance)).depends_on(all).initially_depends_on(PARAMETERS),
        V::boolean_output(format!("collision_{n}"), "Vehicle k collides: its clearance is 0 or less", Field::new(|m: &mut World| &mut m.slots[K].collision)).depends_on(all).initially_depends_on(PARAMETERS),
        V::integer_output(format!("nearest_obstacle_{n}"), "The obstacle nearest vehicle k, by its place in the world description (1-based; 0: none)", Field::new(|m: &mut World| &mut m.slots[K].nearest_obstacle)).depends_on(own).initially_depends_on(PARAMETERS),
        V::integer_output(format!("nearest_vehicle_{n}"), "The other vehicle nearest vehicle k (1-based; 0: none)", Field::new(|m: &mut World| &mut m.slots[K].nearest_vehicle)).depends_on(all).initially_depends_on(PARAMETERS),
        V::output(format!("obstacle_dx_{n}"), METER, "From vehicle k's centre to the nearest obstacle point, x (0: no obstacles)", Field::new(|m: &mut World| &mut m.slots[K].obstacle_vector[0])).depends_on(own).initially_depends_on(PARAMETERS),
        V::output(format!("obstacle_dy_{n}"), METER, "From vehicle k's centre to the nearest obstacle point, y", Field::new(|m: &mut World| &mut m.slots[K].obstacle_vector[1])).depends_on(own).initially_depends_on(PARAMETERS),
        V::output(format!("obstacle_dz_{n}"), METER, "From vehicle k's centre to the nearest obstacle point, z", Field::new(|m: &mut World| &mut m.slots[K].obstacle_vector[2])).depends_on(own).initially_depends_on(PARAMETERS),
        V::output(format!("obstacle_nx_{n}"), ONE, "Outward unit normal of the nearest obstacle at its nearest point, x (towards vehicle k when outside)", Field::new(|m: &mut World| &mut m.slots[K].obstacle_normal[0])).depends_on(own).initially_depends_on(PARAMETERS),
        V::output(format!("obstacle_ny_{n}"), ONE, "Outward unit normal, y", Field::new(|m: &mut World| &mut m.slots[K].obstacle_normal[1])).depends_on(own).initially_depends_on(PARAMETERS),
        V::output(format!("obstacle_nz_{n}"), ONE, "Outward unit normal, z", Field::new(|m: &mut World| &mut m.slots[K].obstacle_normal[2])).depends_on(own).initially_depends_on(PARAMETERS),
        V::output(format!("neighbor_dx_{n}"), METER, "Position of the nearest other vehicle relative to vehicle k, x (0: none)", Field::new(|m: &mut World| &mut m.slots[K].neighbor_position[0])).depends_on(all).initially_depends_on(PARAMETERS),
        V::output(format!("neighbor_dy_{n}"), METER, "Relative position of the nearest other vehicle, y", Field::new(|m: &mut World| &mut m.slots[K].neighbor_position[1])).depends_on(all).initially_depends_on(PARAMETERS),
        V::output(format!("neighbor_dz_{n}"), METER, "Relative position of the nearest other vehicle, z", Field::new(|m: &mut World| &mut m.slots[K].neighbor_position[2])).depends_on(all).initially_depends_on(PARAMETERS),
        V::output(format!("neighbor_dvx_{n}"), METER_PER_SECOND, "Velocity of the nearest other vehicle relative to vehicle k, x", Field::new(|m: &mut World| &mut m.slots[K].neighbor_velocity[0])).depends_on(moving).initially_depends_on(PARAMETERS),
        V::output(format!("neighbor_dvy_{n}"), METER_PER_SECOND, "Relative velocity of the nearest other vehicle, y", Field::new(|m: &mut World| &mut m.slots[K].neighbor_velocity[1])).depends_on(moving).initially_depends_on(PARAMETERS),
        V::output(format!("neighbor_dvz_{n}"), METER_PER_SECOND, "Relative velocity of the nearest other vehicle, z", Field::new(|m: &mut World| &mut m.slots[K].neighbor_velocity[2])).depends_on(moving).initially_depends_on(PARAMETERS),
        V::boolean_output(format!("crashed_{n}"), "Vehicle k has crashed (with contact: a collision or landing faster than crash_speed); stays set", Field::new(|m: &mut World| &mut m.slots[K].crashed)),
    ];
    let rays = [ray::<K, 0>(seen), ray::<K, 1>(seen), ray::<K, 2>(seen), ray::<K, 3>(seen), ray::<K, 4>(seen), ray::<K, 5>(seen), ray::<K, 6>(seen), ray::<K, 7>(seen)];
    assert_eq!(rays.len(), MAX_RAYS, "one row per ray");
    rows.extend(rays);
    rows
}

/// Slot `K`'s ray `J`.
fn ray<const K: usize, const J: usize>(seen: &'static [&'static str]) -> V {
    V::output(
        names().rays[K][J].clone(),
        METER,
        "Range along ray j of vehicle k (ray_j_k), in ray_directions' order; ray_max_range when nothing is nearer or the ray is not in use",
        Field::new(|m: &mut World| &mut m.slots[K].rays[J]),
    )
    .depends_on(seen)
    .initially_depends_on(PARAMETERS)
}

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut table = vec![
        V::integer_parameter("vehicles", Positive, "How many vehicles are in the world: slots 1 to vehicles (at most 16)", field!(params.vehicles)),
        V::parameter("vehicle_radius", unit(METER), NonNegative, "Radius of the sphere around each vehicle's centre of mass that must stay clear (default: hub at l*sqrt(2) = 0.354 m plus a 0.1 m rotor)", field!(params.vehicle_radius)),
        V::parameter("range", unit(METER), Positive, "Clearances are capped here: beyond it (and in the slots not in use) they read range", field!(params.range)),
        V::string_parameter("world", "The world description inline, TOML or JSON ([[obstacle]] tables: box, cylinder, sphere); empty = read world_file", field!(params.world)),
        V::string_parameter("world_file", "A world description file in the FMU's resources folder (or an absolute path); empty = no obstacles", field!(params.world_file)),
        V::string_parameter("ray_directions", "Range-finder rays in the body frame (x forward, y left, z up), \"x y z; x y z; ...\", at most 8; default ArduPilot's rng_1..6: forward, right, back, left, up, down; empty = none", field!(params.ray_directions)),
        V::parameter("ray_max_range", unit(METER), Positive, "Range-finder maximum range: a ray that meets nothing nearer reads this", field!(params.ray_max_range)),
        V::parameter("ray_noise", unit(METER), NonNegative, "Standard deviation of the Gaussian noise added to each range (then kept within 0 and ray_max_range); 0 = exact", field!(params.ray_noise)),
        V::integer_parameter("seed", Finite, "Seed of the range noise", field!(params.seed)),
        V::boolean_parameter("contact", "Judge crashes: a collision, or a touch of the ground, faster than crash_speed marks the vehicle crashed", field!(params.contact)),
        V::parameter("crash_speed", unit(METER_PER_SECOND), NonNegative, "With contact: the speed into an obstacle, another vehicle or the ground above which a collision is a crash", field!(params.crash_speed)),
        V::parameter("forest_density", None, NonNegative, "A random forest beside the described obstacles: vertical poles (trees) per square metre over the square |x|, |y| <= forest_half_width; 0 = none", field!(params.forest_density)),
        V::integer_parameter("forest_seed", Finite, "Seed of the forest's tree positions", field!(params.forest_seed)),
        V::parameter("forest_half_width", unit(METER), Positive, "Half the side of the forest's square, centred on the origin", field!(params.forest_half_width)),
        V::parameter("forest_radius", unit(METER), Positive, "Radius of each tree", field!(params.forest_radius)),
        V::parameter("forest_height", unit(METER), Positive, "Height of each tree (from the ground)", field!(params.forest_height)),
        V::parameter("forest_clearing", unit(METER), NonNegative, "No tree's surface within this distance of the z axis, where a vehicle starts (default: the vehicle's 0.45 m sphere and a margin)", field!(params.forest_clearing)),
    ];
    let slots = fmu::model_description::vehicle_slots!(slot);
    table.extend(slots.into_iter().flatten());
    table
}
