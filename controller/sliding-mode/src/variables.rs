//! The SlidingMode's variable table: the drop-in ports (with jerk), the four surfaces,
//! the tilt limit, the vehicle constants.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};
use shared::OutputDeps;
use shared::ports::law_deps;
use shared::ports::{Options, port_variables, vehicle_variables};

use crate::SlidingMode;

type V = Variable<SlidingMode>;

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

/// Every parameter may move the first outputs.
const PARAMETERS: &[&str] = &[
    "lambda_xy",
    "k_xy",
    "boundary_xy",
    "lambda_z",
    "k_z",
    "boundary_z",
    "lambda_attitude",
    "k_attitude",
    "boundary_attitude",
    "lambda_yaw",
    "k_yaw",
    "boundary_yaw",
    "max_tilt",
    "m",
    "g",
    "Jx",
    "Jy",
    "Jz",
    "kb",
    "kd",
    "l",
    "omega_max",
];
const DEPS: OutputDeps = law_deps(PARAMETERS);

const OPTIONS: Options = Options {
    jerk: true,
    inertia: true,
};

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut rows = port_variables(&DEPS, OPTIONS);
    rows.extend([
        V::parameter("lambda_xy", unit(PER_SECOND), Positive, "Slope of the x and y sliding surfaces s = e_dot + lambda e", field!(horizontal.lambda)).tunable(),
        V::parameter("k_xy", unit(METER_PER_SECOND2), NonNegative, "Switching gain of the x and y surfaces (the acceleration disturbance it rejects)", field!(horizontal.k)).tunable(),
        V::parameter("boundary_xy", unit(METER_PER_SECOND), Positive, "Boundary-layer width of the x and y surfaces", field!(horizontal.boundary)).tunable(),
        V::parameter("lambda_z", unit(PER_SECOND), Positive, "Slope of the z sliding surface", field!(vertical.lambda)).tunable(),
        V::parameter("k_z", unit(METER_PER_SECOND2), NonNegative, "Switching gain of the z surface", field!(vertical.k)).tunable(),
        V::parameter("boundary_z", unit(METER_PER_SECOND), Positive, "Boundary-layer width of the z surface", field!(vertical.boundary)).tunable(),
        V::parameter("lambda_attitude", unit(PER_SECOND), Positive, "Slope of the roll and pitch surfaces", field!(attitude.lambda)).tunable(),
        V::parameter("k_attitude", unit(RADIAN_PER_SECOND2), NonNegative, "Switching gain of the roll and pitch surfaces", field!(attitude.k)).tunable(),
        V::parameter("boundary_attitude", unit(RADIAN_PER_SECOND), Positive, "Boundary-layer width of the roll and pitch surfaces", field!(attitude.boundary)).tunable(),
        V::parameter("lambda_yaw", unit(PER_SECOND), Positive, "Slope of the yaw surface", field!(yaw.lambda)).tunable(),
        V::parameter("k_yaw", unit(RADIAN_PER_SECOND2), NonNegative, "Switching gain of the yaw surface", field!(yaw.k)).tunable(),
        V::parameter("boundary_yaw", unit(RADIAN_PER_SECOND), Positive, "Boundary-layer width of the yaw surface", field!(yaw.boundary)).tunable(),
        V::parameter("max_tilt", unit(RADIAN), Range(0.0, HALF_PI), "Limit on the desired roll and pitch; 0 < max_tilt < pi/2", field!(max_tilt)).tunable(),
    ]);
    rows.extend(vehicle_variables(OPTIONS));
    rows
}
