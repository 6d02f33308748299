//! The Lqr's variable table: the drop-in ports, the weights Q and R, limits, the vehicle
//! constants (which also enter the linearisation).

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};
use shared::ports::{Options, join, port_variables, vehicle_variables};
use shared::{Deps, OutputDeps};

use crate::Lqr;

type V = Variable<Lqr>;

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

// What each output depends on, read off `Lqr::compute` with the hover structure of K.
const HORIZONTAL: [&str; 11] = [
    "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref", "psi_ref", "x", "y", "vx", "vy",
];
const ROLL: &[&str] = &join::<13>(&HORIZONTAL, &["phi", "p"]);
const PITCH: &[&str] = &join::<13>(&HORIZONTAL, &["theta", "q"]);
const THRUST: &[&str] = &["z_ref", "vz_ref", "az_ref", "z", "vz", "phi", "theta"];
const YAW: &[&str] = &["psi_ref", "psi", "r"];
const ALL: &[&str] = &join::<22>(
    &HORIZONTAL,
    &[
        "z_ref", "vz_ref", "az_ref", "z", "vz", "phi", "theta", "psi", "p", "q", "r",
    ],
);
// K depends on every weight and on the vehicle constants of the linearisation.
const DESIGN: [&str; 13] = [
    "q_position",
    "q_velocity",
    "q_attitude",
    "q_rate",
    "q_integral",
    "r_thrust",
    "r_moment",
    "m",
    "g",
    "Jx",
    "Jy",
    "Jz",
    "max_tilt",
];
const MIXER: &[&str] = &join::<17>(&DESIGN, &["kb", "kd", "l", "omega_max"]);

const DEPS: OutputDeps = OutputDeps {
    omega_cmd: Deps {
        inputs: ALL,
        initially: MIXER,
    },
    u: [
        Deps {
            inputs: THRUST,
            initially: &DESIGN,
        },
        Deps {
            inputs: ROLL,
            initially: &DESIGN,
        },
        Deps {
            inputs: PITCH,
            initially: &DESIGN,
        },
        Deps {
            inputs: YAW,
            initially: &DESIGN,
        },
    ],
    phi_des: Deps {
        inputs: &HORIZONTAL,
        initially: &DESIGN,
    },
    theta_des: Deps {
        inputs: &HORIZONTAL,
        initially: &DESIGN,
    },
};

const OPTIONS: Options = Options {
    jerk: false,
    inertia: true,
};

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    let mut rows = port_variables(&DEPS, OPTIONS);
    rows.extend([
        V::parameter("q_position", unit(PER_METER2), Positive, "Q weight on each position error", field!(weights.position)),
        V::parameter("q_velocity", unit(SECOND2_PER_METER2), NonNegative, "Q weight on each velocity error", field!(weights.velocity)),
        V::parameter("q_attitude", unit(PER_RADIAN2), Positive, "Q weight on each Euler-angle error", field!(weights.attitude)),
        V::parameter("q_rate", unit(SECOND2_PER_RADIAN2), NonNegative, "Q weight on each body rate", field!(weights.rate)),
        V::parameter("q_integral", unit(PER_METER2_SECOND2), NonNegative, "Q weight on each integrated position error", field!(weights.integral)),
        V::parameter("r_thrust", unit(PER_NEWTON2), Positive, "R weight on the thrust deviation from hover", field!(weights.thrust)),
        V::parameter("r_moment", unit(PER_NEWTON_METER2), Positive, "R weight on each moment", field!(weights.moment)),
        V::parameter("max_tilt", unit(RADIAN), Range(0.0, HALF_PI), "Limit on the desired roll and pitch; 0 < max_tilt < pi/2", field!(max_tilt)).tunable(),
        V::parameter("integral_limit", unit(METER_SECOND), NonNegative, "Anti-windup: bound on each component of the position-error integral", field!(integral_limit)).tunable(),
        V::parameter("integral_zone", unit(METER), NonNegative, "Conditional integration: a position-error component larger than this is not integrated", field!(integral_zone)).tunable(),
    ]);
    rows.extend(vehicle_variables(OPTIONS));
    rows
}
