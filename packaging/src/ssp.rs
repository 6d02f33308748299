//! SSP 1.0 archives: a SystemStructure.ssd wiring FMUs by equal variable names, and the
//! FMUs under resources/.
//!
//! The default experiment carries the annotations that let OMSimulator
//! (`org.openmodelica`, FixedStepMaster) and libcosim (`com.opensimulationplatform`,
//! FixedStepAlgorithm) run the system with the intended step.
//!
//! Values stated for parameters go in each component's inline parameter binding, except
//! String and Enumeration values of a quadfmu FMU: those become the start values of a copy
//! of the FMU stored for that component ([`crate::variant`]), because OMSimulator 3.0
//! imports only `ssv:Real`, `ssv:Integer` and `ssv:Boolean` (it drops the others with an
//! error) and libcosim ignores Enumeration variables — a start value every master reads.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

use model_description::Causality;

use crate::fmu_info::{self, FmuInfo, VarType};

pub struct Component {
    pub name: String,
    pub fmu: PathBuf,
    pub info: FmuInfo,
    /// The vehicle it belongs to in a system of several (`plant_3`: vehicle 3, base name
    /// `plant`); `None`: a component of the whole system.
    pub vehicle: Option<usize>,
    pub base: String,
    /// Run as Model Exchange (`implementation="ModelExchange"`): the master integrates it.
    pub model_exchange: bool,
}

pub struct System {
    pub name: String,
    pub components: Vec<Component>,
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    /// Where several outputs share an input's name: (sink, source) — the sink's inputs
    /// come from the source component.
    pub feeds: Vec<(String, String)>,
    /// Values the system states for a component's parameters or inputs: (instance, name,
    /// value as text).
    pub values: Vec<(String, String, String)>,
}

/// The Quadrotor's coefficients through which the air acts on it: every one 0 (its
/// default) and a wind changes nothing.
pub const AERODYNAMIC_COEFFICIENTS: [&str; 7] = [
    "drag_x",
    "drag_y",
    "drag_z",
    "rotor_drag",
    "rotor_drag_axial",
    "flapping",
    "translational_lift",
];

/// The inputs a wind reaches a plant through.
pub const WIND_INPUTS: [&str; 3] = ["wind_x", "wind_y", "wind_z"];

/// The one-line warning for `plants`, components fed a wind whose aerodynamic
/// coefficients are all 0 (`quadfmu-package ssp` and `quadfmu run` say the same).
pub fn still_air_warning(plants: &[String]) -> String {
    let first = plants.first().map_or("plant", String::as_str);
    let one = plants.len() == 1;
    format!(
        "{} {} fed a wind but {} aerodynamic coefficients ({}) are all 0, so the wind does \
         nothing; set them, e.g. --set {first}.drag_x=0.009 (docs/quadrotor.md, Aerodynamics)",
        plants.join(", "),
        if one { "is" } else { "are" },
        if one { "its" } else { "their" },
        AERODYNAMIC_COEFFICIENTS.join(", ")
    )
}

/// A connection from `from.0`'s output `from.1` to `to.0`'s input `to.1`.
#[derive(Debug, PartialEq)]
pub struct Connection {
    pub from: (String, String),
    pub to: (String, String),
}

/// Where the vehicles of a formation stand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Layout {
    /// A square grid `spacing` apart centred on the origin, row by row from the top left.
    Grid { spacing: f64 },
    /// Evenly on a circle of `radius` about the origin, vehicle 1 on +x, counter-clockwise.
    Circle { radius: f64 },
}

impl Layout {
    fn check(&self) -> Result<(), String> {
        match *self {
            Layout::Grid { spacing } if !(spacing.is_finite() && spacing > 0.0) => {
                Err(format!("--spacing {spacing}: must be a positive distance"))
            }
            Layout::Circle { radius } if !(radius.is_finite() && radius > 0.0) => {
                Err(format!("--circle {radius}: must be a positive radius"))
            }
            _ => Ok(()),
        }
    }

    /// Vehicle k's (1-based) place among `n`.
    pub fn place(&self, k: usize, n: usize) -> (f64, f64) {
        match *self {
            Layout::Grid { spacing } => {
                let cols = (n as f64).sqrt().ceil() as usize;
                let rows = n.div_ceil(cols);
                let (i, j) = ((k - 1) % cols, (k - 1) / cols);
                (
                    (i as f64 - (cols as f64 - 1.0) / 2.0) * spacing,
                    ((rows as f64 - 1.0) / 2.0 - j as f64) * spacing,
                )
            }
            Layout::Circle { radius } => {
                let a = std::f64::consts::TAU * (k - 1) as f64 / n as f64;
                (radius * a.cos(), radius * a.sin())
            }
        }
    }
}

impl System {
    pub fn new(
        name: &str,
        components: &[(String, PathBuf)],
        start: f64,
        stop: f64,
        step: f64,
    ) -> Result<Self, String> {
        let mut list = Vec::new();
        for (instance, path) in components {
            if list.iter().any(|c: &Component| &c.name == instance) {
                return Err(format!("component name \"{instance}\" is used twice"));
            }
            list.push(Component {
                name: instance.clone(),
                fmu: path.clone(),
                info: fmu_info::read(path)?,
                vehicle: None,
                base: instance.clone(),
                model_exchange: false,
            });
        }
        if !(step > 0.0 && stop > start) {
            return Err(format!(
                "the experiment needs step > 0 and stop > start (got {start}..{stop}, step {step})"
            ));
        }
        Ok(System {
            name: name.to_string(),
            components: list,
            start,
            stop,
            step,
            feeds: Vec::new(),
            values: Vec::new(),
        })
    }

