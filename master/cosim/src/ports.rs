//! The values that flow between FMUs: each FMU's outputs of interest in a cache per kind
//! ([`Ty`]), its connected inputs with where each comes from ([`Source`]), and the
//! compiled batches that read the one and write the other ([`Batch`]).

use anyhow::Result;

use crate::access::{Access, Ty};
use crate::slave::Slave;

/// What happens to a value on a connection.
#[derive(Debug, Clone, PartialEq)]
pub enum Conversion {
    Identity,
    /// `factor·x + offset` (unit conversion and linear transformation together).
    Linear(f64, f64),
    /// A table of integer (or enumeration, or boolean as 0/1) values.
    Table(Vec<(i128, i128)>),
}

impl Conversion {
    #[inline]
    pub fn real(&self, x: f64) -> f64 {
        match self {
            Conversion::Linear(f, o) => f * x + o,
            _ => x,
        }
    }

    #[inline]
    pub fn integer(&self, x: i128) -> i128 {
        match self {
            Conversion::Table(t) => t
                .iter()
                .find(|(a, _)| *a == x)
                .map(|(_, b)| *b)
                .unwrap_or(x),
            _ => x,
        }
    }

    #[inline]
    pub fn boolean(&self, x: bool) -> bool {
        self.integer(i128::from(x)) != 0
    }
}

/// Where an input's value comes from: output `pos` of `slave` (of the input's kind),
/// converted.
#[derive(Debug, Clone)]
pub struct Source {
    pub slave: usize,
    pub pos: usize,
    pub conversion: Conversion,
}

/// One FMU's variables in the exchange, per kind (indexed by `Ty as usize`): the outputs
/// read (with their caches) and the connected inputs. Variables are positions in the
/// FMU's modelDescription (an array element is one).
#[derive(Default)]
pub struct Ports {
    pub out_vars: [Vec<usize>; 5],
    pub out_names: [Vec<String>; 5],
    pub real_out: Vec<f64>,
    pub int_out: Vec<i128>,
    pub bool_out: Vec<bool>,
    pub str_out: Vec<String>,
    pub bin_out: Vec<Vec<u8>>,
    pub in_vars: [Vec<usize>; 5],
    pub in_names: [Vec<String>; 5],
    pub in_sources: [Vec<Source>; 5],
}

impl Ports {
    /// Caches sized for the outputs.
    pub fn allocate(&mut self) {
        self.real_out = vec![0.0; self.out_vars[Ty::Real as usize].len()];
        self.int_out = vec![0; self.out_vars[Ty::Integer as usize].len()];
        self.bool_out = vec![false; self.out_vars[Ty::Boolean as usize].len()];
        self.str_out = vec![String::new(); self.out_vars[Ty::String as usize].len()];
        self.bin_out = vec![Vec::new(); self.out_vars[Ty::Binary as usize].len()];
    }

    /// The exchanged values as a fresh simulation has them.
    pub fn forget(&mut self) {
        self.allocate();
    }

    /// A cached output, as a key that changes whenever the value does (the fixed-point
    /// iteration of loops watches them): reals by value, the rest exactly.
    pub fn key(&self, ty: Ty, pos: usize) -> Key {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        match ty {
            Ty::Real => return Key::Real(self.real_out[pos]),
            Ty::Integer => self.int_out[pos].hash(&mut h),
            Ty::Boolean => self.bool_out[pos].hash(&mut h),
            Ty::String => self.str_out[pos].hash(&mut h),
            Ty::Binary => self.bin_out[pos].hash(&mut h),
        }
        Key::Exact(h.finish())
    }
}

/// What a loop compares between iterations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Key {
    Real(f64),
    Exact(u64),
}

impl Key {
    /// Whether `self` is within the relative `tolerance` of `before`.
    pub fn settled(self, before: Key, tolerance: f64) -> bool {
        match (self, before) {
            (Key::Real(x), Key::Real(p)) => {
                x.is_finite() && (x - p).abs() <= tolerance * (1.0 + x.abs())
            }
            (a, b) => a == b,
        }
    }
}

/// The values a batch moves, of its kind.
pub enum Buffer {
    Real(Vec<f64>),
    Integer(Vec<i128>),
    Boolean(Vec<bool>),
    String(Vec<String>),
    Binary(Vec<Vec<u8>>),
}

