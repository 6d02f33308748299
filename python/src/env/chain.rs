//! One vehicle's FMUs in a chain: [Wind] → Quadrotor → [Sensors → Ekf], each input fed by
//! the output of the same name of another component (as `quadfmu-package ssp --feed`
//! wires them), stepped in that order every physics step (Gauss–Seidel: a component takes
//! the outputs its predecessors computed for the end of the step, Wind the plant's from
//! the start of it).

use anyhow::{Context, Result, anyhow};
use cosim::access::{Access, Ty};
use cosim::slave::{Slave, Unpacked};
use model_description::Causality;

/// The components' FMUs, unpacked once per thread.
pub struct Fmus {
    pub unpacked: Vec<Unpacked>,
}

impl Fmus {
    /// `components` are (instance name, FMU path), in stepping order.
    pub fn unpack(components: &[(String, std::path::PathBuf)]) -> Result<Fmus> {
        let unpacked = components
            .iter()
            .map(|(name, path)| {
                Slave::unpack(name, path, &format!("{name} ({})", path.display()), false)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Fmus { unpacked })
    }
}

/// Where an input's value comes from.
#[derive(Clone, Copy)]
struct Link {
    /// Index into the chain's flat output values.
    from: usize,
    /// Index into the component's input values.
    to: usize,
}

struct Component {
    slave: Slave,
    /// Every real input: set at the start (held inputs keep what was set then).
    real_in: Access,
    real_in_names: Vec<String>,
    real_inputs: Vec<f64>,
    /// The real inputs that change: fed by a link or driven by the environment,
    /// set before every step (positions into `real_inputs`).
    moving: Vec<usize>,
    moving_in: Access,
    moving_values: Vec<f64>,
    real_links: Vec<Link>,
    int_in: Access,
    int_links: Vec<Link>,
    int_inputs: Vec<i128>,
    real_out: Access,
    int_out: Access,
    /// This component's outputs in the chain's flat arrays.
    reals: std::ops::Range<usize>,
    ints: std::ops::Range<usize>,
}

/// One vehicle's instances and the values between them.
pub struct Chain {
    components: Vec<Component>,
    /// The outputs read (those some input or the environment uses), one component's
    /// after the other.
    pub reals: Vec<f64>,
    ints: Vec<i128>,
    /// (component, output name) of each entry of `reals`.
    real_names: Vec<(usize, String)>,
}

fn variables_of(slave: &Slave, causality: Causality, ty: Ty) -> Vec<usize> {
    slave
        .description
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == causality && cosim::access::ty_of(v) == Some(ty))
        .map(|(i, _)| i)
        .collect()
}

/// The start values of the variables at `positions` (0 where none is declared).
fn starts<T: std::str::FromStr + Default>(slave: &Slave, positions: &[usize]) -> Vec<T> {
    positions
        .iter()
        .map(|&i| {
            slave.description.variables[i]
                .start
                .as_deref()
                .and_then(|s| s.trim().parse().ok())
                .unwrap_or_default()
        })
        .collect()
}

/// The component whose output `name` feeds component `c`'s input of that name: the
/// nearest before it, else the nearest after it.
fn source(outputs: &[Vec<String>], c: usize, name: &str) -> Option<usize> {
    let has = |k: &usize| outputs[*k].iter().any(|n| n == name);
    (0..c)
        .rev()
        .find(has)
        .or_else(|| (c + 1..outputs.len()).find(has))
}

