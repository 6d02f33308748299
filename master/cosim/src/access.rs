//! Reading and writing a batch of an FMU's variables, each with its own FMI function.
//!
//! The exchange moves five kinds of value ([`Ty`]): reals (f64), integers (i128, which
//! holds every FMI integer type and FMI 3.0's 64-bit enumerations), booleans, strings and
//! binaries. An [`Access`] is compiled once per batch: when every variable is a scalar of
//! the kind's plain type (every FMI 2.0 variable; FMI 3.0 `Float64`, `Int32`, `Boolean`,
//! `String`, `Binary`) it is one call with the batch's value references, the fast path
//! the seed system takes; otherwise one call per FMI 3.0 type (`fmi3GetFloat32`,
//! `fmi3GetUInt64`, …), each array variable once with all its elements, the values
//! converted (Float32 ↔ f64; integers range-checked on the way in). A batch that names
//! only some elements of an array writes the array whole: the others are read first.

use std::ffi::CString;

use fmi::fmi3::GetSet;
use model_description::read::{ModelDescription, Primitive, ScalarVariable, VarType};

/// The kinds of value the exchange moves, each with its own cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Ty {
    Real = 0,
    Integer = 1,
    Boolean = 2,
    String = 3,
    Binary = 4,
}

impl Ty {
    pub const ALL: [Ty; 5] = [Ty::Real, Ty::Integer, Ty::Boolean, Ty::String, Ty::Binary];

    /// The FMI 3.0 type a variable of this kind has on the fast path.
    fn plain(self) -> Primitive {
        match self {
            Ty::Real => Primitive::Float64,
            Ty::Integer => Primitive::Int32,
            Ty::Boolean => Primitive::Boolean,
            Ty::String => Primitive::String,
            Ty::Binary => Primitive::Binary,
        }
    }
}

/// The kind a variable's values travel as; `None` for a Clock.
pub fn ty_of(v: &ScalarVariable) -> Option<Ty> {
    match v.ty {
        VarType::Real => Some(Ty::Real),
        VarType::Integer | VarType::Enumeration => Some(Ty::Integer),
        VarType::Boolean => Some(Ty::Boolean),
        VarType::String => Some(Ty::String),
        VarType::Binary => Some(Ty::Binary),
        VarType::Clock => None,
    }
}

/// The get and set functions of FMI 2.0 instances (Co-Simulation and Model Exchange).
pub trait Values2 {
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String>;
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), String>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), String>;
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), String>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), String>;
    fn get_string(&mut self, vrs: &[u32], out: &mut [CString]) -> Result<(), String>;
    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Result<(), String>;
}

