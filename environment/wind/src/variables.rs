//! The Wind's variable table.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};

use crate::Wind;

type V = Variable<Wind>;

// The turbulence's intensities and scales follow the altitude: z feeds through.
const ALTITUDE: &[&str] = &["z"];
const PARAMETERS: &[&str] = &[
    "mean_x",
    "mean_y",
    "mean_z",
    "w20",
    "turbulence_airspeed",
    "gust_x",
    "gust_y",
    "gust_z",
    "gust_start",
    "gust_duration",
    "seed",
];

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    vec![
        V::input("x", METER, "Vehicle position x (not used by these models: time, not position, moves through the frozen field)", field!(position[0])),
        V::input("y", METER, "Vehicle position y (not used, as x)", field!(position[1])),
        V::input("z", METER, "Vehicle altitude z: sets the Dryden intensities and length scales", field!(position[2])),
        V::output("wind_x", METER_PER_SECOND, "Wind velocity x at the vehicle, inertial frame", field!(out[0])).discrete().depends_on(ALTITUDE).initially_depends_on(PARAMETERS),
        V::output("wind_y", METER_PER_SECOND, "Wind velocity y at the vehicle, inertial frame", field!(out[1])).discrete().depends_on(ALTITUDE).initially_depends_on(PARAMETERS),
        V::output("wind_z", METER_PER_SECOND, "Wind velocity z at the vehicle, inertial frame (up)", field!(out[2])).discrete().depends_on(ALTITUDE).initially_depends_on(PARAMETERS),
        V::parameter("mean_x", unit(METER_PER_SECOND), Finite, "Constant (mean) wind x", field!(params.mean[0])).tunable(),
        V::parameter("mean_y", unit(METER_PER_SECOND), Finite, "Constant (mean) wind y", field!(params.mean[1])).tunable(),
        V::parameter("mean_z", unit(METER_PER_SECOND), Finite, "Constant (mean) wind z", field!(params.mean[2])).tunable(),
        V::parameter("w20", unit(METER_PER_SECOND), NonNegative, "Wind speed at 20 ft for the Dryden low-altitude intensities (sigma_w = 0.1 w20; MIL-HDBK-1797: light 7.7, moderate 15.4, severe 23.1 m/s); 0 = no turbulence", field!(params.w20)),
        V::parameter("turbulence_airspeed", unit(METER_PER_SECOND), Positive, "Airspeed V through the frozen turbulence field (Taylor), turning its spatial scales into time", field!(params.turbulence_airspeed)),
        V::parameter("gust_x", unit(METER_PER_SECOND), Finite, "1-cosine gust amplitude x (V_m)", field!(params.gust[0])),
        V::parameter("gust_y", unit(METER_PER_SECOND), Finite, "1-cosine gust amplitude y", field!(params.gust[1])),
        V::parameter("gust_z", unit(METER_PER_SECOND), Finite, "1-cosine gust amplitude z", field!(params.gust[2])),
        V::parameter("gust_start", unit(SECOND), Finite, "When the gust starts", field!(params.gust_start)),
        V::parameter("gust_duration", unit(SECOND), Positive, "Rise time d of the gust: (V_m/2)(1 - cos(pi t'/d)) over d, then V_m held", field!(params.gust_duration)),
        V::integer_parameter("seed", Finite, "Seed of the turbulence's random numbers (same seed, same wind)", field!(params.seed)),
    ]
}
