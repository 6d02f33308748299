//! SSP 1.0 systems: the archive, its SystemStructure.ssd, the parameter sets (.ssv) and
//! parameter mappings (.ssm) it binds, and what the master needs of them.
//!
//! Supported as SSP 1.0 defines them: components (FMUs), connectors of components and of
//! the system itself, connections (with `LinearTransformation`,
//! `Boolean`/`Integer`/`EnumerationMappingTransformation` and `suppressUnitConversion`),
//! `ssd:Units`, parameter bindings on components and on the system (inline or from .ssv
//! files, with `prefix`, `sourceBase`, and parameter mappings inline or from .ssm files),
//! and the default experiment (start, stop, and the step from the OSP and OMSimulator
//! annotations). Refused with a message: nested systems, non-FMU components.

use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};

const SSD_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSC_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSV_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const SSM_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Input,
    Output,
    Parameter,
    CalculatedParameter,
    InOut,
}

impl Kind {
    fn parse(text: &str) -> Option<Kind> {
        Some(match text {
            "input" => Kind::Input,
            "output" => Kind::Output,
            "parameter" => Kind::Parameter,
            "calculatedParameter" => Kind::CalculatedParameter,
            "inout" => Kind::InOut,
            _ => return None,
        })
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Input => "input",
            Kind::Output => "output",
            Kind::Parameter => "parameter",
            Kind::CalculatedParameter => "calculatedParameter",
            Kind::InOut => "inout",
        }
    }
}

/// The type an SSD gives a connector (`ssc:Real unit="…"`, …).
#[derive(Debug, Clone, PartialEq)]
pub enum ConnectorType {
    Real { unit: Option<String> },
    Integer,
    Boolean,
    String,
    Enumeration,
    Binary,
}

#[derive(Debug, Clone)]
pub struct Connector {
    pub name: String,
    pub kind: Kind,
    pub ty: Option<ConnectorType>,
}

#[derive(Debug, Clone)]
pub struct Component {
    pub name: String,
    /// The FMU as the SSD names it (a path inside the archive, e.g. resources/A.fmu).
    pub source: String,
    /// The FMU unpacked from the archive.
    pub fmu: PathBuf,
    pub connectors: Vec<Connector>,
    /// `implementation="ModelExchange"`: the master integrates the FMU (SSP 1.0; "any"
    /// and "CoSimulation" run it as Co-Simulation).
    pub model_exchange: bool,
}

/// One end of a connection or the target of a parameter: a connector of an element, or
/// of the system itself (`element` None).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct End {
    pub element: Option<String>,
    pub connector: String,
}

impl std::fmt::Display for End {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.element {
            Some(e) => write!(f, "{e}.{}", self.connector),
            None => write!(f, "{} (system connector)", self.connector),
        }
    }
}

/// What SSP lets a connection or a parameter mapping do to a value on its way.
#[derive(Debug, Clone, PartialEq)]
pub enum Transformation {
    /// `target = factor·source + offset` (after any unit conversion).
    Linear {
        factor: f64,
        offset: f64,
    },
    Boolean(Vec<(bool, bool)>),
    Integer(Vec<(i32, i32)>),
    /// By item names.
    Enumeration(Vec<(String, String)>),
}

#[derive(Debug, Clone)]
pub struct Connection {
    pub from: End,
    pub to: End,
    pub transformation: Option<Transformation>,
    pub suppress_unit_conversion: bool,
    /// Where it is written, for messages (`file:line`).
    pub at: String,
}

/// A parameter value as written in a parameter set.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
    /// An enumeration item, by name.
    Enumeration(String),
    /// `ssv:Binary`: bytes, written as hexadecimal.
    Binary(Vec<u8>),
}

/// A value a parameter binding gives a connector (or variable).
#[derive(Debug, Clone)]
pub struct ParameterValue {
    pub target: End,
    pub value: Value,
    /// The unit the value is written in, if the set says.
    pub unit: Option<String>,
    pub transformation: Option<Transformation>,
    pub suppress_unit_conversion: bool,
    pub at: String,
}

