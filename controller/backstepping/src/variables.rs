//! The Backstepping's variable table: the drop-in ports (with jerk), the gains of the
//! four subsystems, limits, the vehicle constants.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};
use shared::OutputDeps;
use shared::ports::{Options, law_deps, port_variables, vehicle_variables};

use crate::Backstepping;

type V = Variable<Backstepping>;

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

/// Every parameter that may move the first outputs (the integral starts at zero).
const PARAMETERS: &[&str] = &[
    "c1_xy",
    "c2_xy",
    "lambda_xy",
    "c1_z",
    "c2_z",
    "lambda_z",
    "c1_attitude",
    "c2_attitude",
    "c1_yaw",
    "c2_yaw",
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
        V::parameter("c1_xy", unit(PER_SECOND), Positive, "First backstepping gain c1 of x and y (position error)", field!(horizontal.c1)).tunable(),
        V::parameter("c2_xy", unit(PER_SECOND), Positive, "Second backstepping gain c2 of x and y (velocity error)", field!(horizontal.c2)).tunable(),
        V::parameter("lambda_xy", unit(PER_SECOND2), NonNegative, "Integral gain lambda of x and y", field!(horizontal.lambda)).tunable(),
        V::parameter("c1_z", unit(PER_SECOND), Positive, "First backstepping gain c1 of z", field!(vertical.c1)).tunable(),
        V::parameter("c2_z", unit(PER_SECOND), Positive, "Second backstepping gain c2 of z", field!(vertical.c2)).tunable(),
        V::parameter("lambda_z", unit(PER_SECOND2), NonNegative, "Integral gain lambda of z", field!(vertical.lambda)).tunable(),
        V::parameter("c1_attitude", unit(PER_SECOND), Positive, "First backstepping gain c1 of roll and pitch", field!(attitude.c1)).tunable(),
        V::parameter("c2_attitude", unit(PER_SECOND), Positive, "Second backstepping gain c2 of roll and pitch", field!(attitude.c2)).tunable(),
        V::parameter("c1_yaw", unit(PER_SECOND), Positive, "First backstepping gain c1 of yaw", field!(yaw.c1)).tunable(),
        V::parameter("c2_yaw", unit(PER_SECOND), Positive, "Second backstepping gain c2 of yaw", field!(yaw.c2)).tunable(),
        V::parameter("max_tilt", unit(RADIAN), Range(0.0, HALF_PI), "Limit on the desired roll and pitch; 0 < max_tilt < pi/2", field!(max_tilt)).tunable(),
        V::parameter("integral_limit", unit(METER_SECOND), NonNegative, "Anti-windup: bound on each component of the position-error integral", field!(integral_limit)).tunable(),
        V::parameter("integral_zone", unit(METER), NonNegative, "Conditional integration: a position-error component larger than this is not integrated", field!(integral_zone)).tunable(),
    ]);
    rows.extend(vehicle_variables(OPTIONS));
    rows
}
