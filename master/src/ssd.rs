//! SSP 1.0 systems: the archive, its SystemStructure.ssd, and what the master needs of it.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

const SSD_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSC_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSV_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

#[derive(Debug, Clone)]
pub struct Component {
    pub name: String,
    /// The FMU's path inside the unpacked archive.
    pub fmu: PathBuf,
    /// Connector name → (kind, type) as the SSD declares them.
    pub connectors: HashMap<String, (String, String)>,
    /// Parameter values bound in the SSD: variable name → text value.
    pub parameters: Vec<(String, String)>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: (String, String),
    pub to: (String, String),
}

#[derive(Debug, Clone, Copy, Default)]
pub struct Experiment {
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
}

#[derive(Debug)]
pub struct System {
    pub name: String,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub experiment: Experiment,
    /// Keeps the unpacked archive alive as long as the system.
    _dir: tempfile::TempDir,
}

/// Unpacks `path` (an .ssp archive) and reads its SystemStructure.ssd.
pub fn load(path: &Path) -> Result<System> {
    let file = std::fs::File::open(path).map_err(|e| Error::file(path, e))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| Error::msg(format!("{}: not an SSP archive ({e})", path.display())))?;
    let dir = tempfile::Builder::new()
        .prefix("quadfmu-ssp-")
        .tempdir()
        .map_err(|e| Error::msg(format!("cannot create a temporary directory: {e}")))?;
    zip.extract(dir.path())
        .map_err(|e| Error::msg(format!("{}: cannot unpack ({e})", path.display())))?;
    let mut text = String::new();
    zip.by_name("SystemStructure.ssd")
        .map_err(|_| {
            Error::msg(format!(
                "{}: no SystemStructure.ssd in the archive",
                path.display()
            ))
        })?
        .read_to_string(&mut text)
        .map_err(|e| Error::msg(format!("{}: SystemStructure.ssd: {e}", path.display())))?;
    let label = format!("{}/SystemStructure.ssd", path.display());
    let (name, components, connections, experiment) = parse(&text, &label, dir.path())?;
    Ok(System {
        name,
        components,
        connections,
        experiment,
        _dir: dir,
    })
}

type Parsed = (String, Vec<Component>, Vec<Connection>, Experiment);

/// Parses and checks an SSD against the parts of the SSP 1.0 schema the master relies on.
pub fn parse(text: &str, label: &str, root_dir: &Path) -> Result<Parsed> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| Error::msg(format!("{label}: not well-formed XML: {e}")))?;
    let at = |node: roxmltree::Node| {
        let pos = doc.text_pos_at(node.range().start);
        format!("{label}:{}", pos.row)
    };
    let invalid = |node: roxmltree::Node, what: String| {
        Error::msg(format!("{}: invalid SSD: {what}", at(node)))
    };
    let root = doc.root_element();
    if root.tag_name().namespace() != Some(SSD_NS)
        || root.tag_name().name() != "SystemStructureDescription"
    {
        return Err(invalid(
            root,
            "the root element must be ssd:SystemStructureDescription".into(),
        ));
    }
    let attr = |node: roxmltree::Node<'_, '_>, name: &str| -> Result<String> {
        node.attribute(name).map(str::to_string).ok_or_else(|| {
            invalid(
                node,
                format!("<{}> needs the attribute {name}", node.tag_name().name()),
            )
        })
    };
    let version = attr(root, "version")?;
    if !version.starts_with("1.") {
        return Err(invalid(root, format!("version {version} is not SSP 1.x")));
    }
    let name = attr(root, "name")?;
    fn child<'a, 'i>(
        node: roxmltree::Node<'a, 'i>,
        ns: &str,
        tag: &str,
    ) -> Option<roxmltree::Node<'a, 'i>> {
        node.children()
            .find(|c| c.tag_name().namespace() == Some(ns) && c.tag_name().name() == tag)
    }
    let system =
        child(root, SSD_NS, "System").ok_or_else(|| invalid(root, "no ssd:System".into()))?;
    attr(system, "name")?;

    let mut components = Vec::new();
    if let Some(elements) = child(system, SSD_NS, "Elements") {
        for c in elements.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "Component" => {}
                "System" => {
                    return Err(invalid(
                        c,
                        "nested systems are not supported by quadfmu run".into(),
                    ));
                }
                other => {
                    return Err(invalid(
                        c,
                        format!("unexpected element <{other}> in ssd:Elements"),
                    ));
                }
            }
            let name = attr(c, "name")?;
            if components.iter().any(|k: &Component| k.name == name) {
                return Err(invalid(c, format!("two components are named \"{name}\"")));
            }
            let source = attr(c, "source")?;
            if let Some(ty) = c.attribute("type")
                && ty != "application/x-fmu-sharedlibrary"
            {
                return Err(invalid(
                    c,
                    format!("component {name}: type {ty} is not an FMU"),
                ));
            }
            let mut connectors = HashMap::new();
            if let Some(list) = child(c, SSD_NS, "Connectors") {
                for k in list
                    .children()
                    .filter(|k| k.has_tag_name((SSD_NS, "Connector")))
                {
                    let kname = attr(k, "name")?;
                    let kind = attr(k, "kind")?;
                    let ty = k
                        .children()
                        .find(|t| t.is_element() && t.tag_name().namespace() == Some(SSC_NS))
                        .map(|t| t.tag_name().name().to_string())
                        .unwrap_or_default();
                    connectors.insert(kname, (kind, ty));
                }
            }
            let parameters = parameter_values(c, root_dir, &invalid)?;
            let fmu = root_dir.join(source.trim_start_matches("./"));
            components.push(Component {
                name,
                fmu,
                connectors,
                parameters,
            });
        }
    }

    let mut connections = Vec::new();
    if let Some(list) = child(system, SSD_NS, "Connections") {
        for c in list
            .children()
            .filter(|c| c.has_tag_name((SSD_NS, "Connection")))
        {
            let from = (attr(c, "startElement")?, attr(c, "startConnector")?);
            let to = (attr(c, "endElement")?, attr(c, "endConnector")?);
            for (element, connector) in [&from, &to] {
                let comp = components
                    .iter()
                    .find(|k| &k.name == element)
                    .ok_or_else(|| {
                        invalid(
                            c,
                            format!("connection names the unknown component \"{element}\""),
                        )
                    })?;
                if !comp.connectors.is_empty() && !comp.connectors.contains_key(connector) {
                    return Err(invalid(
                        c,
                        format!("component {element} declares no connector \"{connector}\""),
                    ));
                }
            }
            connections.push(Connection { from, to });
        }
    }

    let mut experiment = Experiment::default();
    if let Some(d) = child(root, SSD_NS, "DefaultExperiment") {
        let number = |n: roxmltree::Node, a: &str| -> Result<Option<f64>> {
            n.attribute(a)
                .map(|v| {
                    v.trim()
                        .parse::<f64>()
                        .map_err(|_| invalid(n, format!("{a}=\"{v}\" is not a number")))
                })
                .transpose()
        };
        experiment.start = number(d, "startTime")?;
        experiment.stop = number(d, "stopTime")?;
        // The step, from the annotations libcosim and OMSimulator read.
        for n in d.descendants().chain(system.descendants()) {
            match n.tag_name().name() {
                "FixedStepAlgorithm" if experiment.step.is_none() => {
                    experiment.step = number(n, "baseStepSize")?
                }
                "FixedStepMaster" if experiment.step.is_none() => {
                    experiment.step = number(n, "stepSize")?
                }
                _ => {}
            }
        }
    }
    Ok((name, components, connections, experiment))
}

