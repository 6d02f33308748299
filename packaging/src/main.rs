//! `quadfmu-package`: turns a model's shared library into an FMU archive.
//!
//! The library is the single source of truth: it is asked for its own
//! modelDescription.xml (and variable docs) through `quadfmu_model_description`, so the
//! archive always describes exactly the binary it carries.
//!
//! ```text
//! quadfmu-package fmu  [LIBRARY...] [--registry LIBDIR] [--out DIR] [--resources ID=DIR]... [--windows DIR] [--fmi3 DIR3]
//!                                               # DIR/<modelIdentifier>.fmu (default target/fmu),
//!                                               # the files of DIR in the resources/ of model ID,
//!                                               # and binaries/win64/ from the DLLs in --windows DIR;
//!                                               # the FMI 3.0 FMU of the same binaries in DIR3
//!                                               # --registry: every model in models.toml, from LIBDIR
//! quadfmu-package docs [LIBRARY...] [--registry LIBDIR] [--out DIR]   # DIR/<modelName>.md (default docs/variables)
//! quadfmu-package models [--cargo]              # the registry: a line per model, or cargo's -p flags
//! quadfmu-package ssp OUT.ssp NAME=FMU... [--name N] [--start T0] [--stop T1] [--step H] [--feed SINK=SOURCE] [--set INSTANCE.NAME=VALUE] [--vehicles N [--spacing D | --circle R] [--shared NAME]] [--model-exchange NAME]
//! ```
//!
//! `ssp` wires the FMUs by equal names: every input is connected to the output of the
//! same name of another component.

use packaging::{archive, library, ssp};

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use library::ModelLibrary;

/// Turns the models' shared libraries into FMUs, their variable docs, and SSP systems.
#[derive(Parser)]
#[command(name = "quadfmu-package", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// DIR/<modelIdentifier>.fmu for each library (FMI 2.0; with --fmi3 the FMI 3.0 FMU of
    /// the same binaries too)
    Fmu(FmuArgs),
    /// DIR/<modelName>.md, each library's variable reference
    Docs(DocsArgs),
    /// An SSP system of FMUs wired by equal names: every input is connected to the output
    /// of the same name of another component
    Ssp(SspArgs),
    /// The models registered in models.toml: name, kind and export crate, a line each
    Models(ModelsArgs),
}

#[derive(Args)]
struct ModelsArgs {
    /// Print the export crates as cargo's package flags (-p NAME ...) instead
    #[arg(long)]
    cargo: bool,
}

#[derive(Args)]
struct FmuArgs {
    /// The models' shared libraries (target/dist/libNAME_fmu.so)
    #[arg(required_unless_present = "registry")]
    libraries: Vec<PathBuf>,
    /// Every model registered in models.toml, its library from this folder, with its
    /// registered resources
    #[arg(long, value_name = "LIBDIR")]
    registry: Option<PathBuf>,
    /// Where the FMUs go
    #[arg(long, default_value = "target/fmu")]
    out: PathBuf,
    /// The files of DIR in the resources/ of the model with this identifier
    #[arg(long, value_name = "ID=DIR", value_parser = id_and_dir)]
    resources: Vec<(String, PathBuf)>,
    /// The Windows DLLs (NAME.dll for libNAME.so), put in binaries/win64/
    #[arg(long, value_name = "DIR")]
    windows: Option<PathBuf>,
    /// Where the FMI 3.0 FMUs of the same binaries go
    #[arg(long, value_name = "DIR")]
    fmi3: Option<PathBuf>,
}