/// A unit as SSP defines it (`ssc:Unit`): the same SI exponents, factor and offset as an
/// FMU's unit definitions, read by the same code.
pub use model_description::read::UnitDefinition as Unit;

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Experiment {
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
}

#[derive(Debug)]
pub struct System {
    pub name: String,
    /// The .ssp file, for messages.
    pub archive: PathBuf,
    pub components: Vec<Component>,
    /// The system's own connectors.
    pub connectors: Vec<Connector>,
    pub connections: Vec<Connection>,
    pub parameters: Vec<ParameterValue>,
    /// Units defined in the SSD and in the parameter sets it binds.
    pub units: Vec<Unit>,
    pub experiment: Experiment,
    /// One FMU run alone, not an SSP ([`System::of_fmu`]).
    pub single: bool,
    /// The unpacked archive, kept as long as the system (when `load` unpacked it).
    _dir: Option<tempfile::TempDir>,
}

impl System {
    /// `archive:member`, how messages name a file inside the archive (a single FMU: its
    /// path).
    pub fn member(&self, member: &str) -> String {
        if self.single {
            return self.archive.display().to_string();
        }
        format!("{}:{member}", self.archive.display())
    }

    /// The FMU at `fmu` alone, as instance `name` (Model Exchange with `exchange`), with
    /// its DefaultExperiment as fmusim reads it: start 0 and stop 1 where it gives none;
    /// the step is the experiment's `stepSize` where given.
    pub fn of_fmu(
        fmu: &Path,
        name: &str,
        exchange: bool,
        experiment: Option<model_description::read::Experiment>,
    ) -> System {
        let e = experiment.unwrap_or_default();
        System {
            name: name.to_string(),
            archive: fmu.to_path_buf(),
            components: vec![Component {
                name: name.to_string(),
                source: fmu.display().to_string(),
                fmu: fmu.to_path_buf(),
                connectors: Vec::new(),
                model_exchange: exchange,
            }],
            connectors: Vec::new(),
            connections: Vec::new(),
            parameters: Vec::new(),
            units: Vec::new(),
            experiment: Experiment {
                start: Some(e.start.unwrap_or(0.0)),
                stop: Some(e.stop.unwrap_or(1.0)),
                step: e.step,
            },
            single: true,
            _dir: None,
        }
    }

    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }

    /// Where to find a component's unpacked FMU, and how to name it in a message.
    pub fn component_label(&self, c: &Component) -> String {
        format!("{} ({})", c.name, self.member(&c.source))
    }

    /// Replaces the FMU of component `name` (e.g. `quadfmu run --plant`).
    pub fn replace_fmu(&mut self, name: &str, fmu: &Path) -> Result<()> {
        let c = self
            .components
            .iter_mut()
            .find(|c| c.name == name)
            .ok_or_else(|| anyhow!("the system has no component named {name}"))?;
        c.fmu = fmu.to_path_buf();
        c.source = fmu.display().to_string();
        Ok(())
    }
}

/// Unpacks `path` (an .ssp archive) and reads its SystemStructure.ssd. Messages name the
/// archive `shown`: usually `path`, but a copy unpacked from the binary is named as the
/// file it was, not as where it was written.
pub fn load(path: &Path, shown: &Path) -> Result<System> {
    if path.is_dir() {
        bail!(
            "{} is a directory; give an SSP archive (.ssp), e.g. target/fmu/CircleTracking.ssp",
            shown.display()
        );
    }
    let file = std::fs::File::open(path).with_context(|| shown.display().to_string())?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| anyhow!("{}: not an SSP archive ({e})", shown.display()))?;
    let dir = tempfile::Builder::new()
        .prefix("quadfmu-ssp-")
        .tempdir()
        .context("cannot create a temporary directory")?;
    zip.extract(dir.path())
        .map_err(|e| anyhow!("{}: cannot unpack ({e})", shown.display()))?;
    let mut text = String::new();
    zip.by_name("SystemStructure.ssd")
        .map_err(|_| anyhow!("{}: no SystemStructure.ssd in the archive", shown.display()))?
        .read_to_string(&mut text)
        .map_err(|e| anyhow!("{}: SystemStructure.ssd: {e}", shown.display()))?;
    let mut system = parse(&text, shown, dir.path())?;
    system._dir = Some(dir);
    Ok(system)
}

