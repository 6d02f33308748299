//! The co-simulation: the FMUs of a system, the values that flow between them, and the
//! three ways of stepping them ([`Algorithm`]).
//!
//! Every output of interest (connected or recorded) is read into a per-FMU cache by the
//! exchange; inputs are set from those caches through each connection's conversion (unit
//! conversion, then the SSP transformation). Recording reads the caches, so no value is
//! fetched twice. The order of the gets and sets is the variable-level schedule of
//! [`crate::schedule`].

use std::collections::HashMap;

use anyhow::{Result, anyhow, bail};
use model_description::read::{ScalarVariable, VarType};

use crate::schedule::{Graph, Node, Step};
use crate::slave::{Scalar, Slave, Unpacked};
use crate::ssp::{self, ConnectorType, End, ParameterValue, System, Transformation, Unit, Value};

/// How the FMUs are stepped and their values exchanged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// Every FMU steps from the same t; at each communication point all outputs are read
    /// first, then all inputs set. Every connection carries a value one step old when the
    /// output depends on the inputs (what fmpy.ssp and libcosim do).
    Jacobi,
    /// Every FMU steps from the same t; at each communication point outputs are read and
    /// inputs set in the order of the variable-level dependency graph, so values along
    /// direct feed-through reach their consumers in the same communication point.
    /// Algebraic loops are solved by fixed-point iteration. The default.
    JacobiFeedthrough,
    /// The FMUs step one after another over each step, each with its inputs set from the
    /// newest outputs: those of FMUs stepped before it (already at t + h) and of the
    /// others (still at t). Order: connections' topological order; in a cycle, FMUs with
    /// direct feed-through first.
    GaussSeidel,
}

impl Algorithm {
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Jacobi => "jacobi",
            Algorithm::JacobiFeedthrough => "jacobi-feedthrough",
            Algorithm::GaussSeidel => "gauss-seidel",
        }
    }

    pub const ALL: [Algorithm; 3] = [
        Algorithm::JacobiFeedthrough,
        Algorithm::Jacobi,
        Algorithm::GaussSeidel,
    ];
}

/// What may be tuned of a simulation.
#[derive(Debug, Clone)]
pub struct Options {
    pub algorithm: Algorithm,
    /// Fixed-point iteration of algebraic loops: relative tolerance and most iterations.
    pub loop_tolerance: f64,
    pub loop_iterations: usize,
    /// The outputs read and recorded: every output of every FMU (`None`, what a result
    /// file wants), or only these `instance.variable` recorded, read with those the
    /// exchange needs (a campaign that looks at a few metrics reads and copies less).
    pub outputs: Option<Vec<String>>,
    /// How Model Exchange FMUs are integrated.
    pub solver: crate::exchange::Solver,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            algorithm: Algorithm::JacobiFeedthrough,
            loop_tolerance: 1e-10,
            loop_iterations: 100,
            outputs: None,
            solver: crate::exchange::Solver::default(),
        }
    }
}

/// Value types as the exchange moves them (Enumerations travel as Integers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Ty {
    Real = 0,
    Integer = 1,
    Boolean = 2,
}

fn ty_of(v: &ScalarVariable) -> Option<Ty> {
    match v.ty {
        VarType::Real => Some(Ty::Real),
        VarType::Integer | VarType::Enumeration => Some(Ty::Integer),
        VarType::Boolean => Some(Ty::Boolean),
        VarType::String => None,
    }
}

/// What happens to a value on a connection.
#[derive(Debug, Clone, PartialEq)]
enum Conversion {
    Identity,
    /// `factor·x + offset` (unit conversion and linear transformation together).
    Linear(f64, f64),
    /// A table of integer (or enumeration, or boolean as 0/1) values.
    Table(Vec<(i32, i32)>),
}

impl Conversion {
    #[inline]
    fn real(&self, x: f64) -> f64 {
        match self {
            Conversion::Linear(f, o) => f * x + o,
            _ => x,
        }
    }

    #[inline]
    fn integer(&self, x: i32) -> i32 {
        match self {
            Conversion::Table(t) => t
                .iter()
                .find(|(a, _)| *a == x)
                .map(|(_, b)| *b)
                .unwrap_or(x),
            _ => x,
        }
    }
}

/// Where an input's value comes from: output `pos` of `slave` (of the input's type),
/// converted.
#[derive(Debug, Clone)]
struct Source {
    slave: usize,
    pos: usize,
    conversion: Conversion,
}

/// One FMU's variables in the exchange, per type: outputs (with their cache) and the
/// connected inputs.
#[derive(Default)]
struct Ports {
    out_vrs: [Vec<u32>; 3],
    out_names: [Vec<String>; 3],
    real_out: Vec<f64>,
    int_out: [Vec<i32>; 2],
    in_vrs: [Vec<u32>; 3],
    in_names: [Vec<String>; 3],
    in_sources: [Vec<Source>; 3],
}

impl Ports {
    /// The exchanged values as a fresh simulation has them.
    fn forget(&mut self) {
        self.real_out.iter_mut().for_each(|v| *v = 0.0);
        self.int_out.iter_mut().flatten().for_each(|v| *v = 0);
    }
}

