//! The system's wiring, resolved before any FMU is instantiated: from the parsed SSP
//! [`System`] and the variables each FMU's modelDescription declares ([`Declared`]),
//! which outputs are read, which connections the exchange carries (with their
//! conversions), which columns are recorded, which start values the system gives, and
//! what the user should hear. Plain data ([`Wiring`]):
//! [`crate::simulation::Simulation`] instantiates the FMUs and applies it.
//!
//! The four kinds of connection: component to component (a [`Link`], or a calculated
//! parameter to a parameter, which is only warned about); system connector to component
//! (a [`StartValue`] from the connector's value); component to system connector (a
//! recorded [`Column`] under the connector's name); system connector to system
//! connector (nothing, warned about).

use std::collections::{HashMap, HashSet};

use anyhow::{Result, anyhow, bail};
use model_description::Causality;
use model_description::read::{ModelDescription, Primitive, ScalarVariable, VarType};

use crate::access::{Ty, ty_of};
use crate::conversion::{conversion, output_conversion, routed_start_value, show, start_value};
use crate::ports::{Conversion, Ports, Source};
use crate::results::ColumnType;
use crate::simulation::Options;
use crate::slave::Scalar;
use crate::ssp::{Connection, End, ParameterValue, System};

#[cfg(test)]
mod tests;

/// An FMU as its modelDescription declares it, under its instance name: all the wiring
/// needs, known once the FMU is unpacked.
pub struct Declared<'a> {
    pub name: &'a str,
    pub description: &'a ModelDescription,
    by_name: HashMap<&'a str, usize>,
}

impl<'a> Declared<'a> {
    pub fn new(name: &'a str, description: &'a ModelDescription) -> Self {
        let by_name = description
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.as_str(), i))
            .collect();
        Declared {
            name,
            description,
            by_name,
        }
    }

    /// The position of the variable `name` in the modelDescription.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }
}

/// A variable of the system: FMU number `slave`, position `variable` in its
/// modelDescription.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Var {
    pub slave: usize,
    pub variable: usize,
}

/// A connection the exchange carries: output `from` (at `pos` in its FMU's cache of
/// kind `ty`) to input `to`, through `conversion`.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub from: Var,
    pub to: Var,
    pub ty: Ty,
    pub pos: usize,
    pub conversion: Conversion,
}

/// A recorded column: a cached output of FMU `slave` (variable `variable`, at `pos` in
/// the cache of kind `ty`), under `name`, converted (a system output connector's unit).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: String,
    pub slave: usize,
    pub variable: usize,
    pub ty: Ty,
    pub pos: usize,
    pub conversion: Conversion,
    pub kind: ColumnType,
}

/// A start value the system gives variable `variable` of FMU `slave`; `source` is where
/// it is written, for messages (`file:line`, or `file:line via file:line` for a system
/// connector's value carried by a connection).
#[derive(Debug, Clone, PartialEq)]
pub struct StartValue {
    pub slave: usize,
    pub variable: usize,
    pub value: Scalar,
    pub source: String,
}

/// The resolved wiring of a system.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Wiring {
    /// Per FMU, per kind (`Ty as usize`): the variables read into its cache, in cache
    /// order (connected and recorded outputs).
    pub reads: Vec<[Vec<usize>; 5]>,
    /// In the system's order (an input's position among its FMU's inputs of its kind).
    pub links: Vec<Link>,
    /// In row order: the FMUs' outputs, then the system's output connectors.
    pub columns: Vec<Column>,
    /// In the order they are applied: system connectors' values, then parameter
    /// bindings.
    pub start_values: Vec<StartValue>,
    /// What the user should hear about the system (unconnected inputs, …).
    pub warnings: Vec<String>,
}

impl Wiring {
    /// The exchange's variables per FMU: the outputs read (caches allocated) and the
    /// connected inputs with their sources.
    pub fn ports(&self, fmus: &[Declared]) -> Vec<Ports> {
        let mut ports: Vec<Ports> = fmus.iter().map(|_| Ports::default()).collect();
        for ((p, reads), fmu) in ports.iter_mut().zip(&self.reads).zip(fmus) {
            for (t, vars) in reads.iter().enumerate() {
                for &vi in vars {
                    p.out_vars[t].push(vi);
                    p.out_names[t].push(fmu.description.variables[vi].name.clone());
                }
            }
            p.allocate();
        }
        for link in &self.links {
            let p = &mut ports[link.to.slave];
            let t = link.ty as usize;
            p.in_vars[t].push(link.to.variable);
            p.in_names[t].push(
                fmus[link.to.slave].description.variables[link.to.variable]
                    .name
                    .clone(),
            );
            p.in_sources[t].push(Source {
                slave: link.from.slave,
                pos: link.pos,
                conversion: link.conversion.clone(),
            });
        }
        ports
    }
}

