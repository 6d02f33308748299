//! The co-simulation: slaves, the values that flow between them, and the step loop.

use std::collections::HashMap;

use crate::error::{Error, Result};
use crate::slave::{Slave, VarType};
use crate::ssd::System;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// Components in feed-through order, each seeing this step's outputs of those before.
    GaussSeidel,
    /// All inputs from the outputs at the start of the step (one step of delay).
    Jacobi,
}

impl Algorithm {
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::GaussSeidel => "gauss-seidel",
            Algorithm::Jacobi => "jacobi",
        }
    }
}

/// All connections from one slave to another of one type, as value-reference arrays, so a
/// step moves them with one get and one set call.
struct Transfer {
    from: usize,
    to: usize,
    ty: VarType,
    from_vrs: Vec<u32>,
    to_vrs: Vec<u32>,
    reals: Vec<f64>,
    ints: Vec<i32>,
}

/// One slave's recorded outputs.
struct Recorded {
    slave: usize,
    reals: Vec<u32>,
    ints: Vec<u32>,
    bools: Vec<u32>,
}

pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

pub struct Simulation {
    pub slaves: Vec<Slave>,
    transfers: Vec<Transfer>,
    /// Gauss-Seidel order: slaves without feed-through, then the others in dependency order.
    order: Vec<usize>,
    recorded: Vec<Recorded>,
    /// `instance.variable` of each recorded value, in row order.
    pub columns: Vec<String>,
    row: Vec<f64>,
    scratch_i: Vec<i32>,
}