/// A batch of the schedule, ready to run: value references and the positions they fill.
struct Batch {
    slave: usize,
    input: bool,
    ty: Ty,
    vrs: Vec<u32>,
    positions: Vec<usize>,
    /// `positions` is start..start+len: read straight into the cache.
    contiguous: Option<usize>,
    reals: Vec<f64>,
    ints: Vec<i32>,
}

enum Op {
    Batch(Batch),
    Loop {
        body: Vec<Op>,
        /// The loop's outputs: (slave, type, cache position), and their last values.
        watch: Vec<(usize, Ty, usize)>,
        previous: Vec<f64>,
        label: String,
    },
    Step(usize),
}

/// A recorded column: a cached output, or a system output connector.
#[derive(Debug, Clone)]
struct Column {
    slave: usize,
    ty: Ty,
    pos: usize,
    conversion: Conversion,
}

/// The FMUs of a system, unpacked once (in parallel): simulations made from it share
/// each FMU's folder and library.
pub struct Library {
    fmus: Vec<Unpacked>,
}

impl Library {
    pub fn load(system: &System) -> Result<Self> {
        // Unpacking is most of the loading: every FMU at once.
        let unpacked: Vec<Result<Unpacked>> = std::thread::scope(|scope| {
            let jobs: Vec<_> = system
                .components
                .iter()
                .map(|c| {
                    let label = system.component_label(c);
                    scope.spawn(move || Slave::unpack(&c.name, &c.fmu, &label, c.model_exchange))
                })
                .collect();
            jobs.into_iter()
                .map(|j| {
                    j.join()
                        .unwrap_or_else(|_| Err(anyhow!("unpacking an FMU crashed")))
                })
                .collect()
        });
        Ok(Library {
            fmus: unpacked.into_iter().collect::<Result<Vec<_>>>()?,
        })
    }
}

pub struct Simulation {
    pub slaves: Vec<Slave>,
    ports: Vec<Ports>,
    /// The exchange at a communication point (Jacobi schemes) or one whole step
    /// (Gauss-Seidel: sets, step and reads per FMU).
    exchange: Vec<Op>,
    /// Reading every output once (Gauss-Seidel, after initialization).
    read_all: Vec<Op>,
    /// The exchange during initialization.
    init_exchange: Vec<Op>,
    pub options: Options,
    /// `instance.variable` of each recorded column, in row order.
    pub columns: Vec<String>,
    column_sources: Vec<Column>,
    row: Vec<f64>,
    /// Start values from the system (parameter bindings, system parameters and inputs).
    start_values: Vec<(usize, usize, Scalar, String)>,
    /// What the user should hear about the system (unconnected inputs, loops, …).
    pub warnings: Vec<String>,
    /// Algebraic loops found, described.
    pub loops: Vec<String>,
}

fn ty_index(ty: Ty) -> usize {
    ty as usize
}

impl Simulation {
    /// Loads every FMU of `system`, checks every connection, and plans the exchange.
    pub fn new(system: &System, options: Options) -> Result<Self> {
        Self::from_library(system, &Library::load(system)?, options)
    }

