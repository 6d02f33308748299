//! The 3D flight viewer's server: the page (built from web/ and embedded in the binary),
//! a replay of a results CSV, or a live stream of frames, on 127.0.0.1.
//!
//! `GET /api/info` (mode, source, the vehicle's look), `GET /api/replay` (the run's
//! columns as JSON), `GET /api/scene` (the vehicles of a system of several, the World's
//! obstacles and collisions; live, what the run set), `GET /api/live` (server-sent events, one frame each),
//! `GET /api/stats` (live counters), `GET /meshes/<file>` (CAD meshes), and the page.

mod frames;
mod live;
mod replay;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::Receiver;

use anyhow::{Context, Result, anyhow};
use serde_json::json;
use tiny_http::{Header, Method, Response, Server as Http, StatusCode};

pub use frames::Frame;
pub use live::{Hub, listen_udp};

pub const DEFAULT_PORT: u16 = 8765;

mod assets {
    include!(concat!(env!("OUT_DIR"), "/assets.rs"));
}

/// Whether this build carries the page.
pub fn has_page() -> bool {
    assets::ASSETS.iter().any(|(p, _)| *p == "index.html")
}

/// What the page draws the vehicle with: arm `l` and thrust coefficient `kb`, and CAD
/// meshes (file name, bytes) that replace the procedural model.
#[derive(Debug, Clone)]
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
pub fn look_from_fmu(fmu: &Path) -> Result<Look> {
    let md = model_description::read::from_fmu(fmu).map_err(|e| anyhow!(e))?;
    let mut look = Look::default();
    if let Some(l) = md.real_start("l") {
        look.l = l;
    }
    if let Some(kb) = md.real_start("kb") {
        look.kb = kb;
    }
    let file = std::fs::File::open(fmu).with_context(|| fmu.display().to_string())?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| anyhow!("{}: not an FMU archive: {e}", fmu.display()))?;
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
                .map_err(|e| anyhow!("{}: {name}: {e}", fmu.display()))?;
            look.meshes.push((file.to_string(), bytes));
        }
    }
    Ok(look)
}

/// What the server shows.
pub enum Content {
    /// `json`: the columns; `scene`: the vehicles and the World (obstacles, collisions).
    Replay {
        source: String,
        json: String,
        scene: String,
    },
    Live {
        source: String,
        hub: Arc<Hub>,
    },
}

impl Content {
    /// A results CSV to replay (thinned to what the page plays smoothly), with the World
    /// `quadfmu run` wrote beside it (`NAME.world.json`), if there is one.
    pub fn replay(csv: &Path) -> Result<Content> {
        let sidecar = csv.with_extension("world.json");
        let world: Option<serde_json::Value> = match std::fs::read_to_string(&sidecar) {
            Ok(text) => Some(
                serde_json::from_str(&text).map_err(|e| anyhow!("{}: {e}", sidecar.display()))?,
            ),
            Err(_) => None,
        };
        let slots: Vec<(usize, String)> = world
            .as_ref()
            .and_then(|w| serde_json::from_value(w["scene"]["vehicles"].clone()).ok())
            .unwrap_or_default();
        let rays = world
            .as_ref()
            .and_then(|w| w["scene"]["rays"].as_array().map(Vec::len))
            .unwrap_or(replay::DEFAULT_RAYS);
        let r = replay::load_all(csv, &slots, rays)?;
        let scene = json!({"vehicles": r.vehicles, "world": world});
        Ok(Content::Replay {
            source: csv.display().to_string(),
            json: frames::columns_json(&r.columns),
            scene: scene.to_string(),
        })
    }
}

/// Where the page comes from: the embedded build, or a directory ($QUADFMU_VIEWER, for
/// working on the page).
enum Assets {
    Embedded,
    Directory(PathBuf),
}

/// Where the server listens, and where the page comes from.
#[derive(Debug, Clone)]
pub struct Options {
    pub host: String,
    /// 0: any free port.
    pub port: u16,
    /// Serve the page from this directory instead of the embedded build (for working on
    /// the page; `$QUADFMU_VIEWER` sets it for the command line).
    pub page: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            host: "127.0.0.1".into(),
            port: DEFAULT_PORT,
            page: std::env::var_os("QUADFMU_VIEWER").map(PathBuf::from),
        }
    }
}

/// A running server.
pub struct Server {
    http: Arc<Http>,
    pub url: String,
}

