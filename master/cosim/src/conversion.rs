//! How a value changes on its way: unit conversion between connectors (or a parameter
//! and its variable), SSP transformations on connections and parameter mappings, and
//! the start value a parameter binding gives a variable.

use anyhow::{Result, anyhow, bail};
use model_description::read::{ScalarVariable, VarType};

use crate::ports::Conversion;
use crate::slave::{Scalar, Slave, integer_value};
use crate::ssp::{self, ConnectorType, End, ParameterValue, System, Transformation, Unit, Value};

/// `instance.connector`, or a system connector's name.
pub fn show(e: &End) -> String {
    match &e.element {
        Some(a) => format!("{a}.{}", e.connector),
        None => e.connector.clone(),
    }
}

pub fn connector_unit(connectors: &[ssp::Connector], name: &str) -> Option<String> {
    connectors
        .iter()
        .find(|k| k.name == name)
        .and_then(|k| match &k.ty {
            Some(ConnectorType::Real { unit }) => unit.clone(),
            _ => None,
        })
}

pub fn system_connector_unit(system: &System, name: &str) -> Option<String> {
    connector_unit(&system.connectors, name)
}

/// A variable's unit: the SSD connector's if it gives one, else the FMU's.
pub fn unit_of(v: &ScalarVariable, connector: Option<String>) -> Option<String> {
    connector.or_else(|| v.unit.clone())
}

/// SI exponents, factor and offset of unit `name`, from the SSD's (and parameter sets')
/// definitions, else from the FMUs'.
fn unit_definition<'a>(system: &'a System, fmus: &[&'a Slave], name: &str) -> Option<&'a Unit> {
    system
        .units
        .iter()
        .find(|u| u.name == name)
        .or_else(|| fmus.iter().find_map(|s| s.description.unit(name)))
}

/// `(factor, offset)` taking a value in unit `from` to unit `to`.
pub fn unit_conversion(
    system: &System,
    fmus: &[&Slave],
    from: Option<&str>,
    to: Option<&str>,
    label: &str,
) -> Result<(f64, f64)> {
    let (Some(from), Some(to)) = (from, to) else {
        return Ok((1.0, 0.0));
    };
    if from == to {
        return Ok((1.0, 0.0));
    }
    let defined = |u: &str| {
        unit_definition(system, fmus, u).ok_or_else(|| anyhow!("{label}: the unit {u} has no definition (in the SSD, its parameter sets or the FMUs), so {from} cannot be converted to {to}"))
    };
    let (a, b) = (defined(from)?, defined(to)?);
    if a.exponents != b.exponents {
        bail!("{label}: {from} cannot be converted to {to}: they measure different quantities");
    }
    // SI = f_a·x + o_a = f_b·y + o_b  →  y = (f_a/f_b)·x + (o_a − o_b)/f_b
    Ok((a.factor / b.factor, (a.offset - b.offset) / b.factor))
}

/// The conversion a connection applies: unit conversion (unless suppressed), then its
/// transformation.
pub fn conversion(
    system: &System,
    slaves: &[Slave],
    (sa, out, from): (usize, &ScalarVariable, &End),
    (sb, inp, to): (usize, &ScalarVariable, &End),
    transformation: Option<&Transformation>,
    suppress: bool,
    label: &str,
) -> Result<Conversion> {
    let component_unit = |e: &End| {
        e.element
            .as_deref()
            .and_then(|c| system.component(c))
            .and_then(|c| connector_unit(&c.connectors, &e.connector))
    };
    match (out.ty, transformation) {
        (VarType::Real, t) => {
            let (mut f, mut o) = if suppress {
                (1.0, 0.0)
            } else {
                unit_conversion(
                    system,
                    &[&slaves[sa], &slaves[sb]],
                    unit_of(out, component_unit(from)).as_deref(),
                    unit_of(inp, component_unit(to)).as_deref(),
                    label,
                )?
            };
            match t {
                None => {}
                Some(Transformation::Linear { factor, offset }) => {
                    (f, o) = (factor * f, factor * o + offset);
                }
                Some(other) => bail!("{label}: {other:?} does not apply to Real values"),
            }
            Ok(if (f, o) == (1.0, 0.0) {
                Conversion::Identity
            } else {
                Conversion::Linear(f, o)
            })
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

/// The value a parameter binding gives variable `v` of `slave`: converted from the set's
/// unit to the variable's, then transformed.
pub fn start_value(
    system: &System,
    slave: &Slave,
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
            let (mut f, mut o) = if p.suppress_unit_conversion {
                (1.0, 0.0)
            } else {
                let connector = p
                    .target
                    .element
                    .as_deref()
                    .and_then(|c| system.component(c))
                    .and_then(|c| connector_unit(&c.connectors, &p.target.connector));
                unit_conversion(
                    system,
                    &[slave],
                    p.unit.as_deref(),
                    unit_of(v, connector).as_deref(),
                    &label,
                )?
            };
            if let Some(Transformation::Linear { factor, offset }) = &p.transformation {
                (f, o) = (factor * f, factor * o + offset);
            }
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
