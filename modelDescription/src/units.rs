//! SI units with their base-unit exponents, for `<UnitDefinitions>`.

/// A unit as FMI 2.0 declares it: a name and the exponents of the SI base units
/// (kg, m, s, A, K, mol, cd, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
}

const fn unit(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> Unit {
    Unit {
        name,
        kg,
        m,
        s,
        rad,
    }
}

pub const SECOND: Unit = unit("s", 0, 0, 1, 0);
pub const METER: Unit = unit("m", 0, 1, 0, 0);
pub const METER_PER_SECOND: Unit = unit("m/s", 0, 1, -1, 0);
pub const METER_PER_SECOND2: Unit = unit("m/s2", 0, 1, -2, 0);
pub const RADIAN: Unit = unit("rad", 0, 0, 0, 1);
pub const RADIAN_PER_SECOND: Unit = unit("rad/s", 0, 0, -1, 1);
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
