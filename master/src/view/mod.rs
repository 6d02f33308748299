//! `quadfmu view`: the 3D flight viewer, served to a browser on 127.0.0.1.
//!
//! ```text
//! quadfmu view RESULTS.csv [--port P] [--host H] [--fmu PLANT.fmu]     replay a run
//! quadfmu view --listen PORT [--port P] [--host H] [--fmu PLANT.fmu]   live from the plant's telemetry
//! ```
//!
//! `--fmu` draws the vehicle as that plant FMU describes it: its arm `l`, its `kb`, and
//! CAD meshes (resources/body.*, resources/rotor.*).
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
    crate::run::find_upwards(&crate::run::search_starts(), "viewer/dist/index.html")
        .map(|root| root.join("viewer/dist"))
        .ok_or_else(|| Error::msg("the viewer page is not built (viewer/dist): run `make viewer`"))
}

pub struct ViewOptions {
    pub host: String,
    pub port: u16,
}

/// What the page draws the vehicle with: arm `l` and thrust coefficient `kb`, and CAD
/// meshes (file name, bytes) that replace the procedural model.
pub struct Look {
    pub l: f64,
    pub kb: f64,
    pub meshes: Vec<(String, Vec<u8>)>,
}

impl Default for Look {
    /// The seed's Table 1 vehicle, procedural.
    fn default() -> Self {
        Look {
            l: 0.25,
            kb: 1.5e-5,
            meshes: Vec::new(),
        }
    }
}

/// The plant FMU's look: the start values of `l` and `kb` from its modelDescription, and
/// `resources/body.*` and `resources/rotor.*` (glb, gltf, stl or obj).
pub fn look_from_fmu(fmu: &std::path::Path) -> Result<Look> {
    use std::io::Read;
    let file = std::fs::File::open(fmu).map_err(|e| Error::file(fmu, e))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| Error::msg(format!("{}: not an FMU archive: {e}", fmu.display())))?;
    let mut look = Look::default();
    let mut xml = String::new();
    for i in 0..zip.len() {
        let Ok(mut entry) = zip.by_index(i) else {
            continue;
        };
        let name = entry.name().to_string();
        if name == "modelDescription.xml" {
            let _ = entry.read_to_string(&mut xml);
            continue;
        }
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
            look.meshes.push((file.to_string(), bytes));
        }
    }
    if let Ok(doc) = roxmltree::Document::parse(&xml) {
        for v in doc
            .descendants()
            .filter(|n| n.has_tag_name("ScalarVariable"))
        {
            let start = v
                .children()
                .find(|c| c.has_tag_name("Real"))
                .and_then(|r| r.attribute("start")?.parse::<f64>().ok());
            match (v.attribute("name"), start) {
                (Some("l"), Some(l)) => look.l = l,
                (Some("kb"), Some(kb)) => look.kb = kb,
                _ => {}
            }
        }
    }
    Ok(look)
}

/// Starts the server on a background thread; returns its URL.
pub fn start(
    options: &ViewOptions,
    content_is_live: Option<Arc<Hub>>,
    replay: Option<PathBuf>,
    source: String,
    look: Look,
) -> Result<String> {
    let content = match (content_is_live, replay) {
        (Some(hub), _) => Content::Live { source, hub },
        (None, Some(csv)) => {
            let json = frames::columns_json(&replay::load(&csv)?);
            Content::Replay { source, json }
        }
        (None, None) => return Err(Error::msg("nothing to view")),
    };
    let server = Server::bind(&options.host, options.port, assets()?, content, look)?;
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
    let mut look = Look::default();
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
                look = look_from_fmu(&fmu)?;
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
                look,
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
            look,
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn reads_the_plants_arm_and_meshes() {
        let file = tempfile::NamedTempFile::new().unwrap();
        let mut zip = zip::ZipWriter::new(std::fs::File::create(file.path()).unwrap());
        let options = zip::write::SimpleFileOptions::default();
        zip.start_file("modelDescription.xml", options).unwrap();
        zip.write_all(
            br#"<fmiModelDescription><ModelVariables>
            <ScalarVariable name="l" valueReference="1" causality="parameter"><Real start="0.4"/></ScalarVariable>
            <ScalarVariable name="m" valueReference="2" causality="parameter"><Real start="2.0"/></ScalarVariable>
            </ModelVariables></fmiModelDescription>"#,
        )
        .unwrap();
        for name in [
            "resources/body.stl",
            "resources/rotor.glb",
            "resources/other.stl",
            "resources/notes.txt",
        ] {
            zip.start_file(name, options).unwrap();
            zip.write_all(b"x").unwrap();
        }
        zip.finish().unwrap();
        let look = look_from_fmu(file.path()).unwrap();
        assert_eq!(look.l, 0.4);
        assert_eq!(look.kb, 1.5e-5);
        let names: Vec<&str> = look.meshes.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, vec!["body.stl", "rotor.glb"]);
    }
}