type Node<'a, 'i> = roxmltree::Node<'a, 'i>;

/// A document being read: its label for messages (`archive:member`) and line numbers.
struct Doc<'a, 'i> {
    doc: &'a roxmltree::Document<'i>,
    label: String,
}

impl<'a, 'i> Doc<'a, 'i> {
    fn at(&self, node: Node) -> String {
        format!(
            "{}:{}",
            self.label,
            self.doc.text_pos_at(node.range().start).row
        )
    }

    fn invalid(&self, node: Node, what: impl std::fmt::Display) -> anyhow::Error {
        anyhow!("{}: invalid {what}", self.at(node))
    }

    fn attr(&self, node: Node, name: &str) -> Result<String> {
        node.attribute(name).map(str::to_string).ok_or_else(|| {
            self.invalid(
                node,
                format_args!(
                    "<{}>: it needs the attribute {name}",
                    node.tag_name().name()
                ),
            )
        })
    }

    fn number(&self, node: Node, name: &str) -> Result<Option<f64>> {
        node.attribute(name)
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .map_err(|_| self.invalid(node, format_args!("{name}=\"{v}\" is not a number")))
            })
            .transpose()
    }
}

fn child<'a, 'i>(node: Node<'a, 'i>, ns: &str, tag: &str) -> Option<Node<'a, 'i>> {
    node.children().find(|c| c.has_tag_name((ns, tag)))
}

fn children<'a, 'i>(
    node: Node<'a, 'i>,
    ns: &'a str,
    tag: &'a str,
) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(move |c| c.has_tag_name((ns, tag)))
}

