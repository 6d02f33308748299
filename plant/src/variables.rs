//! The Quadrotor's variable table: names, units and meanings, each declared once.
//! The names are a contract other tools rely on: see docs/conventions.md.

use fmu::field;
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

// Where the Quadrotor keeps the bus's messages.
bus::port!(Command: Quadrotor => bus::RotorCommand, omega_cmd);
bus::port!(Out: Quadrotor => bus::State, out);
bus::port!(WindIn: Quadrotor => bus::Wind, wind);

const PI: f64 = std::f64::consts::PI;
const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

/// One row per variable, one line each, so the table reads as a table. The acceleration
/// and specific force depend directly on the wind (with aerodynamics on); in Model
/// Exchange with ideal motors the rotor speeds are the commands at every instant, so they,
/// the acceleration and the specific force depend directly on `omega_cmd` too (in
/// Co-Simulation the rotors follow a command only over a step: one ModelStructure serves
/// both interfaces, so it declares the union). In
/// Initialization Mode each output depends on the parameters of its initial state.
/// Each state, then its derivative; states first so derivatives follow in state order.
macro_rules! states {
    ($($k:literal)*) => {{
        let rows: Vec<[V; 2]> = vec![$(state::<$k>()),*];
        let (states, derivatives): (Vec<V>, Vec<V>) = rows.into_iter().map(|[s, d]| (s, d)).unzip();
        states.into_iter().chain(derivatives)
    }};
}