impl Buffer {
    fn new(ty: Ty, n: usize) -> Buffer {
        match ty {
            Ty::Real => Buffer::Real(vec![0.0; n]),
            Ty::Integer => Buffer::Integer(vec![0; n]),
            Ty::Boolean => Buffer::Boolean(vec![false; n]),
            Ty::String => Buffer::String(vec![String::new(); n]),
            Ty::Binary => Buffer::Binary(vec![Vec::new(); n]),
        }
    }
}

/// A batch of the schedule, ready to run: how its variables are read or written, and
/// the cache positions (outputs) or input positions they are.
pub struct Batch {
    pub slave: usize,
    pub input: bool,
    pub ty: Ty,
    pub access: Access,
    pub positions: Vec<usize>,
    /// `positions` is start..start+len: reals are read straight into the cache.
    pub contiguous: Option<usize>,
    buffer: Buffer,
}

impl Batch {
    pub fn new(slave: &Slave, input: bool, ty: Ty, vars: &[usize], positions: Vec<usize>) -> Batch {
        let contiguous = (!positions.is_empty() && positions.windows(2).all(|w| w[1] == w[0] + 1))
            .then(|| positions[0]);
        Batch {
            slave: 0,
            input,
            ty,
            access: slave.access(vars, ty),
            buffer: Buffer::new(ty, positions.len()),
            positions,
            contiguous,
        }
    }

    /// The batch for FMU number `slave`.
    pub fn of(mut self, slave: usize) -> Batch {
        self.slave = slave;
        self
    }

    /// Sets the inputs from their sources' caches, or reads the outputs into the cache.
    #[inline]
    pub fn run(&mut self, slaves: &mut [Slave], ports: &mut [Ports]) -> Result<()> {
        if self.input {
            self.gather(ports);
            let slave = &mut slaves[self.slave];
            let a = &mut self.access;
            return match &self.buffer {
                Buffer::Real(v) => slave.set_reals(a, v),
                Buffer::Integer(v) => slave.set_integers(a, v),
                Buffer::Boolean(v) => slave.set_booleans(a, v),
                Buffer::String(v) => slave.set_strings(a, v),
                Buffer::Binary(v) => slave.set_binaries(a, v),
            };
        }
        let slave = &mut slaves[self.slave];
        let p = &mut ports[self.slave];
        let a = &mut self.access;
        if let (Buffer::Real(_), Some(start)) = (&self.buffer, self.contiguous) {
            let n = self.positions.len();
            return slave.get_reals(a, &mut p.real_out[start..start + n]);
        }
        match &mut self.buffer {
            Buffer::Real(v) => {
                slave.get_reals(a, v)?;
                scatter(v, &self.positions, &mut p.real_out);
            }
            Buffer::Integer(v) => {
                slave.get_integers(a, v)?;
                scatter(v, &self.positions, &mut p.int_out);
            }
            Buffer::Boolean(v) => {
                slave.get_booleans(a, v)?;
                scatter(v, &self.positions, &mut p.bool_out);
            }
            Buffer::String(v) => {
                slave.get_strings(a, v)?;
                scatter(v, &self.positions, &mut p.str_out);
            }
            Buffer::Binary(v) => {
                slave.get_binaries(a, v)?;
                scatter(v, &self.positions, &mut p.bin_out);
            }
        }
        Ok(())
    }

    /// The inputs' values from their sources' caches, through each connection's
    /// conversion.
    #[inline]
    fn gather(&mut self, ports: &[Ports]) {
        let t = self.ty as usize;
        let sources = &ports[self.slave].in_sources[t];
        for (k, &i) in self.positions.iter().enumerate() {
            let Source {
                slave,
                pos,
                conversion,
            } = &sources[i];
            let from = &ports[*slave];
            match &mut self.buffer {
                Buffer::Real(v) => v[k] = conversion.real(from.real_out[*pos]),
                Buffer::Integer(v) => v[k] = conversion.integer(from.int_out[*pos]),
                Buffer::Boolean(v) => v[k] = conversion.boolean(from.bool_out[*pos]),
                Buffer::String(v) => v[k].clone_from(&from.str_out[*pos]),
                Buffer::Binary(v) => v[k].clone_from(&from.bin_out[*pos]),
            }
        }
    }
}

fn scatter<T: Clone>(values: &[T], positions: &[usize], into: &mut [T]) {
    for (v, &i) in values.iter().zip(positions) {
        into[i].clone_from(v);
    }
}