#[derive(Args)]
struct DocsArgs {
    /// The models' shared libraries
    #[arg(required_unless_present = "registry")]
    libraries: Vec<PathBuf>,
    /// Every model registered in models.toml, its library from this folder
    #[arg(long, value_name = "LIBDIR")]
    registry: Option<PathBuf>,
    /// Where the pages go
    #[arg(long, default_value = "docs/variables")]
    out: PathBuf,
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
struct SspArgs {
    /// The system to write
    out: PathBuf,
    /// The components, NAME=path/to.fmu
    #[arg(required = true, value_name = "NAME=FMU", value_parser = component)]
    components: Vec<(String, PathBuf)>,
    /// The system's name [default: OUT's stem]
    #[arg(long)]
    name: Option<String>,
    /// The DefaultExperiment's start time
    #[arg(long, default_value_t = 0.0)]
    start: f64,
    /// The DefaultExperiment's stop time
    #[arg(long, default_value_t = 10.0)]
    stop: f64,
    /// The step (the annotation OMSimulator's FixedStepMaster reads)
    #[arg(long, default_value_t = 1e-3)]
    step: f64,
    /// SINK's inputs come from SOURCE where other components have outputs of the same
    /// names too
    #[arg(long, value_name = "SINK=SOURCE", value_parser = sink_and_source)]
    feed: Vec<(String, String)>,
    /// A start value in the system (a parameter binding, or the FMU copy's start value
    /// for a String or Enumeration of a quadfmu FMU)
    #[arg(long, value_name = "INSTANCE.NAME=VALUE", value_parser = start_value)]
    set: Vec<(String, String, String)>,
    /// N vehicles: every component but the --shared ones once per vehicle (NAME_k), on a
    /// square grid --spacing apart, each vehicle's seed its number
    #[arg(long, value_name = "N")]
    vehicles: Option<usize>,
    /// The formation's spacing (m)
    #[arg(long, default_value_t = 3.0, requires = "vehicles")]
    spacing: f64,
    /// The vehicles evenly on a circle of this radius (m) about the origin instead of a
    /// grid: vehicle 1 on +x, counter-clockwise
    #[arg(
        long,
        value_name = "R",
        requires = "vehicles",
        conflicts_with = "spacing"
    )]
    circle: Option<f64>,
    /// A component all vehicles share (once in the system)
    #[arg(long, value_name = "NAME", requires = "vehicles")]
    shared: Vec<String>,
    /// A component to run as Model Exchange (integrated by the master)
    #[arg(
        long = "model-exchange",
        visible_alias = "exchange",
        value_name = "NAME"
    )]
    model_exchange: Vec<String>,
}

fn id_and_dir(text: &str) -> Result<(String, PathBuf), String> {
    let (id, dir) = text
        .split_once('=')
        .ok_or("expected MODEL_IDENTIFIER=DIR")?;
    Ok((id.to_string(), PathBuf::from(dir)))
}

fn component(text: &str) -> Result<(String, PathBuf), String> {
    let (name, path) = text
        .split_once('=')
        .ok_or("components are given as NAME=path/to.fmu")?;
    Ok((name.to_string(), PathBuf::from(path)))
}

fn sink_and_source(text: &str) -> Result<(String, String), String> {
    let (sink, source) = text.split_once('=').ok_or("give it as SINK=SOURCE")?;
    Ok((sink.to_string(), source.to_string()))
}

fn start_value(text: &str) -> Result<(String, String, String), String> {
    let (lhs, value) = text
        .split_once('=')
        .ok_or("give it as INSTANCE.NAME=VALUE")?;
    let (instance, name) = lhs
        .split_once('.')
        .ok_or("give it as INSTANCE.NAME=VALUE")?;
    Ok((instance.to_string(), name.to_string(), value.to_string()))
}

fn main() -> ExitCode {
    // Usage errors exit 2 (clap's own), failures 1.
    let result = match Cli::parse().command {
        Command::Fmu(args) => fmus(&args),
        Command::Docs(args) => docs(&args),
        Command::Ssp(args) => make_ssp(&args),
        Command::Models(args) => {
            print!("{}", models(&args));
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("quadfmu-package: {message}");
            ExitCode::FAILURE
        }
    }
}

/// The registry, as `quadfmu-package models` prints it.
fn models(args: &ModelsArgs) -> String {
    let models = registry::models();
    if args.cargo {
        let flags: Vec<String> = models
            .iter()
            .map(|m| format!("-p {}", m.export_package()))
            .collect();
        return flags.join(" ") + "\n";
    }
    models
        .iter()
        .map(|m| format!("{} {} {}\n", m.name, m.kind, m.export_package()))
        .collect()
}

/// The libraries given, then those of every registered model in `registry` (a folder).
fn libraries(given: &[PathBuf], registry: Option<&Path>) -> Vec<PathBuf> {
    let registered = registry.into_iter().flat_map(|dir| {
        registry::models()
            .iter()
            .map(move |m| dir.join(m.library()))
    });
    given.iter().cloned().chain(registered).collect()
}

fn fmus(args: &FmuArgs) -> Result<(), String> {
    let mut resources = args.resources.clone();
    if args.registry.is_some() {
        // Registered resources, relative to the tree's top (where make runs this).
        resources.extend(registry::models().iter().filter_map(|m| {
            let dir = m.resources.as_ref()?;
            Some((m.name.clone(), PathBuf::from(dir)))
        }));
    }
    let mut used = vec![false; resources.len()];
    for lib in &libraries(&args.libraries, args.registry.as_deref()) {
        let versions = [
            Some((Version::Fmi2, &args.out)),
            args.fmi3.as_ref().map(|d| (Version::Fmi3, d)),
        ];
        for (version, dir) in versions.into_iter().flatten() {
            let path = package(
                lib,
                dir,
                &resources,
                &mut used,
                args.windows.as_deref(),
                version,
            )?;
            println!("{}", path.display());
        }
    }
    match resources.iter().zip(&used).find(|(_, used)| !**used) {
        Some(((id, _), _)) => Err(format!(
            "--resources {id}=...: no library given is model {id}"
        )),
        None => Ok(()),
    }
}

