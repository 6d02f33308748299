//! The co-simulation: the FMUs of a system, the values that flow between them, and the
//! three ways of stepping them ([`Algorithm`]).
//!
//! Every output of interest (connected or recorded) is read into a per-FMU cache by the
//! exchange; inputs are set from those caches through each connection's conversion (unit
//! conversion, then the SSP transformation). Recording reads the caches, so no value is
//! fetched twice. The order of the gets and sets is the variable-level schedule of
//! [`crate::schedule`]. What is connected to what comes resolved from
//! [`crate::wiring`].

use std::collections::HashMap;

use anyhow::{Result, anyhow, bail};
use model_description::read::VarType;
use model_description::{Causality, Variability};

use crate::access::Ty;
use crate::ports::{Batch, Conversion, Key, Ports};
use crate::schedule::{Graph, Node, Step};
use crate::slave::{Scalar, Slave, Unpacked};
use crate::ssp::System;
use crate::wiring::{self, Declared, StartValue, Wiring, an, structural};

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
    pub solver: crate::integrator::Solver,
    /// Record every variable (parameters, locals, inputs too), not only the outputs.
    pub all_variables: bool,
    /// Name columns by variable alone, not `instance.variable` (a single FMU's run, as
    /// fmusim names them).
    pub bare_columns: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            algorithm: Algorithm::JacobiFeedthrough,
            loop_tolerance: 1e-10,
            loop_iterations: 100,
            outputs: None,
            solver: crate::integrator::Solver::default(),
            all_variables: false,
            bare_columns: false,
        }
    }
}