/// Resolves `system`'s connections, system connectors and parameter bindings against
/// `fmus` (in the system's order of components), reading the outputs `options` select.
pub fn resolve(system: &System, fmus: &[Declared], options: &Options) -> Result<Wiring> {
    let connections = element_connections(system, fmus)?;
    let mut r = Resolver {
        system,
        fmus,
        index: fmus.iter().enumerate().map(|(i, f)| (f.name, i)).collect(),
        cached: HashMap::new(),
        connected: HashSet::new(),
        wiring: Wiring::default(),
    };
    r.select_outputs(&connections, options);
    r.record_outputs(options);
    for c in &connections {
        r.connection(c)?;
    }
    r.parameter_bindings()?;
    r.unconnected_inputs();
    Ok(r.wiring)
}

/// The wiring as it is being resolved.
struct Resolver<'s, 'f> {
    system: &'s System,
    fmus: &'s [Declared<'f>],
    index: HashMap<&'f str, usize>,
    /// Each read output's kind and position in its FMU's cache.
    cached: HashMap<Var, (Ty, usize)>,
    /// The inputs a link feeds (an input takes one).
    connected: HashSet<Var>,
    wiring: Wiring,
}

impl<'s, 'f> Resolver<'s, 'f> {
    fn var(&self, v: Var) -> &'f ScalarVariable {
        &self.fmus[v.slave].description.variables[v.variable]
    }

    /// Every output of every FMU is of interest (recorded), unless the options name the
    /// few wanted; then those and the connected ones.
    fn select_outputs(&mut self, connections: &[Connection], options: &Options) {
        let wanted = |fmu: &Declared, name: &str| match &options.outputs {
            None => true,
            Some(list) => {
                list.iter().any(|o| *o == format!("{}.{name}", fmu.name))
                    || connections.iter().any(|c| {
                        c.from.element.as_deref() == Some(fmu.name) && c.from.connector == name
                    })
            }
        };
        for (s, fmu) in self.fmus.iter().enumerate() {
            let mut reads: [Vec<usize>; 5] = Default::default();
            for (vi, v) in fmu.description.variables.iter().enumerate() {
                let read = if options.all_variables {
                    v.causality != Causality::Independent
                } else {
                    v.causality == Causality::Output
                };
                if !read || !wanted(fmu, &v.name) {
                    continue;
                }
                let Some(ty) = ty_of(v) else { continue };
                let t = ty as usize;
                let var = Var {
                    slave: s,
                    variable: vi,
                };
                self.cached.insert(var, (ty, reads[t].len()));
                reads[t].push(vi);
            }
            self.wiring.reads.push(reads);
        }
    }

    /// The columns of the outputs read, by FMU and kind; those read only for the
    /// exchange (not asked for) are not recorded.
    fn record_outputs(&mut self, options: &Options) {
        for (s, fmu) in self.fmus.iter().enumerate() {
            for ty in Ty::ALL {
                for (pos, &vi) in self.wiring.reads[s][ty as usize].iter().enumerate() {
                    let v = &fmu.description.variables[vi];
                    let column = format!("{}.{}", fmu.name, v.name);
                    if options
                        .outputs
                        .as_ref()
                        .is_some_and(|o| !o.contains(&column))
                    {
                        continue;
                    }
                    self.wiring.columns.push(Column {
                        name: if options.bare_columns {
                            v.name.clone()
                        } else {
                            column
                        },
                        slave: s,
                        variable: vi,
                        ty,
                        pos,
                        conversion: Conversion::Identity,
                        kind: column_type(v),
                    });
                }
            }
        }
    }

    fn connection(&mut self, c: &Connection) -> Result<()> {
        let label = format!("{}: connection {} -> {}", c.at, show(&c.from), show(&c.to));
        match (&c.from.element, &c.to.element) {
            (Some(a), Some(b)) => self.between_components(c, a, b, &label),
            (None, Some(b)) => self.system_input(c, b, &label),
            (Some(a), None) => self.system_output(c, a, &label),
            (None, None) => {
                self.wiring.warnings.push(format!("{label}: connections between two system connectors carry nothing in a top-level system; ignored"));
                Ok(())
            }
        }
    }

    /// The variable `e` names on component `element`.
    fn end(&self, element: &str, e: &End, label: &str) -> Result<Var> {
        let slave = self.index[element];
        let fmu = &self.fmus[slave];
        let variable = fmu
            .index(&e.connector)
            .ok_or_else(|| anyhow!("{label}: {} has no variable \"{}\"", fmu.name, e.connector))?;
        Ok(Var { slave, variable })
    }

    /// An output of one component to an input of another: carried by the exchange.
    fn between_components(&mut self, c: &Connection, a: &str, b: &str, label: &str) -> Result<()> {
        let (from, to) = (self.end(a, &c.from, label)?, self.end(b, &c.to, label)?);
        let (out, inp) = (self.var(from), self.var(to));
        let parameter_link = out.causality == Causality::CalculatedParameter
            && inp.causality == Causality::Parameter;
        if !parameter_link {
            if out.causality != Causality::Output {
                bail!(
                    "{label}: {}.{} is {}, not an output",
                    a,
                    out.name,
                    out.causality
                );
            }
            if inp.causality != Causality::Input {
                bail!(
                    "{label}: {}.{} is {}, not an input",
                    b,
                    inp.name,
                    inp.causality
                );
            }
        }
        let ty = same_type(out, inp, label)?;
        let conversion = conversion(
            self.system,
            c,
            (self.fmus[from.slave].description, out),
            (self.fmus[to.slave].description, inp),
            label,
        )?;
        if parameter_link {
            self.wiring.warnings.push(format!(
                "{label}: calculated parameter to parameter connections are applied once, with the start value of {a}.{}",
                out.name
            ));
            return Ok(());
        }
        let &(_, pos) = self.cached.get(&from).ok_or_else(|| {
            anyhow!(
                "{label}: {a}.{} is not a value the exchange can carry",
                out.name
            )
        })?;
        if !self.connected.insert(to) {
            bail!(
                "{label}: {} is already connected; an input takes one connection",
                inp.name
            );
        }
        self.wiring.links.push(Link {
            from,
            to,
            ty,
            pos,
            conversion,
        });
        Ok(())
    }

    /// A system connector into a component: a parameter or a constant input, set from
    /// the connector's value.
    fn system_input(&mut self, c: &Connection, b: &str, label: &str) -> Result<()> {
        let to = self.end(b, &c.to, label)?;
        let inp = self.var(to);
        let Some(value) = self.system_value(&c.from.connector) else {
            self.wiring.warnings.push(format!(
                "{label}: the system connector {} has no value; {b}.{} keeps its start value",
                c.from.connector, inp.name
            ));
            return Ok(());
        };
        let scalar =
            routed_start_value(self.system, c, value, self.fmus[to.slave].description, inp)?;
        self.wiring.start_values.push(StartValue {
            slave: to.slave,
            variable: to.variable,
            value: scalar,
            source: format!("{} via {}", value.at, c.at),
        });
        Ok(())
    }

    /// A component output to a system output: recorded under the system's name.
    fn system_output(&mut self, c: &Connection, a: &str, label: &str) -> Result<()> {
        let from = self.end(a, &c.from, label)?;
        let Some(&(ty, pos)) = self.cached.get(&from) else {
            bail!("{label}: {a}.{} is not an output", c.from.connector);
        };
        let out = self.var(from);
        let conversion = output_conversion(
            self.system,
            c,
            self.fmus[from.slave].description,
            out,
            label,
        )?;
        self.wiring.columns.push(Column {
            name: c.to.connector.clone(),
            slave: from.slave,
            variable: from.variable,
            ty,
            pos,
            conversion,
            kind: column_type(out),
        });
        Ok(())
    }

    /// The value the system's parameter bindings give system connector `name` (the
    /// last binding wins).
    fn system_value(&self, name: &str) -> Option<&'s ParameterValue> {
        self.system
            .parameters
            .iter()
            .rev()
            .find(|p| p.target.element.is_none() && p.target.connector == name)
    }

    /// Start values the system's parameter bindings give components.
    fn parameter_bindings(&mut self) -> Result<()> {
        for p in &self.system.parameters {
            let (slave, name) = match &p.target.element {
                Some(e) if self.index.contains_key(e.as_str()) => {
                    (self.index[e.as_str()], p.target.connector.as_str())
                }
                Some(_) | None => {
                    let whole = show(&p.target);
                    if self.system.connectors.iter().any(|k| k.name == whole) {
                        continue; // a system connector: routed by its connections
                    }
                    bail!(
                        "{}: parameter {whole}: there is no component or system connector of that name",
                        p.at
                    );
                }
            };
            let fmu = &self.fmus[slave];
            let vi = fmu.index(name).ok_or_else(|| {
                let elements = fmu.description.elements_of(name).len();
                let why = if elements > 0 {
                    format!(
                        "{}.{name} is an array of {elements} elements; a parameter set gives \
                         each its own value ({name}[1], …)",
                        fmu.name
                    )
                } else {
                    format!("{} has no variable of that name", fmu.name)
                };
                anyhow!("{}: parameter {name}: {why}", p.at)
            })?;
            let v = &fmu.description.variables[vi];
            if v.causality == Causality::StructuralParameter {
                bail!("{}: parameter {name}: {}", p.at, structural(fmu.name, v));
            }
            if !matches!(v.causality.as_str(), "parameter" | "input") {
                bail!(
                    "{}: parameter {name}: {}.{name} is a{} {}, not a parameter or input",
                    p.at,
                    fmu.name,
                    an(v.causality.as_str()),
                    v.causality
                );
            }
            let value = start_value(self.system, fmu.description, v, p)?;
            self.wiring.start_values.push(StartValue {
                slave,
                variable: vi,
                value,
                source: p.at.clone(),
            });
        }
        Ok(())
    }

    /// Inputs nobody feeds keep their start values: say so (an FMU run alone has no
    /// connections to forget).
    fn unconnected_inputs(&mut self) {
        if self.system.single {
            return;
        }
        for (s, fmu) in self.fmus.iter().enumerate() {
            for (vi, v) in fmu.description.variables.iter().enumerate() {
                let var = Var {
                    slave: s,
                    variable: vi,
                };
                if v.causality == Causality::Input
                    && !self.connected.contains(&var)
                    && !self
                        .wiring
                        .start_values
                        .iter()
                        .any(|sv| (sv.slave, sv.variable) == (s, vi))
                {
                    self.wiring.warnings.push(format!(
                        "{}.{} is not connected: it keeps its start value {}",
                        fmu.name,
                        v.name,
                        v.start.as_deref().unwrap_or("(none declared)")
                    ));
                }
            }
        }
    }
}