/// Parses and checks an SSD. `archive` names the .ssp for messages; `root_dir` is where
/// it was unpacked (FMUs, .ssv and .ssm files are found there), which the caller keeps.
pub fn parse(text: &str, archive: &Path, root_dir: &Path) -> Result<System> {
    let label = format!("{}:SystemStructure.ssd", archive.display());
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| anyhow!("{label}: not well-formed XML: {e}"))?;
    let d = Doc { doc: &doc, label };
    let root = doc.root_element();
    if !root.has_tag_name((SSD_NS, "SystemStructureDescription")) {
        return Err(d.invalid(
            root,
            "SSD: the root element must be ssd:SystemStructureDescription",
        ));
    }
    let version = d.attr(root, "version")?;
    if !version.starts_with("1.") {
        return Err(d.invalid(root, format_args!("SSD: version {version} is not SSP 1.x")));
    }
    let name = d.attr(root, "name")?;
    let system =
        child(root, SSD_NS, "System").ok_or_else(|| d.invalid(root, "SSD: no ssd:System"))?;
    d.attr(system, "name")?;

    let mut units = Vec::new();
    if let Some(list) = child(root, SSD_NS, "Units") {
        read_units(list, &mut units);
    }
    let connectors = read_connectors(&d, system)?;

    let mut components = Vec::new();
    let mut parameters = Vec::new();
    if let Some(elements) = child(system, SSD_NS, "Elements") {
        for c in elements.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "Component" => {}
                "System" => {
                    return Err(d.invalid(
                        c,
                        "SSD: nested systems (ssd:System inside ssd:Elements) are not supported by quadfmu run",
                    ));
                }
                "SignalDictionaryReference" => {
                    return Err(d.invalid(
                        c,
                        "SSD: signal dictionaries are not supported by quadfmu run",
                    ));
                }
                other => {
                    return Err(d.invalid(
                        c,
                        format_args!("SSD: unexpected element <{other}> in ssd:Elements"),
                    ));
                }
            }
            let cname = d.attr(c, "name")?;
            if components.iter().any(|k: &Component| k.name == cname) {
                return Err(d.invalid(c, format_args!("SSD: two components are named \"{cname}\"")));
            }
            let source = d.attr(c, "source")?;
            if let Some(ty) = c.attribute("type")
                && ty != "application/x-fmu-sharedlibrary"
            {
                return Err(d.invalid(
                    c,
                    format_args!("SSD: component {cname}: type {ty} is not an FMU"),
                ));
            }
            let model_exchange = match c.attribute("implementation") {
                None | Some("any") | Some("CoSimulation") => false,
                Some("ModelExchange") => true,
                Some(other) => {
                    return Err(d.invalid(
                        c,
                        format_args!(
                            "SSD: component {cname}: implementation=\"{other}\" is none of \
                             any, CoSimulation, ModelExchange"
                        ),
                    ));
                }
            };
            let member = source.trim_start_matches("./").to_string();
            let fmu = root_dir.join(&member);
            let component_dir = fmu.clone();
            read_bindings(
                &d,
                c,
                Some(&cname),
                root_dir,
                Some(&component_dir),
                &mut units,
                &mut parameters,
            )?;
            components.push(Component {
                name: cname,
                source: member,
                fmu,
                connectors: read_connectors(&d, c)?,
                model_exchange,
            });
        }
    }
    read_bindings(
        &d,
        system,
        None,
        root_dir,
        None,
        &mut units,
        &mut parameters,
    )?;

    let mut connections = Vec::new();
    if let Some(list) = child(system, SSD_NS, "Connections") {
        for c in children(list, SSD_NS, "Connection") {
            let end = |element: &str, connector: &str| -> Result<End> {
                let element = c.attribute(element).map(str::to_string);
                let connector = d.attr(c, connector)?;
                let declared = match &element {
                    None => connectors.iter().any(|k| k.name == connector),
                    Some(e) => {
                        let comp = components.iter().find(|k| &k.name == e).ok_or_else(|| {
                            d.invalid(
                                c,
                                format_args!("SSD: connection names the unknown component \"{e}\""),
                            )
                        })?;
                        comp.connectors.is_empty()
                            || comp.connectors.iter().any(|k| k.name == connector)
                    }
                };
                if !declared {
                    let owner = element
                        .as_deref()
                        .map(|e| format!("component {e}"))
                        .unwrap_or("the system".into());
                    return Err(d.invalid(
                        c,
                        format_args!("SSD: {owner} declares no connector \"{connector}\""),
                    ));
                }
                Ok(End { element, connector })
            };
            let from = end("startElement", "startConnector")?;
            let to = end("endElement", "endConnector")?;
            connections.push(Connection {
                from,
                to,
                transformation: read_transformation(&d, c)?,
                suppress_unit_conversion: c.attribute("suppressUnitConversion") == Some("true"),
                at: d.at(c),
            });
        }
    }

    let mut experiment = Experiment::default();
    if let Some(e) = child(root, SSD_NS, "DefaultExperiment") {
        experiment.start = d.number(e, "startTime")?;
        experiment.stop = d.number(e, "stopTime")?;
        // The step, from the annotations libcosim and OMSimulator read.
        for n in e.descendants().chain(system.descendants()) {
            match n.tag_name().name() {
                "FixedStepAlgorithm" if experiment.step.is_none() => {
                    experiment.step = d.number(n, "baseStepSize")?
                }
                "FixedStepMaster" if experiment.step.is_none() => {
                    experiment.step = d.number(n, "stepSize")?
                }
                _ => {}
            }
        }
    }
    Ok(System {
        name,
        archive: archive.to_path_buf(),
        components,
        connectors,
        connections,
        parameters,
        units,
        experiment,
        single: false,
        _dir: None,
    })
}

fn read_units(list: Node, into: &mut Vec<Unit>) {
    for u in list
        .children()
        .filter(|c| c.is_element() && c.tag_name().name() == "Unit")
    {
        let unit = Unit::from_node(u);
        if !into.iter().any(|k: &Unit| k.name == unit.name) {
            into.push(unit);
        }
    }
}

