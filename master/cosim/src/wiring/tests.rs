//! The wiring of small systems, resolved from SSDs and modelDescriptions written here:
//! no FMU is unpacked or instantiated.

use std::path::Path;

use model_description::read::{ModelDescription, parse};

use super::*;
use crate::ssp;

/// FMU A: an output in km, an Integer output, a calculated parameter.
const A: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="A" guid="{a}">
  <CoSimulation modelIdentifier="A"/>
  <UnitDefinitions><Unit name="km"><BaseUnit m="1" factor="1000"/></Unit></UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output"><Real unit="km"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="1" causality="output"><Integer/></ScalarVariable>
    <ScalarVariable name="c" valueReference="2" causality="calculatedParameter" variability="fixed"><Real/></ScalarVariable>
    <ScalarVariable name="p" valueReference="3" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

/// FMU B: inputs in m and without a unit, a parameter in m, an output.
const B: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="B" guid="{b}">
  <CoSimulation modelIdentifier="B"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/></Unit></UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="input"><Real start="7"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"><Real unit="m" start="1"/></ScalarVariable>
    <ScalarVariable name="i" valueReference="3" causality="input"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="z" valueReference="4" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="q" valueReference="5" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

/// An SSD of components a (FMU A) and b (FMU B) with `system` (connectors, bindings)
/// and `connections` inside its ssd:System.
fn ssd(system: &str, connections: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="S">
  <ssd:System name="S">
    {system}
    <ssd:Elements>
      <ssd:Component name="a" source="resources/A.fmu"/>
      <ssd:Component name="b" source="resources/B.fmu"/>
    </ssd:Elements>
    <ssd:Connections>{connections}</ssd:Connections>
  </ssd:System>
  <ssd:Units>
    <ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
  </ssd:Units>
</ssd:SystemStructureDescription>"#
    )
}

fn connection(from: (&str, &str), to: (&str, &str), inside: &str) -> String {
    let end = |(e, c): (&str, &str), which: &str| {
        if e.is_empty() {
            format!(r#"{which}Connector="{c}""#)
        } else {
            format!(r#"{which}Element="{e}" {which}Connector="{c}""#)
        }
    };
    format!(
        "<ssd:Connection {} {}>{inside}</ssd:Connection>",
        end(from, "start"),
        end(to, "end")
    )
}

fn system(text: &str) -> System {
    ssp::parse(text, Path::new("s.ssp"), Path::new("/nowhere")).unwrap()
}

fn descriptions() -> [ModelDescription; 2] {
    [parse(A).unwrap(), parse(B).unwrap()]
}

fn declared(mds: &[ModelDescription; 2]) -> Vec<Declared<'_>> {
    vec![Declared::new("a", &mds[0]), Declared::new("b", &mds[1])]
}

fn wire(system: &System, options: &Options) -> Result<Wiring> {
    let mds = descriptions();
    resolve(system, &declared(&mds), options)
}

fn error(system: &System) -> String {
    format!("{:#}", wire(system, &Options::default()).unwrap_err())
}

const A_Y: Var = Var {
    slave: 0,
    variable: 0,
};
const B_U: Var = Var {
    slave: 1,
    variable: 0,
};

#[test]
fn a_connection_converts_units_then_transforms() {
    let s = system(&ssd(
        "",
        &connection(
            ("a", "y"),
            ("b", "u"),
            r#"<ssc:LinearTransformation factor="2" offset="1"/>"#,
        ),
    ));
    let w = wire(&s, &Options::default()).unwrap();
    assert_eq!(
        w.links,
        vec![Link {
            from: A_Y,
            to: B_U,
            ty: Ty::Real,
            pos: 0,
            // km → m, then 2·x + 1.
            conversion: Conversion::Linear(2000.0, 1.0),
        }]
    );
    // Every output read and recorded, by FMU and kind.
    assert_eq!(w.reads[0], [vec![0], vec![1], vec![], vec![], vec![]]);
    assert_eq!(w.reads[1], [vec![4], vec![], vec![], vec![], vec![]]);
    let names: Vec<&str> = w.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["a.y", "a.n", "b.z"]);
    assert_eq!(w.columns[1].kind, ColumnType::Integer);
    assert_eq!(
        w.warnings,
        [
            "b.v is not connected: it keeps its start value 7",
            "b.i is not connected: it keeps its start value 0",
        ]
    );
}

