//! The Downwash's variable table: the parameters, then for each vehicle slot k (1-based in
//! the names) its position inputs and its outputs.

use std::sync::OnceLock;

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Field, Variable};

use crate::{Downwash, MAX_VEHICLES};

type V = Variable<Downwash>;

/// What the force depends on beyond the positions.
const FORCE_PARAMETERS: &[&str] = &[
    "vehicles",
    "enabled",
    "prop_radius",
    "dw_coeff_1",
    "dw_coeff_2",
    "dw_coeff_3",
    "cutoff",
    "min_delta_z",
];

/// What the wind depends on beyond the positions: the force's and the conversion's.
const PARAMETERS: &[&str] = &[
    "vehicles",
    "enabled",
    "prop_radius",
    "dw_coeff_1",
    "dw_coeff_2",
    "dw_coeff_3",
    "cutoff",
    "min_delta_z",
    "m",
    "kb",
    "g",
    "rotor_drag_axial",
    "drag_z",
];

/// Every position input (each slot's wake acts on every other), made once (dependencies
/// are `'static`).
fn all_positions() -> &'static [&'static str] {
    static NAMES: OnceLock<&'static [&'static str]> = OnceLock::new();
    NAMES.get_or_init(|| {
        let names: Vec<&'static str> = (1..=MAX_VEHICLES)
            .flat_map(|k| ["x", "y", "z"].map(|a| &*String::leak(format!("{a}_{k}"))))
            .collect();
        Vec::leak(names)
    })
}

/// Slot `K`'s variables (the field accessors must be plain functions, hence the const).
#[rustfmt::skip]
fn slot<const K: usize>() -> Vec<V> {
    let (n, all) = (K + 1, all_positions());
    vec![
        V::input(format!("x_{n}"), METER, "Position x of vehicle k (k in the name)", Field::new(|m: &mut Downwash| &mut m.slots[K].position[0])),
        V::input(format!("y_{n}"), METER, "Position y of vehicle k", Field::new(|m: &mut Downwash| &mut m.slots[K].position[1])),
        V::input(format!("z_{n}"), METER, "Position z (up) of vehicle k", Field::new(|m: &mut Downwash| &mut m.slots[K].position[2])),
        V::output(format!("wind_x_{n}"), METER_PER_SECOND, "Wind velocity x at vehicle k, inertial frame: 0 (the downwash is vertical)", Field::new(|m: &mut Downwash| &mut m.slots[K].wind[0])),
        V::output(format!("wind_y_{n}"), METER_PER_SECOND, "Wind velocity y at vehicle k, inertial frame: 0", Field::new(|m: &mut Downwash| &mut m.slots[K].wind[1])),
        V::output(format!("wind_z_{n}"), METER_PER_SECOND, "Wind velocity z (up) at vehicle k: the vertical wind in which vehicle k, hovering level, feels downwash_force_k", Field::new(|m: &mut Downwash| &mut m.slots[K].wind[2])).depends_on(all).initially_depends_on(PARAMETERS),
        V::output(format!("downwash_force_{n}"), NEWTON, "The downwash model's vertical force on vehicle k from the vehicles above it (z up: negative pushes down)", Field::new(|m: &mut Downwash| &mut m.slots[K].force)).depends_on(all).initially_depends_on(FORCE_PARAMETERS),
    ]
}

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut table = vec![
        V::integer_parameter("vehicles", Positive, "How many vehicles there are: slots 1 to vehicles (at most 16)", field!(params.vehicles)),
        V::boolean_parameter("enabled", "Downwash on; off: every wind and force is 0", field!(params.enabled)),
        V::parameter("prop_radius", unit(METER), Positive, "Propeller radius R in alpha = dw_coeff_1 (R/(4 delta_z))^2 (gym-pybullet-drones' PROP_RADIUS, cf2x: 2.31348e-2 m)", field!(params.coefficients.prop_radius)),
        V::parameter("dw_coeff_1", unit(NEWTON), NonNegative, "Force scale DW_COEFF_1 of alpha = dw_coeff_1 (R/(4 delta_z))^2 (cf2x: 2267.18)", field!(params.coefficients.dw_coeff_1)),
        V::parameter("dw_coeff_2", unit(ONE), Finite, "DW_COEFF_2 of the wake width beta = dw_coeff_2 delta_z + dw_coeff_3 (cf2x: 0.16)", field!(params.coefficients.dw_coeff_2)),
        V::parameter("dw_coeff_3", unit(METER), Finite, "DW_COEFF_3 of the wake width beta (cf2x: -0.11 m)", field!(params.coefficients.dw_coeff_3)),
        V::parameter("cutoff", unit(METER), Positive, "Vehicles this far apart horizontally or farther do not interact (the source's 10 m)", field!(params.coefficients.cutoff)),
        V::parameter("min_delta_z", unit(METER), NonNegative, "Height differences below this count as this much (bounds the 1/delta_z^2 growth); 0 = the source's unbounded law", field!(params.coefficients.min_delta_z)),
        V::parameter("m", unit(KILOGRAM), Positive, "The plant's mass m, for its hover rotor speed sqrt(m g/(4 kb))", field!(params.conversion.m)),
        V::parameter("kb", unit(THRUST_COEFFICIENT), Positive, "The plant's thrust coefficient kb", field!(params.conversion.kb)),
        V::parameter("g", unit(METER_PER_SECOND2), Positive, "The plant's gravitational acceleration g", field!(params.conversion.g)),
        V::parameter("rotor_drag_axial", unit(KILOGRAM_PER_RADIAN), NonNegative, "The plant's rotor_drag_axial k_z: its vertical force per m/s of vertical wind at hover is 4 omega_h k_z (default: the demos' 5.9e-4)", field!(params.conversion.rotor_drag_axial)),
        V::parameter("drag_z", unit(KILOGRAM_PER_METER), NonNegative, "The plant's drag_z c_Dz: adds c_Dz w|w| of vertical force in a vertical wind w (default: the demos' 0.018)", field!(params.conversion.drag_z)),
    ];
    let slots = fmu::model_description::vehicle_slots!(slot);
    table.extend(slots.into_iter().flatten());
    table
}
