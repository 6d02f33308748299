//! The Wind's variable table.

use fmu::field;
use fmu::model_description::units::*;
use fmu::model_description::{Check, Variable};

use crate::Wind;

type V = Variable<Wind>;

bus::port!(Vehicle: Wind => bus::State, vehicle);
bus::port!(Out: Wind => bus::Wind, out);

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
    // The vehicle's position in (the bus's State), the wind out (the bus's Wind).
    let mut table: Vec<V> = bus::inputs::<Wind, Vehicle>(&["position"])
        .describe(&[
            ("x", "Vehicle position x (not used by these models: time, not position, moves through the frozen field)"),
            ("y", "Vehicle position y (not used, as x)"),
            ("z", "Vehicle altitude z: sets the Dryden intensities and length scales"),
        ])
        .into_iter()
        .collect();
    table.extend(bus::outputs::<Wind, Out>(&["wind"]).map(|v| v.discrete().depends_on(ALTITUDE).initially_depends_on(PARAMETERS)));
    table.extend([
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
    ]);
    table
}