    /// `vehicles` vehicles: every component not in `shared` once per vehicle, as
    /// `NAME_k` (k = 1 … vehicles), wired within its vehicle (and to the shared ones),
    /// placed by `layout`: each vehicle's `x0, y0` and `center_x, center_y` (where its
    /// components have them) are its place, and its `seed` (where they have one) is k, so
    /// no two vehicles share noise.
    pub fn formation(
        &mut self,
        vehicles: usize,
        layout: Layout,
        shared: &[String],
    ) -> Result<(), String> {
        if vehicles < 2 {
            return Err(format!("--vehicles {vehicles}: a formation has 2 or more"));
        }
        layout.check()?;
        for s in shared {
            self.component(s)?;
        }
        let place = |k: usize| layout.place(k, vehicles);
        let mut list = Vec::new();
        let mut values = Vec::new();
        for c in std::mem::take(&mut self.components) {
            if shared.contains(&c.name) {
                // A shared component that takes every vehicle (a World) is told how many,
                // and must have a slot for each.
                if has_slots(&c) {
                    let slots = (1..)
                        .take_while(|k| c.info.ports.iter().any(|p| p.name == format!("x_{k}")))
                        .count();
                    if slots > 0 && vehicles > slots {
                        return Err(format!(
                            "--vehicles {vehicles}: the shared {} has {slots} vehicle slots",
                            c.name
                        ));
                    }
                    values.push((c.name.clone(), "vehicles".into(), vehicles.to_string()));
                }
                list.push(c);
                continue;
            }
            for k in 1..=vehicles {
                let name = format!("{}_{k}", c.name);
                let (x, y) = place(k);
                let has = |n: &str| {
                    c.info
                        .ports
                        .iter()
                        .any(|p| p.name == n && p.causality == Causality::Parameter)
                };
                for (n, v) in [("x0", x), ("y0", y), ("center_x", x), ("center_y", y)] {
                    if has(n) {
                        values.push((name.clone(), n.to_string(), format!("{v:?}")));
                    }
                }
                if has("seed") {
                    values.push((name.clone(), "seed".to_string(), k.to_string()));
                }
                list.push(Component {
                    name,
                    fmu: c.fmu.clone(),
                    info: c.info.clone(),
                    vehicle: Some(k),
                    base: c.name.clone(),
                    model_exchange: c.model_exchange,
                });
            }
        }
        self.components = list;
        // Values already stated for a base name apply to each of its vehicles.
        let before = std::mem::take(&mut self.values);
        self.values = values;
        for (instance, name, value) in before {
            let copies: Vec<String> = self
                .components
                .iter()
                .filter(|c| c.base == instance)
                .map(|c| c.name.clone())
                .collect();
            for i in copies {
                self.set(&i, &name, &value)?;
            }
        }
        Ok(())
    }

    /// Component `name` runs as Model Exchange: its FMU must have `<ModelExchange>`.
    pub fn model_exchange(&mut self, name: &str) -> Result<(), String> {
        let c = self
            .components
            .iter_mut()
            .find(|c| c.name == name)
            .ok_or_else(|| format!("--model-exchange {name}: there is no component \"{name}\""))?;
        if !c.info.model_exchange {
            return Err(format!(
                "--model-exchange {name}: {} is not a Model Exchange FMU",
                c.fmu.display()
            ));
        }
        c.model_exchange = true;
        Ok(())
    }