#[test]
fn ports_hold_the_reads_and_the_links() {
    let s = system(&ssd("", &connection(("a", "y"), ("b", "u"), "")));
    let mds = descriptions();
    let fmus = declared(&mds);
    let w = resolve(&s, &fmus, &Options::default()).unwrap();
    let ports = w.ports(&fmus);
    assert_eq!(ports[0].out_names[Ty::Real as usize], ["y"]);
    assert_eq!(ports[0].out_names[Ty::Integer as usize], ["n"]);
    assert_eq!(ports[0].real_out.len(), 1);
    assert_eq!(ports[1].in_vars[Ty::Real as usize], [0]);
    assert_eq!(ports[1].in_names[Ty::Real as usize], ["u"]);
    let source = &ports[1].in_sources[Ty::Real as usize][0];
    assert_eq!((source.slave, source.pos), (0, 0));
    assert_eq!(source.conversion, Conversion::Linear(1000.0, 0.0));
}

#[test]
fn system_connectors_give_values_and_take_outputs() {
    let connectors = r#"<ssd:Connectors>
      <ssd:Connector name="gain" kind="parameter"><ssc:Real unit="mm"/></ssd:Connector>
      <ssd:Connector name="unset" kind="parameter"><ssc:Real/></ssd:Connector>
      <ssd:Connector name="height" kind="output"><ssc:Real unit="m"/></ssd:Connector>
      <ssd:Connector name="other" kind="output"><ssc:Real/></ssd:Connector>
    </ssd:Connectors>
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="s"><ssv:Parameters>
        <ssv:Parameter name="gain"><ssv:Real value="3"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#;
    let connections = [
        connection(
            ("", "gain"),
            ("b", "k"),
            r#"<ssc:LinearTransformation factor="10"/>"#,
        ),
        connection(("", "unset"), ("b", "q"), ""),
        connection(("a", "y"), ("", "height"), ""),
        connection(("", "gain"), ("", "other"), ""),
    ]
    .concat();
    let s = system(&ssd(connectors, &connections));
    let w = wire(&s, &Options::default()).unwrap();
    // 3 mm (the connector's unit) is 0.003 m, then times 10.
    assert_eq!(w.start_values.len(), 1);
    let v = &w.start_values[0];
    assert_eq!((v.slave, v.variable), (1, 2));
    assert_eq!(v.value, Scalar::Real(10.0 * (0.001 * 3.0)));
    assert!(
        v.source
            .starts_with("s.ssp:SystemStructure.ssd:14 via s.ssp:SystemStructure.ssd:"),
        "{}",
        v.source
    );
    // The system output: the last column, under the connector's name, km → m.
    let height = w.columns.last().unwrap();
    assert_eq!(height.name, "height");
    assert_eq!((height.slave, height.variable), (0, 0));
    assert_eq!(height.conversion, Conversion::Linear(1000.0, 0.0));
    let w: Vec<&str> = w.warnings.iter().map(|w| w.as_str()).collect();
    assert!(
        w[0].ends_with(
            "connection unset -> b.q: the system connector unset has no value; b.q keeps its start value"
        ),
        "{}",
        w[0]
    );
    assert!(w[1].ends_with("connection gain -> other: connections between two system connectors carry nothing in a top-level system; ignored"));
    assert_eq!(w.len(), 5, "{w:?}"); // and b.u, b.v, b.i unconnected
}

#[test]
fn parameter_bindings_give_start_values() {
    let bindings = r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="s"><ssv:Parameters>
        <ssv:Parameter name="b.k"><ssv:Real value="5" unit="mm"/></ssv:Parameter>
        <ssv:Parameter name="b.v"><ssv:Real value="2"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#;
    let s = system(&ssd(bindings, ""));
    let w = wire(&s, &Options::default()).unwrap();
    let values: Vec<(usize, usize, &Scalar)> = w
        .start_values
        .iter()
        .map(|v| (v.slave, v.variable, &v.value))
        .collect();
    assert_eq!(
        values,
        [
            (1, 2, &Scalar::Real(0.001 * 5.0)),
            (1, 1, &Scalar::Real(2.0))
        ]
    );
    // An input given a value is not reported unconnected.
    assert!(w.warnings.iter().all(|w| !w.starts_with("b.v")));
}

#[test]
fn the_outputs_asked_for_are_recorded_the_connected_ones_read() {
    let s = system(&ssd("", &connection(("a", "y"), ("b", "u"), "")));
    let options = Options {
        outputs: Some(vec!["b.z".into()]),
        bare_columns: true,
        ..Options::default()
    };
    let w = wire(&s, &options).unwrap();
    assert_eq!(w.reads[0][Ty::Real as usize], [0]); // a.y: connected
    assert!(w.reads[0][Ty::Integer as usize].is_empty()); // a.n: neither
    let names: Vec<&str> = w.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["z"]);
    // Every variable but the independent one, with all_variables.
    let all = Options {
        all_variables: true,
        ..Options::default()
    };
    let w = wire(&s, &all).unwrap();
    assert_eq!(w.reads[1][Ty::Real as usize], [0, 1, 2, 4, 5]);
}