fn docs(args: &DocsArgs) -> Result<(), String> {
    let out = &args.out;
    for lib in &libraries(&args.libraries, args.registry.as_deref()) {
        let model = ModelLibrary::open(lib)?;
        std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
        let path = out.join(format!("{}.md", model.model_name()?));
        std::fs::write(&path, model.variable_docs()?)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        println!("{}", path.display());
    }
    Ok(())
}

#[derive(Clone, Copy, PartialEq)]
enum Version {
    Fmi2,
    Fmi3,
}

/// Writes `<out>/<modelIdentifier>.fmu` for the model in `library`, with the files of the
/// `resources` folders given for its identifier (marked in `used`), and the same model's
/// Windows DLL from `windows` (`libNAME.so` → `NAME.dll`, cross-built from the same
/// source: the modelDescription is the Linux library's).
fn package(
    library: &Path,
    out: &Path,
    resources: &[(String, PathBuf)],
    used: &mut [bool],
    windows: Option<&Path>,
    version: Version,
) -> Result<PathBuf, String> {
    let model = ModelLibrary::open(library)?;
    let (xml, linux, win) = match version {
        Version::Fmi2 => (model.model_description()?, archive::PLATFORM, "win64"),
        Version::Fmi3 => (
            model.model_description3()?,
            archive::PLATFORM3,
            archive::PLATFORM3_WINDOWS,
        ),
    };
    let identifier = model.model_identifier()?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let binary = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
    let mut files = Vec::new();
    for ((id, dir), used) in resources.iter().zip(used.iter_mut()) {
        if *id != identifier {
            continue;
        }
        *used = true;
        let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut names: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect();
        names.sort();
        for file in names {
            let name = file
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            let contents = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            files.push((name, contents));
        }
    }
    let mut binaries = vec![archive::Binary {
        platform: linux,
        extension: "so",
        bytes: &binary,
    }];
    let dll = match windows {
        Some(dir) => {
            let stem = library.file_stem().unwrap_or_default().to_string_lossy();
            let dll = dir.join(format!("{}.dll", stem.trim_start_matches("lib")));
            Some(std::fs::read(&dll).map_err(|e| format!("{}: {e}", dll.display()))?)
        }
        None => None,
    };
    if let Some(bytes) = &dll {
        binaries.push(archive::Binary {
            platform: win,
            extension: "dll",
            bytes,
        });
    }
    let path = out.join(format!("{identifier}.fmu"));
    archive::write_fmu(&path, &xml, &identifier, &binaries, &files)?;
    Ok(path)
}

/// `quadfmu-package ssp`: the system `args` describe, written to `args.out`.
fn make_ssp(args: &SspArgs) -> Result<(), String> {
    let out = &args.out;
    let name = args.name.clone().unwrap_or_else(|| {
        out.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let (components, feeds, values) = (&args.components, &args.feed, &args.set);
    let (start, stop, step) = (args.start, args.stop, args.step);
    let mut system = ssp::System::new(&name, components, start, stop, step)?;
    for (sink, source) in feeds {
        system.feed(sink, source)?;
    }
    for (instance, variable, value) in values {
        system.set(instance, variable, value)?;
    }
    for name in &args.model_exchange {
        system.model_exchange(name)?;
    }
    if let Some(n) = args.vehicles {
        let layout = match args.circle {
            Some(radius) => ssp::Layout::Circle { radius },
            None => ssp::Layout::Grid {
                spacing: args.spacing,
            },
        };
        system.formation(n, layout, &args.shared)?;
    }
    let (connections, unconnected) = system.connections()?;
    for input in &unconnected {
        eprintln!(
            "quadfmu-package: note: {input} is not connected: the system states its start value"
        );
    }
    let still = system.still_air(&connections);
    if !still.is_empty() {
        eprintln!(
            "quadfmu-package: warning: {}",
            ssp::still_air_warning(&still)
        );
    }
    system.write(out)?;
    println!(
        "{} ({} components, {} connections)",
        out.display(),
        system.components.len(),
        connections.len()
    );
    Ok(())
}
