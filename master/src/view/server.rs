//! A small HTTP/1.1 server for the viewer: the built page from viewer/dist, and its API.
//!
//! `GET /api/info` (mode, source), `GET /api/replay` (the run's columns as JSON),
//! `GET /api/live` (server-sent events, one frame each), `GET /api/stats` (live counters).

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::Look;
use super::live::Hub;
use crate::error::{Error, Result};

pub enum Content {
    Replay { source: String, json: String },
    Live { source: String, hub: Arc<Hub> },
}

pub struct Server {
    listener: TcpListener,
    assets: PathBuf,
    content: Arc<Content>,
    look: Arc<Look>,
}

impl Server {
    pub fn bind(
        host: &str,
        port: u16,
        assets: PathBuf,
        content: Content,
        look: Look,
    ) -> Result<Self> {
        let listener = TcpListener::bind((host, port))
            .map_err(|e| Error::msg(format!("cannot listen on {host}:{port}: {e}")))?;
        Ok(Server {
            listener,
            assets,
            content: Arc::new(content),
            look: Arc::new(look),
        })
    }

    pub fn url(&self) -> String {
        let addr = self
            .listener
            .local_addr()
            .map(|a| a.to_string())
            .unwrap_or_default();
        format!("http://{addr}/")
    }

    /// Serves until the process ends, a thread per connection.
    pub fn serve(self) {
        for stream in self.listener.incoming().flatten() {
            let assets = self.assets.clone();
            let content = Arc::clone(&self.content);
            let look = Arc::clone(&self.look);
            std::thread::spawn(move || {
                let _ = handle(stream, &assets, &content, &look);
            });
        }
    }
}

fn handle(
    mut stream: TcpStream,
    assets: &Path,
    content: &Content,
    look: &Look,
) -> std::io::Result<()> {
    let meshes = &look.meshes;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request = String::new();
    reader.read_line(&mut request)?;
    // The headers are not needed; read them off so the client sees a clean exchange.
    let mut line = String::new();
    while reader.read_line(&mut line)? > 2 {
        line.clear();
    }
    let mut parts = request.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or("/"));
    let path = target.split('?').next().unwrap_or("/");
    if method != "GET" {
        return respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"GET only",
        );
    }
    let (mode, source) = match content {
        Content::Replay { source, .. } => ("replay", source),
        Content::Live { source, .. } => ("live", source),
    };
    match (path, content) {
        ("/api/info", _) => {
            let mesh_list: Vec<String> = meshes
                .iter()
                .map(|(name, _)| {
                    format!(
                        "\"{}\":\"meshes/{name}\"",
                        name.split('.').next().unwrap_or("")
                    )
                })
                .collect();
            let json = format!(
                "{{\"mode\":\"{mode}\",\"source\":\"{}\",\"l\":{},\"kb\":{},\"meshes\":{{{}}}}}",
                source.replace('\\', "\\\\").replace('"', "\\\""),
                look.l,
                look.kb,
                mesh_list.join(",")
            );
            respond(&mut stream, "200 OK", "application/json", json.as_bytes())
        }
        ("/api/replay", Content::Replay { json, .. }) => {
            respond(&mut stream, "200 OK", "application/json", json.as_bytes())
        }
        ("/api/live", Content::Live { hub, .. }) => stream_events(stream, hub),
        ("/api/stats", Content::Live { hub, .. }) => respond(
            &mut stream,
            "200 OK",
            "application/json",
            hub.stats_json().as_bytes(),
        ),
        _ if path.starts_with("/meshes/") => match meshes
            .iter()
            .find(|(n, _)| path == format!("/meshes/{n}"))
        {
            Some((_, bytes)) => respond(&mut stream, "200 OK", "application/octet-stream", bytes),
            None => respond(&mut stream, "404 Not Found", "text/plain", b"not found"),
        },
        _ => serve_file(&mut stream, assets, path),
    }
}

fn stream_events(mut stream: TcpStream, hub: &Hub) -> std::io::Result<()> {
    stream.write_all(b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-cache\r\nConnection: keep-alive\r\n\r\n")?;
    let (history, updates) = hub.subscribe();
    for json in history {
        write!(stream, "data: {json}\n\n")?;
    }
    stream.flush()?;
    for json in updates {
        write!(stream, "data: {json}\n\n")?;
        stream.flush()?;
    }
    Ok(())
}

fn serve_file(stream: &mut TcpStream, assets: &Path, path: &str) -> std::io::Result<()> {
    let relative = if path == "/" {
        "index.html"
    } else {
        path.trim_start_matches('/')
    };
    if relative
        .split('/')
        .any(|part| part == ".." || part.is_empty())
    {
        return respond(stream, "404 Not Found", "text/plain", b"not found");
    }
    let file = assets.join(relative);
    match std::fs::read(&file) {
        Ok(bytes) => {
            let kind = match file.extension().and_then(|e| e.to_str()) {
                Some("html") => "text/html; charset=utf-8",
                Some("js") => "text/javascript",
                Some("css") => "text/css",
                Some("svg") => "image/svg+xml",
                Some("png") => "image/png",
                Some("json") => "application/json",
                Some("glb") => "model/gltf-binary",
                Some("stl") => "model/stl",
                _ => "application/octet-stream",
            };
            respond(stream, "200 OK", kind, &bytes)
        }
        Err(_) => respond(stream, "404 Not Found", "text/plain", b"not found"),
    }
}

fn respond(stream: &mut TcpStream, status: &str, kind: &str, body: &[u8]) -> std::io::Result<()> {
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    stream.write_all(body)?;
    stream.flush()
}
