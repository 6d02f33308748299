use std::collections::BTreeMap;

use model_description::{Causality, Kind};
use serde::Serialize;

use crate::*;

fn names_of<T: Message>() -> Vec<&'static str> {
    T::signals::<T, Whole<T>>().iter().map(|s| s.name).collect()
}

/// Scalars per top-level field of the struct, as serde sees it.
fn leaves(v: &serde_json::Value) -> usize {
    match v {
        serde_json::Value::Array(a) => a.iter().map(leaves).sum(),
        serde_json::Value::Object(o) => o.values().map(leaves).sum(),
        _ => 1,
    }
}

/// Every field of the struct is in the table, each of its scalars once, and nothing else.
fn covers<T: Message + Default + Serialize>() {
    let value = serde_json::to_value(T::default()).unwrap();
    let signals = T::signals::<T, Whole<T>>();
    let fields: BTreeMap<String, usize> = match value.as_object() {
        Some(o) => o.iter().map(|(k, v)| (k.clone(), leaves(v))).collect(),
        // An array message: one field, named in its table.
        None => BTreeMap::from([(signals[0].field.to_string(), leaves(&value))]),
    };
    let mut table: BTreeMap<String, usize> = BTreeMap::new();
    for s in signals {
        *table.entry(s.field.to_string()).or_default() += 1;
    }
    assert_eq!(fields, table, "{}", T::NAME);
}

/// Each signal's accessor reaches its own scalar: writing distinct values through every
/// row leaves each row reading back its own.
fn distinct_places<T: Message + Default>() {
    let mut m = T::default();
    let signals = T::signals::<T, Whole<T>>();
    for (i, s) in signals.iter().enumerate() {
        match &s.value {
            Value::Real { field, .. } => *(field.access)(&mut m) = i as f64 + 0.5,
            Value::Integer { field } => *(field.access)(&mut m) = i as i32,
        }
    }
    for (i, s) in signals.iter().enumerate() {
        match &s.value {
            Value::Real { field, .. } => assert_eq!(*(field.access)(&mut m), i as f64 + 0.5),
            Value::Integer { field } => assert_eq!(*(field.access)(&mut m), i as i32),
        }
        assert!(s.field.chars().all(|c| c.is_ascii_lowercase() || c == '_'));
    }
}

#[test]
fn messages_cover_their_structs() {
    covers::<Reference>();
    covers::<State>();
    covers::<RotorCommand>();
    covers::<Wind>();
    covers::<SensorReadings>();
    covers::<Estimate>();
    covers::<Perception>();
    distinct_places::<Reference>();
    distinct_places::<State>();
    distinct_places::<RotorCommand>();
    distinct_places::<Wind>();
    distinct_places::<SensorReadings>();
    distinct_places::<Estimate>();
    distinct_places::<Perception>();
}

#[test]
fn counts() {
    assert_eq!(names_of::<Reference>().len(), 16);
    assert_eq!(names_of::<State>().len(), 26);
    assert_eq!(names_of::<RotorCommand>().len(), 4);
    assert_eq!(names_of::<Wind>().len(), 3);
    assert_eq!(names_of::<SensorReadings>().len(), 24);
    assert_eq!(names_of::<Estimate>().len(), 31);
    assert_eq!(names_of::<Perception>().len(), 14);
    assert_eq!(catalog().len(), 16 + 26 + 4 + 3 + 24 + 31 + 14);
}

#[test]
fn no_name_twice_in_a_message() {
    let messages = [
        names_of::<Reference>(),
        names_of::<State>(),
        names_of::<RotorCommand>(),
        names_of::<Wind>(),
        names_of::<SensorReadings>(),
        names_of::<Estimate>(),
        names_of::<Perception>(),
    ];
    for names in messages {
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "{names:?}");
    }
}