fn read_connectors(d: &Doc, owner: Node) -> Result<Vec<Connector>> {
    let mut out = Vec::new();
    let Some(list) = child(owner, SSD_NS, "Connectors") else {
        return Ok(out);
    };
    for k in children(list, SSD_NS, "Connector") {
        let name = d.attr(k, "name")?;
        let kind_text = d.attr(k, "kind")?;
        let kind = Kind::parse(&kind_text).ok_or_else(|| {
            d.invalid(
                k,
                format_args!("SSD: connector {name}: unknown kind \"{kind_text}\""),
            )
        })?;
        let ty = k
            .children()
            .find(|t| t.is_element() && t.tag_name().namespace() == Some(SSC_NS))
            .map(|t| match t.tag_name().name() {
                "Real" => ConnectorType::Real {
                    unit: t.attribute("unit").map(str::to_string),
                },
                "Integer" => ConnectorType::Integer,
                "Boolean" => ConnectorType::Boolean,
                "String" => ConnectorType::String,
                "Enumeration" => ConnectorType::Enumeration,
                _ => ConnectorType::Binary,
            });
        out.push(Connector { name, kind, ty });
    }
    Ok(out)
}

fn read_transformation(d: &Doc, node: Node) -> Result<Option<Transformation>> {
    let Some(t) = node.children().find(|c| {
        c.is_element()
            && c.tag_name().namespace() == Some(SSC_NS)
            && c.tag_name().name().ends_with("Transformation")
    }) else {
        return Ok(None);
    };
    fn entries<'a, 'i>(t: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
        t.children()
            .filter(|e| e.is_element() && e.tag_name().name() == "MapEntry")
    }
    let pair =
        |e: Node| -> Result<(String, String)> { Ok((d.attr(e, "source")?, d.attr(e, "target")?)) };
    let bool_of = |e: Node, s: &str| -> Result<bool> {
        match s {
            "true" | "1" => Ok(true),
            "false" | "0" => Ok(false),
            _ => Err(d.invalid(e, format_args!("MapEntry: \"{s}\" is not a boolean"))),
        }
    };
    let int_of = |e: Node, s: &str| -> Result<i32> {
        s.trim()
            .parse()
            .map_err(|_| d.invalid(e, format_args!("MapEntry: \"{s}\" is not an integer")))
    };
    Ok(Some(match t.tag_name().name() {
        "LinearTransformation" => Transformation::Linear {
            factor: d.number(t, "factor")?.unwrap_or(1.0),
            offset: d.number(t, "offset")?.unwrap_or(0.0),
        },
        "BooleanMappingTransformation" => Transformation::Boolean(
            entries(t)
                .map(|e| {
                    let (a, b) = pair(e)?;
                    Ok((bool_of(e, &a)?, bool_of(e, &b)?))
                })
                .collect::<Result<_>>()?,
        ),
        "IntegerMappingTransformation" => Transformation::Integer(
            entries(t)
                .map(|e| {
                    let (a, b) = pair(e)?;
                    Ok((int_of(e, &a)?, int_of(e, &b)?))
                })
                .collect::<Result<_>>()?,
        ),
        "EnumerationMappingTransformation" => {
            Transformation::Enumeration(entries(t).map(pair).collect::<Result<_>>()?)
        }
        other => {
            return Err(d.invalid(
                t,
                format_args!("transformation <{other}> is not one SSP 1.0 defines"),
            ));
        }
    }))
}

