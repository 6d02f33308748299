//! Units: which unit a connector or variable has, where a unit is defined, and the
//! factor and offset taking a value from one unit to another.

use anyhow::{Result, anyhow, bail};
use model_description::read::{ModelDescription, ScalarVariable};

use crate::ssp::{self, ConnectorType, End, System, Transformation, Unit};

/// The unit the SSD gives connector `name` of `connectors`, if it is a Real with one.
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

/// The unit the SSD gives a component's connector `e` (None for a system connector).
pub fn component_connector_unit(system: &System, e: &End) -> Option<String> {
    e.element
        .as_deref()
        .and_then(|c| system.component(c))
        .and_then(|c| connector_unit(&c.connectors, &e.connector))
}

/// A variable's unit: the SSD connector's if it gives one, else the FMU's.
pub fn unit_of(v: &ScalarVariable, connector: Option<String>) -> Option<String> {
    connector.or_else(|| v.unit.clone())
}

/// SI exponents, factor and offset of unit `name`, from the SSD's (and parameter sets')
/// definitions, else from the FMUs'.
fn unit_definition<'a>(
    system: &'a System,
    fmus: &[&'a ModelDescription],
    name: &str,
) -> Option<&'a Unit> {
    system
        .units
        .iter()
        .find(|u| u.name == name)
        .or_else(|| fmus.iter().find_map(|md| md.unit(name)))
}

/// `(factor, offset)` taking a value in unit `from` to unit `to`; the identity when
/// either is unknown or they are the same.
pub fn unit_conversion(
    system: &System,
    fmus: &[&ModelDescription],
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

/// [`unit_conversion`] unless `suppress` (SSP's `suppressUnitConversion`), then a linear
/// transformation on top; any other transformation is left to the caller.
pub fn scale(
    system: &System,
    fmus: &[&ModelDescription],
    (from, to): (Option<&str>, Option<&str>),
    transformation: Option<&Transformation>,
    suppress: bool,
    label: &str,
) -> Result<(f64, f64)> {
    let (f, o) = if suppress {
        (1.0, 0.0)
    } else {
        unit_conversion(system, fmus, from, to, label)?
    };
    Ok(match transformation {
        Some(Transformation::Linear { factor, offset }) => (factor * f, factor * o + offset),
        _ => (f, o),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system_with_units() -> System {
        let ssd = r#"<?xml version="1.0"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="S">
  <ssd:System name="S">
    <ssd:Connectors><ssd:Connector name="h" kind="output"><ssc:Real unit="km"/></ssd:Connector></ssd:Connectors>
  </ssd:System>
  <ssd:Units>
    <ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
    <ssc:Unit name="degC"><ssc:BaseUnit K="1" offset="273.15"/></ssc:Unit>
    <ssc:Unit name="degF"><ssc:BaseUnit K="1" factor="0.5555555555555556" offset="255.37222222222223"/></ssc:Unit>
  </ssd:Units>
</ssd:SystemStructureDescription>"#;
        ssp::parse(
            ssd,
            std::path::Path::new("s.ssp"),
            std::path::Path::new("."),
        )
        .unwrap()
    }

    #[test]
    fn units_convert_by_their_si_definitions() {
        let s = system_with_units();
        let c = |a, b| unit_conversion(&s, &[], Some(a), Some(b), "here");
        assert_eq!(c("km", "m").unwrap(), (1000.0, 0.0));
        assert_eq!(c("m", "m").unwrap(), (1.0, 0.0));
        let (f, o) = c("degC", "degF").unwrap();
        assert!((f * 100.0 + o - 212.0).abs() < 1e-9);
        let err = c("km", "degC").unwrap_err().to_string();
        assert_eq!(
            err,
            "here: km cannot be converted to degC: they measure different quantities"
        );
        let err = c("km", "mi").unwrap_err().to_string();
        assert!(err.contains("the unit mi has no definition"), "{err}");
        // No unit on either side: nothing to convert.
        assert_eq!(
            unit_conversion(&s, &[], None, Some("m"), "").unwrap(),
            (1.0, 0.0)
        );
        assert_eq!(system_connector_unit(&s, "h").as_deref(), Some("km"));
    }

    #[test]
    fn an_fmu_defines_the_units_the_ssd_does_not() {
        let s = system_with_units();
        let md = ModelDescription {
            units: vec![Unit {
                name: "mm".into(),
                exponents: [0, 1, 0, 0, 0, 0, 0, 0],
                factor: 0.001,
                offset: 0.0,
            }],
            ..Default::default()
        };
        let c = unit_conversion(&s, &[&md], Some("mm"), Some("m"), "").unwrap();
        assert_eq!(c, (0.001, 0.0));
    }

    #[test]
    fn a_linear_transformation_follows_the_unit_conversion() {
        let s = system_with_units();
        let t = Transformation::Linear {
            factor: 2.0,
            offset: 1.0,
        };
        let units = (Some("km"), Some("m"));
        assert_eq!(
            scale(&s, &[], units, Some(&t), false, "").unwrap(),
            (2000.0, 1.0)
        );
        assert_eq!(
            scale(&s, &[], units, Some(&t), true, "").unwrap(),
            (2.0, 1.0)
        );
        let table = Transformation::Integer(vec![(1, 2)]);
        assert_eq!(
            scale(&s, &[], units, Some(&table), false, "").unwrap(),
            (1000.0, 0.0)
        );
    }
}