impl Chain {
    /// Instances of `fmus`, wired by equal names. `driven` are inputs the environment
    /// sets itself, `needed` outputs it reads (component, name).
    pub fn new(fmus: &Fmus, driven: &[(usize, &str)], needed: &[(usize, &str)]) -> Result<Chain> {
        let slaves = fmus
            .unpacked
            .iter()
            .map(|u| u.instantiate(cosim::Solver::Rk4))
            .collect::<Result<Vec<_>>>()?;
        let name = |s: &Slave, i: usize| s.description.variables[i].name.clone();
        let names_of = |ty: Ty, causality: Causality| -> Vec<Vec<String>> {
            slaves
                .iter()
                .map(|s| {
                    variables_of(s, causality, ty)
                        .into_iter()
                        .map(|i| name(s, i))
                        .collect()
                })
                .collect()
        };
        let (real_outputs, int_outputs) = (
            names_of(Ty::Real, Causality::Output),
            names_of(Ty::Integer, Causality::Output),
        );
        // The outputs read: each input's source, and what the environment needs.
        let mut used: Vec<(usize, String)> =
            needed.iter().map(|(c, n)| (*c, n.to_string())).collect();
        for (c, s) in slaves.iter().enumerate() {
            for (ty, outputs) in [(Ty::Real, &real_outputs), (Ty::Integer, &int_outputs)] {
                for i in variables_of(s, Causality::Input, ty) {
                    let n = name(s, i);
                    if driven.contains(&(c, n.as_str())) {
                        continue;
                    }
                    if let Some(k) = source(outputs, c, &n) {
                        used.push((k, n));
                    }
                }
            }
        }
        let mut real_names = Vec::new();
        let mut int_names = Vec::new();
        let mut layout = Vec::new();
        for (c, s) in slaves.iter().enumerate() {
            let keep = |i: &usize| used.contains(&(c, name(s, *i)));
            let ro: Vec<usize> = variables_of(s, Causality::Output, Ty::Real)
                .into_iter()
                .filter(keep)
                .collect();
            let io: Vec<usize> = variables_of(s, Causality::Output, Ty::Integer)
                .into_iter()
                .filter(keep)
                .collect();
            let (r0, i0) = (real_names.len(), int_names.len());
            real_names.extend(ro.iter().map(|&i| (c, name(s, i))));
            int_names.extend(io.iter().map(|&i| (c, name(s, i))));
            layout.push((ro, io, r0..real_names.len(), i0..int_names.len()));
        }
        let flat = |names: &[(usize, String)], outputs: &[Vec<String>], c: usize, n: &str| {
            let k = source(outputs, c, n)?;
            names.iter().position(|(j, m)| *j == k && m == n)
        };
        let mut components = Vec::new();
        for (c, (slave, (ro, io, reals, ints))) in slaves.into_iter().zip(layout).enumerate() {
            let ri = variables_of(&slave, Causality::Input, Ty::Real);
            let ii = variables_of(&slave, Causality::Input, Ty::Integer);
            let real_in_names: Vec<String> = ri.iter().map(|&i| name(&slave, i)).collect();
            let is_driven = |n: &str| driven.contains(&(c, n));
            let real_links: Vec<Link> = real_in_names
                .iter()
                .enumerate()
                .filter(|(_, n)| !is_driven(n))
                .filter_map(|(to, n)| {
                    Some(Link {
                        from: flat(&real_names, &real_outputs, c, n)?,
                        to,
                    })
                })
                .collect();
            let moving: Vec<usize> = (0..ri.len())
                .filter(|&k| is_driven(&real_in_names[k]) || real_links.iter().any(|l| l.to == k))
                .collect();
            let moving_positions: Vec<usize> = moving.iter().map(|&k| ri[k]).collect();
            let int_links = ii
                .iter()
                .enumerate()
                .filter_map(|(to, &i)| {
                    Some(Link {
                        from: flat(&int_names, &int_outputs, c, &name(&slave, i))?,
                        to,
                    })
                })
                .collect();
            let real_inputs = starts(&slave, &ri);
            components.push(Component {
                real_in: slave.access(&ri, Ty::Real),
                moving_in: slave.access(&moving_positions, Ty::Real),
                moving_values: vec![0.0; moving.len()],
                moving,
                int_in: slave.access(&ii, Ty::Integer),
                real_out: slave.access(&ro, Ty::Real),
                int_out: slave.access(&io, Ty::Integer),
                real_in_names,
                real_links,
                int_links,
                reals,
                ints,
                real_inputs,
                int_inputs: starts(&slave, &ii),
                slave,
            });
        }
        Ok(Chain {
            components,
            reals: vec![0.0; real_names.len()],
            ints: vec![0; int_names.len()],
            real_names,
        })
    }

    /// The index in [`Chain::reals`] of output `name` of component `c`.
    pub fn output(&self, c: usize, name: &str) -> Result<usize> {
        self.real_names
            .iter()
            .position(|(k, n)| *k == c && n == name)
            .ok_or_else(|| {
                anyhow!(
                    "{} has no real output {name}",
                    self.components[c].slave.label
                )
            })
    }

