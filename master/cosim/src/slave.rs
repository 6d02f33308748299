//! One FMU instance in the system, imported with the `fmi` crate (rust-fmi); its
//! variables and ModelStructure as the shared modelDescription reader gives them.
//! FMI 2.0 Co-Simulation and Model Exchange (integrated here) and FMI 3.0
//! Co-Simulation.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Result, anyhow};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, Instance};
use fmi::{CS, ME};

use crate::exchange::Integrated;
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS as Instance3;
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use fmi::traits::FmiImport;
use model_description::read::{ModelDescription, ScalarVariable, VarType};

use crate::fmu_log;

pub struct Slave {
    pub name: String,
    /// Value references of Enumeration variables (FMI 3.0 gets and sets them as Int64).
    enumeration: std::collections::HashSet<u32>,
    /// The start and stop time of fmi2SetupExperiment, for fmi3EnterInitializationMode.
    experiment: (f64, Option<f64>),
    /// How messages name it: `instance (archive.ssp:resources/X.fmu)`.
    pub label: String,
    pub description: ModelDescription,
    by_name: HashMap<String, usize>,
    instance: Kind,
    /// The unpacked FMU; must outlive the instance.
    import: Import,
}

/// An unpacked FMU of either version.
#[derive(Clone)]
enum Import {
    V2(Arc<Fmi2Import>),
    V3(Arc<Fmi3Import>),
}

/// An FMU unpacked, its modelDescription read and its library checked: the slow part of
/// loading, which may run on any thread (several FMUs unpack in parallel).
///
/// Instances made from one `Unpacked` share its folder, so the operating system loads
/// the FMU's library once however many instances (on however many threads) there are.
/// The instance: Co-Simulation (it steps itself) or Model Exchange (integrated here).
enum Kind {
    Cs(Instance<CS>),
    Me(Integrated),
    /// FMI 3.0 Co-Simulation (boxed: its function table is large).
    Cs3(Box<Instance3>),
}

/// `f(instance)` on whichever FMI 2.0 instance a slave holds (the calls both interfaces
/// share), `g(instance)` on an FMI 3.0 one; both give a Result with a displayable error.
macro_rules! both {
    ($kind:expr, $i:ident => $call:expr, $j:ident => $call3:expr) => {
        match $kind {
            Kind::Cs($i) => $call.map(|_| ()).map_err(|e| e.to_string()),
            Kind::Me(m) => {
                let $i = &mut m.instance;
                $call.map(|_| ()).map_err(|e| e.to_string())
            }
            Kind::Cs3($j) => $call3.map(|_| ()).map_err(|e| e.to_string()),
        }
    };
}

pub struct Unpacked {
    name: String,
    label: String,
    description: ModelDescription,
    import: Import,
    /// Instantiate for Model Exchange (the SSD's `implementation="ModelExchange"`).
    exchange: bool,
}

impl Unpacked {
    /// Instantiates the FMU (on the thread that will drive it); a Model Exchange FMU is
    /// integrated with `solver`.
    pub fn instantiate(&self, solver: crate::exchange::Solver) -> Result<Slave> {
        let Unpacked {
            name,
            label,
            description,
            import,
            exchange,
        } = self;
        let (name, label, description) = (name.clone(), label.clone(), description.clone());
        let failed = |e: fmi::Error| {
            let function = match import {
                Import::V2(_) => "fmi2Instantiate",
                Import::V3(_) => "fmi3InstantiateCoSimulation",
            };
            anyhow!(
                "{label}: {function} failed: {e}{}",
                fmu_log::last_error(&name)
            )
        };
        let instance = match (import, *exchange) {
            (Import::V2(import), true) => {
                let states = description
                    .variables
                    .iter()
                    .filter(|v| v.derivative.is_some())
                    .count();
                let me: Instance<ME> = import.instantiate_me(&name, false, true).map_err(failed)?;
                Kind::Me(Integrated::new(
                    me,
                    states,
                    description.event_indicators,
                    solver,
                ))
            }
            (Import::V2(import), false) => {
                Kind::Cs(import.instantiate_cs(&name, false, true).map_err(failed)?)
            }
            (Import::V3(import), _) => Kind::Cs3(Box::new(
                import
                    .instantiate_cs(&name, false, true, false, false, &[])
                    .map_err(failed)?,
            )),
        };
        let by_name = description
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        let enumeration = description
            .variables
            .iter()
            .filter(|v| v.ty == VarType::Enumeration)
            .map(|v| v.value_reference)
            .collect();
        Ok(Slave {
            name,
            label,
            enumeration,
            experiment: (0.0, None),
            description,
            by_name,
            instance,
            import: import.clone(),
        })
    }
}