    /// A simulation of `system` whose FMUs are instantiated from `library` (unpacked
    /// once, shared by every simulation made from it).
    pub fn from_library(system: &System, library: &Library, options: Options) -> Result<Self> {
        let mut slaves = Vec::new();
        for u in &library.fmus {
            slaves.push(u.instantiate(options.solver)?);
        }
        let index: HashMap<&str, usize> = slaves
            .iter()
            .enumerate()
            .map(|(i, s)| (s.name.as_str(), i))
            .collect();
        let mut warnings = Vec::new();

        // Every output of every FMU is of interest (recorded), unless the options name the
        // few wanted; inputs as connected.
        let wanted = |slave: &Slave, name: &str| match &options.outputs {
            None => true,
            Some(list) => {
                list.iter().any(|o| *o == format!("{}.{name}", slave.name))
                    || system.connections.iter().any(|c| {
                        c.from.element.as_deref() == Some(slave.name.as_str())
                            && c.from.connector == name
                    })
            }
        };
        let mut ports: Vec<Ports> = slaves.iter().map(|_| Ports::default()).collect();
        let mut out_pos: HashMap<(usize, usize), (Ty, usize)> = HashMap::new();
        for (s, slave) in slaves.iter().enumerate() {
            for (vi, v) in slave.description.variables.iter().enumerate() {
                if v.causality != "output" || !wanted(slave, &v.name) {
                    continue;
                }
                let Some(ty) = ty_of(v) else { continue };
                let p = &mut ports[s];
                let t = ty_index(ty);
                out_pos.insert((s, vi), (ty, p.out_vrs[t].len()));
                p.out_vrs[t].push(v.value_reference);
                p.out_names[t].push(v.name.clone());
            }
            let p = &mut ports[s];
            p.real_out = vec![0.0; p.out_vrs[0].len()];
            p.int_out = [vec![0; p.out_vrs[1].len()], vec![0; p.out_vrs[2].len()]];
        }

        // System connectors: where their values come from, and where they go.
        let system_value = |name: &str| -> Option<&ParameterValue> {
            system
                .parameters
                .iter()
                .rev()
                .find(|p| p.target.element.is_none() && p.target.connector == name)
        };
        let mut start_values: Vec<(usize, usize, Scalar, String)> = Vec::new();
        let mut in_pos: HashMap<(usize, usize), (Ty, usize)> = HashMap::new();
        let mut column_sources = Vec::new();
        let mut columns = Vec::new();
        for (s, slave) in slaves.iter().enumerate() {
            for t in [Ty::Real, Ty::Integer, Ty::Boolean] {
                for (pos, name) in ports[s].out_names[ty_index(t)].iter().enumerate() {
                    let column = format!("{}.{name}", slave.name);
                    // Read for the exchange, but not asked for: not recorded.
                    if options
                        .outputs
                        .as_ref()
                        .is_some_and(|o| !o.contains(&column))
                    {
                        continue;
                    }
                    columns.push(column);
                    column_sources.push(Column {
                        slave: s,
                        ty: t,
                        pos,
                        conversion: Conversion::Identity,
                    });
                }
            }
        }

        for c in &system.connections {
            let label = format!("{}: connection {} -> {}", c.at, show(&c.from), show(&c.to));
            match (&c.from.element, &c.to.element) {
                (Some(a), Some(b)) => {
                    let (sa, sb) = (index[a.as_str()], index[b.as_str()]);
                    let (va, vb) = (
                        variable(&slaves[sa], &c.from.connector, &label)?,
                        variable(&slaves[sb], &c.to.connector, &label)?,
                    );
                    let (out, inp) = (
                        &slaves[sa].description.variables[va],
                        &slaves[sb].description.variables[vb],
                    );
                    let parameter_link =
                        out.causality == "calculatedParameter" && inp.causality == "parameter";
                    if !parameter_link {
                        if out.causality != "output" {
                            bail!(
                                "{label}: {}.{} is {}, not an output",
                                a,
                                out.name,
                                out.causality
                            );
                        }
                        if inp.causality != "input" {
                            bail!(
                                "{label}: {}.{} is {}, not an input",
                                b,
                                inp.name,
                                inp.causality
                            );
                        }
                    }
                    let ty = same_type(out, inp, &label)?;
                    let conversion = conversion(
                        system,
                        &slaves,
                        (sa, out, &c.from),
                        (sb, inp, &c.to),
                        c.transformation.as_ref(),
                        c.suppress_unit_conversion,
                        &label,
                    )?;
                    if parameter_link {
                        warnings.push(format!(
                            "{label}: calculated parameter to parameter connections are applied once, with the start value of {a}.{}",
                            out.name
                        ));
                        continue;
                    }
                    let &(_, pos) = out_pos.get(&(sa, va)).ok_or_else(|| {
                        anyhow!(
                            "{label}: {a}.{} is not a value the exchange can carry",
                            out.name
                        )
                    })?;
                    add_input(
                        &mut ports,
                        &mut in_pos,
                        sb,
                        vb,
                        inp,
                        ty,
                        Source {
                            slave: sa,
                            pos,
                            conversion,
                        },
                        &label,
                    )?;
                }
                (None, Some(b)) => {
                    // A system connector into a component: a parameter or a constant input.
                    let sb = index[b.as_str()];
                    let vb = variable(&slaves[sb], &c.to.connector, &label)?;
                    let inp = slaves[sb].description.variables[vb].clone();
                    let Some(value) = system_value(&c.from.connector) else {
                        warnings.push(format!(
                            "{label}: the system connector {} has no value; {b}.{} keeps its start value",
                            c.from.connector, inp.name
                        ));
                        continue;
                    };
                    let mut routed = value.clone();
                    routed.target = c.to.clone();
                    let connector_unit = system_connector_unit(system, &c.from.connector);
                    if routed.unit.is_none() {
                        routed.unit = connector_unit;
                    }
                    let scalar = start_value(system, &slaves[sb], &inp, &routed)?;
                    let scalar = match (&scalar, &c.transformation) {
                        (Scalar::Real(x), Some(Transformation::Linear { factor, offset })) => {
                            Scalar::Real(factor * x + offset)
                        }
                        _ => scalar,
                    };
                    start_values.push((sb, vb, scalar, format!("{} via {}", value.at, c.at)));
                }
                (Some(a), None) => {
                    // A component output to a system output: recorded under the system's name.
                    let sa = index[a.as_str()];
                    let va = variable(&slaves[sa], &c.from.connector, &label)?;
                    let Some(&(ty, pos)) = out_pos.get(&(sa, va)) else {
                        bail!("{label}: {a}.{} is not an output", c.from.connector);
                    };
                    let unit_from = unit_of(
                        &slaves[sa].description.variables[va],
                        system
                            .component(a)
                            .and_then(|k| connector_unit(&k.connectors, &c.from.connector)),
                    );
                    let unit_to = system_connector_unit(system, &c.to.connector);
                    let mut factor_offset = if c.suppress_unit_conversion {
                        (1.0, 0.0)
                    } else {
                        unit_conversion(
                            system,
                            &[&slaves[sa]],
                            unit_from.as_deref(),
                            unit_to.as_deref(),
                            &label,
                        )?
                    };
                    if let Some(Transformation::Linear { factor, offset }) = &c.transformation {
                        factor_offset =
                            (factor * factor_offset.0, factor * factor_offset.1 + offset);
                    }
                    columns.push(c.to.connector.clone());
                    column_sources.push(Column {
                        slave: sa,
                        ty,
                        pos,
                        conversion: if factor_offset == (1.0, 0.0) {
                            Conversion::Identity
                        } else {
                            Conversion::Linear(factor_offset.0, factor_offset.1)
                        },
                    });
                }
                (None, None) => {
                    warnings.push(format!("{label}: connections between two system connectors carry nothing in a top-level system; ignored"));
                }
            }
        }

        // Start values the system's parameter bindings give components.
        for p in &system.parameters {
            let (slave, name) = match &p.target.element {
                Some(e) if index.contains_key(e.as_str()) => {
                    (index[e.as_str()], p.target.connector.as_str())
                }
                Some(_) | None => {
                    let whole = match &p.target.element {
                        Some(e) => format!("{e}.{}", p.target.connector),
                        None => p.target.connector.clone(),
                    };
                    if system.connectors.iter().any(|k| k.name == whole) {
                        continue; // a system connector: routed by its connections above
                    }
                    bail!(
                        "{}: parameter {whole}: there is no component or system connector of that name",
                        p.at
                    );
                }
            };
            let vi = slaves[slave].index(name).ok_or_else(|| {
                anyhow!(
                    "{}: parameter {name}: {} has no variable of that name",
                    p.at,
                    slaves[slave].name
                )
            })?;
            let v = slaves[slave].description.variables[vi].clone();
            if !matches!(v.causality.as_str(), "parameter" | "input") {
                bail!(
                    "{}: parameter {name}: {}.{name} is a{} {}, not a parameter or input",
                    p.at,
                    slaves[slave].name,
                    an(&v.causality),
                    v.causality
                );
            }
            let scalar = start_value(system, &slaves[slave], &v, p)?;
            start_values.push((slave, vi, scalar, p.at.clone()));
        }

        // Inputs nobody feeds keep their start values: say so.
        for (s, slave) in slaves.iter().enumerate() {
            for (vi, v) in slave.description.variables.iter().enumerate() {
                if v.causality == "input"
                    && !in_pos.contains_key(&(s, vi))
                    && !start_values.iter().any(|(a, b, ..)| (*a, *b) == (s, vi))
                {
                    warnings.push(format!(
                        "{}.{} is not connected: it keeps its start value {}",
                        slave.name,
                        v.name,
                        v.start.as_deref().unwrap_or("(none declared)")
                    ));
                }
            }
        }

        let width = columns.len();
        let mut sim = Simulation {
            slaves,
            ports,
            exchange: Vec::new(),
            read_all: Vec::new(),
            init_exchange: Vec::new(),
            options,
            columns,
            column_sources,
            row: vec![0.0; width],
            start_values,
            warnings,
            loops: Vec::new(),
        };
        sim.plan()?;
        Ok(sim)
    }