/// The parameter bindings of a component (`component` Some) or of the system: each
/// parameter set, inline or from an .ssv file, through its mapping, as values for
/// connectors. `component_fmu` is the component's source, the base of
/// `sourceBase="component"` (a path inside the FMU archive).
#[allow(clippy::too_many_arguments)]
fn read_bindings(
    d: &Doc,
    owner: Node,
    component: Option<&str>,
    root_dir: &Path,
    component_fmu: Option<&Path>,
    units: &mut Vec<Unit>,
    into: &mut Vec<ParameterValue>,
) -> Result<()> {
    let Some(list) = child(owner, SSD_NS, "ParameterBindings") else {
        return Ok(());
    };
    for b in children(list, SSD_NS, "ParameterBinding") {
        if let Some(ty) = b.attribute("type")
            && ty != "application/x-ssp-parameter-set"
        {
            return Err(d.invalid(
                b,
                format_args!("ParameterBinding: type {ty} is not an SSP parameter set"),
            ));
        }
        let prefix = b.attribute("prefix").unwrap_or("");
        let (set_text, set_label) = match b.attribute("source") {
            Some(source) => read_source(
                d,
                b,
                source,
                b.attribute("sourceBase"),
                root_dir,
                component_fmu,
            )?,
            None => (None, d.label.clone()),
        };
        // The parameter set: from the file, or inline under ssd:ParameterValues.
        let file_doc = match &set_text {
            Some(text) => Some(
                roxmltree::Document::parse(text)
                    .map_err(|e| anyhow!("{set_label}: not well-formed XML: {e}"))?,
            ),
            None => None,
        };
        let (set_doc, set_node) = match &file_doc {
            Some(doc) => (
                Doc {
                    doc,
                    label: set_label.clone(),
                },
                doc.root_element(),
            ),
            None => {
                let Some(values) = child(b, SSD_NS, "ParameterValues") else {
                    return Err(d.invalid(
                        b,
                        "ParameterBinding: neither a source nor ssd:ParameterValues",
                    ));
                };
                let set = child(values, SSV_NS, "ParameterSet")
                    .ok_or_else(|| d.invalid(values, "ParameterValues: no ssv:ParameterSet"))?;
                (
                    Doc {
                        doc: d.doc,
                        label: d.label.clone(),
                    },
                    set,
                )
            }
        };
        if !set_node.has_tag_name((SSV_NS, "ParameterSet")) {
            return Err(set_doc.invalid(
                set_node,
                "parameter set: the root element must be ssv:ParameterSet",
            ));
        }
        if let Some(list) = child(set_node, SSV_NS, "Units") {
            read_units(list, units);
        }
        // The mapping: inline ssm:ParameterMapping, or an .ssm file.
        let mapping = match child(b, SSD_NS, "ParameterMapping") {
            None => Vec::new(),
            Some(m) => match m.attribute("source") {
                Some(source) => {
                    let (text, label) = read_source(
                        d,
                        m,
                        source,
                        m.attribute("sourceBase"),
                        root_dir,
                        component_fmu,
                    )?;
                    let text = text.unwrap_or_default();
                    let doc = roxmltree::Document::parse(&text)
                        .map_err(|e| anyhow!("{label}: not well-formed XML: {e}"))?;
                    let md = Doc { doc: &doc, label };
                    read_mapping(&md, doc.root_element())?
                }
                None => {
                    let inline = child(m, SSM_NS, "ParameterMapping").ok_or_else(|| {
                        d.invalid(
                            m,
                            "ParameterMapping: neither a source nor ssm:ParameterMapping",
                        )
                    })?;
                    read_mapping(d, inline)?
                }
            },
        };
        let list = child(set_node, SSV_NS, "Parameters");
        for p in list.iter().flat_map(|l| children(*l, SSV_NS, "Parameter")) {
            let pname = format!("{prefix}{}", set_doc.attr(p, "name")?);
            let element = p
                .children()
                .find(|v| v.is_element())
                .ok_or_else(|| set_doc.invalid(p, format_args!("parameter {pname}: no value")))?;
            let text = element.attribute("value");
            let need = || {
                text.ok_or_else(|| {
                    set_doc.invalid(
                        element,
                        format_args!("parameter {pname}: no value attribute"),
                    )
                })
            };
            let value = match element.tag_name().name() {
                "Real" => Value::Real(set_doc.number(element, "value")?.ok_or_else(|| {
                    set_doc.invalid(
                        element,
                        format_args!("parameter {pname}: no value attribute"),
                    )
                })?),
                "Integer" => Value::Integer(need()?.trim().parse().map_err(|_| {
                    set_doc.invalid(element, format_args!("parameter {pname}: not an integer"))
                })?),
                "Boolean" => Value::Boolean(match need()?.trim() {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    other => {
                        return Err(set_doc.invalid(
                            element,
                            format_args!("parameter {pname}: \"{other}\" is not a boolean"),
                        ));
                    }
                }),
                "String" => Value::String(need()?.to_string()),
                "Enumeration" => Value::Enumeration(need()?.to_string()),
                "Binary" => Value::Binary(crate::slave::from_hex(need()?).map_err(|e| {
                    set_doc.invalid(element, format_args!("parameter {pname}: {e}"))
                })?),
                other => {
                    return Err(set_doc.invalid(
                        element,
                        format_args!("parameter {pname}: values of type {other} are not supported"),
                    ));
                }
            };
            // A mapping entry renames the parameter and may transform it.
            let entry = mapping.iter().find(|m| m.source == pname);
            let target_name = entry.map(|m| m.target.clone()).unwrap_or(pname);
            let target = match component {
                Some(c) => End {
                    element: Some(c.to_string()),
                    connector: target_name,
                },
                None => split_name(&target_name),
            };
            into.push(ParameterValue {
                target,
                value,
                unit: element.attribute("unit").map(str::to_string),
                transformation: entry.and_then(|m| m.transformation.clone()),
                suppress_unit_conversion: entry.is_some_and(|m| m.suppress_unit_conversion),
                at: set_doc.at(p),
            });
        }
    }
    Ok(())
}