impl Slave {
    /// Unpacks the FMU at `fmu` for instance `name` and reads its modelDescription; with
    /// `exchange`, for Model Exchange (the master integrates it).
    pub fn unpack(name: &str, fmu: &Path, label: &str, exchange: bool) -> Result<Unpacked> {
        if !fmu.exists() {
            return Err(anyhow!("{label}: the FMU file is missing"));
        }
        let xml = model_description::read::text_of_fmu(fmu)
            .map_err(|e| anyhow!("{label}: {}", strip_path(&e, fmu)))?;
        let description =
            model_description::read::parse(&xml).map_err(|e| anyhow!("{label}: {e}"))?;
        let identifier = if exchange {
            description.model_exchange.clone().ok_or_else(|| {
                anyhow!(
                    "{label}: the system asks for Model Exchange (implementation=\"ModelExchange\"), \
                     but the FMU has no <ModelExchange>"
                )
            })?
        } else {
            description
                .co_simulation
                .as_ref()
                .ok_or_else(|| anyhow!("{label}: not a Co-Simulation FMU"))?
                .model_identifier
                .clone()
        };
        let cannot = |e: fmi::Error| anyhow!("{label}: cannot import the FMU: {e}");
        let (import, library) = match description.fmi_version.as_str() {
            "2.0" => {
                let import: Fmi2Import = fmi::import::from_path(fmu).map_err(cannot)?;
                let lib = import.archive_path().join(
                    import
                        .shared_lib_path(&identifier)
                        .map_err(|e| anyhow!("{label}: {e}"))?,
                );
                (Import::V2(Arc::new(import)), lib)
            }
            v if v.starts_with("3.") => {
                if exchange {
                    return Err(anyhow!(
                        "{label}: the system asks for Model Exchange of an FMI 3.0 FMU; this \
                         master integrates FMI 2.0 Model Exchange FMUs and steps FMI 3.0 \
                         Co-Simulation ones"
                    ));
                }
                let import = import3(fmu, &xml).map_err(cannot)?;
                let lib = import.archive_path().join(
                    import
                        .shared_lib_path(&identifier)
                        .map_err(|e| anyhow!("{label}: {e}"))?,
                );
                (Import::V3(Arc::new(import)), lib)
            }
            other => {
                return Err(anyhow!(
                    "{label}: FMI {other} is not supported (FMI 2.0 and 3.0 are)"
                ));
            }
        };
        crate::python_host::prepare(&library).map_err(|e| anyhow!("{label}: {e}"))?;
        Ok(Unpacked {
            name: name.to_string(),
            label: label.to_string(),
            description,
            import,
            exchange,
        })
    }

