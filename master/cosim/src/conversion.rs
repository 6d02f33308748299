//! How a value changes on its way: the conversion a connection applies (unit
//! conversion, then its SSP transformation), that of a component output recorded as a
//! system output, and the start value a parameter binding (or a system connector) gives
//! a variable. The units themselves: [`crate::units`].

use anyhow::{Result, anyhow, bail};
use model_description::read::{ModelDescription, ScalarVariable, VarType};

use crate::ports::Conversion;
use crate::slave::{Scalar, integer_value};
use crate::ssp::{Connection, End, ParameterValue, System, Transformation, Value};
use crate::units::{component_connector_unit, scale, system_connector_unit, unit_of};

/// `instance.connector`, or a system connector's name.
pub fn show(e: &End) -> String {
    match &e.element {
        Some(a) => format!("{a}.{}", e.connector),
        None => e.connector.clone(),
    }
}

/// `factor·x + offset` as a conversion (none for the identity).
fn linear((f, o): (f64, f64)) -> Conversion {
    if (f, o) == (1.0, 0.0) {
        Conversion::Identity
    } else {
        Conversion::Linear(f, o)
    }
}

/// The conversion connection `c` applies from output `out` (of the FMU `md_out`
/// describes) to input `inp`: unit conversion (unless suppressed), then its
/// transformation.
pub fn conversion(
    system: &System,
    c: &Connection,
    (md_out, out): (&ModelDescription, &ScalarVariable),
    (md_in, inp): (&ModelDescription, &ScalarVariable),
    label: &str,
) -> Result<Conversion> {
    match (out.ty, c.transformation.as_ref()) {
        (VarType::Real, t) => {
            let units = (
                unit_of(out, component_connector_unit(system, &c.from)),
                unit_of(inp, component_connector_unit(system, &c.to)),
            );
            let f_o = scale(
                system,
                &[md_out, md_in],
                (units.0.as_deref(), units.1.as_deref()),
                t,
                c.suppress_unit_conversion,
                label,
            )?;
            if let Some(other) = t.filter(|t| !matches!(t, Transformation::Linear { .. })) {
                bail!("{label}: {other:?} does not apply to Real values");
            }
            Ok(linear(f_o))
        }
        (_, None) => Ok(Conversion::Identity),
        (VarType::Integer | VarType::Enumeration, Some(Transformation::Integer(t))) => Ok(
            Conversion::Table(t.iter().map(|&(a, b)| (a.into(), b.into())).collect()),
        ),
        (VarType::Enumeration, Some(Transformation::Enumeration(t))) => {
            let value = |v: &ScalarVariable, name: &str| -> Result<i128> {
                v.items
                    .iter()
                    .find(|(n, _)| n == name)
                    .map(|(_, x)| i128::from(*x))
                    .ok_or_else(|| {
                        anyhow!("{label}: {name} is not an item of {}'s enumeration", v.name)
                    })
            };
            Ok(Conversion::Table(
                t.iter()
                    .map(|(a, b)| Ok((value(out, a)?, value(inp, b)?)))
                    .collect::<Result<_>>()?,
            ))
        }
        (VarType::Boolean, Some(Transformation::Boolean(t))) => Ok(Conversion::Table(
            t.iter()
                .map(|(a, b)| (i128::from(*a), i128::from(*b)))
                .collect(),
        )),
        (ty, Some(other)) => bail!("{label}: {other:?} does not apply to {} values", ty.name()),
    }
}

/// The conversion of output `out` (of the FMU `md` describes) recorded as the system
/// output connection `c` leads to: unit conversion (unless suppressed) to the system
/// connector's unit, then a linear transformation.
pub fn output_conversion(
    system: &System,
    c: &Connection,
    md: &ModelDescription,
    out: &ScalarVariable,
    label: &str,
) -> Result<Conversion> {
    let from = unit_of(out, component_connector_unit(system, &c.from));
    let to = system_connector_unit(system, &c.to.connector);
    let f_o = scale(
        system,
        &[md],
        (from.as_deref(), to.as_deref()),
        c.transformation.as_ref(),
        c.suppress_unit_conversion,
        label,
    )?;
    Ok(linear(f_o))
}

/// The value system connector `value` gives variable `v` (of the FMU `md` describes)
/// through connection `c`: that of a parameter binding of the variable (in the
/// connector's unit where the binding gives none), then the connection's linear
/// transformation.
pub fn routed_start_value(
    system: &System,
    c: &Connection,
    value: &ParameterValue,
    md: &ModelDescription,
    v: &ScalarVariable,
) -> Result<Scalar> {
    let mut routed = value.clone();
    routed.target = c.to.clone();
    if routed.unit.is_none() {
        routed.unit = system_connector_unit(system, &c.from.connector);
    }
    let scalar = start_value(system, md, v, &routed)?;
    Ok(match (&scalar, &c.transformation) {
        (Scalar::Real(x), Some(Transformation::Linear { factor, offset })) => {
            Scalar::Real(factor * x + offset)
        }
        _ => scalar,
    })
}

/// The value parameter binding `p` gives variable `v` (of the FMU `md` describes):
/// converted from the set's unit to the variable's, then transformed.
pub fn start_value(
    system: &System,
    md: &ModelDescription,
    v: &ScalarVariable,
    p: &ParameterValue,
) -> Result<Scalar> {
    let label = format!("{}: parameter {}", p.at, show(&p.target));
    let map_int = |x: i128| -> Result<Scalar> {
        let x = match &p.transformation {
            Some(Transformation::Integer(t)) => t
                .iter()
                .find(|(a, _)| i128::from(*a) == x)
                .map(|(_, b)| i128::from(*b))
                .unwrap_or(x),
            _ => x,
        };
        integer_value(v, x).map_err(|e| anyhow!("{label}: {}: {e}", v.name))
    };
    Ok(match (&p.value, v.ty) {
        (Value::Real(x), VarType::Real) => {
            let to = unit_of(v, component_connector_unit(system, &p.target));
            let (f, o) = scale(
                system,
                &[md],
                (p.unit.as_deref(), to.as_deref()),
                p.transformation.as_ref(),
                p.suppress_unit_conversion,
                &label,
            )?;
            Scalar::Real(f * x + o)
        }
        (Value::Integer(x), VarType::Integer | VarType::Enumeration) => map_int((*x).into())?,
        (Value::Real(x), VarType::Integer) if x.fract() == 0.0 && x.abs() < 1e38 => {
            map_int(*x as i128)?
        }
        (Value::Enumeration(name), VarType::Enumeration) => {
            let name = match &p.transformation {
                Some(Transformation::Enumeration(t)) => t
                    .iter()
                    .find(|(a, _)| a == name)
                    .map(|(_, b)| b.clone())
                    .unwrap_or(name.clone()),
                _ => name.clone(),
            };
            let x = v
                .items
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, x)| i128::from(*x))
                .ok_or_else(|| {
                    anyhow!("{label}: {name} is not an item of {}'s enumeration", v.name)
                })?;
            Scalar::Integer(x)
        }
        (Value::Boolean(b), VarType::Boolean) => Scalar::Boolean(match &p.transformation {
            Some(Transformation::Boolean(t)) => t
                .iter()
                .find(|(a, _)| a == b)
                .map(|(_, c)| *c)
                .unwrap_or(*b),
            _ => *b,
        }),
        (Value::String(s), VarType::String) => Scalar::String(s.clone()),
        (Value::Binary(b), VarType::Binary) => Scalar::Binary(b.clone()),
        (value, ty) => bail!(
            "{label}: a {value:?} cannot be given to {}, a {} variable",
            v.name,
            ty.name()
        ),
    })
}