/// `system`'s connections with each end that names a whole array (FMI 3.0) replaced by
/// its elements, pairwise: `y → u` of two 3-element arrays is `y[1] → u[1]`, … .
fn element_connections(system: &System, fmus: &[Declared]) -> Result<Vec<Connection>> {
    let elements = |e: &End| -> Vec<String> {
        let Some(fmu) = e
            .element
            .as_deref()
            .and_then(|n| fmus.iter().find(|f| f.name == n))
        else {
            return vec![e.connector.clone()];
        };
        if fmu.index(&e.connector).is_some() {
            return vec![e.connector.clone()];
        }
        let positions = fmu.description.elements_of(&e.connector);
        if positions.is_empty() {
            return vec![e.connector.clone()];
        }
        positions
            .iter()
            .map(|&p| fmu.description.variables[p].name.clone())
            .collect()
    };
    let mut out = Vec::new();
    for c in &system.connections {
        let (from, to) = (elements(&c.from), elements(&c.to));
        if from.len() != to.len() {
            bail!(
                "{}: connection {} -> {}: {} has {} elements, {} has {}",
                c.at,
                show(&c.from),
                show(&c.to),
                show(&c.from),
                from.len(),
                show(&c.to),
                to.len()
            );
        }
        for (a, b) in from.into_iter().zip(to) {
            let mut e = c.clone();
            e.from.connector = a;
            e.to.connector = b;
            out.push(e);
        }
    }
    Ok(out)
}