/// A name in two messages is one signal (the Ekf's estimate stands in for the state):
/// it has one unit, and only State and Estimate share names.
#[test]
fn a_shared_name_is_one_signal() {
    let all = catalog();
    for e in &all {
        for other in all.iter().filter(|o| o.name == e.name) {
            assert_eq!(e.unit, other.unit, "{}", e.name);
            let pair = [e.message, other.message];
            assert!(
                e.message == other.message
                    || pair.iter().all(|m| ["State", "Estimate"].contains(m)),
                "{} in {pair:?}",
                e.name
            );
        }
    }
    assert_eq!(find("x").len(), 2);
    assert_eq!(find("wind_x")[0].message, "Wind");
    assert_eq!(find("wind_x")[0].unit, Some("m/s"));
    assert_eq!(find("imu_count")[0].unit, None);
    assert!(find("u1").is_empty());
}

#[test]
fn name_lists_are_the_tables() {
    assert_eq!(
        names::<Reference>(&["position", "velocity", "acceleration", "psi"]),
        REFERENCE_NAMES
    );
    assert_eq!(names::<Reference>(&["jerk"]), JERK_NAMES);
    assert_eq!(names::<RotorCommand>(&["omega_cmd"]), ROTOR_COMMAND_NAMES);
    assert_eq!(
        names::<State>(&["position", "attitude", "velocity", "rates"]),
        KINEMATICS_NAMES
    );
    // The Ekf's estimate reads as the plant's state.
    assert_eq!(
        names::<Estimate>(&["position", "attitude", "velocity", "rates", "quaternion"]),
        names::<State>(&["position", "attitude", "velocity", "rates", "quaternion"])
    );
}

#[derive(Default)]
struct Model {
    _other: f64,
    truth: State,
    readings: SensorReadings,
}
port!(Truth: Model => State, truth);
port!(Readings: Model => SensorReadings, readings);

#[test]
fn rows_reach_into_the_model() {
    let rows: Vec<_> = inputs::<Model, Truth>(&["rates", "position"])
        .describe(&[("p", "True body roll rate")])
        .into_iter()
        .collect();
    let names: Vec<&str> = rows.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["p", "q", "r", "x", "y", "z"]);
    assert_eq!(rows[0].description, "True body roll rate");
    assert_eq!(
        rows[1].description,
        "Body pitch rate (seed dynamics: d(theta)/dt)"
    );
    assert!(rows.iter().all(|v| v.causality == Causality::Input));
    let mut m = Model::default();
    let Kind::Real { field, unit, .. } = &rows[4].kind else {
        panic!("y is a Real")
    };
    assert!(field.plain_path);
    assert_eq!(unit.map(|u| u.name), Some("m"));
    *(field.access)(&mut m) = 2.0;
    assert_eq!(m.truth.position, [0.0, 2.0, 0.0]);

    let counts = outputs::<Model, Readings>(&["gps"]).map(|v| v.discrete());
    assert_eq!(counts.len(), 8);
    let gps_count = counts.into_iter().nth(7).unwrap();
    assert_eq!(gps_count.name, "gps_count");
    let Kind::Integer { field, .. } = gps_count.kind else {
        panic!("gps_count is an Integer")
    };
    *(field.access)(&mut m) = 3;
    assert_eq!(m.readings.gps.count, 3);
}

/// docs/bus.md lists the messages as their tables say (`BUS_BLESS=1` rewrites the list).
#[test]
fn the_docs_list_the_tables() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/bus.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    const START: &str = "<!-- the tables, from bus/src/docs.rs -->\n";
    const END: &str = "<!-- end of the tables -->";
    let (a, b) = (
        doc.find(START).unwrap() + START.len(),
        doc.find(END).unwrap(),
    );
    let tables = docs::markdown();
    if std::env::var_os("BUS_BLESS").is_some() {
        std::fs::write(&path, format!("{}{tables}{}", &doc[..a], &doc[b..])).unwrap();
    }
    assert_eq!(
        doc[a..b],
        tables,
        "docs/bus.md is stale: run BUS_BLESS=1 cargo test -p bus"
    );
}