    /// What column `i` holds.
    pub fn column_type(&self, i: usize) -> crate::results::ColumnType {
        match self.column_sources[i].ty {
            Ty::Real => crate::results::ColumnType::Real,
            Ty::Integer => crate::results::ColumnType::Integer,
            Ty::Boolean => crate::results::ColumnType::Boolean,
        }
    }

    /// The column `instance.variable`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The first FMU with an output column for every one of `names`: its index and the
    /// columns, in the order of `names`.
    pub fn columns_of(&self, names: &[&str]) -> Option<(usize, Vec<usize>)> {
        self.slaves.iter().enumerate().find_map(|(i, s)| {
            let cols: Option<Vec<usize>> = names
                .iter()
                .map(|n| self.column(&format!("{}.{n}", s.name)))
                .collect();
            cols.map(|c| (i, c))
        })
    }

    pub fn slave_index(&self, name: &str) -> Option<usize> {
        self.slaves.iter().position(|s| s.name == name)
    }

    /// Builds the exchanges for the algorithm from the dependency graph.
    fn plan(&mut self) -> Result<()> {
        let (at_steps, at_init) = (self.graph(false), self.graph(true));
        let init_steps = at_init.schedule();
        self.describe_loops(&init_steps, "during initialization");
        self.init_exchange = self.compile(&init_steps);
        let all_outputs = self.all_batches(false);
        let all_inputs = self.all_batches(true);
        self.read_all = self.compile(&all_outputs);
        self.exchange = match self.options.algorithm {
            Algorithm::Jacobi => {
                let mut steps = all_outputs;
                steps.extend(all_inputs);
                self.compile(&steps)
            }
            Algorithm::JacobiFeedthrough => {
                let steps = at_steps.schedule();
                self.describe_loops(&steps, "at each communication point");
                self.compile(&steps)
            }
            Algorithm::GaussSeidel => {
                let mut ops = Vec::new();
                for s in self.gauss_seidel_order() {
                    let writes: Vec<Step> = all_inputs
                        .iter()
                        .filter(|b| matches!(b, Step::Batch { slave, .. } if *slave == s))
                        .cloned()
                        .collect();
                    let reads: Vec<Step> = all_outputs
                        .iter()
                        .filter(|b| matches!(b, Step::Batch { slave, .. } if *slave == s))
                        .cloned()
                        .collect();
                    ops.extend(self.compile(&writes));
                    ops.push(Op::Step(s));
                    ops.extend(self.compile(&reads));
                }
                ops
            }
        };
        Ok(())
    }

