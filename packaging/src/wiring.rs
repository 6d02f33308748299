//! What a by-name connection must agree on: an output feeds an input of its name, and
//! where that name is a signal of the bus (crate `bus`), both ends must carry it in the
//! bus's unit — a model that declares `x` in another unit is not speaking the bus, and
//! connecting it would feed wrong values silently.

use crate::fmu_info::Port;

/// A component's port, named for messages: `(component, port)`.
pub type End<'a> = (&'a str, &'a Port);

/// Whether output `from` may feed input `to` (same name): the same type, and the same
/// unit — the bus's, for a bus signal.
pub fn check((source, output): End, (sink, input): End) -> Result<(), String> {
    // The bus names the signal by the input (or, for a filter's `NAME_in` or a shared
    // component's `NAME_k`, by the other end).
    let mut signal = bus::find(&input.name);
    if signal.is_empty() {
        signal = bus::find(&output.name);
    }
    let message = signal
        .first()
        .map(|e| format!(" (bus message {})", messages(&signal, e.message)))
        .unwrap_or_default();
    if output.ty != input.ty {
        return Err(format!(
            "{source}.{} is {} but {sink}.{} is {}{message}",
            output.name, output.ty, input.name, input.ty
        ));
    }
    let unit = |p: &Port| p.unit.as_ref().map(|u| u.name.clone());
    // A port that declares no unit (another tool's FMU) is taken as it comes.
    if let Some(e) = signal.first()
        && let Some(wanted) = e.unit
    {
        for (component, port) in [(source, output), (sink, input)] {
            if let Some(u) = unit(port).filter(|u| u != wanted) {
                return Err(format!(
                    "{component}.{} is in {u}, but the bus's {} is in {wanted}{message}: \
                     {source}.{} cannot feed {sink}.{}",
                    port.name, e.name, output.name, input.name
                ));
            }
        }
    }
    if let (Some(a), Some(b)) = (unit(output), unit(input))
        && a != b
    {
        return Err(format!(
            "{source}.{} is in {a} but {sink}.{} is in {b}{message}",
            output.name, input.name
        ));
    }
    Ok(())
}

/// "State" or "State or Estimate": the messages that declare the signal.
fn messages(signal: &[bus::Entry], first: &str) -> String {
    let mut names = vec![first];
    for e in signal {
        if !names.contains(&e.message) {
            names.push(e.message);
        }
    }
    names.join(" or ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmu_info::{UnitDefinition, VarType};
    use model_description::Causality;

    fn port(name: &str, causality: &str, ty: VarType, unit: Option<&str>) -> Port {
        Port {
            name: name.into(),
            causality: Causality::parse(causality).unwrap(),
            ty,
            start: None,
            unit: unit.map(|u| UnitDefinition {
                name: u.into(),
                exponents: [0; 8],
                factor: 1.0,
                offset: 0.0,
            }),
            items: Vec::new(),
        }
    }

    #[test]
    fn a_bus_signal_in_the_bus_unit_connects() {
        let out = port("x", "output", VarType::Real, Some("m"));
        let input = port("x", "input", VarType::Real, Some("m"));
        assert_eq!(check(("plant", &out), ("controller", &input)), Ok(()));
        // Undeclared units are taken as they come.
        let bare = port("x", "input", VarType::Real, None);
        assert_eq!(check(("plant", &out), ("controller", &bare)), Ok(()));
        let count = port("gps_count", "output", VarType::Integer, None);
        let count_in = port("gps_count", "input", VarType::Integer, None);
        assert_eq!(check(("sensors", &count), ("ekf", &count_in)), Ok(()));
    }

    #[test]
    fn a_bus_signal_in_another_unit_is_refused_naming_the_message() {
        let out = port("x", "output", VarType::Real, Some("m"));
        let input = port("x", "input", VarType::Real, Some("rad"));
        let e = check(("plant", &out), ("controller", &input)).unwrap_err();
        assert_eq!(
            e,
            "controller.x is in rad, but the bus's x is in m (bus message State or Estimate): \
             plant.x cannot feed controller.x"
        );
        // Both ends agreeing on the wrong unit is still not the bus.
        let out = port("wind_x", "output", VarType::Real, Some("m"));
        let input = port("wind_x", "input", VarType::Real, Some("m"));
        let e = check(("wind", &out), ("plant", &input)).unwrap_err();
        assert!(
            e.starts_with("wind.wind_x is in m, but the bus's wind_x is in m/s (bus message Wind)"),
            "{e}"
        );
    }

    #[test]
    fn other_signals_need_one_unit_and_one_type() {
        let out = port("thing", "output", VarType::Real, Some("m"));
        let input = port("thing", "input", VarType::Real, Some("s"));
        assert_eq!(
            check(("a", &out), ("b", &input)).unwrap_err(),
            "a.thing is in m but b.thing is in s"
        );
        let out = port("imu_count", "output", VarType::Real, None);
        let input = port("imu_count", "input", VarType::Integer, None);
        assert_eq!(
            check(("sensors", &out), ("ekf", &input)).unwrap_err(),
            "sensors.imu_count is Real but ekf.imu_count is Integer (bus message SensorReadings)"
        );
    }
}
