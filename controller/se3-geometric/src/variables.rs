//! The Se3Geometric's variable table: the drop-in ports (with jerk), Lee's four gains,
//! options, the vehicle constants.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};
use shared::ports::{Options, join, port_variables, vehicle_variables};
use shared::{Deps, OutputDeps};

use crate::Se3Geometric;

type V = Variable<Se3Geometric>;

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

// What each output depends on, read off `Se3Geometric::compute`.
/// F_d: the translational errors and the acceleration feed-forward.
const FORCE: [&str; 15] = [
    "x_ref", "y_ref", "z_ref", "vx_ref", "vy_ref", "vz_ref", "ax_ref", "ay_ref", "az_ref", "x",
    "y", "z", "vx", "vy", "vz",
];
/// f = F_d · R e3.
const THRUST: &[&str] = &join::<18>(&FORCE, &["phi", "theta", "psi"]);
/// R_d: F_d and the heading.
const DESIRED: &[&str] = &join::<16>(&FORCE, &["psi_ref"]);
/// The moments: everything.
const MOMENTS: &[&str] = &join::<25>(
    &FORCE,
    &[
        "psi_ref", "jx_ref", "jy_ref", "jz_ref", "phi", "theta", "psi", "p", "q", "r",
    ],
);
const FORCE_GAINS: &[&str] = &["kx", "kv", "max_tilt", "m", "g"];
// (The integral starts at zero, but the rate feed-forward has k_i·e_x: ki enters the moments.)
const MOMENT_GAINS: &[&str] = &join::<12>(
    FORCE_GAINS,
    &["ki", "kR", "kOmega", "jerk_feedforward", "Jx", "Jy", "Jz"],
);
const MIXER_GAINS: &[&str] = &join::<16>(MOMENT_GAINS, &["kb", "kd", "l", "omega_max"]);

const DEPS: OutputDeps = OutputDeps {
    omega_cmd: Deps {
        inputs: MOMENTS,
        initially: MIXER_GAINS,
    },
    u: [
        Deps {
            inputs: THRUST,
            initially: FORCE_GAINS,
        },
        Deps {
            inputs: MOMENTS,
            initially: MOMENT_GAINS,
        },
        Deps {
            inputs: MOMENTS,
            initially: MOMENT_GAINS,
        },
        Deps {
            inputs: MOMENTS,
            initially: MOMENT_GAINS,
        },
    ],
    phi_des: Deps {
        inputs: DESIRED,
        initially: FORCE_GAINS,
    },
    theta_des: Deps {
        inputs: DESIRED,
        initially: FORCE_GAINS,
    },
};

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
        V::parameter("kx", unit(NEWTON_PER_METER), NonNegative, "Position gain k_x: force per metre of position error", field!(gains.kx)).tunable(),
        V::parameter("kv", unit(NEWTON_SECOND_PER_METER), NonNegative, "Velocity gain k_v: force per m/s of velocity error", field!(gains.kv)).tunable(),
        V::parameter("kR", unit(NEWTON_METER_PER_RADIAN), NonNegative, "Attitude gain k_R: moment per unit of the attitude error e_R", field!(gains.kr)).tunable(),
        V::parameter("kOmega", unit(NEWTON_METER_SECOND_PER_RADIAN), NonNegative, "Angular-rate gain k_Omega: moment per rad/s of the rate error e_Omega", field!(gains.komega)).tunable(),
        V::parameter("ki", unit(NEWTON_PER_METER_SECOND), NonNegative, "Integral gain k_i: force per m.s of integrated position error (0 = the 2010 law)", field!(gains.ki)).tunable(),
        V::parameter("integral_limit", unit(METER_SECOND), NonNegative, "Anti-windup: bound on each component of the position-error integral", field!(gains.integral_limit)).tunable(),
        V::parameter("integral_zone", unit(METER), NonNegative, "Conditional integration: a position-error component larger than this is not integrated", field!(gains.integral_zone)).tunable(),
        V::parameter("max_tilt", unit(RADIAN), Range(0.0, HALF_PI), "Limit on the angle between the desired thrust and the vertical; 0 < max_tilt < pi/2", field!(max_tilt)).tunable(),
        V::boolean_parameter("jerk_feedforward", "Desired body rates Omega_d from the rate of the desired force (reference jerk); false = Omega_d = 0", field!(jerk_feedforward)).tunable(),
    ]);
    rows.extend(vehicle_variables(OPTIONS));
    rows
}
