//! One FMU instance in the system, imported with the `fmi` crate (rust-fmi); its
//! variables and ModelStructure as the shared modelDescription reader gives them.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Result, anyhow};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, Instance};
use fmi::{CS, ME};

use crate::exchange::Integrated;
use fmi::traits::FmiImport;
use model_description::read::{ModelDescription, ScalarVariable, VarType};

use crate::fmu_log;

pub struct Slave {
    pub name: String,
    /// How messages name it: `instance (archive.ssp:resources/X.fmu)`.
    pub label: String,
    pub description: ModelDescription,
    by_name: HashMap<String, usize>,
    instance: Kind,
    /// The unpacked FMU; must outlive the instance.
    import: Arc<Fmi2Import>,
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
}

/// `f(instance)` on whichever instance a slave holds (the calls both interfaces share).
macro_rules! both {
    ($kind:expr, $i:ident => $call:expr) => {
        match $kind {
            Kind::Cs($i) => $call,
            Kind::Me(m) => {
                let $i = &mut m.instance;
                $call
            }
        }
    };
}

pub struct Unpacked {
    name: String,
    label: String,
    description: ModelDescription,
    import: Arc<Fmi2Import>,
    /// Instantiate for Model Exchange (the SSD's `implementation="ModelExchange"`).
    exchange: bool,
}

impl Unpacked {
    /// Instantiates the FMU (on the thread that will drive it).
    pub fn instantiate(&self) -> Result<Slave> {
        let Unpacked {
            name,
            label,
            description,
            import,
            exchange,
        } = self;
        let (name, label, description) = (name.clone(), label.clone(), description.clone());
        let failed = |e: fmi::Error| {
            anyhow!(
                "{label}: fmi2Instantiate failed: {e}{}",
                fmu_log::last_error(&name)
            )
        };
        let instance = if *exchange {
            let states = description
                .variables
                .iter()
                .filter(|v| v.derivative.is_some())
                .count();
            let me: Instance<ME> = import.instantiate_me(&name, false, true).map_err(failed)?;
            Kind::Me(Integrated::new(me, states, description.event_indicators))
        } else {
            Kind::Cs(import.instantiate_cs(&name, false, true).map_err(failed)?)
        };
        let by_name = description
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        Ok(Slave {
            name,
            label,
            description,
            by_name,
            instance,
            import: Arc::clone(import),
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
                .ok_or_else(|| anyhow!("{label}: not an FMI 2.0 Co-Simulation FMU"))?
                .model_identifier
                .clone()
        };
        if description.fmi_version != "2.0" {
            return Err(anyhow!(
                "{label}: FMI {} is not supported (FMI 2.0 only)",
                description.fmi_version
            ));
        }
        let import: Fmi2Import = fmi::import::from_path(fmu)
            .map_err(|e| anyhow!("{label}: cannot import the FMU: {e}"))?;
        let library = import.archive_path().join(
            import
                .shared_lib_path(&identifier)
                .map_err(|e| anyhow!("{label}: {e}"))?,
        );
        crate::python_host::prepare(&library).map_err(|e| anyhow!("{label}: {e}"))?;
        Ok(Unpacked {
            name: name.to_string(),
            label: label.to_string(),
            description,
            import: Arc::new(import),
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
        result: std::result::Result<fmi::fmi2::Fmi2Res, fmi::fmi2::Fmi2Error>,
    ) -> Result<()> {
        match result {
            Ok(_) => Ok(()),
            Err(e) => Err(anyhow!(
                "{}: {} failed ({e}){}",
                self.name,
                what(),
                fmu_log::last_error(&self.name)
            )),
        }
    }

    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<()> {
        let r = both!(&mut self.instance, i => i.setup_experiment(None, start, stop));
        self.check(|| "fmi2SetupExperiment".into(), r)
    }

    pub fn enter_initialization(&mut self) -> Result<()> {
        let r = both!(&mut self.instance, i => i.enter_initialization_mode());
        self.check(|| "fmi2EnterInitializationMode".into(), r)
    }

    pub fn exit_initialization(&mut self) -> Result<()> {
        let r = both!(&mut self.instance, i => i.exit_initialization_mode());
        self.check(|| "fmi2ExitInitializationMode".into(), r)?;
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
                let r = i.do_step(t, h, true);
                self.check(|| format!("fmi2DoStep at t = {t} s"), r)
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
        let r = both!(&mut self.instance, i => i.terminate());
        self.check(|| "fmi2Terminate".into(), r)
    }

    /// fmi2Reset: back to the state after instantiation, every variable at its start.
    pub fn reset(&mut self) -> Result<()> {
        let r = both!(&mut self.instance, i => i.reset());
        self.check(|| "fmi2Reset".into(), r)
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        let r = both!(&mut self.instance, i => i.get_real(vrs, out));
        self.check(|| "fmi2GetReal".into(), r)
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        let r = both!(&mut self.instance, i => i.set_real(vrs, values));
        self.check(|| "fmi2SetReal".into(), r)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        let r = both!(&mut self.instance, i => i.get_integer(vrs, out));
        self.check(|| "fmi2GetInteger".into(), r)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        let r = both!(&mut self.instance, i => i.set_integer(vrs, values));
        self.check(|| "fmi2SetInteger".into(), r)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        let r = both!(&mut self.instance, i => i.get_boolean(vrs, out));
        self.check(|| "fmi2GetBoolean".into(), r)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        let r = both!(&mut self.instance, i => i.set_boolean(vrs, values));
        self.check(|| "fmi2SetBoolean".into(), r)
    }

    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        let mut out = vec![std::ffi::CString::default(); vrs.len()];
        let r = both!(&mut self.instance, i => i.get_string(vrs, &mut out));
        self.check(
            || "fmi2GetString".into(),
            r.map(|()| fmi::fmi2::Fmi2Res::OK),
        )?;
        Ok(out
            .into_iter()
            .map(|s| s.to_string_lossy().into_owned())
            .collect())
    }

    /// The FMU's unpacked resources folder.
    pub fn resources(&self) -> std::path::PathBuf {
        self.import.resource_path()
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<()> {
        let owned: Vec<std::ffi::CString> = values
            .iter()
            .map(|v| std::ffi::CString::new(*v).unwrap_or_default())
            .collect();
        let r = both!(&mut self.instance, i => i.set_string(vrs, &owned))
            .map(|()| fmi::fmi2::Fmi2Res::OK);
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
