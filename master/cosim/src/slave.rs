//! One FMU instance in the system, imported with the `fmi` crate (rust-fmi); its
//! variables and ModelStructure as the shared modelDescription reader gives them (FMI
//! 3.0 arrays as their elements). FMI 2.0 and FMI 3.0, Co-Simulation and Model Exchange
//! (integrated here). Values are read and written in batches through [`Access`], each
//! variable with its own type's function.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Result, anyhow};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, Instance};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::{InstanceCS as Instance3, InstanceME as Instance3Me};
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _};
use fmi::traits::FmiImport;
use fmi::{CS, ME};
use model_description::read::{ModelDescription, ScalarVariable, VarType};

use crate::access::{Access, Failed, Handle, Ty, ty_of};
use crate::fmu_log;
use crate::integrator::Integrated;

pub struct Slave {
    pub name: String,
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

/// The instance: Co-Simulation (it steps itself) or Model Exchange (integrated here), of
/// either version (FMI 3.0 boxed: its function table is large).
enum Kind {
    Cs(Instance<CS>),
    Me(Integrated<Instance<ME>>),
    Cs3(Box<Instance3>),
    Me3(Box<Integrated<Instance3Me>>),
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
            Kind::Cs3($j) => {
                let $j = &mut **$j;
                $call3.map(|_| ()).map_err(|e| e.to_string())
            }
            Kind::Me3(m) => {
                let $j = &mut m.instance;
                $call3.map(|_| ()).map_err(|e| e.to_string())
            }
        }
    };
}

/// An FMU unpacked, its modelDescription read and its library checked: the slow part of
/// loading, which may run on any thread (several FMUs unpack in parallel).
///
/// Instances made from one `Unpacked` share its folder, so the operating system loads
/// the FMU's library once however many instances (on however many threads) there are.
pub struct Unpacked {
    name: String,
    label: String,
    description: ModelDescription,
    import: Import,
    /// Instantiate for Model Exchange (the SSD's `implementation="ModelExchange"`).
    exchange: bool,
}

