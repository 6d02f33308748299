//! The Trajectory's variable table: its outputs are the bus's Reference, which the
//! controllers read.

use fmu::field;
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
        EnumItem {
            name: "figure_eight",
            value: 5,
            description: "The Lissajous figure with frequency ratio 2: x = amplitude_x sin(w t + phase), y = amplitude_y sin(2 w t)",
        },
        EnumItem {
            name: "helix",
            value: 6,
            description: "The circle, climbing: z = altitude + climb_rate t",
        },
        EnumItem {
            name: "min_snap",
            value: 7,
            description: "Minimum-snap polynomials through timed waypoints (Mellinger & Kumar 2011), at rest at the first and last",
        },
    ],
};

type V = Variable<Trajectory>;

bus::port!(Out: Trajectory => bus::Reference, out);

// In Initialization Mode the outputs depend on the parameters of the shapes that use
// them (the String parameters waypoints and waypoints_file too, for min_snap; FMI 2.0
// lists them like any known).
const X: &[&str] = &[
    "shape",
    "shape_override",
    "center_x",
    "radius",
    "angular_rate",
    "phase",
    "step_time",
    "step_x",
    "amplitude_x",
    "waypoints",
    "waypoints_file",
];
const Y: &[&str] = &[
    "shape",
    "shape_override",
    "center_y",
    "radius",
    "angular_rate",
    "phase",
    "step_time",
    "step_y",
    "amplitude_y",
    "frequency_ratio",
    "waypoints",
    "waypoints_file",
];
const Z: &[&str] = &[
    "shape",
    "shape_override",
    "altitude",
    "step_time",
    "step_z",
    "climb_rate",
    "waypoints",
    "waypoints_file",
];
const DX: &[&str] = &[
    "shape",
    "shape_override",
    "radius",
    "angular_rate",
    "phase",
    "amplitude_x",
    "waypoints",
    "waypoints_file",
];
const DY: &[&str] = &[
    "shape",
    "shape_override",
    "radius",
    "angular_rate",
    "phase",
    "amplitude_y",
    "frequency_ratio",
    "waypoints",
    "waypoints_file",
];
const VZ: &[&str] = &[
    "shape",
    "shape_override",
    "climb_rate",
    "waypoints",
    "waypoints_file",
];
const DZ: &[&str] = &["shape", "shape_override", "waypoints", "waypoints_file"];

/// One row per variable, kept on one line each so the table reads as a table. The
/// outputs have no inputs to depend on.
#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    // Outputs: the bus's Reference, all of it.
    let all = ["position", "velocity", "acceleration", "psi", "jerk", "snap"];
    let mut table: Vec<V> = bus::outputs::<Trajectory, Out>(&all)
        .map(|v| {
            let initially = match v.name.as_str() {
                "x_ref" => X,
                "y_ref" => Y,
                "z_ref" => Z,
                "vx_ref" | "ax_ref" | "jx_ref" | "sx_ref" => DX,
                "vy_ref" | "ay_ref" | "jy_ref" | "sy_ref" => DY,
                "vz_ref" => VZ,
                "psi_ref" => &["yaw"],
                _ => DZ,
            };
            v.initially_depends_on(initially)
        })
        .into_iter()
        .collect();
    table.extend([
        // Shape
        V::enumeration_parameter("shape", &SHAPE, "Reference shape", field!(params.shape)),
        V::integer_parameter("shape_override", Range(0.0, 7.0), "Integer twin of shape for masters without Enumeration support (libcosim): 0 = use shape, else the shape's value (1 hover ... 7 min_snap)", field!(params.shape_override)),
        V::parameter("center_x", unit(METER), Finite, "Centre (circle, Lissajous, helix) or hover point x", field!(params.center[0])),
        V::parameter("center_y", unit(METER), Finite, "Centre (circle, Lissajous, helix) or hover point y", field!(params.center[1])),
        V::parameter("altitude", unit(METER), Finite, "Reference altitude z (helix: at t = 0)", field!(params.altitude)),
        V::parameter("yaw", unit(RADIAN), Finite, "Reference yaw angle psi_ref", field!(params.yaw)),
        V::parameter("radius", unit(METER), NonNegative, "Circle and helix radius", field!(params.radius)),
        V::parameter("angular_rate", unit(RADIAN_PER_SECOND), Finite, "Circle and helix angular rate (negative = clockwise); Lissajous x frequency", field!(params.angular_rate)),
        V::parameter("phase", unit(RADIAN), Finite, "Phase at t = 0 (circle: angle of the start point)", field!(params.phase)),
        V::parameter("step_time", unit(SECOND), Finite, "Time of the step", field!(params.step_time)),
        V::parameter("step_x", unit(METER), Finite, "Step size in x", field!(params.step[0])),
        V::parameter("step_y", unit(METER), Finite, "Step size in y", field!(params.step[1])),
        V::parameter("step_z", unit(METER), Finite, "Step size in z", field!(params.step[2])),
        V::parameter("amplitude_x", unit(METER), Finite, "Lissajous and figure-eight amplitude in x", field!(params.amplitude[0])),
        V::parameter("amplitude_y", unit(METER), Finite, "Lissajous and figure-eight amplitude in y", field!(params.amplitude[1])),
        V::parameter("frequency_ratio", None, Finite, "Lissajous y/x frequency ratio (2 = figure-eight)", field!(params.frequency_ratio)),
        V::parameter("climb_rate", unit(METER_PER_SECOND), Finite, "Helix climb rate", field!(params.climb_rate)),
        V::string_parameter("waypoints", "min_snap waypoints inline, \"t x y z; t x y z; ...\" (s, m); empty = read waypoints_file", field!(params.waypoints)),
        V::string_parameter("waypoints_file", "min_snap waypoint file in the FMU's resources folder, one \"t,x,y,z\" per line (# comments, a header allowed)", field!(params.waypoints_file)),
    ]);
    table
}