#[rustfmt::skip]
pub fn table() -> Vec<V> {
    use Check::*;
    let unit = Some;
    const ATTITUDE0: &[&str] = &["phi0", "theta0", "psi0", "dynamics", "dynamics_override"];
    // The acceleration is the equations of motion at the current state and rotor speeds
    // (beyond the commands and the wind, its direct dependencies).
    const ACCELERATION0: &[&str] = &[
        "omega_max", "m", "kb", "l", "g",
        "Jx", "Jy", "Jz", "Jxy", "Jxz", "Jyz", "dynamics", "dynamics_override", "ground_contact",
        "x0", "y0", "z0", "phi0", "theta0", "psi0", "vx0", "vy0", "vz0", "p0", "q0", "r0",
        "drag_x", "drag_y", "drag_z", "rotor_drag", "rotor_drag_axial", "flapping", "rotor_radius",
        "translational_lift", "rotor_inertia", "bemt", "propeller_file", "air_density",
    ];
    // With aerodynamics on, the acceleration feels the wind at once; as Model Exchange with
    // ideal motors, the commands too.
    const LOAD: &[&str] = &["omega_cmd[1]", "omega_cmd[2]", "omega_cmd[3]", "omega_cmd[4]", "wind_x", "wind_y", "wind_z"];
    // Inputs, then the kinematic outputs and the rotor speeds: the bus's RotorCommand and State.
    let mut table: Vec<V> = bus::inputs::<Quadrotor, Command>(&["omega_cmd"]).into_iter().collect();
    table.extend(bus::outputs::<Quadrotor, Out>(&["position", "attitude", "velocity", "rates", "omega"]).map(|v| {
        let initially: &'static [&'static str] = match v.name.as_str() {
            "x" => &["x0"], "y" => &["y0"], "z" => &["z0"],
            "vx" => &["vx0"], "vy" => &["vy0"], "vz" => &["vz0"],
            "p" => &["p0"], "q" => &["q0"], "r" => &["r0"],
            "phi" | "theta" | "psi" => ATTITUDE0,
            _ => &["omega_max"],
        };
        let v = match v.name.as_str() {
            "phi" => v.within(Range(-PI, PI)),
            "theta" => v.within(Range(-HALF_PI, HALF_PI)),
            "omega[1]" => v.within(NonNegative).depends_on(&["omega_cmd[1]"]),
            "omega[2]" => v.within(NonNegative).depends_on(&["omega_cmd[2]"]),
            "omega[3]" => v.within(NonNegative).depends_on(&["omega_cmd[3]"]),
            "omega[4]" => v.within(NonNegative).depends_on(&["omega_cmd[4]"]),
            _ => v,
        };
        v.initially_depends_on(initially)
    }));
    table.extend([
        // Vehicle (seed Table 1)
        V::parameter("m", unit(KILOGRAM), Positive, "Mass", field!(params.frame.m)),
        V::parameter("Jx", unit(KILOGRAM_METER2), Positive, "Moment of inertia about x_b", field!(params.frame.jx)),
        V::parameter("Jy", unit(KILOGRAM_METER2), Positive, "Moment of inertia about y_b", field!(params.frame.jy)),
        V::parameter("Jz", unit(KILOGRAM_METER2), Positive, "Moment of inertia about z_b", field!(params.frame.jz)),
        V::parameter("Jxy", unit(KILOGRAM_METER2), Finite, "Inertia tensor entry J[x,y] (= -integral of x*y dm); rigid_body only. The tensor must stay positive definite: set related entries in one call", field!(params.jxy)),
        V::parameter("Jxz", unit(KILOGRAM_METER2), Finite, "Inertia tensor entry J[x,z] (= -integral of x*z dm); rigid_body only", field!(params.jxz)),
        V::parameter("Jyz", unit(KILOGRAM_METER2), Finite, "Inertia tensor entry J[y,z] (= -integral of y*z dm); rigid_body only", field!(params.jyz)),
        V::parameter("kb", unit(THRUST_COEFFICIENT), Positive, "Thrust coefficient: F_i = kb*omega_i^2", field!(params.frame.kb)),
        V::parameter("kd", unit(TORQUE_COEFFICIENT), NonNegative, "Drag-torque coefficient: T_i = kd*omega_i^2", field!(params.frame.kd)),
        V::parameter("l", unit(METER), Positive, "Moment arm of each rotor about the body x and y axes", field!(params.frame.l)),
        V::parameter("g", unit(METER_PER_SECOND2), NonNegative, "Gravitational acceleration (along -z)", field!(params.frame.g)),
        // Model options
        V::enumeration_parameter("dynamics", &DYNAMICS, "Equations of motion: seed or rigid_body", field!(params.dynamics)),
        V::integer_parameter("dynamics_override", Range(0.0, 2.0), "Integer twin of dynamics for masters without Enumeration support (libcosim): 0 = use dynamics, 1 = seed, 2 = rigid_body", field!(params.dynamics_override)),
        V::parameter("motor_time_constant", unit(SECOND), NonNegative, "First-order motor lag; 0 = ideal motors (omega = omega_cmd, clamped)", field!(params.motor_time_constant)),
        V::parameter("rotor_inertia", unit(ROTOR_INERTIA), NonNegative, "Inertia of each rotor about its spin axis; > 0 adds gyroscopic and reaction torques", field!(params.rotor_inertia)),
        V::parameter("omega_max", unit(ROTOR_SPEED), Positive, "Maximum rotor speed; speeds are clamped to [0, omega_max]", field!(params.omega_max)),
        V::boolean_parameter("ground_contact", "Ground plane at z = 0 that the body cannot sink below", field!(params.ground_contact)),
        V::parameter("max_solver_step", unit(SECOND), Positive, "Longest RK4 step; a communication step is split into equal sub-steps", field!(params.max_solver_step)),
        // Live view
        V::integer_parameter("telemetry_port", Range(0.0, 65535.0), "UDP port on 127.0.0.1 for live telemetry to `quadfmu view --listen PORT` (~60 datagrams/s of wall clock); 0 = off", field!(params.telemetry_port)),
        V::parameter("realtime_factor", unit(ONE), NonNegative, "Pace the simulation to wall clock: simulated seconds per wall second; 0 = as fast as possible", field!(params.realtime_factor)),
        // Initial state
        V::parameter("x0", unit(METER), Finite, "Initial position x", field!(params.position0[0])),
        V::parameter("y0", unit(METER), Finite, "Initial position y", field!(params.position0[1])),
        V::parameter("z0", unit(METER), Finite, "Initial altitude z", field!(params.position0[2])),
        V::parameter("phi0", unit(RADIAN), Finite, "Initial roll angle", field!(params.attitude0[0])),
        V::parameter("theta0", unit(RADIAN), Finite, "Initial pitch angle", field!(params.attitude0[1])),
        V::parameter("psi0", unit(RADIAN), Finite, "Initial yaw angle", field!(params.attitude0[2])),
        V::parameter("vx0", unit(METER_PER_SECOND), Finite, "Initial velocity x (inertial)", field!(params.velocity0[0])),
        V::parameter("vy0", unit(METER_PER_SECOND), Finite, "Initial velocity y (inertial)", field!(params.velocity0[1])),
        V::parameter("vz0", unit(METER_PER_SECOND), Finite, "Initial velocity z (inertial)", field!(params.velocity0[2])),
        V::parameter("p0", unit(RADIAN_PER_SECOND), Finite, "Initial body roll rate", field!(params.rates0[0])),
        V::parameter("q0", unit(RADIAN_PER_SECOND), Finite, "Initial body pitch rate", field!(params.rates0[1])),
        V::parameter("r0", unit(RADIAN_PER_SECOND), Finite, "Initial body yaw rate", field!(params.rates0[2])),
    ]);
    // Sensor outputs and aerodynamics (appended, so the value references above stay)
    table.extend(bus::outputs::<Quadrotor, Out>(&["acceleration", "specific_force"]).map(|v| v.depends_on(LOAD).initially_depends_on(ACCELERATION0)));
    table.extend(bus::outputs::<Quadrotor, Out>(&["quaternion"]).map(|v| v.initially_depends_on(ATTITUDE0)));
    table.extend([
        V::parameter("drag_x", unit(KILOGRAM_PER_METER), NonNegative, "Parasitic drag coefficient of the body along x_b: D = -|v_a| c_D v_a (air-relative velocity v_a); 0 = off", field!(params.aero.body_drag[0])),
        V::parameter("drag_y", unit(KILOGRAM_PER_METER), NonNegative, "Parasitic drag coefficient along y_b", field!(params.aero.body_drag[1])),
        V::parameter("drag_z", unit(KILOGRAM_PER_METER), NonNegative, "Parasitic drag coefficient along z_b", field!(params.aero.body_drag[2])),
        V::parameter("rotor_drag", unit(KILOGRAM_PER_RADIAN), NonNegative, "Rotor (induced) drag in the rotor plane: H_i = -omega_i k_d v_i, per rotor at its hub (RotorPy's k_d, not kd); 0 = off", field!(params.aero.rotor_drag)),
        V::parameter("rotor_drag_axial", unit(KILOGRAM_PER_RADIAN), NonNegative, "Rotor drag along the rotor axis (inflow term), k_z", field!(params.aero.rotor_drag_axial)),
        V::parameter("flapping", unit(KILOGRAM_METER_PER_RADIAN), NonNegative, "Blade flapping moment: M_i = -k_flap omega_i (v_i x e3), per rotor; 0 = off", field!(params.aero.flapping)),
        V::parameter("rotor_radius", unit(METER), NonNegative, "Rotor radius for ground effect (Cheeseman-Bennett, bounded below half a radius); 0 = off", field!(params.aero.rotor_radius)),
    ]);
    table.extend(bus::inputs::<Quadrotor, WindIn>(&["wind"]).describe(&[
        ("wind_x", "Wind velocity x at the vehicle, inertial frame (the Wind FMU's output); the aerodynamic terms act on the air-relative velocity"),
    ]));
    // Model Exchange's states and derivatives, appended: the value references above stay.
    table.extend(states!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16));
    // Appended after the states: every value reference above stays.
    table.push(V::parameter("translational_lift", unit(KILOGRAM_PER_METER), NonNegative, "Translational lift: T_i += k_h (v_i,x^2 + v_i,y^2), each rotor's edgewise airspeed at its hub (RotorPy's k_h; its Hummingbird has 3.39e-3); 0 = off", field!(params.aero.translational_lift)));
    // Propulsion (appended: every value reference above stays): power.rs and the
    // propulsion crate; docs/propulsion.md.
    // What the acceleration depends on initially, and the propulsion's parameters.
    const POWER0: &[&str] = &[
        "omega_max", "m", "kb", "kd", "l", "g",
        "Jx", "Jy", "Jz", "Jxy", "Jxz", "Jyz", "dynamics", "dynamics_override", "ground_contact",
        "x0", "y0", "z0", "phi0", "theta0", "psi0", "vx0", "vy0", "vz0", "p0", "q0", "r0",
        "drag_x", "drag_y", "drag_z", "rotor_drag", "rotor_drag_axial", "flapping", "rotor_radius",
        "translational_lift",
        "rotor_inertia", "motor_time_constant", "bemt", "propeller_file", "air_density",
        "electric", "throttle_control", "motor_kv", "motor_resistance", "motor_no_load_current", "battery",
        "supply_voltage", "battery_cells", "battery_parallel", "battery_capacity", "battery_soc0", "battery_r0",
        "battery_r1", "battery_c1", "battery_cutoff",
    ];
    const DRIVE: &[&str] = &[
        "omega_cmd[1]", "omega_cmd[2]", "omega_cmd[3]", "omega_cmd[4]", "wind_x", "wind_y", "wind_z",
        "throttle[1]", "throttle[2]", "throttle[3]", "throttle[4]",
    ];
    table.extend([
        V::boolean_parameter("bemt", "Each rotor's thrust and torque by blade-element momentum theory from propeller_file (its C_T, C_Q table over axial and edgewise advance ratio), instead of kb*omega^2, kd*omega^2", field!(params.power.bemt)),
        V::string_parameter("propeller_file", "The propeller (TOML: blades, radius, hub, r/R c/R beta rows, airfoil polar) in the FMU's resources folder, or an absolute path; read when bemt = true", field!(params.power.propeller_file)),
        V::parameter("air_density", unit(KILOGRAM_PER_METER3), Positive, "Air density for bemt", field!(params.power.air_density)),
        V::boolean_parameter("electric", "A DC motor per rotor driven by its ESC: the rotor speeds become the motors' states (needs rotor_inertia > 0, dynamics = rigid_body)", field!(params.power.electric)),
        V::boolean_parameter("throttle_control", "With electric: the ESCs take throttle[1..4] (duty 0..1, averaged PWM) instead of holding omega_cmd", field!(params.power.throttle_control)),
        V::parameter("motor_kv", unit(RPM_PER_VOLT), Positive, "Motor speed constant (rpm per volt)", field!(params.power.motor.kv)),
        V::parameter("motor_resistance", unit(OHM), Positive, "Motor winding resistance", field!(params.power.motor.resistance)),
        V::parameter("motor_no_load_current", unit(AMPERE), NonNegative, "Motor no-load current (friction and iron losses)", field!(params.power.motor.no_load_current)),
        V::boolean_parameter("battery", "With electric: an equivalent-circuit LiPo battery feeds the ESCs (else an ideal supply at supply_voltage)", field!(params.power.battery)),
        V::parameter("supply_voltage", unit(VOLT), Positive, "Bus voltage of the ideal supply (electric without battery)", field!(params.power.supply_voltage)),
        V::integer_parameter("battery_cells", Range(1.0, 24.0), "Cells in series (4 = 4S)", field!(params.power.cells)),
        V::integer_parameter("battery_parallel", Range(1.0, 16.0), "Cells in parallel", field!(params.power.parallel)),
        V::parameter("battery_capacity", unit(AMPERE_HOUR), Positive, "Capacity of one cell", field!(params.power.capacity)),
        V::parameter("battery_soc0", unit(ONE), Range(0.0, 1.0), "Initial state of charge", field!(params.power.soc0)),
        V::parameter("battery_r0", unit(OHM), NonNegative, "Series resistance of one cell", field!(params.power.r0)),
        V::parameter("battery_r1", unit(OHM), Positive, "Resistance of one cell's RC pair", field!(params.power.r1)),
        V::parameter("battery_c1", unit(FARAD), Positive, "Capacitance of one cell's RC pair", field!(params.power.c1)),
        V::parameter("battery_cutoff", unit(VOLT), NonNegative, "Cut-off voltage per cell: below it the ESCs cut the motors off (latched)", field!(params.power.cutoff)),
        V::input("throttle[1]", ONE, "ESC throttle of rotor 1 (duty, clamped to [0, 1]; with electric and throttle_control)", field!(throttle[0])),
        V::input("throttle[2]", ONE, "ESC throttle of rotor 2", field!(throttle[1])),
        V::input("throttle[3]", ONE, "ESC throttle of rotor 3", field!(throttle[2])),
        V::input("throttle[4]", ONE, "ESC throttle of rotor 4", field!(throttle[3])),
        V::output("thrust[1]", NEWTON, "Thrust of rotor 1 along its axis (kb*omega^2, or bemt's; ground effect not included)", field!(power_out.thrust[0])).depends_on(&["omega_cmd[1]", "wind_x", "wind_y", "wind_z"]).initially_depends_on(POWER0),
        V::output("thrust[2]", NEWTON, "Thrust of rotor 2", field!(power_out.thrust[1])).depends_on(&["omega_cmd[2]", "wind_x", "wind_y", "wind_z"]).initially_depends_on(POWER0),
        V::output("thrust[3]", NEWTON, "Thrust of rotor 3", field!(power_out.thrust[2])).depends_on(&["omega_cmd[3]", "wind_x", "wind_y", "wind_z"]).initially_depends_on(POWER0),
        V::output("thrust[4]", NEWTON, "Thrust of rotor 4", field!(power_out.thrust[3])).depends_on(&["omega_cmd[4]", "wind_x", "wind_y", "wind_z"]).initially_depends_on(POWER0),
        V::output("battery_voltage", VOLT, "Bus voltage at the ESCs (the battery's terminal voltage, or the supply's); 0 without electric", field!(power_out.battery_voltage)).depends_on(DRIVE).initially_depends_on(POWER0),
        V::output("battery_current", AMPERE, "Current the ESCs draw from the bus; 0 without electric", field!(power_out.battery_current)).depends_on(DRIVE).initially_depends_on(POWER0),
        V::output("battery_soc", ONE, "Battery state of charge; 0 without a battery", field!(power_out.battery_soc)).initially_depends_on(POWER0),
        V::output("battery_power", WATT, "Power the ESCs draw from the bus", field!(power_out.battery_power)).depends_on(DRIVE).initially_depends_on(POWER0),
    ]);
    table.extend(states!(17 18));
    table
}