impl Server {
    /// Serves `content` on background threads.
    pub fn start(options: &Options, content: Content, look: Look) -> Result<Server> {
        let (host, port) = (options.host.as_str(), options.port);
        let assets = match &options.page {
            Some(dir) => Assets::Directory(dir.clone()),
            None if has_page() => Assets::Embedded,
            None => {
                return Err(anyhow!(
                    "this quadfmu was built without the viewer page: run `make viewer` (it builds viewer/web/dist), then rebuild quadfmu"
                ));
            }
        };
        let http =
            Http::http((host, port)).map_err(|e| anyhow!("cannot listen on {host}:{port}: {e}"))?;
        let addr = http
            .server_addr()
            .to_ip()
            .map(|a| a.to_string())
            .unwrap_or_else(|| format!("{host}:{port}"));
        let http = Arc::new(http);
        let shared = Arc::new((content, look, assets));
        let server = Arc::clone(&http);
        std::thread::spawn(move || {
            for request in server.incoming_requests() {
                let shared = Arc::clone(&shared);
                // One thread per request: the live stream stays open.
                std::thread::spawn(move || {
                    let (content, look, assets) = &*shared;
                    let _ = handle(request, content, look, assets);
                });
            }
        });
        Ok(Server {
            http,
            url: format!("http://{addr}/"),
        })
    }

    /// Stops accepting requests.
    pub fn stop(&self) {
        self.http.unblock();
    }
}

fn header(name: &str, value: &str) -> Header {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("valid header")
}

fn respond(
    request: tiny_http::Request,
    status: u16,
    kind: &str,
    body: Vec<u8>,
) -> std::io::Result<()> {
    request.respond(
        Response::from_data(body)
            .with_status_code(StatusCode(status))
            .with_header(header("Content-Type", kind))
            .with_header(header("Cache-Control", "no-store")),
    )
}

fn kind_of(path: &str) -> &'static str {
    match path.rsplit_once('.').map(|(_, e)| e) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript",
        Some("css") => "text/css",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("json") => "application/json",
        Some("glb") => "model/gltf-binary",
        Some("stl") => "model/stl",
        _ => "application/octet-stream",
    }
}

/// The live stream: the history, then each new frame, as server-sent events, each
/// flushed as it is written. (tiny_http's own responses go through a chunked encoder
/// that holds 8 KB before sending: a frame could wait seconds, or forever.)
fn stream_events(
    request: tiny_http::Request,
    history: Vec<String>,
    updates: Receiver<String>,
) -> std::io::Result<()> {
    let mut out = request.into_writer();
    // No length and no chunking: the stream ends when the connection closes.
    out.write_all(
        b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n",
    )?;
    for json in history {
        write!(out, "data: {json}\n\n")?;
    }
    out.flush()?;
    // Blocks until the next frame; ends when the hub is gone or the page has left.
    while let Ok(json) = updates.recv() {
        write!(out, "data: {json}\n\n")?;
        out.flush()?;
    }
    Ok(())
}