#[test]
fn a_calculated_parameter_to_a_parameter_is_only_warned_about() {
    let s = system(&ssd("", &connection(("a", "c"), ("b", "q"), "")));
    let w = wire(&s, &Options::default()).unwrap();
    assert!(w.links.is_empty());
    assert!(w.warnings[0].ends_with(
        "connection a.c -> b.q: calculated parameter to parameter connections are applied once, with the start value of a.c"
    ));
}

#[test]
fn connections_that_cannot_be_are_refused() {
    let refused = |from, to, inside: &str| error(&system(&ssd("", &connection(from, to, inside))));
    let e = refused(("a", "p"), ("b", "u"), "");
    assert!(
        e.ends_with("connection a.p -> b.u: a.p is parameter, not an output"),
        "{e}"
    );
    let e = refused(("a", "y"), ("b", "k"), "");
    assert!(e.ends_with("b.k is parameter, not an input"), "{e}");
    let e = refused(("a", "n"), ("b", "u"), "");
    assert!(
        e.ends_with("type mismatch, n is Integer but u is Real"),
        "{e}"
    );
    let e = refused(
        ("a", "y"),
        ("b", "u"),
        r#"<ssc:BooleanMappingTransformation><ssc:MapEntry source="true" target="false"/></ssc:BooleanMappingTransformation>"#,
    );
    assert!(e.contains("does not apply to Real values"), "{e}");
    let twice = [
        connection(("a", "y"), ("b", "u"), ""),
        connection(("b", "z"), ("b", "u"), ""),
    ]
    .concat();
    let e = error(&system(&ssd("", &twice)));
    assert!(
        e.ends_with("connection b.z -> b.u: u is already connected; an input takes one connection"),
        "{e}"
    );
    let e = error(&system(&ssd(
        "",
        &connection(("a", "nope"), ("b", "u"), ""),
    )));
    assert!(e.ends_with("a has no variable \"nope\""), "{e}");
}

#[test]
fn bindings_that_name_nothing_settable_are_refused() {
    let binding = |name: &str| {
        format!(
            r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="s"><ssv:Parameters>
        <ssv:Parameter name="{name}"><ssv:Real value="1"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#
        )
    };
    let refused = |name: &str| error(&system(&ssd(&binding(name), "")));
    let e = refused("b.nope");
    assert!(
        e.ends_with("parameter nope: b has no variable of that name"),
        "{e}"
    );
    let e = refused("c.k");
    assert!(
        e.ends_with("parameter c.k: there is no component or system connector of that name"),
        "{e}"
    );
    let e = refused("b.z");
    assert!(
        e.ends_with("parameter z: b.z is an output, not a parameter or input"),
        "{e}"
    );
}

/// FMI 3.0 arrays connect element by element; a connection between arrays of
/// different sizes is refused.
#[test]
fn arrays_connect_element_by_element() {
    let md = |n: usize| {
        parse(&format!(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{{t}}">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
    <Float64 name="y" valueReference="1" causality="output"><Dimension start="3"/></Float64>
    <Float64 name="u" valueReference="2" causality="input"><Dimension start="{n}"/></Float64>
  </ModelVariables>
</fmiModelDescription>"#
        ))
        .unwrap()
    };
    let s = system(&ssd("", &connection(("a", "y"), ("b", "u"), "")));
    let (a, b) = (md(3), md(3));
    let fmus = [Declared::new("a", &a), Declared::new("b", &b)];
    let w = resolve(&s, &fmus, &Options::default()).unwrap();
    let pairs: Vec<(usize, usize, usize)> = w
        .links
        .iter()
        .map(|l| (l.from.variable, l.to.variable, l.pos))
        .collect();
    assert_eq!(pairs, [(0, 3, 0), (1, 4, 1), (2, 5, 2)]);
    let b = md(2);
    let fmus = [Declared::new("a", &a), Declared::new("b", &b)];
    let e = format!("{:#}", resolve(&s, &fmus, &Options::default()).unwrap_err());
    assert!(
        e.ends_with("connection a.y -> b.u: a.y has 3 elements, b.u has 2"),
        "{e}"
    );
}
