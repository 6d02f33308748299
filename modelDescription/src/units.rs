//! SI units with their base-unit exponents and display units, for `<UnitDefinitions>`.

/// A unit tools may show a value in: `display = factor·value + offset` (FMI 2.0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
    pub offset: f64,
}

/// A unit as FMI 2.0 declares it: a name, the exponents of the SI base units
/// (kg, m, s, A, K, mol, cd, rad), and the display units it offers. The first display
/// unit is the one a variable of this unit shows in by default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    /// Ampere, for magnetic fields.
    pub a: i32,
    /// `value in SI = factor · value` (µT: 1e-6).
    pub factor: f64,
    /// False for units that no integer powers of the base units express (noise densities,
    /// per square root of hertz): they are declared without a `<BaseUnit>`.
    pub si: bool,
    pub displays: &'static [DisplayUnit],
}

const fn unit(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> Unit {
    Unit {
        name,
        kg,
        m,
        s,
        rad,
        a: 0,
        factor: 1.0,
        si: true,
        displays: &[],
    }
}

/// A unit with a name only (FMI 2.0's base-unit exponents are integers).
const fn named(name: &'static str) -> Unit {
    let mut u = unit(name, 0, 0, 0, 0);
    u.si = false;
    u
}

const fn shown(mut u: Unit, displays: &'static [DisplayUnit]) -> Unit {
    u.displays = displays;
    u
}

const fn display(name: &'static str, factor: f64) -> DisplayUnit {
    DisplayUnit {
        name,
        factor,
        offset: 0.0,
    }
}

pub const DEGREE: DisplayUnit = display("deg", 180.0 / std::f64::consts::PI);
pub const DEGREE_PER_SECOND: DisplayUnit = display("deg/s", 180.0 / std::f64::consts::PI);
pub const RPM: DisplayUnit = display("rpm", 60.0 / (2.0 * std::f64::consts::PI));

pub const SECOND: Unit = unit("s", 0, 0, 1, 0);
pub const METER: Unit = unit("m", 0, 1, 0, 0);
pub const METER_PER_SECOND: Unit = unit("m/s", 0, 1, -1, 0);
pub const METER_PER_SECOND2: Unit = unit("m/s2", 0, 1, -2, 0);
pub const METER_PER_SECOND3: Unit = unit("m/s3", 0, 1, -3, 0);
pub const METER_PER_SECOND4: Unit = unit("m/s4", 0, 1, -4, 0);
pub const RADIAN: Unit = shown(unit("rad", 0, 0, 0, 1), &[DEGREE]);
/// Body rates and other angular velocities, shown in deg/s.
pub const RADIAN_PER_SECOND: Unit = shown(unit("rad/s", 0, 0, -1, 1), &[DEGREE_PER_SECOND, RPM]);
/// Rotor speeds: the same unit, shown in rpm.
pub const ROTOR_SPEED: Unit = shown(unit("rad/s", 0, 0, -1, 1), &[RPM, DEGREE_PER_SECOND]);
pub const RADIAN_PER_SECOND2: Unit = unit("rad/s2", 0, 0, -2, 1);
pub const KILOGRAM: Unit = unit("kg", 1, 0, 0, 0);
pub const KILOGRAM_METER2: Unit = unit("kg.m2", 1, 2, 0, 0);
pub const NEWTON: Unit = unit("N", 1, 1, -2, 0);
pub const NEWTON_METER: Unit = unit("N.m", 1, 2, -2, 0);
/// Thrust coefficient kb: N/(rad/s)^2 = kg.m/rad2.
pub const THRUST_COEFFICIENT: Unit = unit("N.s2/rad2", 1, 1, 0, -2);
/// Drag-torque coefficient kd: N.m/(rad/s)^2 = kg.m2/rad2.
pub const TORQUE_COEFFICIENT: Unit = unit("N.m.s2/rad2", 1, 2, 0, -2);
/// Rotor inertia about its spin axis.
pub const ROTOR_INERTIA: Unit = KILOGRAM_METER2;
/// Integral of a position error.
pub const METER_SECOND: Unit = unit("m.s", 0, 1, 1, 0);
/// Integral of an angle error.
pub const RADIAN_SECOND: Unit = unit("rad.s", 0, 0, 1, 1);
/// A dimensionless ratio.
pub const ONE: Unit = unit("1", 0, 0, 0, 0);

// Gains of the position loops (acceleration per position error, its integral, its rate).
pub const PER_SECOND2: Unit = unit("1/s2", 0, 0, -2, 0);
pub const PER_SECOND3: Unit = unit("1/s3", 0, 0, -3, 0);
pub const PER_SECOND: Unit = unit("1/s", 0, 0, -1, 0);
// Gains of the attitude loops (moment per angle error, its integral, its rate).
pub const NEWTON_METER_PER_RADIAN: Unit = unit("N.m/rad", 1, 2, -2, -1);
pub const NEWTON_METER_PER_RADIAN_SECOND: Unit = unit("N.m/(rad.s)", 1, 2, -3, -1);
pub const NEWTON_METER_SECOND_PER_RADIAN: Unit = unit("N.m.s/rad", 1, 2, -1, -1);
// Gains of laws written in forces and moments (Lee et al. 2010).
pub const NEWTON_PER_METER: Unit = unit("N/m", 1, 0, -2, 0);
pub const NEWTON_SECOND_PER_METER: Unit = unit("N.s/m", 1, 0, -1, 0);
/// Weights of a quadratic cost on rates and integrals: 1/m2, s2/m2, 1/(m2.s2), ...
pub const PER_METER2: Unit = unit("1/m2", 0, -2, 0, 0);
pub const SECOND2_PER_METER2: Unit = unit("s2/m2", 0, -2, 2, 0);
pub const PER_METER2_SECOND2: Unit = unit("1/(m2.s2)", 0, -2, -2, 0);
pub const PER_RADIAN2: Unit = unit("1/rad2", 0, 0, 0, -2);
pub const SECOND2_PER_RADIAN2: Unit = unit("s2/rad2", 0, 0, 2, -2);
pub const PER_NEWTON2: Unit = unit("1/N2", -2, -2, 4, 0);
pub const PER_NEWTON_METER2: Unit = unit("1/(N.m)2", -2, -4, 4, 0);
pub const SECOND4_PER_METER2: Unit = unit("s4/m2", 0, -2, 4, 0);
pub const NEWTON_PER_METER_SECOND: Unit = unit("N/(m.s)", 1, 0, -3, 0);
// Aerodynamic coefficients: parasitic drag (N/(m/s)²), rotor drag (N/((rad/s)·(m/s))),
// flapping (N·m/((rad/s)·(m/s))).
pub const PASCAL: Unit = unit("Pa", 1, -1, -2, 0);
/// The gain of a potential field's repulsion η·(1/h − 1/d₀)/h² (an acceleration).
pub const METER3_PER_SECOND2: Unit = unit("m3/s2", 0, 3, -2, 0);
pub const HERTZ: Unit = unit("Hz", 0, 0, -1, 0);
pub const MICROTESLA: Unit = Unit {
    a: -1,
    factor: 1e-6,
    ..unit("uT", 1, 0, -2, 0)
};
// Sensor noise: white-noise densities and bias random walks, per square root of hertz.
pub const ACCEL_NOISE_DENSITY: Unit = named("m/(s2.sqrt(Hz))");
pub const ACCEL_RANDOM_WALK: Unit = named("m/(s3.sqrt(Hz))");
pub const GYRO_NOISE_DENSITY: Unit = named("rad/(s.sqrt(Hz))");
pub const GYRO_RANDOM_WALK: Unit = named("rad/(s2.sqrt(Hz))");
pub const KILOGRAM_PER_METER: Unit = unit("kg/m", 1, -1, 0, 0);
pub const KILOGRAM_PER_RADIAN: Unit = unit("kg/rad", 1, 0, 0, -1);
pub const KILOGRAM_METER_PER_RADIAN: Unit = unit("kg.m/rad", 1, 1, 0, -1);
// Electric propulsion: motors and the battery.
pub const VOLT: Unit = Unit {
    a: -1,
    ..unit("V", 1, 2, -3, 0)
};
pub const AMPERE: Unit = Unit {
    a: 1,
    ..unit("A", 0, 0, 0, 0)
};
pub const OHM: Unit = Unit {
    a: -2,
    ..unit("Ohm", 1, 2, -3, 0)
};
pub const FARAD: Unit = Unit {
    a: 2,
    ..unit("F", -1, -2, 4, 0)
};
pub const WATT: Unit = unit("W", 1, 2, -3, 0);
/// Battery capacity: 1 A·h = 3600 A·s.
pub const AMPERE_HOUR: Unit = Unit {
    a: 1,
    factor: 3600.0,
    ..unit("A.h", 0, 0, 1, 0)
};
pub const KILOGRAM_PER_METER3: Unit = unit("kg/m3", 1, -3, 0, 0);
/// A motor's speed constant as tables give it: rpm per volt (rad/s per V times 60/2π).
pub const RPM_PER_VOLT: Unit = Unit {
    a: 1,
    factor: 2.0 * std::f64::consts::PI / 60.0,
    ..unit("rpm/V", -1, -2, 2, 1)
};
pub const VOLT_PER_SECOND: Unit = Unit {
    a: -1,
    ..unit("V/s", 1, 2, -4, 0)
};