/// A system-level parameter name: `element.connector`, or a connector of the system.
/// Which it is, is decided when the components are known (see `Simulation`): here the
/// first dot splits.
fn split_name(name: &str) -> End {
    match name.split_once('.') {
        Some((e, c)) => End {
            element: Some(e.to_string()),
            connector: c.to_string(),
        },
        None => End {
            element: None,
            connector: name.to_string(),
        },
    }
}

struct MappingEntry {
    source: String,
    target: String,
    transformation: Option<Transformation>,
    suppress_unit_conversion: bool,
}

fn read_mapping(d: &Doc, root: Node) -> Result<Vec<MappingEntry>> {
    if !root.has_tag_name((SSM_NS, "ParameterMapping")) {
        return Err(d.invalid(
            root,
            "parameter mapping: the root element must be ssm:ParameterMapping",
        ));
    }
    children(root, SSM_NS, "MappingEntry")
        .map(|e| {
            Ok(MappingEntry {
                source: d.attr(e, "source")?,
                target: d.attr(e, "target")?,
                transformation: read_transformation(d, e)?,
                suppress_unit_conversion: e.attribute("suppressUnitConversion") == Some("true"),
            })
        })
        .collect()
}

/// The text a `source` URI names: a file of the archive (relative to the SSD), or with
/// `sourceBase="component"` a file inside the component's FMU. Returns it with its label.
fn read_source(
    d: &Doc,
    node: Node,
    source: &str,
    base: Option<&str>,
    root_dir: &Path,
    component_fmu: Option<&Path>,
) -> Result<(Option<String>, String)> {
    if source.contains("://") && !source.starts_with("file:") {
        return Err(d.invalid(
            node,
            format_args!("source {source}: only files inside the archive can be read"),
        ));
    }
    let relative = source.trim_start_matches("file:").trim_start_matches("./");
    match base.unwrap_or("SSD") {
        "SSD" => {
            let path = root_dir.join(relative);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| anyhow!("{}: {source}: {e}", d.at(node)))?;
            let label = format!(
                "{}:{relative}",
                d.label.rsplit_once(':').map(|(a, _)| a).unwrap_or(&d.label)
            );
            Ok((Some(text), label))
        }
        "component" => {
            let fmu = component_fmu
                .ok_or_else(|| d.invalid(node, "sourceBase=\"component\" outside a component"))?;
            let file = std::fs::File::open(fmu)
                .map_err(|e| anyhow!("{}: {}: {e}", d.at(node), fmu.display()))?;
            let mut zip = zip::ZipArchive::new(file)
                .map_err(|e| anyhow!("{}: {}: {e}", d.at(node), fmu.display()))?;
            let mut text = String::new();
            zip.by_name(relative)
                .map_err(|_| anyhow!("{}: {source}: not in the component's FMU", d.at(node)))?
                .read_to_string(&mut text)
                .map_err(|e| anyhow!("{}: {source}: {e}", d.at(node)))?;
            Ok((Some(text), format!("{}!{relative}", fmu.display())))
        }
        other => Err(d.invalid(
            node,
            format_args!("sourceBase=\"{other}\" is neither SSD nor component"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SSD: &str = r#"<?xml version="1.0"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
  xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="S">
  <ssd:System name="S">
    <ssd:Connectors><ssd:Connector name="gain" kind="parameter"><ssc:Real unit="mm"/></ssd:Connector></ssd:Connectors>
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="s"><ssv:Parameters>
        <ssv:Parameter name="gain"><ssv:Real value="3" unit="mm"/></ssv:Parameter>
        <ssv:Parameter name="b.k"><ssv:Integer value="4"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="a" source="resources/A.fmu">
        <ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding prefix="p_"><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
            <ssv:Parameter name="k"><ssv:Real value="2.5"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues>
        <ssd:ParameterMapping><ssm:ParameterMapping version="1.0">
          <ssm:MappingEntry source="p_k" target="gain_k"><ssc:LinearTransformation factor="2" offset="1"/></ssm:MappingEntry>
        </ssm:ParameterMapping></ssd:ParameterMapping></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="resources/B.fmu">
        <ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u" suppressUnitConversion="true">
        <ssc:LinearTransformation factor="0.5"/>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:Units><ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit></ssd:Units>
  <ssd:DefaultExperiment startTime="0" stopTime="5"><ssd:Annotations>
    <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.01"/></osp:Algorithm></ssc:Annotation>
  </ssd:Annotations></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>"#;

    fn parsed(text: &str) -> Result<System> {
        parse(text, Path::new("t.ssp"), Path::new("/x"))
    }

    #[test]
    fn reads_components_connectors_connections_parameters_units_and_experiment() {
        let p = parsed(SSD).unwrap();
        assert_eq!(p.name, "S");
        assert_eq!(p.components.len(), 2);
        assert_eq!(p.components[0].fmu, Path::new("/x/resources/A.fmu"));
        assert_eq!(
            p.connectors[0].ty,
            Some(ConnectorType::Real {
                unit: Some("mm".into())
            })
        );
        let c = &p.connections[0];
        assert_eq!(
            c.transformation,
            Some(Transformation::Linear {
                factor: 0.5,
                offset: 0.0
            })
        );
        assert!(c.suppress_unit_conversion);
        let k = p
            .parameters
            .iter()
            .find(|v| v.target.connector == "gain_k")
            .unwrap();
        assert_eq!(k.target.element.as_deref(), Some("a"));
        assert_eq!(k.value, Value::Real(2.5));
        assert_eq!(
            k.transformation,
            Some(Transformation::Linear {
                factor: 2.0,
                offset: 1.0
            })
        );
        let gain = p
            .parameters
            .iter()
            .find(|v| v.target.connector == "gain")
            .unwrap();
        assert_eq!(
            (gain.target.element.clone(), gain.unit.as_deref()),
            (None, Some("mm"))
        );
        let bk = p
            .parameters
            .iter()
            .find(|v| v.target.connector == "k")
            .unwrap();
        assert_eq!(bk.target.element.as_deref(), Some("b"));
        assert_eq!(p.units[0].factor, 0.001);
        assert_eq!(
            (p.experiment.start, p.experiment.stop, p.experiment.step),
            (Some(0.0), Some(5.0), Some(0.01))
        );
    }

    #[test]
    fn errors_name_the_file_the_line_and_the_problem() {
        let bad = SSD.replace("endConnector=\"u\"", "endConnector=\"nope\"");
        let err = parsed(&bad).unwrap_err().to_string();
        assert!(err.contains("t.ssp:SystemStructure.ssd:32: invalid SSD: component b declares no connector \"nope\""), "{err}");
        let bad = SSD.replace(
            "<ssd:Component name=\"b\" source=\"resources/B.fmu\">",
            "<ssd:Component name=\"b\">",
        );
        let err = parsed(&bad).unwrap_err().to_string();
        assert!(
            err.contains("<Component>: it needs the attribute source"),
            "{err}"
        );
        let err = parsed("<a/>").unwrap_err().to_string();
        assert!(
            err.contains("root element must be ssd:SystemStructureDescription"),
            "{err}"
        );
    }
}
