//! `quadfmu view`: the 3D flight viewer, served to a browser on 127.0.0.1.
//!
//! ```text
//! quadfmu view RESULTS.csv [--port P] [--host H] [--fmu PLANT.fmu]     replay a run
//! quadfmu view --listen PORT [--port P] [--host H] [--fmu PLANT.fmu]   live from the plant's telemetry
//! ```
//!
//! `--fmu` takes CAD meshes (resources/body.*, resources/rotor.*) from the plant FMU.
//! ```text
//! ```

mod frames;
mod live;
mod replay;
mod server;

use std::path::PathBuf;
use std::sync::Arc;

pub use frames::Frame;
pub use live::Hub;
use server::{Content, Server};

use crate::error::{Error, Result};

pub const DEFAULT_PORT: u16 = 8765;

/// The built page, viewer/dist, beside the checkout the binary or the working directory
/// belongs to, or at $QUADFMU_VIEWER.
pub fn assets() -> Result<PathBuf> {
    if let Some(dir) = std::env::var_os("QUADFMU_VIEWER") {
        return Ok(PathBuf::from(dir));
    }
    let mut starts: Vec<PathBuf> = std::env::current_dir().into_iter().collect();
    starts.extend(std::env::current_exe());
    starts
        .iter()
        .flat_map(|p| {
            p.ancestors()
                .map(|a| a.join("viewer/dist"))
                .collect::<Vec<_>>()
        })
        .find(|d| d.join("index.html").exists())
        .ok_or_else(|| Error::msg("the viewer page is not built (viewer/dist): run `make viewer`"))
}

pub struct ViewOptions {
    pub host: String,
    pub port: u16,
}

/// CAD meshes the viewer draws instead of its procedural model: `resources/body.*` and
/// `resources/rotor.*` (glb, gltf, stl or obj) in the plant FMU.
pub fn meshes_from_fmu(fmu: &std::path::Path) -> Result<Vec<(String, Vec<u8>)>> {
    use std::io::Read;
    let file = std::fs::File::open(fmu).map_err(|e| Error::file(fmu, e))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| Error::msg(format!("{}: not an FMU archive: {e}", fmu.display())))?;
    let mut meshes = Vec::new();
    for i in 0..zip.len() {
        let Ok(mut entry) = zip.by_index(i) else {
            continue;
        };
        let name = entry.name().to_string();
        let Some(file) = name.strip_prefix("resources/") else {
            continue;
        };
        let (stem, ext) = file.rsplit_once('.').unwrap_or((file, ""));
        let known = matches!(stem, "body" | "rotor")
            && matches!(
                ext.to_ascii_lowercase().as_str(),
                "glb" | "gltf" | "stl" | "obj"
            );
        if known {
            let mut bytes = Vec::new();
            entry
                .read_to_end(&mut bytes)
                .map_err(|e| Error::msg(format!("{}: {name}: {e}", fmu.display())))?;
            meshes.push((file.to_string(), bytes));
        }
    }
    Ok(meshes)
}

/// Starts the server on a background thread; returns its URL.
pub fn start(
    options: &ViewOptions,
    content_is_live: Option<Arc<Hub>>,
    replay: Option<PathBuf>,
    source: String,
    meshes: Vec<(String, Vec<u8>)>,
) -> Result<String> {
    let content = match (content_is_live, replay) {
        (Some(hub), _) => Content::Live { source, hub },
        (None, Some(csv)) => {
            let json = frames::columns_json(&replay::load(&csv)?);
            Content::Replay { source, json }
        }
        (None, None) => return Err(Error::msg("nothing to view")),
    };
    let server = Server::bind(&options.host, options.port, assets()?, content, meshes)?;
    let url = server.url();
    std::thread::spawn(move || server.serve());
    Ok(url)
}

/// `quadfmu view …`: serves until interrupted.
pub fn command(args: &[String]) -> Result<()> {
    let mut options = ViewOptions {
        host: "127.0.0.1".into(),
        port: DEFAULT_PORT,
    };
    let mut listen = None;
    let mut csv = None;
    let mut meshes = Vec::new();
    let mut it = args.iter();
    let number = |flag: &str, v: Option<&String>| -> Result<u16> {
        let v = v.ok_or_else(|| Error::msg(format!("{flag} needs a port number")))?;
        v.parse()
            .map_err(|_| Error::msg(format!("{flag} {v}: not a port number")))
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--port" => options.port = number("--port", it.next())?,
            "--listen" => listen = Some(number("--listen", it.next())?),
            "--fmu" => {
                let fmu = PathBuf::from(
                    it.next()
                        .ok_or_else(|| Error::msg("--fmu needs the plant FMU"))?,
                );
                meshes = meshes_from_fmu(&fmu)?;
            }
            "--host" => {
                options.host = it
                    .next()
                    .ok_or_else(|| Error::msg("--host needs an address"))?
                    .clone()
            }
            p if !p.starts_with('-') && csv.is_none() => csv = Some(PathBuf::from(p)),
            other => return Err(Error::msg(format!("view: unexpected argument {other}"))),
        }
    }
    let url = match (listen, csv) {
        (Some(port), _) => {
            let hub = Arc::new(Hub::default());
            let bound = live::listen_udp(port, Arc::clone(&hub)).map_err(|e| {
                Error::msg(format!(
                    "cannot listen for telemetry on 127.0.0.1:{port}: {e}"
                ))
            })?;
            let url = start(
                &options,
                Some(hub),
                None,
                format!("telemetry on udp 127.0.0.1:{bound}"),
                meshes,
            )?;
            println!(
                "listening for telemetry on udp 127.0.0.1:{bound} (set the Quadrotor's telemetry_port = {bound})"
            );
            url
        }
        (None, Some(csv)) => start(
            &options,
            None,
            Some(csv.clone()),
            csv.display().to_string(),
            meshes,
        )?,
        (None, None) => {
            return Err(Error::msg(
                "view: give a results CSV to replay, or --listen PORT for live telemetry",
            ));
        }
    };
    println!("quadfmu viewer: {url}");
    loop {
        std::thread::park();
    }
}