    /// The position of the variable `name` in the modelDescription.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.index(name).map(|i| &self.description.variables[i])
    }

    pub fn can_vary_step(&self) -> bool {
        matches!(self.instance, Kind::Me(_))
            || self
                .description
                .co_simulation
                .as_ref()
                .is_some_and(|cs| cs.can_handle_variable_communication_step_size)
    }

    /// Integrated here (Model Exchange), not stepping itself.
    pub fn is_model_exchange(&self) -> bool {
        matches!(self.instance, Kind::Me(_))
    }

    /// The label is built only on failure: this runs on every call in the step loop.
    #[inline]
    fn check(
        &self,
        what: impl FnOnce() -> String,
        result: std::result::Result<(), String>,
    ) -> Result<()> {
        match result {
            Ok(()) => Ok(()),
            Err(e) => Err(anyhow!(
                "{}: {} failed ({e}){}",
                self.name,
                what(),
                fmu_log::last_error(&self.name)
            )),
        }
    }

    /// The function's name in the FMU's FMI version.
    fn named(&self, fmi2: &str, fmi3: &str) -> String {
        match self.instance {
            Kind::Cs3(_) => fmi3.to_string(),
            _ => fmi2.to_string(),
        }
    }

    /// fmi2SetupExperiment; an FMI 3.0 FMU takes the times at fmi3EnterInitializationMode.
    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<()> {
        self.experiment = (start, stop);
        let r = match &mut self.instance {
            Kind::Cs(i) => i
                .setup_experiment(None, start, stop)
                .map(|_| ())
                .map_err(|e| e.to_string()),
            Kind::Me(m) => m
                .instance
                .setup_experiment(None, start, stop)
                .map(|_| ())
                .map_err(|e| e.to_string()),
            Kind::Cs3(_) => Ok(()),
        };
        self.check(|| "fmi2SetupExperiment".into(), r)
    }

    pub fn enter_initialization(&mut self) -> Result<()> {
        let (start, stop) = self.experiment;
        let r = both!(&mut self.instance, i => i.enter_initialization_mode(),
                      j => j.enter_initialization_mode(None, start, stop));
        let what = self.named("fmi2EnterInitializationMode", "fmi3EnterInitializationMode");
        self.check(|| what, r)
    }

    pub fn exit_initialization(&mut self) -> Result<()> {
        let r = both!(&mut self.instance, i => i.exit_initialization_mode(), j => j.exit_initialization_mode());
        let what = self.named("fmi2ExitInitializationMode", "fmi3ExitInitializationMode");
        self.check(|| what, r)?;
        if let Kind::Me(m) = &mut self.instance {
            m.start()
                .map_err(|e| anyhow!("{}: {e}{}", self.name, fmu_log::last_error(&self.name)))?;
        }
        Ok(())
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        match &mut self.instance {
            Kind::Cs(i) => {
                let r = i.do_step(t, h, true).map(|_| ()).map_err(|e| e.to_string());
                self.check(|| format!("fmi2DoStep at t = {t} s"), r)
            }
            Kind::Cs3(i) => {
                let (mut event, mut stop, mut early, mut last) = (false, false, false, t);
                let r = i
                    .do_step(t, h, true, &mut event, &mut stop, &mut early, &mut last)
                    .map(|_| ())
                    .map_err(|e| e.to_string());
                self.check(|| format!("fmi3DoStep at t = {t} s"), r)?;
                if early || stop {
                    return Err(anyhow!(
                        "{}: fmi3DoStep at t = {t} s returned early at {last} s (or asked to \
                         stop); this master does not handle early returns",
                        self.name
                    ));
                }
                Ok(())
            }
            Kind::Me(m) => m.step(t, h).map_err(|e| {
                anyhow!(
                    "{}: integrating from t = {t} s: {e}{}",
                    self.name,
                    fmu_log::last_error(&self.name)
                )
            }),
        }
    }

    pub fn terminate(&mut self) -> Result<()> {
        let r = both!(&mut self.instance, i => i.terminate(), j => j.terminate());
        let what = self.named("fmi2Terminate", "fmi3Terminate");
        self.check(|| what, r)
    }

    /// fmi2Reset: back to the state after instantiation, every variable at its start.
    pub fn reset(&mut self) -> Result<()> {
        let r = both!(&mut self.instance, i => i.reset(), j => j.reset());
        let what = self.named("fmi2Reset", "fmi3Reset");
        self.check(|| what, r)
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        let r = both!(&mut self.instance, i => i.get_real(vrs, out), j => j.get_float64(vrs, out));
        self.check(|| "fmi2GetReal".into(), r)
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        let r = both!(&mut self.instance, i => i.set_real(vrs, values), j => j.set_float64(vrs, values));
        self.check(|| "fmi2SetReal".into(), r)
    }

    /// Integer and Enumeration values (FMI 3.0: Int32 and Int64).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        if let Kind::Cs3(j) = &mut self.instance {
            let enums: Vec<bool> = vrs.iter().map(|&r| self.enumeration.contains(&r)).collect();
            let mut r = Ok(());
            for ((&vr, o), &e) in vrs.iter().zip(out.iter_mut()).zip(&enums) {
                r = if e {
                    let mut v = [0i64];
                    j.get_int64(&[vr], &mut v).map(|_| *o = v[0] as i32)
                } else {
                    j.get_int32(&[vr], std::slice::from_mut(o)).map(|_| ())
                }
                .map_err(|e| e.to_string());
                if r.is_err() {
                    break;
                }
            }
            return self.check(|| "fmi3GetInt32/fmi3GetInt64".into(), r);
        }
        let r = both!(&mut self.instance, i => i.get_integer(vrs, out), j => j.get_int32(vrs, out));
        self.check(|| "fmi2GetInteger".into(), r)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if let Kind::Cs3(j) = &mut self.instance {
            let mut r = Ok(());
            for (&vr, &x) in vrs.iter().zip(values) {
                r = if self.enumeration.contains(&vr) {
                    j.set_int64(&[vr], &[i64::from(x)])
                } else {
                    j.set_int32(&[vr], &[x])
                }
                .map(|_| ())
                .map_err(|e| e.to_string());
                if r.is_err() {
                    break;
                }
            }
            return self.check(|| "fmi3SetInt32/fmi3SetInt64".into(), r);
        }
        let r = both!(&mut self.instance, i => i.set_integer(vrs, values), j => j.set_int32(vrs, values));
        self.check(|| "fmi2SetInteger".into(), r)
    }

    /// Booleans as FMI 2.0 integers (0 or 1) for either version.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        let mut b = vec![false; out.len()];
        let r = both!(&mut self.instance, i => i.get_boolean(vrs, out), j => j.get_boolean(vrs, &mut b));
        if let Kind::Cs3(_) = self.instance {
            for (o, x) in out.iter_mut().zip(b) {
                *o = i32::from(x);
            }
        }
        self.check(|| "fmi2GetBoolean".into(), r)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        let b: Vec<bool> = values.iter().map(|&v| v != 0).collect();
        let r =
            both!(&mut self.instance, i => i.set_boolean(vrs, values), j => j.set_boolean(vrs, &b));
        self.check(|| "fmi2SetBoolean".into(), r)
    }

    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        let mut out = vec![std::ffi::CString::default(); vrs.len()];
        let r = both!(&mut self.instance, i => i.get_string(vrs, &mut out), j => j.get_string(vrs, &mut out));
        self.check(|| "fmi2GetString".into(), r)?;
        Ok(out
            .into_iter()
            .map(|s| s.to_string_lossy().into_owned())
            .collect())
    }

    /// The FMU's unpacked resources folder.
    pub fn resources(&self) -> std::path::PathBuf {
        match &self.import {
            Import::V2(i) => i.resource_path(),
            Import::V3(i) => i.resource_path(),
        }
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<()> {
        let owned: Vec<std::ffi::CString> = values
            .iter()
            .map(|v| std::ffi::CString::new(*v).unwrap_or_default())
            .collect();
        let r = both!(&mut self.instance, i => i.set_string(vrs, &owned), j => j.set_string(vrs, &owned));
        self.check(|| "fmi2SetString".into(), r)
    }

    /// Sets one start value given as text, converted for the variable's type (numbers,
    /// true/false, enumeration item names).
    pub fn set_text(&mut self, v: &ScalarVariable, text: &str) -> Result<()> {
        match parse_value(v, text).map_err(|why| anyhow!(why))? {
            Scalar::Real(x) => self.set_real(&[v.value_reference], &[x]),
            Scalar::Integer(x) => self.set_integer(&[v.value_reference], &[x]),
            Scalar::Boolean(x) => self.set_boolean(&[v.value_reference], &[i32::from(x)]),
            Scalar::String(x) => self.set_string(&[v.value_reference], &[x.as_str()]),
        }
    }
}