    /// The position among component `c`'s real inputs of input `name`.
    pub fn input(&self, c: usize, name: &str) -> Result<usize> {
        self.components[c]
            .real_in_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| {
                anyhow!(
                    "{} has no real input {name}",
                    self.components[c].slave.label
                )
            })
    }

    /// Whether component `c` has a variable `name`.
    pub fn has(&self, c: usize, name: &str) -> bool {
        self.components[c].slave.index(name).is_some()
    }

    /// Whether component `c`'s input `name` is fed by another component's output (so a
    /// value set on it would be overwritten at the first step).
    pub fn is_fed(&self, c: usize, name: &str) -> bool {
        let comp = &self.components[c];
        comp.real_in_names
            .iter()
            .position(|n| n == name)
            .is_some_and(|k| comp.real_links.iter().any(|l| l.to == k))
    }

    /// Sets input `i` of component `c` (an input the environment drives).
    #[inline]
    pub fn set_input(&mut self, c: usize, i: usize, value: f64) {
        self.components[c].real_inputs[i] = value;
    }

    /// The start value of component `c`'s real variable `name`, as its FMU declares it.
    pub fn start(&self, c: usize, name: &str) -> Option<f64> {
        let s = &self.components[c].slave;
        s.variable(name)?.start.as_deref()?.trim().parse().ok()
    }

    /// Back to the start (fmi2Reset), `values` (name, text) set, initialized at `t0`;
    /// the outputs read.
    pub fn restart(&mut self, t0: f64, values: &[Vec<(String, String)>]) -> Result<()> {
        for (c, comp) in self.components.iter_mut().enumerate() {
            let s = &mut comp.slave;
            s.reset()?;
            s.setup(t0, None)?;
            for (name, text) in &values[c] {
                let i = s
                    .index(name)
                    .ok_or_else(|| anyhow!("{} has no variable {name}", s.label))?;
                s.set_text(i, text)
                    .with_context(|| format!("{}: {name} = {text}", s.label))?;
                // An input set so is held: the steps set it again with the others.
                if let Some(k) = comp.real_in_names.iter().position(|n| n == name) {
                    comp.real_inputs[k] = text
                        .trim()
                        .parse()
                        .with_context(|| format!("{}: {name} = {text}", s.label))?;
                }
            }
            s.enter_initialization()?;
        }
        // Inputs during initialization: what the others' start values give; every
        // input once (the held ones keep these values).
        self.read_all()?;
        for comp in &mut self.components {
            Self::gather(comp, &self.reals, &self.ints);
            comp.slave.set_reals(&mut comp.real_in, &comp.real_inputs)?;
            if !comp.int_links.is_empty() {
                comp.slave
                    .set_integers(&mut comp.int_in, &comp.int_inputs)?;
            }
        }
        for comp in &mut self.components {
            comp.slave.exit_initialization()?;
        }
        self.read_all()
    }

    fn read_all(&mut self) -> Result<()> {
        for comp in &mut self.components {
            comp.slave
                .get_reals(&mut comp.real_out, &mut self.reals[comp.reals.clone()])?;
            comp.slave
                .get_integers(&mut comp.int_out, &mut self.ints[comp.ints.clone()])?;
        }
        Ok(())
    }

    #[inline]
    fn gather(comp: &mut Component, reals: &[f64], ints: &[i128]) {
        for l in &comp.real_links {
            comp.real_inputs[l.to] = reals[l.from];
        }
        for l in &comp.int_links {
            comp.int_inputs[l.to] = ints[l.from];
        }
    }

    /// The changing inputs into the FMU before a step.
    #[inline]
    fn feed(comp: &mut Component, reals: &[f64], ints: &[i128]) -> Result<()> {
        Self::gather(comp, reals, ints);
        if !comp.moving.is_empty() {
            for (v, &k) in comp.moving_values.iter_mut().zip(&comp.moving) {
                *v = comp.real_inputs[k];
            }
            comp.slave
                .set_reals(&mut comp.moving_in, &comp.moving_values)?;
        }
        if !comp.int_links.is_empty() {
            comp.slave
                .set_integers(&mut comp.int_in, &comp.int_inputs)?;
        }
        Ok(())
    }

    /// One physics step from `t` over `h`: each component fed, stepped, read, in order.
    #[inline]
    pub fn step(&mut self, t: f64, h: f64) -> Result<()> {
        for comp in &mut self.components {
            Self::feed(comp, &self.reals, &self.ints)?;
            if let Some(at) = comp.slave.do_step(t, h)? {
                return Err(anyhow!(
                    "{} asked to end the simulation at t = {at} s",
                    comp.slave.label
                ));
            }
            comp.slave
                .get_reals(&mut comp.real_out, &mut self.reals[comp.reals.clone()])?;
            if !comp.ints.is_empty() {
                comp.slave
                    .get_integers(&mut comp.int_out, &mut self.ints[comp.ints.clone()])?;
            }
        }
        Ok(())
    }
}