impl Unpacked {
    /// The instance name it is unpacked for.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its modelDescription, read when unpacking.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// Instantiates the FMU (on the thread that will drive it); a Model Exchange FMU is
    /// integrated with `solver`.
    pub fn instantiate(&self, solver: crate::integrator::Solver) -> Result<Slave> {
        let Unpacked {
            name,
            label,
            description,
            import,
            exchange,
        } = self;
        let (name, label, description) = (name.clone(), label.clone(), description.clone());
        let failed = |e: fmi::Error| {
            let function = match (import, exchange) {
                (Import::V2(_), _) => "fmi2Instantiate",
                (Import::V3(_), false) => "fmi3InstantiateCoSimulation",
                (Import::V3(_), true) => "fmi3InstantiateModelExchange",
            };
            anyhow!(
                "{label}: {function} failed: {e}{}",
                fmu_log::last_error(&name)
            )
        };
        let states = description
            .variables
            .iter()
            .filter(|v| v.derivative.is_some())
            .count();
        let indicators = description.event_indicators;
        let instance = match (import, *exchange) {
            (Import::V2(import), true) => {
                let me: Instance<ME> = import.instantiate_me(&name, false, true).map_err(failed)?;
                Kind::Me(Integrated::new(
                    me,
                    &crate::integrator::FMI2,
                    states,
                    indicators,
                    solver,
                ))
            }
            (Import::V2(import), false) => {
                Kind::Cs(import.instantiate_cs(&name, false, true).map_err(failed)?)
            }
            (Import::V3(import), true) => {
                let me = import.instantiate_me(&name, false, true).map_err(failed)?;
                Kind::Me3(Box::new(Integrated::new(
                    me,
                    &crate::integrator::FMI3,
                    states,
                    indicators,
                    solver,
                )))
            }
            (Import::V3(import), false) => Kind::Cs3(Box::new(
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
        Ok(Slave {
            name,
            label,
            experiment: (0.0, None),
            description,
            by_name,
            instance,
            import: import.clone(),
        })
    }
}

/// The FMU's interface the master will instantiate, checked against what it has.
fn identifier(md: &ModelDescription, exchange: bool, label: &str) -> Result<String> {
    if exchange {
        return md.model_exchange.clone().ok_or_else(|| {
            anyhow!(
                "{label}: the system asks for Model Exchange (implementation=\"ModelExchange\"), \
                 but the FMU has no <ModelExchange>"
            )
        });
    }
    match (&md.co_simulation, &md.scheduled_execution) {
        (Some(cs), _) => Ok(cs.model_identifier.clone()),
        (None, Some(_)) => Err(anyhow!(
            "{label}: the FMU is Scheduled Execution only, which this master does not run \
             (it runs Co-Simulation and Model Exchange)"
        )),
        (None, None) => Err(anyhow!("{label}: not a Co-Simulation FMU")),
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
        if let Some(v) = description.clocked() {
            let what = if v.ty == VarType::Clock {
                format!("{} is a Clock", v.name)
            } else {
                format!("{} is clocked (clocks=\"…\")", v.name)
            };
            return Err(anyhow!(
                "{label}: {what}; this master does not run FMI 3.0 Clocks or clocked \
                 variables (their activations need Scheduled Execution or Co-Simulation's \
                 Event Mode, which it does not drive)"
            ));
        }
        let identifier = identifier(&description, exchange, label)?;
        let cannot = |e: fmi::Error| anyhow!("{label}: cannot import the FMU: {e}");
        let (import, library) = if description.fmi_version == "2.0" {
            let import: Fmi2Import = fmi::import::from_path(fmu).map_err(cannot)?;
            let lib = import.archive_path().join(
                import
                    .shared_lib_path(&identifier)
                    .map_err(|e| anyhow!("{label}: {e}"))?,
            );
            (Import::V2(Arc::new(import)), lib)
        } else {
            let import = import3(fmu, &xml).map_err(cannot)?;
            let lib = import.archive_path().join(
                import
                    .shared_lib_path(&identifier)
                    .map_err(|e| anyhow!("{label}: {e}"))?,
            );
            (Import::V3(Arc::new(import)), lib)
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

    pub fn is_fmi3(&self) -> bool {
        matches!(self.import, Import::V3(_))
    }

    pub fn can_vary_step(&self) -> bool {
        self.is_model_exchange()
            || self
                .description
                .co_simulation
                .as_ref()
                .is_some_and(|cs| cs.can_handle_variable_communication_step_size)
    }

    /// Integrated here (Model Exchange), not stepping itself.
    pub fn is_model_exchange(&self) -> bool {
        matches!(self.instance, Kind::Me(_) | Kind::Me3(_))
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
        if self.is_fmi3() {
            fmi3.to_string()
        } else {
            fmi2.to_string()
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
            Kind::Cs3(_) | Kind::Me3(_) => Ok(()),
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
        let t0 = self.experiment.0;
        let started = match &mut self.instance {
            Kind::Me(m) => m.start(t0),
            Kind::Me3(m) => m.start(t0),
            _ => Ok(()),
        };
        started.map_err(|e| anyhow!("{}: {e}{}", self.name, fmu_log::last_error(&self.name)))
    }

    /// One communication step from `t` over `h`; `Some(time)` when the FMU asked to end
    /// the simulation (FMI 2.0: fmi2Discard with fmi2Terminated; FMI 3.0:
    /// terminateSimulation), at that time.
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Option<f64>> {
        let integrated = match &mut self.instance {
            Kind::Cs(i) => {
                let r = match i.do_step(t, h, true) {
                    Ok(_) => Ok(()),
                    Err(fmi::fmi2::Fmi2Error::Discard) if i.terminated().unwrap_or(false) => {
                        return Ok(Some(i.last_successful_time().unwrap_or(t + h)));
                    }
                    Err(e) => Err(e.to_string()),
                };
                return self
                    .check(|| format!("fmi2DoStep at t = {t} s"), r)
                    .map(|()| None);
            }
            Kind::Cs3(i) => {
                let (mut event, mut stop, mut early, mut last) = (false, false, false, t);
                let r = i
                    .do_step(t, h, true, &mut event, &mut stop, &mut early, &mut last)
                    .map(|_| ())
                    .map_err(|e| e.to_string());
                self.check(|| format!("fmi3DoStep at t = {t} s"), r)?;
                if stop {
                    return Ok(Some(last));
                }
                if early {
                    return Err(anyhow!(
                        "{}: fmi3DoStep at t = {t} s returned early at {last} s; this master \
                         does not allow early returns (earlyReturnAllowed is false)",
                        self.name
                    ));
                }
                return Ok(None);
            }
            Kind::Me(m) => m.step(t, h).map(|()| m.ended),
            Kind::Me3(m) => m.step(t, h).map(|()| m.ended),
        };
        integrated.map_err(|e| {
            anyhow!(
                "{}: integrating from t = {t} s: {e}{}",
                self.name,
                fmu_log::last_error(&self.name)
            )
        })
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

    /// How the variables at `positions` (all of kind `ty`) are read and written.
    pub fn access(&self, positions: &[usize], ty: Ty) -> Access {
        Access::new(&self.description, positions, ty, self.is_fmi3())
    }

    fn handle(&mut self) -> Handle<'_> {
        match &mut self.instance {
            Kind::Cs(i) => Handle::V2(i),
            Kind::Me(m) => Handle::V2(&mut m.instance),
            Kind::Cs3(i) => Handle::V3(&mut **i),
            Kind::Me3(m) => Handle::V3(&mut m.instance),
        }
    }

    /// The result of a batch call, with the FMU's last logged error.
    #[inline]
    fn called(&self, r: std::result::Result<(), Failed>) -> Result<()> {
        r.map_err(|f| {
            anyhow!(
                "{}: {} failed ({}){}",
                self.name,
                f.function,
                f.message,
                fmu_log::last_error(&self.name)
            )
        })
    }

    #[inline]
    pub fn get_reals(&mut self, a: &mut Access, out: &mut [f64]) -> Result<()> {
        let r = a.get_reals(self.handle(), out);
        self.called(r)
    }

    #[inline]
    pub fn set_reals(&mut self, a: &mut Access, values: &[f64]) -> Result<()> {
        let r = a.set_reals(self.handle(), values);
        self.called(r)
    }

    pub fn get_integers(&mut self, a: &mut Access, out: &mut [i128]) -> Result<()> {
        let r = a.get_integers(self.handle(), out);
        self.called(r)
    }

    pub fn set_integers(&mut self, a: &mut Access, values: &[i128]) -> Result<()> {
        let r = a.set_integers(self.handle(), values);
        self.called(r)
    }

    pub fn get_booleans(&mut self, a: &mut Access, out: &mut [bool]) -> Result<()> {
        let r = a.get_booleans(self.handle(), out);
        self.called(r)
    }

    pub fn set_booleans(&mut self, a: &mut Access, values: &[bool]) -> Result<()> {
        let r = a.set_booleans(self.handle(), values);
        self.called(r)
    }

    pub fn get_strings(&mut self, a: &mut Access, out: &mut [String]) -> Result<()> {
        let r = a.get_strings(self.handle(), out);
        self.called(r)
    }

    pub fn set_strings(&mut self, a: &mut Access, values: &[String]) -> Result<()> {
        let r = a.set_strings(self.handle(), values);
        self.called(r)
    }

    pub fn get_binaries(&mut self, a: &mut Access, out: &mut [Vec<u8>]) -> Result<()> {
        let r = a.get_binaries(self.handle(), out);
        self.called(r)
    }

    pub fn set_binaries(&mut self, a: &mut Access, values: &[Vec<u8>]) -> Result<()> {
        let r = a.set_binaries(self.handle(), values);
        self.called(r)
    }

    /// The positions of the variables with value references `vrs` (scalars: the callers
    /// read their own FMUs' variables by reference).
    fn positions_of(&self, vrs: &[u32]) -> Result<Vec<usize>> {
        vrs.iter()
            .map(|&vr| {
                self.description
                    .variables
                    .iter()
                    .position(|v| v.value_reference == vr && v.element.is_none())
                    .ok_or_else(|| {
                        anyhow!(
                            "{}: value reference {vr} names no scalar variable",
                            self.name
                        )
                    })
            })
            .collect()
    }

    /// Reals by value reference (scalar variables).
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        let mut a = self.access(&self.positions_of(vrs)?, Ty::Real);
        self.get_reals(&mut a, out)
    }

    /// Integers by value reference (scalar variables).
    pub fn get_integer(&mut self, vrs: &[u32]) -> Result<Vec<i128>> {
        let mut a = self.access(&self.positions_of(vrs)?, Ty::Integer);
        let mut out = vec![0; vrs.len()];
        self.get_integers(&mut a, &mut out)?;
        Ok(out)
    }

    /// Strings by value reference (scalar variables).
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        let mut a = self.access(&self.positions_of(vrs)?, Ty::String);
        let mut out = vec![String::new(); vrs.len()];
        self.get_strings(&mut a, &mut out)?;
        Ok(out)
    }

    /// The current value of the variable at `position`.
    pub fn value(&mut self, position: usize) -> Result<Scalar> {
        let v = &self.description.variables[position];
        let ty = ty_of(v).ok_or_else(|| anyhow!("{}: {} is a Clock", self.name, v.name))?;
        let mut a = self.access(&[position], ty);
        Ok(match ty {
            Ty::Real => {
                let mut x = [0.0];
                self.get_reals(&mut a, &mut x)?;
                Scalar::Real(x[0])
            }
            Ty::Integer => {
                let mut x = [0];
                self.get_integers(&mut a, &mut x)?;
                Scalar::Integer(x[0])
            }
            Ty::Boolean => {
                let mut x = [false];
                self.get_booleans(&mut a, &mut x)?;
                Scalar::Boolean(x[0])
            }
            Ty::String => {
                let mut x = [String::new()];
                self.get_strings(&mut a, &mut x)?;
                Scalar::String(std::mem::take(&mut x[0]))
            }
            Ty::Binary => {
                let mut x = [Vec::new()];
                self.get_binaries(&mut a, &mut x)?;
                Scalar::Binary(std::mem::take(&mut x[0]))
            }
        })
    }

    /// Sets the variable at `position` to `value` (of its kind).
    pub fn set_value(&mut self, position: usize, value: &Scalar) -> Result<()> {
        let v = &self.description.variables[position];
        let ty = ty_of(v).ok_or_else(|| anyhow!("{}: {} is a Clock", self.name, v.name))?;
        let mut a = self.access(&[position], ty);
        match value {
            Scalar::Real(x) => self.set_reals(&mut a, &[*x]),
            Scalar::Integer(x) => self.set_integers(&mut a, &[*x]),
            Scalar::Boolean(x) => self.set_booleans(&mut a, &[*x]),
            Scalar::String(x) => self.set_strings(&mut a, std::slice::from_ref(x)),
            Scalar::Binary(x) => self.set_binaries(&mut a, std::slice::from_ref(x)),
        }
    }

    /// The FMU's unpacked resources folder.
    pub fn resources(&self) -> std::path::PathBuf {
        match &self.import {
            Import::V2(i) => i.resource_path(),
            Import::V3(i) => i.resource_path(),
        }
    }

    /// Sets one start value given as text, converted for the variable's type (numbers,
    /// true/false, enumeration item names, hexadecimal bytes).
    pub fn set_text(&mut self, position: usize, text: &str) -> Result<()> {
        let value =
            parse_value(&self.description.variables[position], text).map_err(|why| anyhow!(why))?;
        self.set_value(position, &value)
    }
}

/// The FMI 3.0 FMU at `fmu` unpacked and imported with the `fmi` crate, which reads the
/// description `xml` into its own schema types. fmi-schema 0.8 refuses the standard's
/// `unit` and `displayUnit` attributes of Float64 variables (its strict parser does not
/// declare them), and calls the ampere exponent of a `BaseUnit` `a` where the standard
/// says `A`; so its copy of the text goes without the first and with `a` for `A`. The
/// master reads the units from the full text with the shared reader.
fn import3(fmu: &Path, xml: &str) -> std::result::Result<Fmi3Import, fmi::Error> {
    let file = std::fs::File::open(fmu)?;
    let mut archive = zip::ZipArchive::new(file)?;
    let dir = tempfile::Builder::new().prefix("fmi-rs").tempdir()?;
    archive.extract(&dir)?;
    mirror_resources(dir.path())?;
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
    let mut from = 0;
    while let Some(at) = plain[from..].find("<BaseUnit").map(|i| from + i) {
        let end = plain[at..].find('>').map_or(plain.len(), |e| at + e);
        let element = plain[at..end].replace(" A=\"", " a=\"");
        plain.replace_range(at..end, &element);
        from = at + element.len();
    }
    Fmi3Import::new(dir, &plain)
}

/// FMI 3.0 gives an FMU its resources as a path "with a trailing file separator", but
/// rust-fmi 0.8 passes `…/resources` without one, so an FMU that appends a file name to
/// it (as the Reference FMUs do) opens `…/resourcesy.txt`. Each entry of `resources/`
/// gets a sibling link of that concatenated name, so both readings of the path find it.
fn mirror_resources(dir: &Path) -> std::io::Result<()> {
    let resources = dir.join("resources");
    let Ok(entries) = std::fs::read_dir(&resources) else {
        return Ok(());
    };
    for entry in entries {
        let entry = entry?;
        let mut name = std::ffi::OsString::from("resources");
        name.push(entry.file_name());
        let link = dir.join(name);
        if link.exists() {
            continue;
        }
        #[cfg(unix)]
        std::os::unix::fs::symlink(entry.path(), &link)?;
        #[cfg(not(unix))]
        if entry.file_type()?.is_file() {
            std::fs::copy(entry.path(), &link)?;
        }
    }
    Ok(())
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
    /// Every FMI integer type (and enumerations) fits.
    Integer(i128),
    Boolean(bool),
    String(String),
    Binary(Vec<u8>),
}

/// `hex` (two hexadecimal digits per byte, as FMI 3.0 and SSP write binaries) as bytes.
pub fn from_hex(hex: &str) -> std::result::Result<Vec<u8>, String> {
    let digits = hex.trim();
    if !digits.len().is_multiple_of(2) || !digits.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(format!(
            "\"{digits}\" is not hexadecimal bytes (two digits 0-9, a-f per byte)"
        ));
    }
    (0..digits.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&digits[i..i + 2], 16).map_err(|e| e.to_string()))
        .collect()
}

/// Bytes as lowercase hexadecimal, two digits each.
pub fn to_hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `x` checked against the range of `v`'s integer type.
pub fn integer_value(v: &ScalarVariable, x: i128) -> std::result::Result<Scalar, String> {
    match v.primitive.integer_range() {
        Some((lo, hi)) if x < lo || x > hi => Err(format!(
            "{x} is outside the range of {} ({lo} to {hi})",
            v.primitive.name()
        )),
        _ => Ok(Scalar::Integer(x)),
    }
}

/// `text` as a value of `v`: a number, an integer (within its type's range),
/// true/false, an enumeration item (by name or number), a string, or hexadecimal bytes.
pub fn parse_value(v: &ScalarVariable, text: &str) -> std::result::Result<Scalar, String> {
    let text = text.trim();
    match v.ty {
        VarType::Real => text
            .parse()
            .map(Scalar::Real)
            .map_err(|_| format!("\"{text}\" is not a number")),
        VarType::Integer => text
            .parse::<i128>()
            .map_err(|_| format!("\"{text}\" is not an integer"))
            .and_then(|x| integer_value(v, x)),
        VarType::Enumeration => {
            if let Ok(x) = text.parse::<i128>() {
                return integer_value(v, x);
            }
            v.items
                .iter()
                .find(|(n, _)| n == text)
                .map(|(_, x)| Scalar::Integer(i128::from(*x)))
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
        VarType::Binary => from_hex(text).map(Scalar::Binary),
        VarType::Clock => Err(format!("{} is a Clock, which takes no value", v.name)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::read::Primitive;

    fn variable(ty: VarType, primitive: Primitive) -> ScalarVariable {
        ScalarVariable {
            name: "v".into(),
            value_reference: 1,
            ty,
            primitive,
            causality: model_description::Causality::Input,
            variability: model_description::Variability::Discrete,
            start: None,
            unit: None,
            items: vec![("big".into(), 5_000_000_000)],
            derivative: None,
            element: None,
            clocks: Vec::new(),
            description: None,
        }
    }

    #[test]
    fn values_are_checked_against_their_type() {
        let int8 = variable(VarType::Integer, Primitive::Int8);
        assert_eq!(parse_value(&int8, "-128"), Ok(Scalar::Integer(-128)));
        let err = parse_value(&int8, "300").unwrap_err();
        assert_eq!(err, "300 is outside the range of Int8 (-128 to 127)");
        let u64 = variable(VarType::Integer, Primitive::UInt64);
        assert_eq!(
            parse_value(&u64, "18446744073709551615"),
            Ok(Scalar::Integer(u64::MAX.into()))
        );
        assert!(parse_value(&u64, "-1").is_err());
        let e = variable(VarType::Enumeration, Primitive::Int64);
        assert_eq!(parse_value(&e, "big"), Ok(Scalar::Integer(5_000_000_000)));
        let b = variable(VarType::Binary, Primitive::Binary);
        assert_eq!(
            parse_value(&b, "666f6F"),
            Ok(Scalar::Binary(b"foo".to_vec()))
        );
        assert!(
            parse_value(&b, "66f")
                .unwrap_err()
                .contains("not hexadecimal")
        );
        assert_eq!(to_hex(b"foo"), "666f6f");
    }
}