    /// One batch per FMU and type of all its outputs (or connected inputs).
    fn all_batches(&self, input: bool) -> Vec<Step> {
        let mut steps = Vec::new();
        for (s, p) in self.ports.iter().enumerate() {
            for t in [Ty::Real, Ty::Integer, Ty::Boolean] {
                let n = if input {
                    p.in_vrs[ty_index(t)].len()
                } else {
                    p.out_vrs[ty_index(t)].len()
                };
                if n > 0 {
                    steps.push(Step::Batch {
                        slave: s,
                        input,
                        ty: t as u8,
                        indices: (0..n).collect(),
                    });
                }
            }
        }
        steps
    }

    /// The variable-level graph: outputs → connected inputs, inputs → outputs that depend
    /// on them (at initialization: the initial unknowns' dependencies).
    fn graph(&self, initialization: bool) -> Graph {
        let mut nodes = Vec::new();
        for (s, p) in self.ports.iter().enumerate() {
            for t in 0..3 {
                for i in 0..p.out_vrs[t].len() {
                    nodes.push(Node {
                        slave: s,
                        input: false,
                        ty: t as u8,
                        index: i,
                    });
                }
                for i in 0..p.in_vrs[t].len() {
                    nodes.push(Node {
                        slave: s,
                        input: true,
                        ty: t as u8,
                        index: i,
                    });
                }
            }
        }
        let mut g = Graph::new(nodes);
        let at: HashMap<Node, usize> = g.nodes.iter().enumerate().map(|(i, n)| (*n, i)).collect();
        for (s, p) in self.ports.iter().enumerate() {
            let md = &self.slaves[s].description;
            let position = |name: &str| md.variables.iter().position(|v| v.name == name);
            // Which of this FMU's connected inputs each output depends on.
            let input_nodes: Vec<(usize, Node)> = (0..3)
                .flat_map(|t| (0..p.in_vrs[t].len()).map(move |i| (t, i)))
                .filter_map(|(t, i)| {
                    position(&p.in_names[t][i]).map(|vi| {
                        (
                            vi,
                            Node {
                                slave: s,
                                input: true,
                                ty: t as u8,
                                index: i,
                            },
                        )
                    })
                })
                .collect();
            for t in 0..3 {
                for (i, name) in p.out_names[t].iter().enumerate() {
                    let out = Node {
                        slave: s,
                        input: false,
                        ty: t as u8,
                        index: i,
                    };
                    let Some(vi) = position(name) else { continue };
                    let list = if initialization {
                        &md.initial_unknowns
                    } else {
                        &md.outputs
                    };
                    let deps = list
                        .iter()
                        .find(|u| u.index == vi)
                        .or_else(|| md.outputs.iter().find(|u| u.index == vi))
                        .map(|u| u.dependencies.clone())
                        .unwrap_or(None);
                    for (input_var, node) in &input_nodes {
                        if deps.as_ref().is_none_or(|d| d.contains(input_var)) {
                            g.edge(at[node], at[&out]);
                        }
                    }
                }
                for (i, source) in p.in_sources[t].iter().enumerate() {
                    let from = Node {
                        slave: source.slave,
                        input: false,
                        ty: t as u8,
                        index: source.pos,
                    };
                    g.edge(
                        at[&from],
                        at[&Node {
                            slave: s,
                            input: true,
                            ty: t as u8,
                            index: i,
                        }],
                    );
                }
            }
        }
        g
    }

    /// Gauss-Seidel's order of the FMUs: topological order of the connections; inside a
    /// cycle, FMUs with direct feed-through first, then the rest, each in system order.
    fn gauss_seidel_order(&self) -> Vec<usize> {
        let n = self.slaves.len();
        let feeds = |a: usize, b: usize| {
            self.ports[b]
                .in_sources
                .iter()
                .flatten()
                .any(|s| s.slave == a)
        };
        let feedthrough = |s: usize| {
            self.slaves[s]
                .description
                .outputs
                .iter()
                .any(|u| match &u.dependencies {
                    None => true,
                    Some(d) => !d.is_empty(),
                })
                && self.ports[s].in_vrs.iter().any(|v| !v.is_empty())
        };
        let mut order = Vec::new();
        let mut pending: Vec<usize> = (0..n).collect();
        while !pending.is_empty() {
            // Ready: fed by nothing still pending (but itself).
            let ready: Vec<usize> = pending
                .iter()
                .copied()
                .filter(|&b| !pending.iter().any(|&a| a != b && feeds(a, b)))
                .collect();
            let pick = if let Some(&r) = ready.first() {
                r
            } else {
                // A cycle: take a feed-through FMU first (it reacts to what it is fed at
                // once, so the FMUs it feeds step with its newest outputs).
                pending
                    .iter()
                    .copied()
                    .find(|&s| feedthrough(s))
                    .unwrap_or(pending[0])
            };
            order.push(pick);
            pending.retain(|&s| s != pick);
        }
        order
    }

    fn describe_loops(&mut self, steps: &[Step], when: &str) {
        for s in steps {
            if let Step::Loop { nodes, .. } = s {
                let names: Vec<String> = nodes.iter().map(|n| self.node_name(n)).collect();
                let text = format!(
                    "algebraic loop {when}: {}; solved by fixed-point iteration (relative tolerance {:e}, at most {} iterations)",
                    names.join(", "),
                    self.options.loop_tolerance,
                    self.options.loop_iterations
                );
                if !self.loops.contains(&text) {
                    self.loops.push(text);
                }
            }
        }
    }