impl<T: fmi::fmi2::instance::Common> Values2 for T {
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        fmi::fmi2::instance::Common::get_real(self, vrs, out)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        fmi::fmi2::instance::Common::set_real(self, vrs, values)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), String> {
        fmi::fmi2::instance::Common::get_integer(self, vrs, out)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), String> {
        fmi::fmi2::instance::Common::set_integer(self, vrs, values)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), String> {
        fmi::fmi2::instance::Common::get_boolean(self, vrs, out)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), String> {
        fmi::fmi2::instance::Common::set_boolean(self, vrs, values)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn get_string(&mut self, vrs: &[u32], out: &mut [CString]) -> Result<(), String> {
        fmi::fmi2::instance::Common::get_string(self, vrs, out)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Result<(), String> {
        fmi::fmi2::instance::Common::set_string(self, vrs, values)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
}

/// An instance of either version, for its gets and sets.
pub enum Handle<'a> {
    V2(&'a mut dyn Values2),
    V3(&'a mut dyn GetSet),
}

/// A call that failed: the FMI function and why.
#[derive(Debug)]
pub struct Failed {
    pub function: String,
    pub message: String,
}

type Done = Result<(), Failed>;

fn failed(function: impl Into<String>, message: impl std::fmt::Display) -> Failed {
    Failed {
        function: function.into(),
        message: message.to_string(),
    }
}

/// One FMI 3.0 call of a batch: the variables of one type, each array with all its
/// elements.
#[derive(Debug, Clone)]
struct Call {
    primitive: Primitive,
    vrs: Vec<u32>,
    /// Where each variable's values start among the call's values.
    offsets: Vec<usize>,
    /// For each value the call moves, its position in the batch; `None` for an element
    /// the batch does not name.
    slots: Vec<Option<usize>>,
}

impl Call {
    fn partial(&self) -> bool {
        self.slots.iter().any(Option::is_none)
    }
}

/// How a batch of variables of one kind is read and written.
#[derive(Debug, Clone)]
pub struct Access {
    ty: Ty,
    /// The fast path: one call with these value references.
    direct: Option<Vec<u32>>,
    calls: Vec<Call>,
    /// The batch's variables by name, for messages.
    names: Vec<String>,
    /// FMI 2.0 integers and booleans pass through this buffer.
    scratch: Vec<i32>,
}

impl Access {
    /// The access to the variables at `positions` of `md` (all of kind `ty`), for an FMU
    /// of FMI 3.0 (`fmi3`) or 2.0.
    pub fn new(md: &ModelDescription, positions: &[usize], ty: Ty, fmi3: bool) -> Access {
        let vars: Vec<&ScalarVariable> = positions.iter().map(|&p| &md.variables[p]).collect();
        let names = vars.iter().map(|v| v.name.clone()).collect();
        let plain = !fmi3
            || vars
                .iter()
                .all(|v| v.element.is_none() && v.primitive == ty.plain());
        let mut access = Access {
            ty,
            direct: None,
            calls: Vec::new(),
            names,
            scratch: vec![0; positions.len()],
        };
        if plain {
            access.direct = Some(vars.iter().map(|v| v.value_reference).collect());
            return access;
        }
        for (k, v) in vars.iter().enumerate() {
            let calls = &mut access.calls;
            let c = match calls.iter().position(|c| c.primitive == v.primitive) {
                Some(c) => c,
                None => {
                    calls.push(Call {
                        primitive: v.primitive,
                        vrs: Vec::new(),
                        offsets: Vec::new(),
                        slots: Vec::new(),
                    });
                    calls.len() - 1
                }
            };
            let call = &mut calls[c];
            let (index, count) = v.element.as_ref().map_or((0, 1), |e| (e.index, e.count));
            let offset = match call.vrs.iter().position(|&r| r == v.value_reference) {
                Some(i) => call.offsets[i],
                None => {
                    call.vrs.push(v.value_reference);
                    call.offsets.push(call.slots.len());
                    call.slots.extend(std::iter::repeat_n(None, count));
                    call.offsets[call.offsets.len() - 1]
                }
            };
            call.slots[offset + index] = Some(k);
        }
        access
    }

    /// The FMI function a kind's fast path calls.
    fn plain_function(&self, v3: bool, set: bool) -> String {
        let verb = if set { "Set" } else { "Get" };
        let ty = match (v3, self.ty) {
            (false, Ty::Real) => "Real",
            (false, Ty::Integer) => "Integer",
            (false, Ty::Boolean) => "Boolean",
            (false, _) => "String",
            (true, ty) => ty.plain().name(),
        };
        format!("fmi{}{verb}{ty}", if v3 { 3 } else { 2 })
    }
}

fn function3(set: bool, p: Primitive) -> String {
    format!("fmi3{}{}", if set { "Set" } else { "Get" }, p.name())
}

/// Reads the FMI 3.0 typed values of `call` into a fresh buffer.
macro_rules! get3 {
    ($i:expr, $call:expr, $get:ident, $t:ty) => {{
        let mut buf: Vec<$t> = vec![<$t>::default(); $call.slots.len()];
        $i.$get(&$call.vrs, &mut buf)
            .map_err(|e| failed(function3(false, $call.primitive), e))?;
        buf
    }};
}

/// Integers of an FMI 3.0 call, widened.
fn get_ints3(i: &mut dyn GetSet, c: &Call) -> Result<Vec<i128>, Failed> {
    Ok(match c.primitive {
        Primitive::Int8 => get3!(i, c, get_int8, i8)
            .into_iter()
            .map(i128::from)
            .collect(),
        Primitive::UInt8 => get3!(i, c, get_uint8, u8)
            .into_iter()
            .map(i128::from)
            .collect(),
        Primitive::Int16 => get3!(i, c, get_int16, i16)
            .into_iter()
            .map(i128::from)
            .collect(),
        Primitive::UInt16 => get3!(i, c, get_uint16, u16)
            .into_iter()
            .map(i128::from)
            .collect(),
        Primitive::Int32 => get3!(i, c, get_int32, i32)
            .into_iter()
            .map(i128::from)
            .collect(),
        Primitive::UInt32 => get3!(i, c, get_uint32, u32)
            .into_iter()
            .map(i128::from)
            .collect(),
        Primitive::Int64 => get3!(i, c, get_int64, i64)
            .into_iter()
            .map(i128::from)
            .collect(),
        Primitive::UInt64 => get3!(i, c, get_uint64, u64)
            .into_iter()
            .map(i128::from)
            .collect(),
        other => return Err(failed(function3(false, other), "not an integer type")),
    })
}

/// Narrows `values` to the call's type (each checked against its range) and sets them.
fn set_ints3(i: &mut dyn GetSet, c: &Call, values: &[i128], names: &[String]) -> Done {
    let f = || function3(true, c.primitive);
    macro_rules! narrow_set {
        ($set:ident, $t:ty) => {{
            let mut buf = Vec::with_capacity(values.len());
            for (k, &x) in values.iter().enumerate() {
                let v = <$t>::try_from(x).map_err(|_| {
                    let who = c.slots[k].map_or("an element", |s| names[s].as_str());
                    failed(
                        f(),
                        format!(
                            "{x} for {who} is outside the range of {} ({} to {})",
                            c.primitive.name(),
                            <$t>::MIN,
                            <$t>::MAX
                        ),
                    )
                })?;
                buf.push(v);
            }
            i.$set(&c.vrs, &buf).map(|_| ()).map_err(|e| failed(f(), e))
        }};
    }
    match c.primitive {
        Primitive::Int8 => narrow_set!(set_int8, i8),
        Primitive::UInt8 => narrow_set!(set_uint8, u8),
        Primitive::Int16 => narrow_set!(set_int16, i16),
        Primitive::UInt16 => narrow_set!(set_uint16, u16),
        Primitive::Int32 => narrow_set!(set_int32, i32),
        Primitive::UInt32 => narrow_set!(set_uint32, u32),
        Primitive::Int64 => narrow_set!(set_int64, i64),
        Primitive::UInt64 => narrow_set!(set_uint64, u64),
        other => Err(failed(function3(true, other), "not an integer type")),
    }
}

/// The values a set of `call` writes: the batch's where it names them, the FMU's own
/// (read first) for the elements it does not.
fn merged<T: Clone>(call: &Call, current: Option<Vec<T>>, batch: &[T], fill: T) -> Vec<T> {
    let mut out = current.unwrap_or_else(|| vec![fill; call.slots.len()]);
    for (o, slot) in out.iter_mut().zip(&call.slots) {
        if let Some(s) = slot {
            *o = batch[*s].clone();
        }
    }
    out
}

fn scatter<T: Clone>(call: &Call, values: Vec<T>, out: &mut [T]) {
    for (v, slot) in values.into_iter().zip(&call.slots) {
        if let Some(s) = slot {
            out[*s] = v;
        }
    }
}

fn cstrings(values: &[String], names: &[String], function: &str) -> Result<Vec<CString>, Failed> {
    values
        .iter()
        .zip(names)
        .map(|(v, n)| {
            CString::new(v.as_str()).map_err(|_| {
                failed(
                    function,
                    format!("the value for {n} contains a NUL character"),
                )
            })
        })
        .collect()
}

fn strings(values: Vec<CString>) -> Vec<String> {
    values
        .into_iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect()
}

/// rust-fmi 0.8's `get_binary` copies each value into a buffer the caller gives and
/// fails when one is too small, without saying how large it must be; buffers start at
/// this size and grow sixteenfold on a failure, to [`BINARY_MOST`].
const BINARY_FIRST: usize = 1 << 12;
const BINARY_MOST: usize = 1 << 28;

fn get_binaries3(
    i: &mut dyn GetSet,
    vrs: &[u32],
    n: usize,
    function: &str,
) -> Result<Vec<Vec<u8>>, Failed> {
    let mut size = BINARY_FIRST;
    loop {
        let mut buffers = vec![vec![0u8; size]; n];
        let mut views: Vec<&mut [u8]> = buffers.iter_mut().map(Vec::as_mut_slice).collect();
        match i.get_binary(vrs, &mut views) {
            Ok(sizes) => {
                for (b, s) in buffers.iter_mut().zip(sizes) {
                    b.truncate(s);
                }
                return Ok(buffers);
            }
            Err(e) if size >= BINARY_MOST => return Err(failed(function, e)),
            Err(_) => size *= 16,
        }
    }
}

fn set_binaries3(i: &mut dyn GetSet, vrs: &[u32], values: &[Vec<u8>], function: &str) -> Done {
    let views: Vec<&[u8]> = values.iter().map(Vec::as_slice).collect();
    i.set_binary(vrs, &views).map_err(|e| failed(function, e))
}

impl Access {
    pub fn get_reals(&mut self, h: Handle, out: &mut [f64]) -> Done {
        match (h, &self.direct) {
            (Handle::V2(i), Some(vrs)) => i
                .get_real(vrs, out)
                .map_err(|e| failed(self.plain_function(false, false), e)),
            (Handle::V3(i), Some(vrs)) => i
                .get_float64(vrs, out)
                .map(|_| ())
                .map_err(|e| failed(self.plain_function(true, false), e)),
            (Handle::V3(i), None) => {
                for c in &self.calls {
                    match c.primitive {
                        Primitive::Float64 => scatter(c, get3!(i, c, get_float64, f64), out),
                        Primitive::Float32 => {
                            let v = get3!(i, c, get_float32, f32);
                            scatter(c, v.into_iter().map(f64::from).collect(), out)
                        }
                        other => return Err(failed(function3(false, other), "not a real type")),
                    }
                }
                Ok(())
            }
            (Handle::V2(_), None) => unreachable!("FMI 2.0 batches are direct"),
        }
    }

    pub fn set_reals(&mut self, h: Handle, values: &[f64]) -> Done {
        match (h, &self.direct) {
            (Handle::V2(i), Some(vrs)) => i
                .set_real(vrs, values)
                .map_err(|e| failed(self.plain_function(false, true), e)),
            (Handle::V3(i), Some(vrs)) => i
                .set_float64(vrs, values)
                .map(|_| ())
                .map_err(|e| failed(self.plain_function(true, true), e)),
            (Handle::V3(i), None) => {
                for c in &self.calls {
                    let f = function3(true, c.primitive);
                    match c.primitive {
                        Primitive::Float64 => {
                            let current = if c.partial() {
                                Some(get3!(i, c, get_float64, f64))
                            } else {
                                None
                            };
                            let buf = merged(c, current, values, 0.0);
                            i.set_float64(&c.vrs, &buf).map_err(|e| failed(f, e))?;
                        }
                        Primitive::Float32 => {
                            // A Float32 takes the nearest float to each value; a finite one
                            // beyond its range would become infinite.
                            let beyond = c
                                .slots
                                .iter()
                                .flatten()
                                .map(|&s| (s, values[s]))
                                .find(|(_, x)| x.is_finite() && x.abs() > f64::from(f32::MAX));
                            if let Some((s, x)) = beyond {
                                return Err(failed(
                                    f,
                                    format!(
                                        "{x} for {} is outside the range of Float32 (±{:e})",
                                        self.names[s],
                                        f32::MAX
                                    ),
                                ));
                            }
                            let narrow: Vec<f32> = values.iter().map(|&x| x as f32).collect();
                            let current = if c.partial() {
                                Some(get3!(i, c, get_float32, f32))
                            } else {
                                None
                            };
                            let buf = merged(c, current, &narrow, 0.0);
                            i.set_float32(&c.vrs, &buf).map_err(|e| failed(f, e))?;
                        }
                        other => return Err(failed(function3(true, other), "not a real type")),
                    }
                }
                Ok(())
            }
            (Handle::V2(_), None) => unreachable!("FMI 2.0 batches are direct"),
        }
    }

    pub fn get_integers(&mut self, h: Handle, out: &mut [i128]) -> Done {
        match (h, &self.direct) {
            (Handle::V2(i), Some(vrs)) => {
                i.get_integer(vrs, &mut self.scratch)
                    .map_err(|e| failed("fmi2GetInteger", e))?;
                for (o, &x) in out.iter_mut().zip(&self.scratch) {
                    *o = i128::from(x);
                }
                Ok(())
            }
            (Handle::V3(i), Some(vrs)) => {
                i.get_int32(vrs, &mut self.scratch)
                    .map_err(|e| failed("fmi3GetInt32", e))?;
                for (o, &x) in out.iter_mut().zip(&self.scratch) {
                    *o = i128::from(x);
                }
                Ok(())
            }
            (Handle::V3(i), None) => {
                for c in &self.calls {
                    let values = get_ints3(i, c)?;
                    scatter(c, values, out);
                }
                Ok(())
            }
            (Handle::V2(_), None) => unreachable!("FMI 2.0 batches are direct"),
        }
    }

    pub fn set_integers(&mut self, h: Handle, values: &[i128]) -> Done {
        let narrow = |scratch: &mut Vec<i32>, names: &[String], f: &str| -> Done {
            for ((s, &x), n) in scratch.iter_mut().zip(values).zip(names) {
                *s = i32::try_from(x).map_err(|_| {
                    failed(
                        f,
                        format!("{x} for {n} is outside the range of a 32-bit integer"),
                    )
                })?;
            }
            Ok(())
        };
        match (h, &self.direct) {
            (Handle::V2(i), Some(vrs)) => {
                narrow(&mut self.scratch, &self.names, "fmi2SetInteger")?;
                i.set_integer(vrs, &self.scratch)
                    .map_err(|e| failed("fmi2SetInteger", e))
            }
            (Handle::V3(i), Some(vrs)) => {
                narrow(&mut self.scratch, &self.names, "fmi3SetInt32")?;
                i.set_int32(vrs, &self.scratch)
                    .map(|_| ())
                    .map_err(|e| failed("fmi3SetInt32", e))
            }
            (Handle::V3(i), None) => {
                for c in &self.calls {
                    let current = if c.partial() {
                        Some(get_ints3(i, c)?)
                    } else {
                        None
                    };
                    let buf = merged(c, current, values, 0);
                    set_ints3(i, c, &buf, &self.names)?;
                }
                Ok(())
            }
            (Handle::V2(_), None) => unreachable!("FMI 2.0 batches are direct"),
        }
    }

    pub fn get_booleans(&mut self, h: Handle, out: &mut [bool]) -> Done {
        match (h, &self.direct) {
            (Handle::V2(i), Some(vrs)) => {
                i.get_boolean(vrs, &mut self.scratch)
                    .map_err(|e| failed("fmi2GetBoolean", e))?;
                for (o, &x) in out.iter_mut().zip(&self.scratch) {
                    *o = x != 0;
                }
                Ok(())
            }
            (Handle::V3(i), Some(vrs)) => i
                .get_boolean(vrs, out)
                .map(|_| ())
                .map_err(|e| failed("fmi3GetBoolean", e)),
            (Handle::V3(i), None) => {
                for c in &self.calls {
                    scatter(c, get3!(i, c, get_boolean, bool), out);
                }
                Ok(())
            }
            (Handle::V2(_), None) => unreachable!("FMI 2.0 batches are direct"),
        }
    }

    pub fn set_booleans(&mut self, h: Handle, values: &[bool]) -> Done {
        match (h, &self.direct) {
            (Handle::V2(i), Some(vrs)) => {
                for (s, &x) in self.scratch.iter_mut().zip(values) {
                    *s = i32::from(x);
                }
                i.set_boolean(vrs, &self.scratch)
                    .map_err(|e| failed("fmi2SetBoolean", e))
            }
            (Handle::V3(i), Some(vrs)) => i
                .set_boolean(vrs, values)
                .map(|_| ())
                .map_err(|e| failed("fmi3SetBoolean", e)),
            (Handle::V3(i), None) => {
                for c in &self.calls {
                    let current = if c.partial() {
                        Some(get3!(i, c, get_boolean, bool))
                    } else {
                        None
                    };
                    let buf = merged(c, current, values, false);
                    i.set_boolean(&c.vrs, &buf)
                        .map_err(|e| failed("fmi3SetBoolean", e))?;
                }
                Ok(())
            }
            (Handle::V2(_), None) => unreachable!("FMI 2.0 batches are direct"),
        }
    }

    pub fn get_strings(&mut self, h: Handle, out: &mut [String]) -> Done {
        let mut raw = vec![CString::default(); out.len()];
        match (h, &self.direct) {
            (Handle::V2(i), Some(vrs)) => i
                .get_string(vrs, &mut raw)
                .map_err(|e| failed("fmi2GetString", e))?,
            (Handle::V3(i), Some(vrs)) => i
                .get_string(vrs, &mut raw)
                .map_err(|e| failed("fmi3GetString", e))?,
            (Handle::V3(i), None) => {
                for c in &self.calls {
                    let mut buf = vec![CString::default(); c.slots.len()];
                    i.get_string(&c.vrs, &mut buf)
                        .map_err(|e| failed("fmi3GetString", e))?;
                    scatter(c, buf, &mut raw);
                }
            }
            (Handle::V2(_), None) => unreachable!("FMI 2.0 batches are direct"),
        }
        for (o, s) in out.iter_mut().zip(strings(raw)) {
            *o = s;
        }
        Ok(())
    }

    pub fn set_strings(&mut self, h: Handle, values: &[String]) -> Done {
        match (h, &self.direct) {
            (Handle::V2(i), Some(vrs)) => {
                let c = cstrings(values, &self.names, "fmi2SetString")?;
                i.set_string(vrs, &c)
                    .map_err(|e| failed("fmi2SetString", e))
            }
            (Handle::V3(i), Some(vrs)) => {
                let c = cstrings(values, &self.names, "fmi3SetString")?;
                i.set_string(vrs, &c)
                    .map_err(|e| failed("fmi3SetString", e))
            }
            (Handle::V3(i), None) => {
                for c in &self.calls {
                    let current = if c.partial() {
                        let mut buf = vec![CString::default(); c.slots.len()];
                        i.get_string(&c.vrs, &mut buf)
                            .map_err(|e| failed("fmi3GetString", e))?;
                        Some(strings(buf))
                    } else {
                        None
                    };
                    let buf = merged(c, current, values, String::new());
                    let names: Vec<String> = c
                        .slots
                        .iter()
                        .map(|s| s.map_or("an element".to_string(), |s| self.names[s].clone()))
                        .collect();
                    let cs = cstrings(&buf, &names, "fmi3SetString")?;
                    i.set_string(&c.vrs, &cs)
                        .map_err(|e| failed("fmi3SetString", e))?;
                }
                Ok(())
            }
            (Handle::V2(_), None) => unreachable!("FMI 2.0 batches are direct"),
        }
    }

    pub fn get_binaries(&mut self, h: Handle, out: &mut [Vec<u8>]) -> Done {
        let Handle::V3(i) = h else {
            return Err(failed("a Binary get", "FMI 2.0 has no Binary variables"));
        };
        match &self.direct {
            Some(vrs) => {
                let values = get_binaries3(i, vrs, vrs.len(), "fmi3GetBinary")?;
                for (o, v) in out.iter_mut().zip(values) {
                    *o = v;
                }
            }
            None => {
                for c in &self.calls {
                    let values = get_binaries3(i, &c.vrs, c.slots.len(), "fmi3GetBinary")?;
                    scatter(c, values, out);
                }
            }
        }
        Ok(())
    }

    pub fn set_binaries(&mut self, h: Handle, values: &[Vec<u8>]) -> Done {
        let Handle::V3(i) = h else {
            return Err(failed("a Binary set", "FMI 2.0 has no Binary variables"));
        };
        match &self.direct {
            Some(vrs) => set_binaries3(i, vrs, values, "fmi3SetBinary"),
            None => {
                for c in &self.calls {
                    let current = if c.partial() {
                        Some(get_binaries3(i, &c.vrs, c.slots.len(), "fmi3GetBinary")?)
                    } else {
                        None
                    };
                    let buf = merged(c, current, values, Vec::new());
                    set_binaries3(i, &c.vrs, &buf, "fmi3SetBinary")?;
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML3: &str = r#"<fmiModelDescription fmiVersion="3.0" modelName="S" instantiationToken="{t}">
  <CoSimulation modelIdentifier="S"/>
  <ModelVariables>
    <Float64 name="a" valueReference="1" causality="output"/>
    <Float32 name="b" valueReference="2" causality="output"/>
    <Float64 name="y" valueReference="3" causality="output"><Dimension start="3"/></Float64>
    <Float64 name="c" valueReference="4" causality="output"/>
  </ModelVariables>
</fmiModelDescription>"#;

    /// Plain scalars take one call; other types and arrays one call per type, each array
    /// once with every element, and a batch that names only some elements of an array
    /// leaves the others to the FMU.
    #[test]
    fn batches_group_by_type_and_array() {
        let md = model_description::read::parse(XML3).unwrap();
        let pos = |n: &str| md.variables.iter().position(|v| v.name == n).unwrap();
        let fast = Access::new(&md, &[pos("a"), pos("c")], Ty::Real, true);
        assert_eq!(fast.direct, Some(vec![1, 4]));
        let mixed = Access::new(
            &md,
            &[pos("a"), pos("y[3]"), pos("b"), pos("y[1]")],
            Ty::Real,
            true,
        );
        assert!(mixed.direct.is_none());
        let f64s = &mixed.calls[0];
        assert_eq!(
            (f64s.primitive, f64s.vrs.as_slice()),
            (Primitive::Float64, &[1, 3][..])
        );
        assert_eq!(f64s.slots, vec![Some(0), Some(3), None, Some(1)]);
        assert!(f64s.partial());
        assert_eq!(mixed.calls[1].slots, vec![Some(2)]);
        // FMI 2.0 descriptions have only plain scalars.
        let two = Access::new(&md, &[pos("a"), pos("c")], Ty::Real, false);
        assert!(two.direct.is_some());
    }

    #[test]
    fn merged_values_take_the_batch_where_it_names_them() {
        let call = Call {
            primitive: Primitive::Float64,
            vrs: vec![3],
            offsets: vec![0],
            slots: vec![None, Some(1), Some(0)],
        };
        let out = merged(&call, Some(vec![7.0, 8.0, 9.0]), &[1.0, 2.0], 0.0);
        assert_eq!(out, vec![7.0, 2.0, 1.0]);
        let mut into = vec![0.0; 2];
        scatter(&call, vec![7.0, 8.0, 9.0], &mut into);
        assert_eq!(into, vec![9.0, 8.0]);
    }
}