enum Op {
    Batch(Batch),
    Loop {
        body: Vec<Op>,
        /// The loop's outputs: (slave, type, cache position), and their last values.
        watch: Vec<(usize, Ty, usize)>,
        previous: Vec<Key>,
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
    kind: crate::results::ColumnType,
    /// Text columns: the value last recorded, and its number in the text table.
    last: Option<(Vec<u8>, u64)>,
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

    /// Each FMU's declared variables, under its instance name (what the wiring is
    /// resolved against, before any instance exists).
    pub fn declared(&self) -> Vec<Declared<'_>> {
        self.fmus
            .iter()
            .map(|u| Declared::new(u.name(), u.description()))
            .collect()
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
    /// Start values from the system (system connectors' values, parameter bindings).
    start_values: Vec<StartValue>,
    /// The text of the recorded String and Binary values, numbered as the rows hold
    /// them (shared with the result writer).
    pub texts: crate::results::Texts,
    /// What the user should hear about the system (unconnected inputs, loops, …).
    pub warnings: Vec<String>,
    /// Algebraic loops found, described.
    pub loops: Vec<String>,
    /// The FMU that asked to end the simulation, and when (the run ends after that step).
    pub ended: Option<(String, f64)>,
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
    /// once, shared by every simulation made from it). The wiring is resolved from the
    /// FMUs' declared variables first, so a system wired wrong is refused before any
    /// FMU is instantiated.
    pub fn from_library(system: &System, library: &Library, options: Options) -> Result<Self> {
        let fmus = library.declared();
        let wiring = wiring::resolve(system, &fmus, &options)?;
        let ports = wiring.ports(&fmus);
        let slaves = library
            .fmus
            .iter()
            .map(|u| u.instantiate(options.solver))
            .collect::<Result<Vec<_>>>()?;
        Self::wired(slaves, ports, wiring, options)
    }

    /// The simulation of `slaves` wired as `wiring` says (`ports` its exchange), with the
    /// exchange planned.
    fn wired(
        slaves: Vec<Slave>,
        ports: Vec<Ports>,
        wiring: Wiring,
        options: Options,
    ) -> Result<Self> {
        let Wiring {
            columns: recorded,
            start_values,
            warnings,
            ..
        } = wiring;
        let columns: Vec<String> = recorded.iter().map(|c| c.name.clone()).collect();
        let column_sources = recorded
            .into_iter()
            .map(|c| Column {
                slave: c.slave,
                ty: c.ty,
                pos: c.pos,
                conversion: c.conversion,
                kind: c.kind,
                last: None,
            })
            .collect();
        let width = columns.len();
        let mut sim = Simulation {
            texts: crate::results::Texts::default(),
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
            ended: None,
        };
        sim.plan()?;
        Ok(sim)
    }

    /// What column `i` holds.
    pub fn column_type(&self, i: usize) -> crate::results::ColumnType {
        self.column_sources[i].kind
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
            for t in Ty::ALL {
                let n = if input {
                    p.in_vars[ty_index(t)].len()
                } else {
                    p.out_vars[ty_index(t)].len()
                };
                if n > 0 {
                    steps.push(Step::Batch {
                        slave: s,
                        input,
                        ty: t,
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
            for t in 0..Ty::ALL.len() {
                for i in 0..p.out_vars[t].len() {
                    nodes.push(Node {
                        slave: s,
                        input: false,
                        ty: Ty::ALL[t],
                        index: i,
                    });
                }
                for i in 0..p.in_vars[t].len() {
                    nodes.push(Node {
                        slave: s,
                        input: true,
                        ty: Ty::ALL[t],
                        index: i,
                    });
                }
            }
        }
        let mut g = Graph::new(nodes);
        let at: HashMap<Node, usize> = g.nodes.iter().enumerate().map(|(i, n)| (*n, i)).collect();
        for (s, p) in self.ports.iter().enumerate() {
            let md = &self.slaves[s].description;
            // Which of this FMU's connected inputs each output depends on.
            let input_nodes: Vec<(usize, Node)> = (0..Ty::ALL.len())
                .flat_map(|t| (0..p.in_vars[t].len()).map(move |i| (t, i)))
                .map(|(t, i)| {
                    (
                        p.in_vars[t][i],
                        Node {
                            slave: s,
                            input: true,
                            ty: Ty::ALL[t],
                            index: i,
                        },
                    )
                })
                .collect();
            for t in 0..Ty::ALL.len() {
                for i in 0..p.out_vars[t].len() {
                    let out = Node {
                        slave: s,
                        input: false,
                        ty: Ty::ALL[t],
                        index: i,
                    };
                    let vi = p.out_vars[t][i];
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
                        ty: Ty::ALL[t],
                        index: source.pos,
                    };
                    g.edge(
                        at[&from],
                        at[&Node {
                            slave: s,
                            input: true,
                            ty: Ty::ALL[t],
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
                && self.ports[s].in_vars.iter().any(|v| !v.is_empty())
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
                    let vars: Vec<usize> = indices
                        .iter()
                        .map(|&i| {
                            if *input {
                                p.in_vars[t][i]
                            } else {
                                p.out_vars[t][i]
                            }
                        })
                        .collect();
                    Op::Batch(
                        Batch::new(
                            &self.slaves[*slave],
                            *input,
                            Ty::ALL[t],
                            &vars,
                            indices.clone(),
                        )
                        .of(*slave),
                    )
                }
                Step::Loop { body, nodes } => {
                    let watch: Vec<(usize, Ty, usize)> = nodes
                        .iter()
                        .filter(|n| !n.input)
                        .map(|n| (n.slave, n.ty, n.index))
                        .collect();
                    let names: Vec<String> = nodes.iter().map(|n| self.node_name(n)).collect();
                    Op::Loop {
                        body: self.compile(body),
                        previous: vec![Key::Real(0.0); watch.len()],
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
        for v in &self.start_values {
            self.slaves[v.slave]
                .set_value(v.variable, &v.value)
                .map_err(|e| anyhow!("{}: {e:#}", v.source))?;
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
            (0.0, 0.0),
            &mut self.ended,
        );
        self.init_exchange = ops;
        run.map_err(|e| anyhow!("during initialization: {e:#}"))?;
        for s in &mut self.slaves {
            s.exit_initialization()?;
        }
        Ok(())
    }

    /// `instance.variable = text` (instance `*`: every FMU that has the variable). A whole
    /// array (FMI 3.0) takes its elements' values in row-major order, separated by white
    /// space (`--set 'm.u=1 2 3'`); an element is set by its own name (`m.u[2]=5`).
    pub fn set_start_value(&mut self, instance: &str, variable: &str, text: &str) -> Result<()> {
        let label = if instance.is_empty() {
            variable.to_string()
        } else {
            format!("{instance}.{variable}")
        };
        let has = |s: &Slave| {
            s.variable(variable).is_some() || !s.description.elements_of(variable).is_empty()
        };
        let targets: Vec<usize> = if instance == "*" {
            let t: Vec<usize> = (0..self.slaves.len())
                .filter(|&i| has(&self.slaves[i]))
                .collect();
            if t.is_empty() {
                bail!("{label}: no component has a variable {variable}");
            }
            t
        } else if instance.is_empty() && self.slaves.len() == 1 {
            vec![0]
        } else {
            vec![
                self.slave_index(instance)
                    .ok_or_else(|| anyhow!("{label}: there is no component named {instance}"))?,
            ]
        };
        for s in targets {
            let slave = &mut self.slaves[s];
            let (positions, texts): (Vec<usize>, Vec<&str>) = match slave.index(variable) {
                Some(i) => (vec![i], vec![text]),
                None => {
                    let elements = slave.description.elements_of(variable);
                    if elements.is_empty() {
                        bail!("{label}: {} has no variable {variable}", slave.name);
                    }
                    let v = &slave.description.variables[elements[0]];
                    if matches!(v.ty, VarType::String) {
                        bail!(
                            "{label}: an array of strings is set element by element ({variable}[1]=…)"
                        );
                    }
                    let texts: Vec<&str> = text.split_whitespace().collect();
                    if texts.len() != elements.len() {
                        bail!(
                            "{label}: the array has {} elements, the value gives {} (separate \
                             them by spaces, in row-major order)",
                            elements.len(),
                            texts.len()
                        );
                    }
                    (elements, texts)
                }
            };
            for (i, t) in positions.into_iter().zip(texts) {
                let v = slave.description.variables[i].clone();
                if v.causality == Causality::StructuralParameter {
                    bail!("{label}: {}", structural(&slave.name, &v));
                }
                let settable = (v.causality == Causality::Parameter
                    && v.variability != Variability::Constant)
                    || v.causality == Causality::Input;
                if !settable {
                    bail!(
                        "{label}: cannot be set, it is a{} {} {} (only parameters and inputs can)",
                        an(v.variability.as_str()),
                        v.variability,
                        v.causality
                    );
                }
                slave
                    .set_text(i, t)
                    .map_err(|e| anyhow!("{label}: {e:#}"))?;
            }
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
            (0.0, 0.0),
            &mut self.ended,
        )
    }

    /// From t to t + h: the FMUs step and the values are exchanged, as the algorithm
    /// says; afterwards every cached output is the one at t + h.
    pub fn advance(&mut self, t: f64, h: f64) -> Result<()> {
        if self.options.algorithm != Algorithm::GaussSeidel {
            for s in &mut self.slaves {
                if let Some(te) = s.do_step(t, h)? {
                    self.ended.get_or_insert((s.name.clone(), te));
                }
            }
            // An FMU that ended inside the step did not reach t + h: the caches keep the
            // values at t, the run's last point.
            if self.ended_within(t + h) {
                return Ok(());
            }
        }
        run_ops(
            &mut self.exchange,
            &mut self.slaves,
            &mut self.ports,
            &self.options,
            (t, h),
            &mut self.ended,
        )
    }

    /// Whether an FMU asked to end the simulation before `t` (inside the step to it).
    pub fn ended_within(&self, t: f64) -> bool {
        self.ended
            .as_ref()
            .is_some_and(|(_, te)| *te < t - 1e-9 * t.abs().max(1.0))
    }

    /// The recorded values at the current communication point (from the caches).
    pub fn row(&mut self) -> &[f64] {
        use crate::results::ColumnType;
        for (slot, c) in self.row.iter_mut().zip(self.column_sources.iter_mut()) {
            let p = &self.ports[c.slave];
            *slot = match (c.ty, c.kind) {
                (Ty::Real, _) => c.conversion.real(p.real_out[c.pos]),
                // Exact in the slot's bits; the writers read them back as integers.
                (Ty::Integer, ColumnType::Int64) => f64::from_bits(p.int_out[c.pos] as i64 as u64),
                (Ty::Integer, ColumnType::UInt64) => f64::from_bits(p.int_out[c.pos] as u64),
                (Ty::Integer, _) => p.int_out[c.pos] as f64,
                (Ty::Boolean, _) => f64::from(u8::from(p.bool_out[c.pos])),
                (Ty::String | Ty::Binary, _) => {
                    let bytes: &[u8] = match c.ty {
                        Ty::String => p.str_out[c.pos].as_bytes(),
                        _ => &p.bin_out[c.pos],
                    };
                    let id = match &c.last {
                        Some((last, id)) if last == bytes => *id,
                        _ => {
                            let id = self.texts.add(bytes);
                            c.last = Some((bytes.to_vec(), id));
                            id
                        }
                    };
                    f64::from_bits(id)
                }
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
        for c in &mut self.column_sources {
            c.last = None;
        }
        self.ended = None;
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
                let Some(i) = s.index(name).filter(|&i| {
                    let v = &s.description.variables[i];
                    v.causality == Causality::Parameter && v.ty == VarType::Real
                }) else {
                    continue;
                };
                if let Scalar::Real(x) = s.value(i)? {
                    values.push((s.name.clone(), x));
                }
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

/// Runs the operations of an exchange. `(t, h)`: the step a Gauss-Seidel round takes;
/// an FMU that asks to end the simulation is noted in `ended`.
fn run_ops(
    ops: &mut [Op],
    slaves: &mut [Slave],
    ports: &mut [Ports],
    options: &Options,
    (t, h): (f64, f64),
    ended: &mut Option<(String, f64)>,
) -> Result<()> {
    for op in ops.iter_mut() {
        match op {
            Op::Batch(b) => b.run(slaves, ports)?,
            Op::Step(s) => {
                if let Some(te) = slaves[*s].do_step(t, h)? {
                    ended.get_or_insert((slaves[*s].name.clone(), te));
                }
            }
            Op::Loop {
                body,
                watch,
                previous,
                label,
            } => {
                let key = |ports: &[Ports], (s, ty, pos): (usize, Ty, usize)| ports[s].key(ty, pos);
                for (p, w) in previous.iter_mut().zip(watch.iter()) {
                    *p = key(ports, *w);
                }
                let mut converged = false;
                for _ in 0..options.loop_iterations {
                    run_ops(body, slaves, ports, options, (t, h), ended)?;
                    let mut settled = true;
                    for (p, w) in previous.iter_mut().zip(watch.iter()) {
                        let x = key(ports, *w);
                        settled &= x.settled(*p, options.loop_tolerance);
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