    fn component(&self, name: &str) -> Result<&Component, String> {
        self.components
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| format!("there is no component \"{name}\""))
    }

    /// `sink`'s inputs come from `source` where other components have outputs of the same
    /// names too.
    pub fn feed(&mut self, sink: &str, source: &str) -> Result<(), String> {
        let known = |n: &str| self.components.iter().any(|c| c.name == n || c.base == n);
        for n in [sink, source] {
            if !known(n) {
                return Err(format!("there is no component \"{n}\""));
            }
        }
        self.feeds.push((sink.to_string(), source.to_string()));
        Ok(())
    }

    /// States `instance.name = value` in the system (an inline parameter binding).
    pub fn set(&mut self, instance: &str, name: &str, value: &str) -> Result<(), String> {
        let c = self.component(instance)?;
        let port = c
            .info
            .ports
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| format!("{instance} has no variable \"{name}\""))?;
        if port.causality == Causality::Output {
            return Err(format!(
                "{instance}.{name} is an output: only parameters and inputs take values"
            ));
        }
        let ok = match port.ty {
            VarType::Real => value.parse::<f64>().is_ok_and(f64::is_finite),
            VarType::Integer => value.parse::<i32>().is_ok(),
            VarType::Enumeration => port.item(value).is_some(),
            VarType::Boolean => matches!(value, "true" | "false"),
            VarType::Binary => {
                value.len().is_multiple_of(2) && value.bytes().all(|b| b.is_ascii_hexdigit())
            }
            _ => true,
        };
        if !ok {
            return Err(format!(
                "{instance}.{name} = {value}: not a {} value",
                port.ty
            ));
        }
        self.values
            .retain(|(i, n, _)| !(i == instance && n == name));
        self.values
            .push((instance.to_string(), name.to_string(), value.to_string()));
        Ok(())
    }

    /// Every input is fed by the one output of another component that has its name.
    /// Returns the connections and the names of inputs left unconnected.
    pub fn connections(&self) -> Result<(Vec<Connection>, Vec<String>), String> {
        let mut connections = Vec::new();
        let mut unconnected = Vec::new();
        for sink in &self.components {
            for input in sink
                .info
                .ports
                .iter()
                .filter(|p| p.causality == Causality::Input)
            {
                // A shared component's input `NAME_k` takes vehicle k's output `NAME`; in a
                // system of one vehicle, slot 1 is that vehicle's, where no output has the
                // input's own name.
                let mut sources = self.sources(sink, &input.name, false);
                if sources.is_empty() && self.one_vehicle() {
                    sources = self.sources(sink, &input.name, true);
                }
                let preferred: Vec<&String> = self
                    .feeds
                    .iter()
                    .filter(|(s, _)| *s == sink.name || *s == sink.base)
                    .map(|(_, source)| source)
                    .collect();
                if sources.len() > 1 && !preferred.is_empty() {
                    sources.retain(|(c, _)| {
                        preferred.contains(&&c.name) || preferred.contains(&&c.base)
                    });
                    if sources.is_empty() {
                        return Err(format!(
                            "{}.{} could be fed by several components, none of them one that \
                             --feed names for {}",
                            sink.name, input.name, sink.name
                        ));
                    }
                }
                match sources.as_slice() {
                    [] => unconnected.push(format!("{}.{}", sink.name, input.name)),
                    [(c, p)] => {
                        // One type, and the bus's unit for a bus signal.
                        crate::wiring::check((&c.name, p), (&sink.name, input))?;
                        connections.push(Connection {
                            from: (c.name.clone(), p.name.clone()),
                            to: (sink.name.clone(), input.name.clone()),
                        });
                    }
                    many => {
                        let names: Vec<String> = many
                            .iter()
                            .map(|(c, p)| format!("{}.{}", c.name, p.name))
                            .collect();
                        return Err(format!(
                            "{}.{} could be fed by {}",
                            sink.name,
                            input.name,
                            names.join(" or ")
                        ));
                    }
                }
            }
        }
        Ok((connections, unconnected))
    }

    /// The components `connections` feed a wind (`wind_x`, `wind_y`, `wind_z` from another
    /// component) while every aerodynamic coefficient they have is 0, by their start
    /// values and the values the system states.
    pub fn still_air(&self, connections: &[Connection]) -> Vec<String> {
        let value = |c: &Component, name: &str| -> Option<f64> {
            let stated = self
                .values
                .iter()
                .rev()
                .find(|(i, n, _)| *i == c.name && n == name)
                .map(|(_, _, v)| v.clone());
            let port = c.info.ports.iter().find(|p| p.name == name)?;
            stated.or(port.start.clone())?.parse().ok()
        };
        self.components
            .iter()
            .filter(|c| {
                connections
                    .iter()
                    .any(|k| k.to.0 == c.name && WIND_INPUTS.contains(&k.to.1.as_str()))
            })
            .filter(|c| {
                let values: Option<Vec<f64>> = AERODYNAMIC_COEFFICIENTS
                    .iter()
                    .map(|n| value(c, n))
                    .collect();
                values.is_some_and(|v| v.iter().all(|&x| x == 0.0))
            })
            .map(|c| c.name.clone())
            .collect()
    }

    /// The outputs that could feed `sink`'s `input` by the naming rules; `slot_1`: with a
    /// system of one vehicle as slot 1 of the components with vehicle slots.
    fn sources<'a>(
        &'a self,
        sink: &Component,
        input: &str,
        slot_1: bool,
    ) -> Vec<(&'a Component, &'a fmu_info::Port)> {
        let per_vehicle = self.per_vehicle(sink, input, slot_1);
        let wanted = per_vehicle.map_or(input, |(name, _)| name);
        // A filter's input `NAME_in` takes the output `NAME` it passes on changed (FMI
        // names are unique: its output is `NAME`).
        let wanted = wanted.strip_suffix(FILTERED).unwrap_or(wanted);
        self.components
            .iter()
            .filter(|c| c.name != sink.name)
            // Within a vehicle, and to and from the system's shared components.
            .filter(|c| match per_vehicle {
                Some((_, k)) => c.vehicle == Some(k) || (slot_1 && !has_slots(c)),
                None => sink.vehicle.is_none() || c.vehicle.is_none() || c.vehicle == sink.vehicle,
            })
            .flat_map(|c| c.info.ports.iter().map(move |p| (c, p)))
            .filter(|(c, p)| {
                p.causality == Causality::Output
                    && (p.name == wanted
                        || for_vehicle(sink, c, p, input)
                        || (slot_1 && for_the_one_vehicle(sink, c, p, input)))
            })
            .collect()
    }

    /// For an input `NAME_k` of a shared component in a system of vehicles, where vehicle
    /// k exists: `(NAME, k)`. With `slot_1`, in a system of one vehicle (no component
    /// numbered), a component with vehicle slots (a World, a Swarm, a Downwash:
    /// [`has_slots`]) has that vehicle in its slot 1: `(NAME, 1)` for its inputs `NAME_1`.
    fn per_vehicle<'a>(
        &self,
        sink: &Component,
        input: &'a str,
        slot_1: bool,
    ) -> Option<(&'a str, usize)> {
        if sink.vehicle.is_some() {
            return None;
        }
        let (name, k) = input.rsplit_once('_')?;
        let k: usize = k.parse().ok()?;
        let numbered = self.components.iter().any(|c| c.vehicle == Some(k));
        let alone = slot_1 && k == 1 && self.one_vehicle() && has_slots(sink);
        (numbered || alone).then_some((name, k))
    }

    /// No component belongs to a numbered vehicle: the system is one vehicle.
    fn one_vehicle(&self) -> bool {
        self.components.iter().all(|c| c.vehicle.is_none())
    }

    pub fn ssd(&self) -> Result<String, String> {
        let (connections, unconnected) = self.connections()?;
        let e = model_description::xml::escape;
        let mut x = String::new();
        x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            x,
            "<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
             xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
             xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\" \
             xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\" \
             xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
             version=\"1.0\" name=\"{}\" generationTool=\"quadfmu-package\">",
            e(&self.name)
        );
        let _ = writeln!(x, "  <ssd:System name=\"{}\">", e(&self.name));
        x.push_str("    <ssd:Elements>\n");
        for c in &self.components {
            let _ = writeln!(
                x,
                "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}\"{}>",
                e(&c.name),
                e(&self.stored_name(c)),
                if c.model_exchange {
                    " implementation=\"ModelExchange\""
                } else {
                    ""
                }
            );
            x.push_str("        <ssd:Connectors>\n");
            // Inputs first, then outputs, as the SSD schema's examples order them.
            for kind in [Causality::Input, Causality::Output] {
                for p in c.info.ports.iter().filter(|p| p.causality == kind) {
                    // An ssc:Enumeration must name an ssd:Enumerations entry; the connector
                    // leaves its type to the FMU instead (SSP 1.0 makes the type optional).
                    let ty = match p.ty {
                        VarType::Enumeration => String::new(),
                        t => format!("<ssc:{t}/>"),
                    };
                    let _ = writeln!(
                        x,
                        "          <ssd:Connector name=\"{}\" kind=\"{kind}\">{ty}</ssd:Connector>",
                        e(&p.name),
                    );
                }
            }
            x.push_str("        </ssd:Connectors>\n");
            let bound: Vec<(String, String, String)> = self
                .values
                .iter()
                .filter(|(i, n, _)| !(*i == c.name && self.baked(c).iter().any(|(b, _)| b == n)))
                .cloned()
                .collect();
            stated_values(&mut x, c, &unconnected, &bound);
            x.push_str("      </ssd:Component>\n");
        }
        x.push_str("    </ssd:Elements>\n");
        // The schema wants at least one ssd:Connection inside ssd:Connections.
        if !connections.is_empty() {
            x.push_str("    <ssd:Connections>\n");
        }
        for c in &connections {
            let _ = writeln!(
                x,
                "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
                e(&c.from.0),
                e(&c.from.1),
                e(&c.to.0),
                e(&c.to.1)
            );
        }
        if !connections.is_empty() {
            x.push_str("    </ssd:Connections>\n");
        }
        let step = self.step;
        let _ = writeln!(
            x,
            "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>\n          \
             <oms:SimulationInformation>\n            <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{step:?}\" \
             absoluteTolerance=\"0.0001\" relativeTolerance=\"0.0001\"/>\n          </oms:SimulationInformation>\n        \
             </oms:Annotations>\n      </ssc:Annotation>\n    </ssd:Annotations>"
        );
        x.push_str("  </ssd:System>\n");
        let _ = writeln!(
            x,
            "  <ssd:DefaultExperiment startTime=\"{:?}\" stopTime=\"{:?}\">\n    <ssd:Annotations>\n      \
             <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm>\n          \
             <osp:FixedStepAlgorithm baseStepSize=\"{step:?}\"/>\n        </osp:Algorithm>\n      </ssc:Annotation>\n      \
             <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>\n          <oms:SimulationInformation \
             resultFile=\"{}_res.mat\" loggingInterval=\"0.0\" bufferSize=\"10\"/>\n        </oms:Annotations>\n      \
             </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>",
            self.start,
            self.stop,
            e(&self.name)
        );
        x.push_str("</ssd:SystemStructureDescription>\n");
        Ok(x)
    }

    /// The String and Enumeration values stated for quadfmu FMU `c`: its own start values
    /// in the archive (name, value).
    fn baked(&self, c: &Component) -> Vec<(String, String)> {
        let typed = |name: &str| {
            c.info
                .ports
                .iter()
                .any(|p| p.name == name && matches!(p.ty, VarType::String | VarType::Enumeration))
        };
        if !self.values.iter().any(|(i, n, _)| *i == c.name && typed(n))
            || !crate::variant::is_quadfmu(&c.fmu)
        {
            return Vec::new();
        }
        self.values
            .iter()
            .filter(|(i, n, _)| *i == c.name && typed(n))
            .map(|(_, n, v)| (n.clone(), v.clone()))
            .collect()
    }

    /// The file under resources/ that holds component `c`'s FMU: the FMU's own, or the
    /// copy with its baked start values (`Stem_component.fmu`).
    fn stored_name(&self, c: &Component) -> String {
        let name = file_name(&c.fmu);
        if self.baked(c).is_empty() {
            return name;
        }
        let stem = name.strip_suffix(".fmu").unwrap_or(&name);
        format!("{stem}_{}.fmu", c.name)
    }

    /// The bytes stored for component `c`.
    fn stored_bytes(&self, c: &Component) -> Result<Vec<u8>, String> {
        let baked = self.baked(c);
        if baked.is_empty() {
            return std::fs::read(&c.fmu).map_err(|e| format!("{}: {e}", c.fmu.display()));
        }
        let text: String = baked
            .iter()
            .map(|(n, v)| model_description::parameters::line(n, v))
            .collect();
        let dir = tempfile::tempdir().map_err(|e| format!("temporary directory: {e}"))?;
        let out = dir.path().join(self.stored_name(c));
        crate::variant::derive(&c.fmu, &text, &[], &out)
            .map_err(|e| format!("{}'s start values: {e}", c.name))?;
        std::fs::read(&out).map_err(|e| format!("{}: {e}", out.display()))
    }

    /// Writes the .ssp archive (atomically: no partial archive is left on failure).
    pub fn write(&self, path: &Path) -> Result<(), String> {
        let ssd = self.ssd()?;
        let partial = path.with_extension("ssp.partial");
        let result = self
            .write_archive(&partial, &ssd)
            .and_then(|()| std::fs::rename(&partial, path).map_err(|e| e.to_string()));
        if result.is_err() {
            let _ = std::fs::remove_file(&partial);
        }
        result.map_err(|e| format!("{}: {e}", path.display()))
    }

    fn write_archive(&self, path: &Path, ssd: &str) -> Result<(), String> {
        let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
        let mut zip = ZipWriter::new(file);
        let options = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
        let zerr = |e: zip::result::ZipError| e.to_string();
        zip.start_file("SystemStructure.ssd", options)
            .map_err(zerr)?;
        zip.write_all(ssd.as_bytes()).map_err(|e| e.to_string())?;
        zip.add_directory("resources/", options).map_err(zerr)?;
        // An FMU is itself a zip: store it as it is, once however many components use it.
        let stored = SimpleFileOptions::default().compression_method(CompressionMethod::Stored);
        let mut written: Vec<String> = Vec::new();
        for c in &self.components {
            let name = self.stored_name(c);
            if written.contains(&name) {
                continue;
            }
            let bytes = self.stored_bytes(c)?;
            zip.start_file(format!("resources/{name}"), stored)
                .map_err(zerr)?;
            written.push(name);
            zip.write_all(&bytes).map_err(|e| e.to_string())?;
        }
        zip.finish().map_err(zerr)?;
        Ok(())
    }
}