    fn node_name(&self, n: &Node) -> String {
        let p = &self.ports[n.slave];
        let t = n.ty as usize;
        let name = if n.input {
            &p.in_names[t][n.index]
        } else {
            &p.out_names[t][n.index]
        };
        format!("{}.{name}", self.slaves[n.slave].name)
    }

    fn compile(&self, steps: &[Step]) -> Vec<Op> {
        steps
            .iter()
            .map(|s| match s {
                Step::Batch {
                    slave,
                    input,
                    ty,
                    indices,
                } => {
                    let t = *ty as usize;
                    let p = &self.ports[*slave];
                    let vrs: Vec<u32> = indices
                        .iter()
                        .map(|&i| {
                            if *input {
                                p.in_vrs[t][i]
                            } else {
                                p.out_vrs[t][i]
                            }
                        })
                        .collect();
                    let contiguous = (!indices.is_empty()
                        && indices.windows(2).all(|w| w[1] == w[0] + 1))
                    .then(|| indices[0]);
                    Op::Batch(Batch {
                        slave: *slave,
                        input: *input,
                        ty: [Ty::Real, Ty::Integer, Ty::Boolean][t],
                        vrs,
                        positions: indices.clone(),
                        contiguous,
                        reals: vec![0.0; indices.len()],
                        ints: vec![0; indices.len()],
                    })
                }
                Step::Loop { body, nodes } => {
                    let watch: Vec<(usize, Ty, usize)> = nodes
                        .iter()
                        .filter(|n| !n.input)
                        .map(|n| {
                            (
                                n.slave,
                                [Ty::Real, Ty::Integer, Ty::Boolean][n.ty as usize],
                                n.index,
                            )
                        })
                        .collect();
                    let names: Vec<String> = nodes.iter().map(|n| self.node_name(n)).collect();
                    Op::Loop {
                        body: self.compile(body),
                        previous: vec![0.0; watch.len()],
                        watch,
                        label: names.join(", "),
                    }
                }
            })
            .collect()
    }

    /// Sets up every FMU, applies the system's and then `values`' start values
    /// (`instance.variable` = text; `*.variable` for every FMU that has it), exchanges
    /// the connected values in Initialization Mode, and ends initialization.
    pub fn initialize(
        &mut self,
        start: f64,
        stop: Option<f64>,
        values: &[(String, String, String)],
    ) -> Result<()> {
        for s in &mut self.slaves {
            s.setup(start, stop)?;
            s.enter_initialization()?;
        }
        for (slave, vi, value, at) in self.start_values.clone() {
            let v = self.slaves[slave].description.variables[vi].clone();
            set_scalar(&mut self.slaves[slave], &v, &value).map_err(|e| anyhow!("{at}: {e:#}"))?;
        }
        for (instance, variable, text) in values {
            self.set_start_value(instance, variable, text)?;
        }
        let mut ops = std::mem::take(&mut self.init_exchange);
        let run = run_ops(
            &mut ops,
            &mut self.slaves,
            &mut self.ports,
            &self.options,
            0.0,
            0.0,
        );
        self.init_exchange = ops;
        run.map_err(|e| anyhow!("during initialization: {e:#}"))?;
        for s in &mut self.slaves {
            s.exit_initialization()?;
        }
        Ok(())
    }

    /// `instance.variable = text` (instance `*`: every FMU that has the variable).
    pub fn set_start_value(&mut self, instance: &str, variable: &str, text: &str) -> Result<()> {
        let label = format!("{instance}.{variable}");
        let targets: Vec<usize> = if instance == "*" {
            let t: Vec<usize> = (0..self.slaves.len())
                .filter(|&i| self.slaves[i].variable(variable).is_some())
                .collect();
            if t.is_empty() {
                bail!("{label}: no component has a variable {variable}");
            }
            t
        } else {
            vec![
                self.slave_index(instance)
                    .ok_or_else(|| anyhow!("{label}: there is no component named {instance}"))?,
            ]
        };
        for s in targets {
            let slave = &mut self.slaves[s];
            let v = slave
                .variable(variable)
                .ok_or_else(|| anyhow!("{label}: {instance} has no variable {variable}"))?
                .clone();
            let settable = (v.causality == "parameter" && v.variability != "constant")
                || v.causality == "input";
            if !settable {
                bail!(
                    "{label}: cannot be set, it is a{} {} {} (only parameters and inputs can)",
                    an(&v.variability),
                    v.variability,
                    v.causality
                );
            }
            slave
                .set_text(&v, text)
                .map_err(|e| anyhow!("{label}: {e:#}"))?;
        }
        Ok(())
    }

    /// Reads every output once (after initialization, before the first step).
    pub fn start(&mut self) -> Result<()> {
        let ops = if self.options.algorithm == Algorithm::GaussSeidel {
            &mut self.read_all
        } else {
            &mut self.exchange
        };
        run_ops(
            ops,
            &mut self.slaves,
            &mut self.ports,
            &self.options,
            0.0,
            0.0,
        )
    }

