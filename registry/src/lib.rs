//! The registry of the models quadfmu ships (`models.toml` at the top of the tree), compiled
//! in: the packager's lists, `quadfmu compare`'s controllers and the tests read it here, so
//! one entry adds a model everywhere.

use std::sync::OnceLock;

use serde::Deserialize;

/// The registry as written, checked by this crate's tests (so the parse below cannot fail
/// in a build whose tests pass).
pub const SOURCE: &str = include_str!("../../models.toml");

/// What a model is, which decides where it sits in a system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    Plant,
    Trajectory,
    Controller,
    Environment,
    /// A bridge to real flight software.
    FlightStack,
    /// Between a reference and a controller: avoidance, swarm coordination.
    Guidance,
}

impl std::fmt::Display for Kind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Kind::Plant => "plant",
            Kind::Trajectory => "trajectory",
            Kind::Controller => "controller",
            Kind::Environment => "environment",
            Kind::FlightStack => "flight-stack",
            Kind::Guidance => "guidance",
        })
    }
}

/// A set of ports a model keeps, so a system swaps one such model for another by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Contract {
    /// The controller ports every law has: the reference and the measured state in,
    /// `omega_cmd[1..4]` out (docs/your-controller.md).
    DropInController,
}

/// One model: an FMU and the crates it is built from.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// The FMU's model name and identifier: `NAME.fmu`.
    pub name: String,
    pub kind: Kind,
    /// The model's crate folder; the crate is named after its last component.
    #[serde(rename = "crate")]
    pub krate: String,
    /// The cdylib crate folder packaged as the FMU.
    pub export: String,
    /// A folder whose files go into the FMU's `resources/`.
    #[serde(default)]
    pub resources: Option<String>,
    #[serde(default)]
    pub implements: Vec<Contract>,
    /// The user's page for the model.
    pub docs: String,
}

impl Model {
    /// The export crate's package name (its folder's name).
    pub fn export_package(&self) -> &str {
        last(&self.export)
    }

    /// The model crate's package name.
    pub fn package(&self) -> &str {
        last(&self.krate)
    }

    /// The file name of the export crate's Linux library, `lib<crate>.so`.
    pub fn library(&self) -> String {
        format!("lib{}.so", self.export_package().replace('-', "_"))
    }

    pub fn keeps(&self, contract: Contract) -> bool {
        self.implements.contains(&contract)
    }
}

fn last(folder: &str) -> &str {
    folder.rsplit('/').next().unwrap_or(folder)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    model: Vec<Model>,
}

/// Reads a registry and checks what TOML cannot say: names unique, one plant and one
/// trajectory, every drop-in controller a controller.
pub fn parse(text: &str) -> Result<Vec<Model>, String> {
    let file: File = toml::from_str(text).map_err(|e| format!("models.toml: {e}"))?;
    let models = file.model;
    for (i, m) in models.iter().enumerate() {
        if models[..i].iter().any(|o| o.name == m.name) {
            return Err(format!(
                "models.toml: the model name {} is registered twice",
                m.name
            ));
        }
        if m.name.is_empty() || !m.name.chars().all(|c| c.is_ascii_alphanumeric()) {
            return Err(format!(
                "models.toml: the model name {:?} is not a plain identifier",
                m.name
            ));
        }
        if m.keeps(Contract::DropInController) && m.kind != Kind::Controller {
            return Err(format!(
                "models.toml: {} keeps the drop-in-controller ports but is a {:?}",
                m.name, m.kind
            ));
        }
    }
    for kind in [Kind::Plant, Kind::Trajectory] {
        let n = models.iter().filter(|m| m.kind == kind).count();
        if n != 1 {
            return Err(format!("models.toml: {n} models of kind {kind:?}, not one"));
        }
    }
    Ok(models)
}

/// Every registered model, in the registry's order.
pub fn models() -> &'static [Model] {
    static MODELS: OnceLock<Vec<Model>> = OnceLock::new();
    // The compiled-in text is checked by this crate's tests: a failure here is a tree
    // whose tests fail.
    MODELS.get_or_init(|| parse(SOURCE).expect("models.toml"))
}