/// The values the system states for a component, in one inline parameter binding: those
/// set with [`System::set`], and the start value of each input nothing feeds — so that a
/// master (and its user) can tell a value the system states from a connection that was
/// forgotten (SSP 1.0 lets bindings set inputs).
fn stated_values(
    x: &mut String,
    c: &Component,
    unconnected: &[String],
    values: &[(String, String, String)],
) {
    let e = model_description::xml::escape;
    let value_of = |p: &fmu_info::Port| {
        values
            .iter()
            .find(|(i, n, _)| *i == c.name && *n == p.name)
            .map(|(_, _, v)| v.clone())
    };
    let open: Vec<(&fmu_info::Port, String)> = c
        .info
        .ports
        .iter()
        .filter(|p| {
            matches!(
                p.ty,
                VarType::Real
                    | VarType::Integer
                    | VarType::Boolean
                    | VarType::String
                    | VarType::Binary
                    | VarType::Enumeration
            )
        })
        .filter_map(|p| {
            if let Some(v) = value_of(p) {
                return Some((p, v));
            }
            let open = p.causality == Causality::Input
                && unconnected.contains(&format!("{}.{}", c.name, p.name));
            open.then(|| p.start.clone()).flatten().map(|v| (p, v))
        })
        // ssv:Integer is 32-bit (xs:int): a wider start value stays the FMU's own; an
        // ssv:Enumeration names its item.
        .filter_map(|(p, v)| {
            let stated = match p.ty {
                VarType::Integer => v.trim().parse::<i32>().is_ok().then_some(v),
                VarType::Enumeration => p.item(&v).map(str::to_string),
                _ => Some(v),
            };
            if stated.is_none() {
                eprintln!(
                    "quadfmu-package: note: {}.{}: its value cannot be written as an ssv:{} (SSP \
                     1.0 takes 32-bit integers and enumeration item names); the system leaves it \
                     to the FMU",
                    c.name, p.name, p.ty
                );
            }
            stated.map(|v| (p, v))
        })
        .collect();
    if open.is_empty() {
        return;
    }
    x.push_str(
        "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n              \
         <ssv:ParameterSet version=\"1.0\" name=\"stated values\">\n                <ssv:Parameters>\n",
    );
    let mut units: Vec<&fmu_info::UnitDefinition> = Vec::new();
    for (p, value) in &open {
        // Reals carry their unit (defined below), as SSP tools that read ssv:Real expect.
        let unit = match (&p.unit, p.ty) {
            (Some(u), VarType::Real) => {
                if !units.iter().any(|k| k.name == u.name) {
                    units.push(u);
                }
                format!(" unit=\"{}\"", e(&u.name))
            }
            _ => String::new(),
        };
        let _ = writeln!(
            x,
            "                  <ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"{unit}/></ssv:Parameter>",
            e(&p.name),
            p.ty,
            e(value)
        );
    }
    x.push_str("                </ssv:Parameters>\n");
    if !units.is_empty() {
        x.push_str("                <ssv:Units>\n");
        for u in units {
            let _ = writeln!(
                x,
                "                  <ssc:Unit name=\"{}\"><ssc:BaseUnit{}/></ssc:Unit>",
                e(&u.name),
                base_unit_attributes(u)
            );
        }
        x.push_str("                </ssv:Units>\n");
    }
    x.push_str(
        "              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          \
         </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n",
    );
}

