//! The Avoidance's variable table: the bus's Reference in (as `NAME_in`, a filter's
//! inputs, which the Trajectory's `NAME` feeds) and out (as `NAME`, so a system says
//! `--feed controller=avoidance`), the vehicle's position and velocity, the World's
//! Perception, the correction and the parameters.

use std::sync::OnceLock;

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};

use crate::Avoidance;

type V = Variable<Avoidance>;

bus::port!(ReferenceIn: Avoidance => bus::Reference, reference);
bus::port!(VehicleIn: Avoidance => bus::State, vehicle);
bus::port!(PerceptionIn: Avoidance => bus::Perception, perception);
bus::port!(ReferenceOut: Avoidance => bus::Reference, out);

const REFERENCE: [&str; 6] = [
    "position",
    "velocity",
    "acceleration",
    "psi",
    "jerk",
    "snap",
];

/// Every input the correction reads.
const ALL: &[&str] = &[
    "x_ref_in",
    "y_ref_in",
    "z_ref_in",
    "vx_ref_in",
    "vy_ref_in",
    "vz_ref_in",
    "ax_ref_in",
    "ay_ref_in",
    "az_ref_in",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "obstacle_clearance",
    "obstacle_nx",
    "obstacle_ny",
    "obstacle_nz",
    "vehicle_clearance",
    "neighbor_dx",
    "neighbor_dy",
    "neighbor_dz",
    "neighbor_dvx",
    "neighbor_dvy",
    "neighbor_dvz",
];
const PARAMETERS: &[&str] = &[
    "potential_field",
    "margin",
    "alpha1",
    "alpha2",
    "kp_xy",
    "kd_xy",
    "kp_z",
    "kd_z",
    "avoid_vehicles",
    "share",
    "max_correction",
    "apf_gain",
    "apf_range",
];

/// The filter's input for its output `name`: `NAME_in`.
fn input(name: &str) -> String {
    format!("{name}_in")
}

/// A pass-through output `name` depends on its own input `NAME_in` only (the names made
/// once: dependencies are `'static`).
fn own(name: &str) -> &'static [&'static str] {
    static NAMES: OnceLock<Vec<(&'static str, &'static str)>> = OnceLock::new();
    let all = NAMES.get_or_init(|| {
        bus::names::<bus::Reference>(&REFERENCE)
            .into_iter()
            .map(|n| (n, &*String::leak(input(n))))
            .collect()
    });
    let i = all
        .iter()
        .position(|(n, _)| *n == name)
        .expect("a reference signal");
    std::slice::from_ref(&all[i].1)
}

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut table: Vec<V> = bus::inputs::<Avoidance, ReferenceIn>(&REFERENCE)
        .map(|mut v| {
            v.name = input(&v.name);
            v
        })
        .into_iter()
        .collect();
    table.extend(bus::inputs::<Avoidance, VehicleIn>(&["position", "velocity"]));
    table.extend(bus::inputs::<Avoidance, PerceptionIn>(&[
        "obstacle_clearance", "obstacle_vector", "obstacle_normal",
        "vehicle_clearance", "neighbor_position", "neighbor_velocity",
    ]));
    table.extend(bus::outputs::<Avoidance, ReferenceOut>(&REFERENCE).map(|v| {
        let corrected = matches!(v.name.as_str(), "ax_ref" | "ay_ref" | "az_ref");
        let deps = if corrected { ALL } else { own(&v.name) };
        v.depends_on(deps).initially_depends_on(if corrected { PARAMETERS } else { &[] })
    }));
    table.extend([
        V::output("correction_x", METER_PER_SECOND2, "What the filter adds to ax_ref (0: passed through)", field!(correction[0])).depends_on(ALL).initially_depends_on(PARAMETERS),
        V::output("correction_y", METER_PER_SECOND2, "What the filter adds to ay_ref", field!(correction[1])).depends_on(ALL).initially_depends_on(PARAMETERS),
        V::output("correction_z", METER_PER_SECOND2, "What the filter adds to az_ref", field!(correction[2])).depends_on(ALL).initially_depends_on(PARAMETERS),
        V::boolean_output("avoiding", "The filter is correcting the reference", field!(active)).depends_on(ALL).initially_depends_on(PARAMETERS),
        V::output("barrier", METER, "The smaller clearance beyond the margin, obstacle or (with avoid_vehicles) vehicle: h of the barrier", field!(barrier)).depends_on(&["obstacle_clearance", "vehicle_clearance"]).initially_depends_on(&["margin", "avoid_vehicles"]),
        V::boolean_parameter("potential_field", "Khatib's artificial potential field (repulsion within apf_range) instead of the control-barrier-function filter", field!(params.potential_field)),
        V::parameter("margin", unit(METER), NonNegative, "Clearance kept beyond the World's vehicle spheres (its obstacle_clearance and vehicle_clearance)", field!(params.margin)),
        V::parameter("alpha1", unit(PER_SECOND), Positive, "CBF: first pole of the exponential barrier, h'' + (alpha1 + alpha2) h' + alpha1 alpha2 h >= 0", field!(params.alpha1)),
        V::parameter("alpha2", unit(PER_SECOND), Positive, "CBF: second pole of the exponential barrier", field!(params.alpha2)),
        V::parameter("kp_xy", unit(PER_SECOND2), NonNegative, "The controller's position-loop proportional gain in x and y, as the filter models it (CascadedPid's kp_x)", field!(params.kp_xy)),
        V::parameter("kd_xy", unit(PER_SECOND), NonNegative, "The controller's position-loop derivative gain in x and y (CascadedPid's kd_x)", field!(params.kd_xy)),
        V::parameter("kp_z", unit(PER_SECOND2), NonNegative, "The controller's altitude-loop proportional gain (CascadedPid's kp_z)", field!(params.kp_z)),
        V::parameter("kd_z", unit(PER_SECOND), NonNegative, "The controller's altitude-loop derivative gain (CascadedPid's kd_z)", field!(params.kd_z)),
        V::boolean_parameter("avoid_vehicles", "Keep the clearance from the nearest other vehicle too", field!(params.avoid_vehicles)),
        V::parameter("share", None, Range(0.0, 1.0), "This vehicle's part of each vehicle-vehicle constraint (0.5: reciprocal, each does half)", field!(params.share)),
        V::parameter("max_correction", unit(METER_PER_SECOND2), NonNegative, "Bound on the correction's magnitude", field!(params.max_correction)),
        V::parameter("apf_gain", unit(METER3_PER_SECOND2), NonNegative, "Potential field: eta of the repulsion eta (1/h - 1/apf_range)/h^2", field!(params.apf_gain)),
        V::parameter("apf_range", unit(METER), Positive, "Potential field: influence distance d0 beyond the margin", field!(params.apf_range)),
    ]);
    table
}