/// State `K` of the Model Exchange state vector and its derivative (field accessors must
/// be plain functions, hence the const).
fn state<const K: usize>() -> [V; 2] {
    use crate::model_exchange::{DERIVATIVE_NAMES, STATE_DESCRIPTIONS, STATE_NAMES};
    let (unit, rate) = match K {
        0..=2 => (METER, METER_PER_SECOND),
        3..=5 => (METER_PER_SECOND, METER_PER_SECOND2),
        6..=9 => (ONE, PER_SECOND),
        10..=12 => (RADIAN_PER_SECOND, RADIAN_PER_SECOND2),
        17 => (ONE, PER_SECOND),
        18 => (VOLT, VOLT_PER_SECOND),
        _ => (ROTOR_SPEED, RADIAN_PER_SECOND2),
    };
    [
        V::state(
            STATE_NAMES[K],
            unit,
            STATE_DESCRIPTIONS[K],
            fmu::model_description::Field::new(|m: &mut Quadrotor| &mut m.me.x[K]),
        ),
        V::derivative(
            DERIVATIVE_NAMES[K],
            rate,
            STATE_NAMES[K],
            "Model Exchange: the time derivative of the state of that name",
            fmu::model_description::Field::new(|m: &mut Quadrotor| &mut m.me.dx[K]),
        ),
    ]
}