    /// From t to t + h: the FMUs step and the values are exchanged, as the algorithm
    /// says; afterwards every cached output is the one at t + h.
    pub fn advance(&mut self, t: f64, h: f64) -> Result<()> {
        if self.options.algorithm != Algorithm::GaussSeidel {
            for s in &mut self.slaves {
                s.do_step(t, h)?;
            }
        }
        run_ops(
            &mut self.exchange,
            &mut self.slaves,
            &mut self.ports,
            &self.options,
            t,
            h,
        )
    }

    /// The recorded values at the current communication point (from the caches).
    pub fn row(&mut self) -> &[f64] {
        for (slot, c) in self.row.iter_mut().zip(&self.column_sources) {
            let p = &self.ports[c.slave];
            *slot = match c.ty {
                Ty::Real => c.conversion.real(p.real_out[c.pos]),
                Ty::Integer => f64::from(p.int_out[0][c.pos]),
                Ty::Boolean => f64::from(p.int_out[1][c.pos]),
            };
        }
        &self.row
    }

    pub fn terminate(&mut self) -> Result<()> {
        for s in &mut self.slaves {
            s.terminate()?;
        }
        Ok(())
    }

    /// Back to before initialization (fmi2Reset on every FMU, the exchanged values
    /// forgotten), for another run with other start values: [`Simulation::initialize`]
    /// then starts it as a new simulation would.
    pub fn reset(&mut self) -> Result<()> {
        for s in &mut self.slaves {
            s.reset()?;
        }
        for p in &mut self.ports {
            p.forget();
        }
        self.row.iter_mut().for_each(|v| *v = 0.0);
        Ok(())
    }

    /// Parameters of the same name on several FMUs whose values differ (e.g. the mass on
    /// the plant and on the controller after `--set plant.m=…`): `(name, [(instance,
    /// value)])`. Read from the FMUs after initialization.
    pub fn disagreements(&mut self, names: &[String]) -> Result<Vec<Disagreement>> {
        let mut out = Vec::new();
        for name in names {
            let mut values = Vec::new();
            for s in &mut self.slaves {
                let Some(v) = s
                    .variable(name)
                    .filter(|v| v.causality == "parameter" && v.ty == VarType::Real)
                    .cloned()
                else {
                    continue;
                };
                let mut x = [0.0];
                s.get_real(&[v.value_reference], &mut x)?;
                values.push((s.name.clone(), x[0]));
            }
            if values.len() > 1
                && values
                    .iter()
                    .any(|(_, x)| x.to_bits() != values[0].1.to_bits())
            {
                out.push((name.clone(), values));
            }
        }
        Ok(out)
    }
}

/// A parameter name and the different values FMUs give it: (instance, value).
pub type Disagreement = (String, Vec<(String, f64)>);

fn show(e: &End) -> String {
    match &e.element {
        Some(a) => format!("{a}.{}", e.connector),
        None => e.connector.clone(),
    }
}

fn an(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "n"
    } else {
        ""
    }
}

fn variable(slave: &Slave, name: &str, label: &str) -> Result<usize> {
    slave
        .index(name)
        .ok_or_else(|| anyhow!("{label}: {} has no variable \"{name}\"", slave.name))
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
            if out.ty == VarType::String {
                " (String connections are not supported)"
            } else {
                ""
            }
        ),
    }
}

#[allow(clippy::too_many_arguments)]
fn add_input(
    ports: &mut [Ports],
    in_pos: &mut HashMap<(usize, usize), (Ty, usize)>,
    slave: usize,
    vi: usize,
    v: &ScalarVariable,
    ty: Ty,
    source: Source,
    label: &str,
) -> Result<()> {
    if in_pos.contains_key(&(slave, vi)) {
        bail!(
            "{label}: {} is already connected; an input takes one connection",
            v.name
        );
    }
    let p = &mut ports[slave];
    let t = ty_index(ty);
    in_pos.insert((slave, vi), (ty, p.in_vrs[t].len()));
    p.in_vrs[t].push(v.value_reference);
    p.in_names[t].push(v.name.clone());
    p.in_sources[t].push(source);
    Ok(())
}

fn connector_unit(connectors: &[ssp::Connector], name: &str) -> Option<String> {
    connectors
        .iter()
        .find(|k| k.name == name)
        .and_then(|k| match &k.ty {
            Some(ConnectorType::Real { unit }) => unit.clone(),
            _ => None,
        })
}

fn system_connector_unit(system: &System, name: &str) -> Option<String> {
    connector_unit(&system.connectors, name)
}