fn base_unit_attributes(u: &fmu_info::UnitDefinition) -> String {
    let symbols = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    let mut a = String::new();
    for (symbol, exp) in symbols.iter().zip(u.exponents) {
        if exp != 0 {
            let _ = write!(a, " {symbol}=\"{exp}\"");
        }
    }
    if u.factor != 1.0 {
        let _ = write!(a, " factor=\"{:?}\"", u.factor);
    }
    if u.offset != 0.0 {
        let _ = write!(a, " offset=\"{:?}\"", u.offset);
    }
    a
}

/// The suffix of a filter's inputs: `NAME_in` is fed by the output `NAME` of another
/// component, which the filter passes on, changed, as its own output `NAME`.
pub const FILTERED: &str = "_in";

/// A shared component's output `NAME_k` feeds vehicle k's inputs `NAME` (a World's
/// perception of each vehicle, a Swarm's reference for each).
fn for_vehicle(sink: &Component, source: &Component, port: &fmu_info::Port, input: &str) -> bool {
    let input = input.strip_suffix(FILTERED).unwrap_or(input);
    match (sink.vehicle, source.vehicle) {
        (Some(k), None) => port.name == format!("{input}_{k}"),
        _ => false,
    }
}

/// A model with vehicle slots: it has the Integer parameter `vehicles` (a World, a Swarm,
/// a Downwash).
fn has_slots(c: &Component) -> bool {
    c.info.ports.iter().any(|p| {
        p.name == "vehicles" && p.causality == Causality::Parameter && p.ty == VarType::Integer
    })
}

