//! The World's variable table: the parameters, then for each vehicle slot k (1-based in
//! the names) its position inputs and its outputs.

use std::sync::OnceLock;

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Field, Variable};

use crate::{MAX_VEHICLES, World};

type V = Variable<World>;

const PARAMETERS: &[&str] = &["vehicles", "vehicle_radius", "range", "world", "world_file"];

/// Names the dependency lists need, made once (dependencies are `'static`).
struct Names {
    /// Every position input.
    all: &'static [&'static str],
    /// Each slot's own position inputs.
    own: Vec<&'static [&'static str]>,
}

fn names() -> &'static Names {
    static NAMES: OnceLock<Names> = OnceLock::new();
    NAMES.get_or_init(|| {
        let leak = |v: Vec<String>| -> &'static [&'static str] {
            Vec::leak(v.into_iter().map(|s| &*String::leak(s)).collect())
        };
        let own_names = |k: usize| ["x", "y", "z"].map(|a| format!("{a}_{k}")).to_vec();
        Names {
            all: leak((1..=MAX_VEHICLES).flat_map(own_names).collect()),
            own: (1..=MAX_VEHICLES).map(|k| leak(own_names(k))).collect(),
        }
    })
}

/// Slot `K`'s variables (the field accessors must be plain functions, hence the const).
#[rustfmt::skip]
fn slot<const K: usize>() -> Vec<V> {
    let (n, own, all) = (K + 1, names().own[K], names().all);
    vec![
        V::input(format!("x_{n}"), METER, "Position x of vehicle k (k in the name)", Field::new(|m: &mut World| &mut m.slots[K].position[0])),
        V::input(format!("y_{n}"), METER, "Position y of vehicle k", Field::new(|m: &mut World| &mut m.slots[K].position[1])),
        V::input(format!("z_{n}"), METER, "Position z (up) of vehicle k", Field::new(|m: &mut World| &mut m.slots[K].position[2])),
        V::output(format!("clearance_{n}"), METER, "Clearance of vehicle k: the smaller of its obstacle and vehicle clearances (capped at range)", Field::new(|m: &mut World| &mut m.slots[K].clearance)).depends_on(all).initially_depends_on(PARAMETERS),
        V::output(format!("obstacle_clearance_{n}"), METER, "Distance from vehicle k's sphere to the nearest obstacle's surface; negative: inside it", Field::new(|m: &mut World| &mut m.slots[K].obstacle_clearance)).depends_on(own).initially_depends_on(PARAMETERS),
        V::output(format!("vehicle_clearance_{n}"), METER, "Distance between vehicle k's sphere and the nearest other vehicle's", Field::new(|m: &mut World| &mut m.slots[K].vehicle_clearance)).depends_on(all).initially_depends_on(PARAMETERS),
        V::boolean_output(format!("collision_{n}"), "Vehicle k collides: its clearance is 0 or less", Field::new(|m: &mut World| &mut m.slots[K].collision)).depends_on(all).initially_depends_on(PARAMETERS),
        V::integer_output(format!("nearest_obstacle_{n}"), "The obstacle nearest vehicle k, by its place in the world description (1-based; 0: none)", Field::new(|m: &mut World| &mut m.slots[K].nearest_obstacle)).depends_on(own).initially_depends_on(PARAMETERS),
        V::integer_output(format!("nearest_vehicle_{n}"), "The other vehicle nearest vehicle k (1-based; 0: none)", Field::new(|m: &mut World| &mut m.slots[K].nearest_vehicle)).depends_on(all).initially_depends_on(PARAMETERS),
    ]
}

macro_rules! slots {
    ($($k:literal)*) => {{
        let slots: Vec<Vec<V>> = vec![$(slot::<$k>()),*];
        assert_eq!(slots.len(), MAX_VEHICLES, "one slot per vehicle");
        slots
    }};
}

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut table = vec![
        V::integer_parameter("vehicles", Positive, "How many vehicles are in the world: slots 1 to vehicles (at most 32)", field!(params.vehicles)),
        V::parameter("vehicle_radius", unit(METER), NonNegative, "Radius of the sphere around each vehicle's centre of mass that must stay clear (default: hub at l*sqrt(2) = 0.354 m plus a 0.1 m rotor)", field!(params.vehicle_radius)),
        V::parameter("range", unit(METER), Positive, "Clearances are capped here: beyond it (and in the slots not in use) they read range", field!(params.range)),
        V::string_parameter("world", "The world description inline, TOML or JSON ([[obstacle]] tables: box, cylinder, sphere); empty = read world_file", field!(params.world)),
        V::string_parameter("world_file", "A world description file in the FMU's resources folder (or an absolute path); empty = no obstacles", field!(params.world_file)),
    ];
    let slots = slots!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31);
    table.extend(slots.into_iter().flatten());
    table
}