impl Simulation {
    /// Loads every FMU of `system` and checks every connection.
    pub fn new(system: &System) -> Result<Self> {
        let mut slaves = Vec::new();
        for c in &system.components {
            slaves.push(Slave::load(&c.name, &c.fmu)?);
        }
        let index: HashMap<&str, usize> = slaves
            .iter()
            .enumerate()
            .map(|(i, s)| (s.name.as_str(), i))
            .collect();
        let mut groups: HashMap<(usize, usize, &'static str), Transfer> = HashMap::new();
        for c in &system.connections {
            let label = format!(
                "connection {}.{} -> {}.{}",
                c.from.0, c.from.1, c.to.0, c.to.1
            );
            let (a, b) = (index[c.from.0.as_str()], index[c.to.0.as_str()]);
            let out = slaves[a].variable(&c.from.1).ok_or_else(|| {
                Error::msg(format!(
                    "{label}: {} has no variable \"{}\"",
                    c.from.0, c.from.1
                ))
            })?;
            let inp = slaves[b].variable(&c.to.1).ok_or_else(|| {
                Error::msg(format!(
                    "{label}: {} has no variable \"{}\"",
                    c.to.0, c.to.1
                ))
            })?;
            if out.causality != "output" {
                return Err(Error::msg(format!(
                    "{label}: {}.{} is {}, not an output",
                    c.from.0, c.from.1, out.causality
                )));
            }
            if inp.causality != "input" {
                return Err(Error::msg(format!(
                    "{label}: {}.{} is {}, not an input",
                    c.to.0, c.to.1, inp.causality
                )));
            }
            let same = out.ty == inp.ty
                || matches!(
                    (out.ty, inp.ty),
                    (VarType::Integer, VarType::Enumeration)
                        | (VarType::Enumeration, VarType::Integer)
                );
            if !same || out.ty == VarType::String {
                return Err(Error::msg(format!(
                    "{label}: type mismatch, {} is {} but {} is {}",
                    c.from.1,
                    out.ty.name(),
                    c.to.1,
                    inp.ty.name()
                )));
            }
            let ty = match out.ty {
                VarType::Enumeration => VarType::Integer,
                t => t,
            };
            let t = groups.entry((a, b, ty.name())).or_insert_with(|| Transfer {
                from: a,
                to: b,
                ty,
                from_vrs: vec![],
                to_vrs: vec![],
                reals: vec![],
                ints: vec![],
            });
            t.from_vrs.push(out.vr);
            t.to_vrs.push(inp.vr);
        }
        let mut transfers: Vec<Transfer> = groups.into_values().collect();
        transfers.sort_by_key(|t| (t.to, t.from, t.ty.name()));
        for t in &mut transfers {
            t.reals = vec![0.0; t.from_vrs.len()];
            t.ints = vec![0; t.from_vrs.len()];
        }
        let order = feedthrough_order(&slaves, &transfers)?;

        let mut recorded = Vec::new();
        let mut columns = Vec::new();
        for (i, s) in slaves.iter().enumerate() {
            let mut r = Recorded {
                slave: i,
                reals: vec![],
                ints: vec![],
                bools: vec![],
            };
            let outputs: Vec<_> = s
                .description
                .variables
                .iter()
                .filter(|v| v.causality == "output")
                .collect();
            for ty in [
                VarType::Real,
                VarType::Integer,
                VarType::Enumeration,
                VarType::Boolean,
            ] {
                for v in outputs.iter().filter(|v| v.ty == ty) {
                    columns.push(format!("{}.{}", s.name, v.name));
                    match ty {
                        VarType::Real => r.reals.push(v.vr),
                        VarType::Boolean => r.bools.push(v.vr),
                        _ => r.ints.push(v.vr),
                    }
                }
            }
            recorded.push(r);
        }
        let width = columns.len();
        Ok(Simulation {
            slaves,
            transfers,
            order,
            recorded,
            columns,
            row: vec![0.0; width],
            scratch_i: vec![0; width],
        })
    }

    /// Index of the column `instance.variable`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The first slave with an output column for every one of `names`: its index and the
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

    /// Sets up, applies the start values, initializes every slave.
    pub fn initialize(
        &mut self,
        e: &Experiment,
        values: &[(String, String, String)],
    ) -> Result<()> {
        for s in &mut self.slaves {
            s.setup(e.start, e.stop)?;
            s.enter_initialization()?;
        }
        for (instance, variable, text) in values {
            self.set_start_value(instance, variable, text)?;
        }
        for s in &mut self.slaves {
            s.exit_initialization()?;
        }
        Ok(())
    }

    fn set_start_value(&mut self, instance: &str, variable: &str, text: &str) -> Result<()> {
        let label = format!("{instance}.{variable}");
        let slave = self
            .slaves
            .iter_mut()
            .find(|s| s.name == instance)
            .ok_or_else(|| {
                Error::msg(format!("{label}: there is no component named {instance}"))
            })?;
        let v = slave
            .variable(variable)
            .ok_or_else(|| Error::msg(format!("{label}: {instance} has no variable {variable}")))?
            .clone();
        let settable =
            (v.causality == "parameter" && v.variability != "constant") || v.causality == "input";
        if !settable {
            return Err(Error::msg(format!(
                "{label}: cannot be set, it is a{} {} {} (only parameters and inputs can)",
                if v.variability.starts_with(['a', 'e', 'i', 'o', 'u']) {
                    "n"
                } else {
                    ""
                },
                v.variability,
                v.causality
            )));
        }
        let value = v
            .parse(text)
            .map_err(|why| Error::msg(format!("{label}: {why}")))?;
        slave.set_value(v.vr, &value)
    }

    /// Moves the values of one transfer (source outputs → sink inputs).
    fn apply(&mut self, t: usize) -> Result<()> {
        let Transfer {
            from,
            to,
            ty,
            from_vrs,
            to_vrs,
            reals,
            ints,
        } = &mut self.transfers[t];
        match ty {
            VarType::Real => {
                self.slaves[*from].get_real(from_vrs, reals)?;
                self.slaves[*to].set_real(to_vrs, reals)
            }
            VarType::Boolean => {
                self.slaves[*from].get_boolean(from_vrs, ints)?;
                self.slaves[*to].set_boolean(to_vrs, ints)
            }
            _ => {
                self.slaves[*from].get_integer(from_vrs, ints)?;
                self.slaves[*to].set_integer(to_vrs, ints)
            }
        }
    }

    /// Updates every input from the outputs, as the algorithm orders it.
    pub fn exchange(&mut self, algorithm: Algorithm) -> Result<()> {
        match algorithm {
            Algorithm::GaussSeidel => {
                // Feed-through slaves first, in dependency order, so their outputs are up
                // to date before the others' inputs are taken from them.
                let feedthrough = |i: usize| self.slaves[i].description.feedthrough;
                let sinks: Vec<usize> = self
                    .order
                    .iter()
                    .copied()
                    .filter(|&i| feedthrough(i))
                    .chain(self.order.iter().copied().filter(|&i| !feedthrough(i)))
                    .collect();
                for sink in sinks {
                    for t in 0..self.transfers.len() {
                        if self.transfers[t].to == sink {
                            self.apply(t)?;
                        }
                    }
                }
            }
            Algorithm::Jacobi => {
                // Read everything first, so no input sees a value set in this exchange.
                for t in &mut self.transfers {
                    let Transfer {
                        from,
                        ty,
                        from_vrs,
                        reals,
                        ints,
                        ..
                    } = t;
                    match ty {
                        VarType::Real => self.slaves[*from].get_real(from_vrs, reals)?,
                        VarType::Boolean => self.slaves[*from].get_boolean(from_vrs, ints)?,
                        _ => self.slaves[*from].get_integer(from_vrs, ints)?,
                    }
                }
                for t in &self.transfers {
                    match t.ty {
                        VarType::Real => self.slaves[t.to].set_real(&t.to_vrs, &t.reals)?,
                        VarType::Boolean => self.slaves[t.to].set_boolean(&t.to_vrs, &t.ints)?,
                        _ => self.slaves[t.to].set_integer(&t.to_vrs, &t.ints)?,
                    }
                }
            }
        }
        Ok(())
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        for k in 0..self.order.len() {
            let i = self.order[k];
            self.slaves[i].do_step(t, h)?;
        }
        Ok(())
    }

    /// Reads every recorded output into the row buffer.
    pub fn sample(&mut self) -> Result<&[f64]> {
        let mut col = 0;
        for r in &self.recorded {
            let s = &mut self.slaves[r.slave];
            let n = r.reals.len();
            if n > 0 {
                s.get_real(&r.reals, &mut self.row[col..col + n])?;
            }
            col += n;
            for (vrs, boolean) in [(&r.ints, false), (&r.bools, true)] {
                let n = vrs.len();
                if n == 0 {
                    continue;
                }
                let buf = &mut self.scratch_i[..n];
                if boolean {
                    s.get_boolean(vrs, buf)?;
                } else {
                    s.get_integer(vrs, buf)?;
                }
                for (dst, &v) in self.row[col..col + n].iter_mut().zip(buf.iter()) {
                    *dst = f64::from(v);
                }
                col += n;
            }
        }
        Ok(&self.row)
    }

    pub fn terminate(&mut self) -> Result<()> {
        for s in &mut self.slaves {
            s.terminate()?;
        }
        Ok(())
    }
}

/// Slaves without feed-through first (their outputs are valid before their inputs are
/// set), then the feed-through ones so that each comes after those that feed it.
fn feedthrough_order(slaves: &[Slave], transfers: &[Transfer]) -> Result<Vec<usize>> {
    let mut order: Vec<usize> = (0..slaves.len())
        .filter(|&i| !slaves[i].description.feedthrough)
        .collect();
    let mut pending: Vec<usize> = (0..slaves.len())
        .filter(|&i| slaves[i].description.feedthrough)
        .collect();
    while !pending.is_empty() {
        let ready = pending.iter().position(|&i| {
            transfers
                .iter()
                .filter(|t| t.to == i)
                .all(|t| !pending.contains(&t.from) || t.from == i)
        });
        match ready {
            Some(k) => order.push(pending.remove(k)),
            None => {
                let names: Vec<&str> = pending.iter().map(|&i| slaves[i].name.as_str()).collect();
                return Err(Error::msg(format!(
                    "algebraic loop: {} feed each other directly (all have direct feed-through)",
                    names.join(", ")
                )));
            }
        }
    }
    Ok(order)
}