/// The model called `name`.
pub fn model(name: &str) -> Option<&'static Model> {
    models().iter().find(|m| m.name == name)
}

/// The models of one kind, in the registry's order.
pub fn of_kind(kind: Kind) -> impl Iterator<Item = &'static Model> {
    models().iter().filter(move |m| m.kind == kind)
}

/// The controllers that keep the drop-in ports, in the order every table lists them.
pub fn drop_in_controllers() -> impl Iterator<Item = &'static Model> {
    models()
        .iter()
        .filter(|m| m.keeps(Contract::DropInController))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_registry_reads_and_names_sixteen_models() {
        let models = parse(SOURCE).unwrap();
        assert_eq!(models.len(), 16);
        assert_eq!(model("Avoidance").unwrap().kind, Kind::Guidance);
        assert_eq!(model("FlightStack").unwrap().kind, Kind::FlightStack);
        assert_eq!(Kind::FlightStack.to_string(), "flight-stack");
        assert_eq!(model("Swarm").unwrap().kind, Kind::Guidance);
        assert_eq!(model("Swarm").unwrap().package(), "swarm");
        assert_eq!(model("Quadrotor").unwrap().library(), "libquadrotor_fmu.so");
        assert_eq!(model("Quadrotor").unwrap().package(), "plant");
        let laws: Vec<&str> = drop_in_controllers().map(|m| m.name.as_str()).collect();
        assert_eq!(
            laws,
            [
                "CascadedPid",
                "Se3Geometric",
                "Lqr",
                "SlidingMode",
                "Backstepping",
                "Mpc"
            ]
        );
    }

    #[test]
    fn every_folder_it_names_exists() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        for m in models() {
            for folder in [&m.krate, &m.export]
                .into_iter()
                .chain(m.resources.as_ref())
            {
                assert!(root.join(folder).is_dir(), "{}: no folder {folder}", m.name);
            }
            assert!(
                root.join(&m.docs).is_file(),
                "{}: no page {}",
                m.name,
                m.docs
            );
            for (folder, package) in [(&m.krate, m.package()), (&m.export, m.export_package())] {
                let manifest = std::fs::read_to_string(root.join(folder).join("Cargo.toml"))
                    .unwrap_or_else(|e| panic!("{}: {folder}/Cargo.toml: {e}", m.name));
                assert!(
                    manifest.contains(&format!("name = \"{package}\"")),
                    "{}: {folder}'s crate is not named {package}",
                    m.name
                );
            }
        }
    }

    #[test]
    fn what_toml_cannot_say_is_refused() {
        let one = |name: &str, kind: &str, extra: &str| {
            format!(
                "[[model]]\nname = \"{name}\"\nkind = \"{kind}\"\ncrate = \"c\"\nexport = \"e\"\ndocs = \"d\"\n{extra}\n"
            )
        };
        let base = one("P", "plant", "") + &one("T", "trajectory", "");
        let twice = base.clone() + &one("P", "controller", "");
        assert!(parse(&twice).unwrap_err().contains("P is registered twice"));
        let wrong =
            base.clone() + &one("W", "environment", "implements = [\"drop-in-controller\"]");
        assert!(
            parse(&wrong)
                .unwrap_err()
                .contains("W keeps the drop-in-controller ports")
        );
        let spaced = base.clone() + &one("A B", "controller", "");
        assert!(
            parse(&spaced)
                .unwrap_err()
                .contains("not a plain identifier")
        );
        let no_plant = one("T", "trajectory", "");
        assert!(
            parse(&no_plant)
                .unwrap_err()
                .contains("0 models of kind Plant")
        );
        let unknown = base
            + "[[model]]\nname = \"X\"\nkind = \"controller\"\ncrate = \"c\"\nexport = \"e\"\ndocs = \"d\"\ncolour = 1\n";
        assert!(parse(&unknown).unwrap_err().contains("colour"));
    }
}
