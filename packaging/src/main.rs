//! `quadfmu-package`: turns a model's shared library into an FMU archive.
//!
//! The library is the single source of truth: it is asked for its own
//! modelDescription.xml (and variable docs) through `quadfmu_model_description`, so the
//! archive always describes exactly the binary it carries.
//!
//! ```text
//! quadfmu-package fmu  LIBRARY... [--out DIR] [--resources ID=DIR]... [--windows DIR] [--fmi3 DIR3]
//!                                               # DIR/<modelIdentifier>.fmu (default target/fmu),
//!                                               # the files of DIR in the resources/ of model ID,
//!                                               # and binaries/win64/ from the DLLs in --windows DIR;
//!                                               # the FMI 3.0 FMU of the same binaries in DIR3
//! quadfmu-package docs LIBRARY... [--out DIR]   # DIR/<modelName>.md (default docs/variables)
//! quadfmu-package ssp OUT.ssp NAME=FMU... [--name N] [--start T0] [--stop T1] [--step H] [--feed SINK=SOURCE] [--set INSTANCE.NAME=VALUE] [--vehicles N [--spacing D] [--shared NAME]] [--exchange NAME]
//! ```
//!
//! `ssp` wires the FMUs by equal names: every input is connected to the output of the
//! same name of another component.

use packaging::{archive, library, ssp};

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use library::ModelLibrary;