/// Parameter values bound to a component: inline ssv:ParameterSets or .ssv files.
fn parameter_values(
    component: roxmltree::Node,
    root_dir: &Path,
    invalid: &dyn Fn(roxmltree::Node, String) -> Error,
) -> Result<Vec<(String, String)>> {
    let mut values = Vec::new();
    let Some(bindings) = component
        .children()
        .find(|c| c.has_tag_name((SSD_NS, "ParameterBindings")))
    else {
        return Ok(values);
    };
    for b in bindings
        .children()
        .filter(|b| b.has_tag_name((SSD_NS, "ParameterBinding")))
    {
        let prefix = b.attribute("prefix").unwrap_or("");
        let mut collect = |set: roxmltree::Node| {
            for p in set
                .descendants()
                .filter(|p| p.has_tag_name((SSV_NS, "Parameter")))
            {
                let name = p.attribute("name").unwrap_or_default();
                if let Some(v) = p
                    .children()
                    .find(|v| v.is_element())
                    .and_then(|v| v.attribute("value"))
                {
                    values.push((format!("{prefix}{name}"), v.to_string()));
                }
            }
        };
        if let Some(source) = b.attribute("source") {
            let path = root_dir.join(source);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| invalid(b, format!("parameter values {}: {e}", path.display())))?;
            let doc = roxmltree::Document::parse(&text)
                .map_err(|e| invalid(b, format!("parameter values {}: {e}", path.display())))?;
            collect(doc.root_element());
        } else {
            for v in b
                .children()
                .filter(|v| v.has_tag_name((SSD_NS, "ParameterValues")))
            {
                collect(v);
            }
        }
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SSD: &str = r#"<?xml version="1.0"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="S">
  <ssd:System name="S">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/A.fmu">
        <ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
            <ssv:Parameter name="k"><ssv:Real value="2.5"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="resources/B.fmu">
        <ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="5"><ssd:Annotations>
    <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.01"/></osp:Algorithm></ssc:Annotation>
  </ssd:Annotations></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>"#;

    #[test]
    fn reads_components_connections_parameters_and_experiment() {
        let (name, comps, conns, exp) = parse(SSD, "t.ssd", Path::new("/x")).unwrap();
        assert_eq!(name, "S");
        assert_eq!(comps.len(), 2);
        assert_eq!(comps[0].fmu, Path::new("/x/resources/A.fmu"));
        assert_eq!(
            comps[0].parameters,
            vec![("k".to_string(), "2.5".to_string())]
        );
        assert_eq!(
            conns,
            vec![Connection {
                from: ("a".into(), "y".into()),
                to: ("b".into(), "u".into())
            }]
        );
        assert_eq!(
            (exp.start, exp.stop, exp.step),
            (Some(0.0), Some(5.0), Some(0.01))
        );
    }

    #[test]
    fn errors_name_the_line_and_the_problem() {
        let bad = SSD.replace("endConnector=\"u\"", "endConnector=\"nope\"");
        let err = parse(&bad, "t.ssd", Path::new("/x"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("t.ssd:21: invalid SSD: component b declares no connector \"nope\""),
            "{err}"
        );
        let bad = SSD.replace(
            "<ssd:Component name=\"b\" source=\"resources/B.fmu\">",
            "<ssd:Component name=\"b\">",
        );
        let err = parse(&bad, "t.ssd", Path::new("/x"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("<Component> needs the attribute source"),
            "{err}"
        );
        let err = parse("<a/>", "t.ssd", Path::new("/x"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("root element must be ssd:SystemStructureDescription"),
            "{err}"
        );
    }
}