/// In a system of one vehicle, its input `NAME` takes slot 1's output `NAME_1` of a
/// component with vehicle slots.
fn for_the_one_vehicle(
    sink: &Component,
    source: &Component,
    port: &fmu_info::Port,
    input: &str,
) -> bool {
    let input = input.strip_suffix(FILTERED).unwrap_or(input);
    has_slots(source) && !has_slots(sink) && port.name == format!("{input}_1")
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmu_info::Port;

    fn component(name: &str, ports: &[(&str, &str)]) -> Component {
        Component {
            name: name.into(),
            fmu: PathBuf::from(format!("{name}.fmu")),
            info: FmuInfo {
                ports: ports
                    .iter()
                    .map(|(n, c)| Port {
                        name: n.to_string(),
                        causality: Causality::parse(c).unwrap(),
                        ty: VarType::Real,
                        start: Some("0.5".into()),
                        unit: None,
                        items: Vec::new(),
                    })
                    .collect(),
                model_exchange: false,
            },
            vehicle: None,
            base: name.into(),
            model_exchange: false,
        }
    }

    /// `c` with the Integer parameter `vehicles` of a model with vehicle slots.
    fn with_slots(mut c: Component) -> Component {
        c.info.ports.push(Port {
            name: "vehicles".into(),
            causality: Causality::Parameter,
            ty: VarType::Integer,
            start: Some("1".into()),
            unit: None,
            items: Vec::new(),
        });
        c
    }

    fn system(components: Vec<Component>) -> System {
        System {
            name: "S".into(),
            components,
            start: 0.0,
            stop: 1.0,
            step: 0.1,
            feeds: Vec::new(),
            values: Vec::new(),
        }
    }

    #[test]
    fn connects_inputs_to_outputs_of_the_same_name() {
        let s = system(vec![
            component("a", &[("u", "input"), ("y", "output")]),
            component("b", &[("y", "input"), ("u", "output"), ("w", "input")]),
        ]);
        let (connections, unconnected) = s.connections().unwrap();
        assert_eq!(
            connections,
            vec![
                Connection {
                    from: ("b".into(), "u".into()),
                    to: ("a".into(), "u".into())
                },
                Connection {
                    from: ("a".into(), "y".into()),
                    to: ("b".into(), "y".into())
                },
            ]
        );
        assert_eq!(unconnected, vec!["b.w".to_string()]);
        let ssd = s.ssd().unwrap();
        assert!(ssd.contains("<ssd:Connection startElement=\"b\" startConnector=\"u\" endElement=\"a\" endConnector=\"u\"/>"));
        assert!(ssd.contains("<osp:FixedStepAlgorithm baseStepSize=\"0.1\"/>"));
        // The open input's start value is stated by the system, on b only.
        assert_eq!(ssd.matches("<ssd:ParameterBinding>").count(), 1);
        assert!(
            ssd.contains("<ssv:Parameter name=\"w\"><ssv:Real value=\"0.5\"/></ssv:Parameter>")
        );
    }

    #[test]
    fn an_input_with_two_sources_is_an_error() {
        let s = system(vec![
            component("a", &[("y", "output")]),
            component("b", &[("y", "output")]),
            component("c", &[("y", "input")]),
        ]);
        let err = s.connections().unwrap_err();
        assert!(err.contains("c.y could be fed by a.y or b.y"), "{err}");
    }

    #[test]
    fn a_formation_wires_each_vehicle_within_itself() {
        let mut s = system(vec![
            component(
                "traj",
                &[
                    ("r", "output"),
                    ("center_x", "parameter"),
                    ("center_y", "parameter"),
                ],
            ),
            component(
                "plant",
                &[
                    ("u", "input"),
                    ("y", "output"),
                    ("x0", "parameter"),
                    ("seed", "parameter"),
                ],
            ),
            component(
                "ctl",
                &[
                    ("r", "input"),
                    ("y", "input"),
                    ("u", "output"),
                    ("k", "parameter"),
                ],
            ),
            component("world", &[("w", "output")]),
        ]);
        s.set("ctl", "k", "2.0").unwrap();
        s.formation(4, Layout::Grid { spacing: 2.0 }, &["world".to_string()])
            .unwrap();
        assert_eq!(s.components.len(), 3 * 4 + 1);
        let (connections, _) = s.connections().unwrap();
        assert_eq!(connections.len(), 3 * 4);
        assert!(
            connections
                .iter()
                .all(|c| c.from.0.rsplit('_').next() == c.to.0.rsplit('_').next())
        );
        let value = |i: &str, n: &str| {
            s.values
                .iter()
                .find(|(a, b, _)| a == i && b == n)
                .map(|(_, _, v)| v.clone())
        };
        // A 2 x 2 grid 2 m apart around the origin, k = 1 top left.
        assert_eq!(value("plant_1", "x0").as_deref(), Some("-1.0"));
        assert_eq!(value("traj_4", "center_y").as_deref(), Some("-1.0"));
        assert_eq!(value("plant_3", "seed").as_deref(), Some("3"));
        // A value set on the base name holds for every vehicle.
        assert_eq!(value("ctl_2", "k").as_deref(), Some("2.0"));
        assert!(s.formation(1, Layout::Grid { spacing: 2.0 }, &[]).is_err());
        let ring = Layout::Circle { radius: 4.0 };
        let (x, y) = ring.place(3, 8);
        assert!(
            x.abs() < 1e-12 && (y - 4.0).abs() < 1e-12,
            "vehicle 3 of 8 at 90°"
        );
        assert!(Layout::Circle { radius: -1.0 }.check().is_err());
    }

    /// A shared World takes each vehicle's `y` as `y_k`, and is told how many there are.
    #[test]
    fn a_shared_component_takes_each_vehicle_by_its_number() {
        let world = with_slots(component(
            "world",
            &[("y_1", "input"), ("y_2", "input"), ("y_3", "input")],
        ));
        let mut s = system(vec![component("plant", &[("y", "output")]), world]);
        s.formation(2, Layout::Grid { spacing: 2.0 }, &["world".to_string()])
            .unwrap();
        let (connections, unconnected) = s.connections().unwrap();
        let wired: Vec<(String, String)> = connections
            .iter()
            .map(|c| (c.from.0.clone(), c.to.1.clone()))
            .collect();
        assert_eq!(
            wired,
            [
                ("plant_1".into(), "y_1".into()),
                ("plant_2".into(), "y_2".into())
            ]
        );
        // No vehicle 3: its slot keeps its start value.
        assert_eq!(unconnected, ["world.y_3"]);
        assert!(
            s.values
                .contains(&("world".into(), "vehicles".into(), "2".into()))
        );
    }

    /// A shared component's output `NAME_k` feeds vehicle k's input `NAME`, and only
    /// vehicle k's.
    #[test]
    fn a_shared_component_feeds_each_vehicle_by_its_number() {
        let world = component("world", &[("d_1", "output"), ("d_2", "output")]);
        let mut s = system(vec![component("filter", &[("d", "input")]), world]);
        s.formation(2, Layout::Grid { spacing: 2.0 }, &["world".to_string()])
            .unwrap();
        let (connections, unconnected) = s.connections().unwrap();
        let wired: Vec<(String, String)> = connections
            .iter()
            .map(|c| (c.from.1.clone(), c.to.0.clone()))
            .collect();
        assert_eq!(
            wired,
            [
                ("d_1".into(), "filter_1".into()),
                ("d_2".into(), "filter_2".into())
            ]
        );
        assert!(unconnected.is_empty());
    }

    /// In a system of one vehicle, a component with vehicle slots has it in slot 1: its
    /// `y_1` takes the vehicle's `y`, its `d_1` feeds the vehicle's `d`; slot 2 stays
    /// unconnected, and a component without slots is wired by equal names only.
    #[test]
    fn one_vehicle_is_slot_1_of_a_component_with_slots() {
        let world = with_slots(component(
            "world",
            &[("y_1", "input"), ("y_2", "input"), ("d_1", "output")],
        ));
        let s = system(vec![
            component("plant", &[("y", "output")]),
            component("filter", &[("d", "input")]),
            component("other", &[("y_1", "input"), ("e_1", "output")]),
            component("sink", &[("e", "input")]),
            world,
        ]);
        let (connections, unconnected) = s.connections().unwrap();
        let wired: Vec<String> = connections
            .iter()
            .map(|c| format!("{}.{}->{}.{}", c.from.0, c.from.1, c.to.0, c.to.1))
            .collect();
        assert_eq!(wired, ["world.d_1->filter.d", "plant.y->world.y_1"]);
        assert_eq!(unconnected, ["other.y_1", "sink.e", "world.y_2"]);
    }

    /// Slot 1 only where no output has the input's own name: a one-vehicle system with a
    /// Wind and a Downwash gives the plant the Wind's `wind_x`, not the Downwash's
    /// `wind_x_1` too (which would be ambiguous).
    #[test]
    fn an_equal_name_goes_before_slot_1() {
        let downwash = with_slots(component("downwash", &[("w_1", "output")]));
        let s = system(vec![
            component("wind", &[("w", "output")]),
            component("plant", &[("w", "input")]),
            downwash,
        ]);
        let (connections, _) = s.connections().unwrap();
        let wired: Vec<String> = connections
            .iter()
            .map(|c| format!("{}.{}->{}.{}", c.from.0, c.from.1, c.to.0, c.to.1))
            .collect();
        assert_eq!(wired, ["wind.w->plant.w"]);
    }

    /// More vehicles than a shared component has slots is refused when the system is made.
    #[test]
    fn more_vehicles_than_slots_are_refused() {
        let world = with_slots(component("world", &[("x_1", "input"), ("x_2", "input")]));
        let mut s = system(vec![component("plant", &[("x", "output")]), world]);
        let e = s
            .formation(3, Layout::Grid { spacing: 2.0 }, &["world".to_string()])
            .unwrap_err();
        assert_eq!(e, "--vehicles 3: the shared world has 2 vehicle slots");
    }

    /// A filter's input `NAME_in` takes the other components' `NAME`, and its output
    /// `NAME` feeds the sink that `--feed` points at it.
    #[test]
    fn a_filter_takes_name_in_and_gives_name() {
        let mut s = system(vec![
            component("traj", &[("r", "output")]),
            component("filter", &[("r_in", "input"), ("r", "output")]),
            component("ctl", &[("r", "input")]),
        ]);
        s.feed("ctl", "filter").unwrap();
        let (connections, unconnected) = s.connections().unwrap();
        let wired: Vec<String> = connections
            .iter()
            .map(|c| format!("{}.{}->{}.{}", c.from.0, c.from.1, c.to.0, c.to.1))
            .collect();
        assert_eq!(wired, ["traj.r->filter.r_in", "filter.r->ctl.r"]);
        assert!(unconnected.is_empty());
    }

    #[test]
    fn feed_picks_the_source_and_set_states_values() {
        let mut s = system(vec![
            component("a", &[("y", "output")]),
            component("b", &[("y", "output")]),
            component("c", &[("y", "input"), ("k", "parameter")]),
        ]);
        s.feed("c", "b").unwrap();
        let (connections, _) = s.connections().unwrap();
        assert_eq!(connections[0].from, ("b".into(), "y".into()));
        s.set("c", "k", "2.5").unwrap();
        assert!(s.set("c", "k", "fast").unwrap_err().contains("not a Real"));
        assert!(s.set("a", "y", "1").unwrap_err().contains("is an output"));
        assert!(s.set("c", "nope", "1").is_err() && s.feed("c", "d").is_err());
        let ssd = s.ssd().unwrap();
        assert!(
            ssd.contains("<ssv:Parameter name=\"k\"><ssv:Real value=\"2.5\"/></ssv:Parameter>")
        );
    }

    /// A component alone has no ssd:Connections (the schema wants one connection in it);
    /// an enumeration connector leaves its type to the FMU; binaries, enumeration items
    /// and array elements are stated one parameter each; a start value wider than
    /// ssv:Integer's 32 bits is left to the FMU.
    #[test]
    fn stated_values_of_every_kind_and_no_empty_connections() {
        let port = |name: &str, ty: &str, start: &str| Port {
            name: name.into(),
            causality: Causality::Input,
            ty: VarType::parse(ty).unwrap(),
            start: Some(start.into()),
            unit: None,
            items: vec![("Option 1".into(), 1), ("Option 2".into(), 2)],
        };
        let mut c = component("m", &[]);
        c.info.ports = vec![
            port("e", "Enumeration", "2"),
            port("b", "Binary", "666f6f"),
            port("u[1]", "Real", "1"),
            port("u[2]", "Real", "2"),
            port("big", "Integer", "18446744073709551615"),
        ];
        let ssd = system(vec![c]).ssd().unwrap();
        assert!(!ssd.contains("ssd:Connections"), "{ssd}");
        assert!(ssd.contains(r#"<ssd:Connector name="e" kind="input"></ssd:Connector>"#));
        for stated in [
            r#"<ssv:Parameter name="e"><ssv:Enumeration value="Option 2"/></ssv:Parameter>"#,
            r#"<ssv:Parameter name="b"><ssv:Binary value="666f6f"/></ssv:Parameter>"#,
            r#"<ssv:Parameter name="u[2]"><ssv:Real value="2"/></ssv:Parameter>"#,
        ] {
            assert!(ssd.contains(stated), "{stated} in {ssd}");
        }
        assert!(!ssd.contains(r#"<ssv:Parameter name="big""#));
    }

    #[test]
    fn a_wind_on_a_plant_without_aerodynamics_is_found() {
        let mut ports = vec![
            ("wind_x", "input"),
            ("wind_y", "input"),
            ("wind_z", "input"),
        ];
        ports.extend(AERODYNAMIC_COEFFICIENTS.map(|n| (n, "parameter")));
        let mut plant = component("plant", &ports);
        for p in &mut plant.info.ports {
            p.start = Some("0.0".into());
        }
        let wind = component(
            "wind",
            &[
                ("wind_x", "output"),
                ("wind_y", "output"),
                ("wind_z", "output"),
            ],
        );
        let mut s = system(vec![wind, plant]);
        let (connections, _) = s.connections().unwrap();
        assert_eq!(s.still_air(&connections), ["plant"]);
        assert_eq!(
            still_air_warning(&s.still_air(&connections)),
            "plant is fed a wind but its aerodynamic coefficients (drag_x, drag_y, drag_z, \
             rotor_drag, rotor_drag_axial, flapping, translational_lift) are all 0, so the wind \
             does nothing; set \
             them, e.g. --set plant.drag_x=0.009 (docs/quadrotor.md, Aerodynamics)"
        );
        s.set("plant", "rotor_drag", "3e-4").unwrap();
        assert!(s.still_air(&connections).is_empty());
        // Without a wind there is nothing to warn of.
        let alone = system(vec![s.components.remove(1)]);
        let (connections, _) = alone.connections().unwrap();
        assert!(alone.still_air(&connections).is_empty());
    }
}
