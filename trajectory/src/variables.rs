//! The Trajectory's variable table. Output names are the CascadedPid's input names.

use fmu::model_description::units::*;
use fmu::model_description::{Check, EnumItem, Enumeration, Variable};

use crate::Trajectory;

pub static SHAPE: Enumeration = Enumeration {
    name: "Trajectory.Shape",
    items: &[
        EnumItem {
            name: "hover",
            value: 1,
            description: "Hold (center_x, center_y, altitude)",
        },
        EnumItem {
            name: "step",
            value: 2,
            description: "Hover, then jump by (step_x, step_y, step_z) at step_time",
        },
        EnumItem {
            name: "circle",
            value: 3,
            description: "Circle of radius about the centre at angular_rate, altitude z",
        },
        EnumItem {
            name: "lissajous",
            value: 4,
            description: "x = amplitude_x sin(w t + phase), y = amplitude_y sin(frequency_ratio w t); ratio 2 = figure-eight",
        },
    ],
};

type V = Variable<Trajectory>;

/// One row per variable, kept on one line each so the table reads as a table.
#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    vec![
        // Outputs
        V::output("x_ref", METER, "Reference position x", |m| &mut m.out.position[0]),
        V::output("y_ref", METER, "Reference position y", |m| &mut m.out.position[1]),
        V::output("z_ref", METER, "Reference altitude z", |m| &mut m.out.position[2]),
        V::output("vx_ref", METER_PER_SECOND, "Reference velocity x", |m| &mut m.out.velocity[0]),
        V::output("vy_ref", METER_PER_SECOND, "Reference velocity y", |m| &mut m.out.velocity[1]),
        V::output("vz_ref", METER_PER_SECOND, "Reference velocity z", |m| &mut m.out.velocity[2]),
        V::output("ax_ref", METER_PER_SECOND2, "Reference acceleration x", |m| &mut m.out.acceleration[0]),
        V::output("ay_ref", METER_PER_SECOND2, "Reference acceleration y", |m| &mut m.out.acceleration[1]),
        V::output("az_ref", METER_PER_SECOND2, "Reference acceleration z", |m| &mut m.out.acceleration[2]),
        V::output("psi_ref", RADIAN, "Reference yaw angle", |m| &mut m.out.psi),
        // Shape
        V::enumeration_parameter("shape", &SHAPE, "Reference shape", |m| &mut m.params.shape),
        V::integer_parameter("shape_override", Range(0.0, 4.0), "Integer twin of shape for masters without Enumeration support (libcosim): 0 = use shape, 1 hover, 2 step, 3 circle, 4 lissajous", |m| &mut m.params.shape_override),
        V::parameter("center_x", unit(METER), Finite, "Centre (circle, Lissajous) or hover point x", |m| &mut m.params.center[0]),
        V::parameter("center_y", unit(METER), Finite, "Centre (circle, Lissajous) or hover point y", |m| &mut m.params.center[1]),
        V::parameter("altitude", unit(METER), Finite, "Reference altitude z", |m| &mut m.params.altitude),
        V::parameter("yaw", unit(RADIAN), Finite, "Reference yaw angle psi_ref", |m| &mut m.params.yaw),
        V::parameter("radius", unit(METER), NonNegative, "Circle radius", |m| &mut m.params.radius),
        V::parameter("angular_rate", unit(RADIAN_PER_SECOND), Finite, "Circle angular rate (negative = clockwise); Lissajous x frequency", |m| &mut m.params.angular_rate),
        V::parameter("phase", unit(RADIAN), Finite, "Phase at t = 0 (circle: angle of the start point)", |m| &mut m.params.phase),
        V::parameter("step_time", unit(SECOND), Finite, "Time of the step", |m| &mut m.params.step_time),
        V::parameter("step_x", unit(METER), Finite, "Step size in x", |m| &mut m.params.step[0]),
        V::parameter("step_y", unit(METER), Finite, "Step size in y", |m| &mut m.params.step[1]),
        V::parameter("step_z", unit(METER), Finite, "Step size in z", |m| &mut m.params.step[2]),
        V::parameter("amplitude_x", unit(METER), Finite, "Lissajous amplitude in x", |m| &mut m.params.amplitude[0]),
        V::parameter("amplitude_y", unit(METER), Finite, "Lissajous amplitude in y", |m| &mut m.params.amplitude[1]),
        V::parameter("frequency_ratio", None, Finite, "Lissajous y/x frequency ratio (2 = figure-eight)", |m| &mut m.params.frequency_ratio),
    ]
}