fn handle(
    request: tiny_http::Request,
    content: &Content,
    look: &Look,
    assets: &Assets,
) -> std::io::Result<()> {
    if *request.method() != Method::Get {
        return respond(request, 405, "text/plain", b"GET only".to_vec());
    }
    let path = request.url().split('?').next().unwrap_or("/").to_string();
    let (mode, source) = match content {
        Content::Replay { source, .. } => ("replay", source),
        Content::Live { source, .. } => ("live", source),
    };
    match (path.as_str(), content) {
        ("/api/info", _) => {
            let meshes: serde_json::Map<String, serde_json::Value> = look
                .meshes
                .iter()
                .map(|(name, _)| {
                    (
                        name.split('.').next().unwrap_or("").to_string(),
                        json!(format!("meshes/{name}")),
                    )
                })
                .collect();
            let body = json!({"mode": mode, "source": source, "l": look.l, "kb": look.kb, "meshes": meshes});
            respond(
                request,
                200,
                "application/json",
                body.to_string().into_bytes(),
            )
        }
        ("/api/replay", Content::Replay { json, .. }) => {
            respond(request, 200, "application/json", json.clone().into_bytes())
        }
        ("/api/scene", Content::Replay { scene, .. }) => {
            respond(request, 200, "application/json", scene.clone().into_bytes())
        }
        ("/api/scene", Content::Live { hub, .. }) => respond(
            request,
            200,
            "application/json",
            hub.scene_json().into_bytes(),
        ),
        ("/api/live", Content::Live { hub, .. }) => {
            let (history, updates) = hub.subscribe();
            stream_events(request, history, updates)
        }
        ("/api/stats", Content::Live { hub, .. }) => respond(
            request,
            200,
            "application/json",
            hub.stats_json().into_bytes(),
        ),
        _ if path.starts_with("/meshes/") => match look
            .meshes
            .iter()
            .find(|(n, _)| path == format!("/meshes/{n}"))
        {
            Some((_, bytes)) => respond(request, 200, "application/octet-stream", bytes.clone()),
            None => respond(request, 404, "text/plain", b"not found".to_vec()),
        },
        _ => {
            let relative = if path == "/" {
                "index.html"
            } else {
                path.trim_start_matches('/')
            };
            if relative
                .split('/')
                .any(|part| part == ".." || part.is_empty())
            {
                return respond(request, 404, "text/plain", b"not found".to_vec());
            }
            let body = match assets {
                Assets::Embedded => assets::ASSETS
                    .iter()
                    .find(|(p, _)| *p == relative)
                    .map(|(_, b)| b.to_vec()),
                Assets::Directory(dir) => std::fs::read(dir.join(relative)).ok(),
            };
            match body {
                Some(bytes) => respond(request, 200, kind_of(relative), bytes),
                None => respond(request, 404, "text/plain", b"not found".to_vec()),
            }
        }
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
            br#"<fmiModelDescription fmiVersion="2.0" modelName="Q" guid="g"><ModelVariables>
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

    /// The server answers on its own: info, the page (or its absence), 404s.
    #[test]
    fn serves_info_and_refuses_what_is_not_there() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("index.html"), "<html>quadfmu</html>").unwrap();
        // A page directory keeps the test independent of whether web/dist was built.
        let options = Options {
            host: "127.0.0.1".into(),
            port: 0,
            page: Some(dir.path().to_path_buf()),
        };
        let content = Content::Replay {
            source: "r.csv".into(),
            json: "{}".into(),
            scene: r#"{"vehicles": []}"#.into(),
        };
        let server = Server::start(&options, content, Look::default()).unwrap();
        let get = |path: &str| -> (u16, String) {
            let url = format!("{}{}", server.url, path.trim_start_matches('/'));
            let addr = url
                .trim_start_matches("http://")
                .split('/')
                .next()
                .unwrap()
                .to_string();
            let mut s = std::net::TcpStream::connect(addr).unwrap();
            write!(
                s,
                "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
            )
            .unwrap();
            let mut text = String::new();
            s.read_to_string(&mut text).unwrap();
            let status = text.split_whitespace().nth(1).unwrap().parse().unwrap();
            (status, text)
        };
        let (status, text) = get("/api/info");
        assert_eq!(status, 200);
        assert!(
            text.contains("\"mode\":\"replay\"") && text.contains("\"l\":0.25"),
            "{text}"
        );
        assert!(get("/").1.contains("quadfmu"));
        assert_eq!(get("/../etc/passwd").0, 404);
        assert_eq!(get("/meshes/none.stl").0, 404);
        server.stop();
    }

    /// One frame published reaches an open stream at once: nothing waits for more
    /// data to fill a buffer (it did, behind an 8 KB chunked encoder).
    #[test]
    fn a_single_live_frame_reaches_the_page() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("index.html"), "<html></html>").unwrap();
        let options = Options {
            host: "127.0.0.1".into(),
            port: 0,
            page: Some(dir.path().to_path_buf()),
        };
        let hub = Arc::new(Hub::default());
        let content = Content::Live {
            source: "test".into(),
            hub: Arc::clone(&hub),
        };
        let server = Server::start(&options, content, Look::default()).unwrap();
        let addr = server
            .url
            .trim_start_matches("http://")
            .trim_end_matches('/');
        let mut s = std::net::TcpStream::connect(addr).unwrap();
        write!(s, "GET /api/live HTTP/1.1\r\nHost: x\r\n\r\n").unwrap();
        hub.wait_for_viewer();
        hub.publish(&Frame {
            pose: telemetry::Frame {
                time: 0.25,
                position: [1.0, 2.0, 3.0],
                ..Default::default()
            },
            reference: None,
            vehicles: vec![
                [1.0, 2.0, 3.0, 0.0, 0.0, 0.0],
                [4.0, 5.0, 6.0, 0.0, 0.0, 0.0],
            ],
        });
        // Reads until the frame is there; the stream stays open, so this would block for
        // ever if the frame were held back (the guard turns that into a failure).
        s.set_read_timeout(Some(std::time::Duration::from_secs(120)))
            .unwrap();
        let mut text = Vec::new();
        let mut buf = [0u8; 4096];
        while !String::from_utf8_lossy(&text).contains("\n\n")
            || !String::from_utf8_lossy(&text).contains("data: ")
        {
            let n = s.read(&mut buf).expect("the frame arrives");
            assert!(
                n > 0,
                "the stream ended: {}",
                String::from_utf8_lossy(&text)
            );
            text.extend_from_slice(&buf[..n]);
        }
        let text = String::from_utf8_lossy(&text);
        assert!(text.starts_with("HTTP/1.1 200"), "{text}");
        assert!(text.contains("text/event-stream"), "{text}");
        assert!(text.contains("\"time\":0.25"), "{text}");
        assert!(text.contains("\"vehicles\":[[1.0,2.0,3.0"), "{text}");
        server.stop();
    }
}