fn main() -> ExitCode {
    match run(std::env::args().skip(1).collect()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("quadfmu-package: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Vec<String>) -> Result<(), String> {
    let usage = "usage: quadfmu-package fmu|docs LIBRARY... [--out DIR] [--resources ID=DIR] [--windows DIR] [--fmi3 DIR]\n       \
                 quadfmu-package ssp OUT.ssp NAME=FMU... [--name N] [--start T0] [--stop T1] [--step H] [--feed SINK=SOURCE] [--set INSTANCE.NAME=VALUE] [--vehicles N [--spacing D] [--shared NAME]] [--exchange NAME]";
    let (command, rest) = args.split_first().ok_or(usage)?;
    if command == "ssp" {
        return make_ssp(rest).map_err(|e| format!("{e}\n{usage}"));
    }
    let mut libraries = Vec::new();
    let mut out = None;
    let mut resources: Vec<(String, PathBuf)> = Vec::new();
    let mut windows = None;
    let mut fmi3 = None;
    let mut it = rest.iter();
    while let Some(arg) = it.next() {
        if arg == "--out" {
            out = Some(PathBuf::from(it.next().ok_or("--out needs a directory")?));
        } else if arg == "--windows" {
            windows = Some(PathBuf::from(
                it.next().ok_or("--windows needs a directory")?,
            ));
        } else if arg == "--fmi3" {
            fmi3 = Some(PathBuf::from(it.next().ok_or("--fmi3 needs a directory")?));
        } else if arg == "--resources" {
            let given = it.next().ok_or("--resources needs ID=DIR")?;
            let (id, dir) = given.split_once('=').ok_or(format!(
                "--resources {given}: expected MODEL_IDENTIFIER=DIR"
            ))?;
            resources.push((id.to_string(), PathBuf::from(dir)));
        } else {
            libraries.push(PathBuf::from(arg));
        }
    }
    if libraries.is_empty() {
        return Err(usage.to_string());
    }
    match command.as_str() {
        "fmu" => {
            let out = out.unwrap_or_else(|| PathBuf::from("target/fmu"));
            let mut used = vec![false; resources.len()];
            for lib in &libraries {
                let versions = [
                    Some((Version::Fmi2, &out)),
                    fmi3.as_ref().map(|d| (Version::Fmi3, d)),
                ];
                for (version, dir) in versions.into_iter().flatten() {
                    let path =
                        package(lib, dir, &resources, &mut used, windows.as_deref(), version)?;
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
        "docs" => {
            let out = out.unwrap_or_else(|| PathBuf::from("docs/variables"));
            for lib in &libraries {
                let model = ModelLibrary::open(lib)?;
                std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
                let path = out.join(format!("{}.md", model.model_name()?));
                std::fs::write(&path, model.variable_docs()?)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                println!("{}", path.display());
            }
            Ok(())
        }
        other => Err(format!("unknown command \"{other}\"; {usage}")),
    }
}

/// Writes `<out>/<modelIdentifier>.fmu` for the model in `library`, with the files of the
/// `resources` folders given for its identifier (marked in `used`), and the same model's
/// Windows DLL from `windows` (`libNAME.so` → `NAME.dll`, cross-built from the same
/// source: the modelDescription is the Linux library's).
#[derive(Clone, Copy, PartialEq)]
enum Version {
    Fmi2,
    Fmi3,
}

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

/// `quadfmu-package ssp OUT.ssp NAME=FMU... [--name N] [--start T0] [--stop T1] [--step H] [--feed SINK=SOURCE] [--set INSTANCE.NAME=VALUE] [--vehicles N [--spacing D] [--shared NAME]] [--exchange NAME]`
fn make_ssp(args: &[String]) -> Result<(), String> {
    let (out, rest) = args.split_first().ok_or("ssp needs an output path")?;
    let out = PathBuf::from(out);
    let mut name = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (mut start, mut stop, mut step) = (0.0, 10.0, 1e-3);
    let mut components = Vec::new();
    let (mut feeds, mut values) = (Vec::new(), Vec::new());
    let (mut vehicles, mut spacing, mut shared) = (None::<usize>, 3.0, Vec::new());
    let mut exchange = Vec::new();
    let mut it = rest.iter();
    while let Some(arg) = it.next() {
        let mut number = |flag: &str| -> Result<f64, String> {
            let text = it.next().ok_or(format!("{flag} needs a value"))?;
            text.parse()
                .map_err(|_| format!("{flag} {text}: not a number"))
        };
        match arg.as_str() {
            "--start" => start = number("--start")?,
            "--stop" => stop = number("--stop")?,
            "--step" => step = number("--step")?,
            "--name" => name = it.next().ok_or("--name needs a value")?.clone(),
            "--vehicles" => {
                let text = it.next().ok_or("--vehicles needs a number")?;
                vehicles = Some(
                    text.parse()
                        .map_err(|_| format!("--vehicles {text}: not a whole number"))?,
                );
            }
            "--spacing" => spacing = number("--spacing")?,
            "--shared" => shared.push(it.next().ok_or("--shared needs a component name")?.clone()),
            "--exchange" => exchange.push(
                it.next()
                    .ok_or("--exchange needs a component name")?
                    .clone(),
            ),
            "--feed" => {
                let text = it.next().ok_or("--feed needs SINK=SOURCE")?;
                let (sink, source) = text
                    .split_once('=')
                    .ok_or(format!("--feed {text}: give it as SINK=SOURCE"))?;
                feeds.push((sink.to_string(), source.to_string()));
            }
            "--set" => {
                let text = it.next().ok_or("--set needs INSTANCE.NAME=VALUE")?;
                let parsed = text
                    .split_once('=')
                    .and_then(|(lhs, v)| lhs.split_once('.').map(|(i, n)| (i, n, v)));
                let (instance, variable, value) =
                    parsed.ok_or(format!("--set {text}: give it as INSTANCE.NAME=VALUE"))?;
                values.push((
                    instance.to_string(),
                    variable.to_string(),
                    value.to_string(),
                ));
            }
            component => {
                let (instance, path) = component.split_once('=').ok_or(format!(
                    "\"{component}\": components are given as NAME=path/to.fmu"
                ))?;
                components.push((instance.to_string(), PathBuf::from(path)));
            }
        }
    }
    let mut system = ssp::System::new(&name, &components, start, stop, step)?;
    for (sink, source) in &feeds {
        system.feed(sink, source)?;
    }
    for (instance, variable, value) in &values {
        system.set(instance, variable, value)?;
    }
    for name in &exchange {
        system.model_exchange(name)?;
    }
    if let Some(n) = vehicles {
        system.formation(n, spacing, &shared)?;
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
    system.write(&out)?;
    println!(
        "{} ({} components, {} connections)",
        out.display(),
        system.components.len(),
        connections.len()
    );
    Ok(())
}