/// A variable's unit: the SSD connector's if it gives one, else the FMU's.
fn unit_of(v: &ScalarVariable, connector: Option<String>) -> Option<String> {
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
fn unit_conversion(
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
fn conversion(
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
        (VarType::Integer | VarType::Enumeration, Some(Transformation::Integer(t))) => {
            Ok(Conversion::Table(t.clone()))
        }
        (VarType::Enumeration, Some(Transformation::Enumeration(t))) => {
            let value = |v: &ScalarVariable, name: &str| -> Result<i32> {
                v.items
                    .iter()
                    .find(|(n, _)| n == name)
                    .map(|(_, x)| *x)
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
                .map(|(a, b)| (i32::from(*a), i32::from(*b)))
                .collect(),
        )),
        (ty, Some(other)) => bail!("{label}: {other:?} does not apply to {} values", ty.name()),
    }
}

/// The value a parameter binding gives variable `v` of `slave`: converted from the set's
/// unit to the variable's, then transformed.
fn start_value(
    system: &System,
    slave: &Slave,
    v: &ScalarVariable,
    p: &ParameterValue,
) -> Result<Scalar> {
    let label = format!("{}: parameter {}", p.at, show(&p.target));
    let map_int = |x: i32| match &p.transformation {
        Some(Transformation::Integer(t)) => t
            .iter()
            .find(|(a, _)| *a == x)
            .map(|(_, b)| *b)
            .unwrap_or(x),
        _ => x,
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
        (Value::Integer(x), VarType::Integer | VarType::Enumeration) => {
            Scalar::Integer(map_int(*x))
        }
        (Value::Real(x), VarType::Integer) if x.fract() == 0.0 => {
            Scalar::Integer(map_int(*x as i32))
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
                .map(|(_, x)| *x)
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
        (value, ty) => bail!(
            "{label}: a {value:?} cannot be given to {}, a {} variable",
            v.name,
            ty.name()
        ),
    })
}

fn set_scalar(slave: &mut Slave, v: &ScalarVariable, value: &Scalar) -> Result<()> {
    let vr = [v.value_reference];
    match value {
        Scalar::Real(x) => slave.set_real(&vr, &[*x]),
        Scalar::Integer(x) => slave.set_integer(&vr, &[*x]),
        Scalar::Boolean(x) => slave.set_boolean(&vr, &[i32::from(*x)]),
        Scalar::String(x) => slave.set_string(&vr, &[x.as_str()]),
    }
}

/// Runs the operations of an exchange. `t`, `h`: the step a Gauss-Seidel round takes.
fn run_ops(
    ops: &mut [Op],
    slaves: &mut [Slave],
    ports: &mut [Ports],
    options: &Options,
    t: f64,
    h: f64,
) -> Result<()> {
    for op in ops.iter_mut() {
        match op {
            Op::Batch(b) => run_batch(b, slaves, ports)?,
            Op::Step(s) => slaves[*s].do_step(t, h)?,
            Op::Loop {
                body,
                watch,
                previous,
                label,
            } => {
                let value = |ports: &[Ports], (s, ty, pos): (usize, Ty, usize)| match ty {
                    Ty::Real => ports[s].real_out[pos],
                    Ty::Integer => f64::from(ports[s].int_out[0][pos]),
                    Ty::Boolean => f64::from(ports[s].int_out[1][pos]),
                };
                for (p, w) in previous.iter_mut().zip(watch.iter()) {
                    *p = value(ports, *w);
                }
                let mut converged = false;
                for _ in 0..options.loop_iterations {
                    run_ops(body, slaves, ports, options, t, h)?;
                    let mut settled = true;
                    for (p, w) in previous.iter_mut().zip(watch.iter()) {
                        let x = value(ports, *w);
                        if (x - *p).abs() > options.loop_tolerance * (1.0 + x.abs())
                            || !x.is_finite()
                        {
                            settled = false;
                        }
                        *p = x;
                    }
                    if settled {
                        converged = true;
                        break;
                    }
                }
                if !converged {
                    bail!(
                        "the algebraic loop {label} did not converge in {} fixed-point iterations (relative tolerance {:e}); \
                         its gains may make it unstable, or --loop-iterations may be too small",
                        options.loop_iterations,
                        options.loop_tolerance
                    );
                }
            }
        }
    }
    Ok(())
}

#[inline]
fn run_batch(b: &mut Batch, slaves: &mut [Slave], ports: &mut [Ports]) -> Result<()> {
    let slave = &mut slaves[b.slave];
    if b.input {
        let t = ty_index(b.ty);
        // Gather from the caches through each connection's conversion.
        for (k, &i) in b.positions.iter().enumerate() {
            let Source {
                slave,
                pos,
                conversion,
            } = &ports[b.slave].in_sources[t][i];
            match b.ty {
                Ty::Real => b.reals[k] = conversion.real(ports[*slave].real_out[*pos]),
                _ => b.ints[k] = conversion.integer(ports[*slave].int_out[t - 1][*pos]),
            }
        }
        match b.ty {
            Ty::Real => slave.set_real(&b.vrs, &b.reals),
            Ty::Integer => slave.set_integer(&b.vrs, &b.ints),
            Ty::Boolean => slave.set_boolean(&b.vrs, &b.ints),
        }
    } else {
        let p = &mut ports[b.slave];
        match (b.ty, b.contiguous) {
            (Ty::Real, Some(start)) => {
                slave.get_real(&b.vrs, &mut p.real_out[start..start + b.vrs.len()])
            }
            (Ty::Real, None) => {
                slave.get_real(&b.vrs, &mut b.reals)?;
                for (k, &i) in b.positions.iter().enumerate() {
                    p.real_out[i] = b.reals[k];
                }
                Ok(())
            }
            (ty, _) => {
                let t = ty_index(ty) - 1;
                if ty == Ty::Integer {
                    slave.get_integer(&b.vrs, &mut b.ints)?;
                } else {
                    slave.get_boolean(&b.vrs, &mut b.ints)?;
                }
                for (k, &i) in b.positions.iter().enumerate() {
                    p.int_out[t][i] = b.ints[k];
                }
                Ok(())
            }
        }
    }
}