/// The FMI 3.0 FMU at `fmu` unpacked and imported with the `fmi` crate, which reads the
/// description `xml` into its own schema types. fmi-schema 0.8 refuses the standard's
/// `unit` and `displayUnit` attributes of Float64 variables (its strict parser does not
/// declare them), so its copy of the text goes without them; the master reads the units
/// from the full text with the shared reader.
fn import3(fmu: &Path, xml: &str) -> std::result::Result<Fmi3Import, fmi::Error> {
    let file = std::fs::File::open(fmu)?;
    let mut archive = zip::ZipArchive::new(file)?;
    let dir = tempfile::Builder::new().prefix("fmi-rs").tempdir()?;
    archive.extract(&dir)?;
    let mut plain = xml.to_string();
    for attribute in [" unit=\"", " displayUnit=\""] {
        while let Some(at) = plain.find(attribute) {
            let value = at + attribute.len();
            let end = plain[value..]
                .find('"')
                .map_or(plain.len(), |e| value + e + 1);
            plain.replace_range(at..end, "");
        }
    }
    Fmi3Import::new(dir, &plain)
}

/// A path in a message is the unpacked temporary file; the label already names it.
fn strip_path(message: &str, path: &Path) -> String {
    message
        .strip_prefix(&format!("{}: ", path.display()))
        .unwrap_or(message)
        .to_string()
}

/// A value converted for a variable's type.
#[derive(Debug, Clone, PartialEq)]
pub enum Scalar {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// `text` as a value of `v`: a number, an integer, true/false, an enumeration item (by
/// name or number), or a string.
pub fn parse_value(v: &ScalarVariable, text: &str) -> std::result::Result<Scalar, String> {
    let text = text.trim();
    match v.ty {
        VarType::Real => text
            .parse()
            .map(Scalar::Real)
            .map_err(|_| format!("\"{text}\" is not a number")),
        VarType::Integer => text
            .parse()
            .map(Scalar::Integer)
            .map_err(|_| format!("\"{text}\" is not an integer")),
        VarType::Enumeration => {
            if let Ok(x) = text.parse() {
                return Ok(Scalar::Integer(x));
            }
            v.items
                .iter()
                .find(|(n, _)| n == text)
                .map(|(_, x)| Scalar::Integer(*x))
                .ok_or_else(|| {
                    let names: Vec<&str> = v.items.iter().map(|(n, _)| n.as_str()).collect();
                    format!("\"{text}\" is not one of {}", names.join(", "))
                })
        }
        VarType::Boolean => match text {
            "true" | "1" => Ok(Scalar::Boolean(true)),
            "false" | "0" => Ok(Scalar::Boolean(false)),
            _ => Err(format!("\"{text}\" is not true or false")),
        },
        VarType::String => Ok(Scalar::String(text.to_string())),
    }
}
