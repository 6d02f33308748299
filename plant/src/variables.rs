//! The Quadrotor's variable table: names, units and meanings, each declared once.
//! The names are the contract of DESIGN §4.

use fmu::model_description::units::*;
use fmu::model_description::{Check, EnumItem, Enumeration, Variable};

use crate::Quadrotor;

pub static DYNAMICS: Enumeration = Enumeration {
    name: "Quadrotor.Dynamics",
    items: &[
        EnumItem {
            name: "seed",
            value: 1,
            description: "The seed paper's boxed equations: Euler-angle states, eta_dot = Omega",
        },
        EnumItem {
            name: "rigid_body",
            value: 2,
            description: "Full Newton-Euler rigid body with quaternion attitude",
        },
    ],
};

type V = Variable<Quadrotor>;

/// One row per variable, kept on one line each so the table reads as a table.
#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    vec![
        // Inputs
        V::input("omega_cmd[1]", RADIAN_PER_SECOND, "Commanded speed of rotor 1 (CCW, at (-l, -l))", |m| &mut m.omega_cmd[0]),
        V::input("omega_cmd[2]", RADIAN_PER_SECOND, "Commanded speed of rotor 2 (CCW, at (+l, +l))", |m| &mut m.omega_cmd[1]),
        V::input("omega_cmd[3]", RADIAN_PER_SECOND, "Commanded speed of rotor 3 (CW, at (-l, +l))", |m| &mut m.omega_cmd[2]),
        V::input("omega_cmd[4]", RADIAN_PER_SECOND, "Commanded speed of rotor 4 (CW, at (+l, -l))", |m| &mut m.omega_cmd[3]),
        // Outputs
        V::output("x", METER, "Position x of the centre of mass, inertial frame", |m| &mut m.out.position[0]),
        V::output("y", METER, "Position y of the centre of mass, inertial frame", |m| &mut m.out.position[1]),
        V::output("z", METER, "Altitude z of the centre of mass (up), inertial frame", |m| &mut m.out.position[2]),
        V::output("phi", RADIAN, "Roll angle (ZYX Euler)", |m| { &mut m.out.attitude[0] }), V::output("theta", RADIAN, "Pitch angle (ZYX Euler)", |m| { &mut m.out.attitude[1] }), V::output("psi", RADIAN, "Yaw angle (ZYX Euler), continuous across +-pi", |m| &mut m.out.attitude[2]),
        V::output("vx", METER_PER_SECOND, "Velocity x, inertial frame", |m| { &mut m.out.velocity[0] }), V::output("vy", METER_PER_SECOND, "Velocity y, inertial frame", |m| { &mut m.out.velocity[1] }), V::output("vz", METER_PER_SECOND, "Velocity z, inertial frame", |m| { &mut m.out.velocity[2] }), V::output("p", RADIAN_PER_SECOND, "Body roll rate (seed dynamics: d(phi)/dt)", |m| &mut m.out.rates[0]),
        V::output("q", RADIAN_PER_SECOND, "Body pitch rate (seed dynamics: d(theta)/dt)", |m| &mut m.out.rates[1]),
        V::output("r", RADIAN_PER_SECOND, "Body yaw rate (seed dynamics: d(psi)/dt)", |m| &mut m.out.rates[2]),
        V::output("omega[1]", RADIAN_PER_SECOND, "Actual speed of rotor 1", |m| &mut m.out.omega[0]),
        V::output("omega[2]", RADIAN_PER_SECOND, "Actual speed of rotor 2", |m| &mut m.out.omega[1]),
        V::output("omega[3]", RADIAN_PER_SECOND, "Actual speed of rotor 3", |m| &mut m.out.omega[2]),
        V::output("omega[4]", RADIAN_PER_SECOND, "Actual speed of rotor 4", |m| &mut m.out.omega[3]),
        // Vehicle (seed Table 1)
        V::parameter("m", unit(KILOGRAM), Positive, "Mass", |m| { &mut m.params.frame.m }), V::parameter("Jx", unit(KILOGRAM_METER2), Positive, "Moment of inertia about x_b", |m| &mut m.params.frame.jx),
        V::parameter("Jy", unit(KILOGRAM_METER2), Positive, "Moment of inertia about y_b", |m| &mut m.params.frame.jy),
        V::parameter("Jz", unit(KILOGRAM_METER2), Positive, "Moment of inertia about z_b", |m| &mut m.params.frame.jz),
        V::parameter("Jxy", unit(KILOGRAM_METER2), Finite, "Inertia tensor entry J[x,y] (= -integral of x*y dm); rigid_body only", |m| &mut m.params.jxy),
        V::parameter("Jxz", unit(KILOGRAM_METER2), Finite, "Inertia tensor entry J[x,z] (= -integral of x*z dm); rigid_body only", |m| &mut m.params.jxz),
        V::parameter("Jyz", unit(KILOGRAM_METER2), Finite, "Inertia tensor entry J[y,z] (= -integral of y*z dm); rigid_body only", |m| &mut m.params.jyz),
        V::parameter("kb", unit(THRUST_COEFFICIENT), Positive, "Thrust coefficient: F_i = kb*omega_i^2", |m| &mut m.params.frame.kb),
        V::parameter("kd", unit(TORQUE_COEFFICIENT), NonNegative, "Drag-torque coefficient: T_i = kd*omega_i^2", |m| &mut m.params.frame.kd),
        V::parameter("l", unit(METER), Positive, "Moment arm of each rotor about the body x and y axes", |m| &mut m.params.frame.l),
        V::parameter("g", unit(METER_PER_SECOND2), NonNegative, "Gravitational acceleration (along -z)", |m| &mut m.params.frame.g),
        // Model options
        V::enumeration_parameter("dynamics", &DYNAMICS, "Equations of motion: seed or rigid_body", |m| &mut m.params.dynamics),
        V::integer_parameter("dynamics_override", Range(0.0, 2.0), "Integer twin of dynamics for masters without Enumeration support (libcosim): 0 = use dynamics, 1 = seed, 2 = rigid_body", |m| &mut m.params.dynamics_override),
        V::parameter("motor_time_constant", unit(SECOND), NonNegative, "First-order motor lag; 0 = ideal motors (omega = omega_cmd)", |m| &mut m.params.motor_time_constant),
        V::parameter("rotor_inertia", unit(ROTOR_INERTIA), NonNegative, "Inertia of each rotor about its spin axis; > 0 adds gyroscopic and reaction torques", |m| &mut m.params.rotor_inertia),
        V::parameter("omega_max", unit(RADIAN_PER_SECOND), Positive, "Maximum rotor speed; speeds are clamped to [0, omega_max]", |m| &mut m.params.omega_max),
        V::boolean_parameter("ground_contact", "Ground plane at z = 0 that the body cannot sink below", |m| &mut m.params.ground_contact),
        V::parameter("max_solver_step", unit(SECOND), Positive, "Longest RK4 step; a communication step is split into equal sub-steps", |m| &mut m.params.max_solver_step),
        // Live view
        V::integer_parameter("telemetry_port", Range(0.0, 65535.0), "UDP port on 127.0.0.1 for live telemetry to `quadfmu view --listen PORT` (~60 datagrams/s of wall clock); 0 = off", |m| &mut m.params.telemetry_port),
        V::parameter("realtime_factor", unit(ONE), NonNegative, "Pace the simulation to wall clock: simulated seconds per wall second; 0 = as fast as possible", |m| &mut m.params.realtime_factor),
        // Initial state
        V::parameter("x0", unit(METER), Finite, "Initial position x", |m| { &mut m.params.position0[0] }), V::parameter("y0", unit(METER), Finite, "Initial position y", |m| { &mut m.params.position0[1] }), V::parameter("z0", unit(METER), Finite, "Initial altitude z", |m| { &mut m.params.position0[2] }), V::parameter("phi0", unit(RADIAN), Finite, "Initial roll angle", |m| { &mut m.params.attitude0[0] }), V::parameter("theta0", unit(RADIAN), Finite, "Initial pitch angle", |m| { &mut m.params.attitude0[1] }), V::parameter("psi0", unit(RADIAN), Finite, "Initial yaw angle", |m| { &mut m.params.attitude0[2] }), V::parameter("vx0", unit(METER_PER_SECOND), Finite, "Initial velocity x (inertial)", |m| &mut m.params.velocity0[0]),
        V::parameter("vy0", unit(METER_PER_SECOND), Finite, "Initial velocity y (inertial)", |m| &mut m.params.velocity0[1]),
        V::parameter("vz0", unit(METER_PER_SECOND), Finite, "Initial velocity z (inertial)", |m| &mut m.params.velocity0[2]),
        V::parameter("p0", unit(RADIAN_PER_SECOND), Finite, "Initial body roll rate", |m| &mut m.params.rates0[0]),
        V::parameter("q0", unit(RADIAN_PER_SECOND), Finite, "Initial body pitch rate", |m| &mut m.params.rates0[1]),
        V::parameter("r0", unit(RADIAN_PER_SECOND), Finite, "Initial body yaw rate", |m| &mut m.params.rates0[2]),
    ]
}