/// How a variable is written in a result file.
fn column_type(v: &ScalarVariable) -> ColumnType {
    match (v.ty, v.primitive) {
        (VarType::Real, _) => ColumnType::Real,
        (VarType::Boolean, _) => ColumnType::Boolean,
        (VarType::String, _) => ColumnType::String,
        (VarType::Binary, _) => ColumnType::Binary,
        // Wider than 32 bits (or unsigned 32): written exactly, as 64-bit integers.
        (_, Primitive::Int64 | Primitive::UInt32) => ColumnType::Int64,
        (_, Primitive::UInt64) => ColumnType::UInt64,
        _ => ColumnType::Integer,
    }
}

fn same_type(out: &ScalarVariable, inp: &ScalarVariable, label: &str) -> Result<Ty> {
    match (ty_of(out), ty_of(inp)) {
        (Some(a), Some(b)) if a == b => Ok(a),
        _ => bail!(
            "{label}: type mismatch, {} is {} but {} is {}{}",
            out.name,
            out.ty.name(),
            inp.name,
            inp.ty.name(),
            if out.ty == VarType::Clock || inp.ty == VarType::Clock {
                " (Clocks are not supported)"
            } else {
                ""
            }
        ),
    }
}

/// Why a structural parameter cannot be set.
pub(crate) fn structural(instance: &str, v: &ScalarVariable) -> String {
    format!(
        "{instance}.{} is a structural parameter: the master sizes the FMU's arrays from its \
         start value and does not change it (no Configuration Mode)",
        v.name
    )
}

/// The article's "n" before `word` ("a parameter", "an input").
pub(crate) fn an(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "n"
    } else {
        ""
    }
}
