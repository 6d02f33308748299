//! The live stream: frames from a UDP listener or a running simulation, fanned out to
//! every open page (server-sent events), with a bounded history for pages opened late.

use std::collections::VecDeque;
use std::net::UdpSocket;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Condvar, Mutex};

use super::frames::{self, Frame, Rejected};

const HISTORY: usize = 60 * 600; // ten minutes at 60 Hz

#[derive(Default)]
pub struct Hub {
    history: Mutex<VecDeque<String>>,
    subscribers: Mutex<Vec<Sender<String>>>,
    /// Pages that have opened the live stream (for `quadfmu run --view --wait`).
    viewers: Mutex<u64>,
    viewer_arrived: Condvar,
    /// What `/api/scene` answers: the vehicles of a system of several and its World.
    scene: Mutex<Option<String>>,
    pub frames: AtomicU64,
    pub malformed: AtomicU64,
    pub oversized: AtomicU64,
}

impl Hub {
    pub fn publish(&self, frame: &Frame) {
        let json = frame.to_json();
        self.frames.fetch_add(1, Ordering::Relaxed);
        if let Ok(mut h) = self.history.lock() {
            if h.len() == HISTORY {
                h.pop_front();
            }
            h.push_back(json.clone());
        }
        if let Ok(mut subs) = self.subscribers.lock() {
            subs.retain(|s| s.send(json.clone()).is_ok());
        }
    }

    /// Blocks until a page has opened the live stream.
    pub fn wait_for_viewer(&self) {
        let mut n = self.viewers.lock().unwrap_or_else(|e| e.into_inner());
        while *n == 0 {
            n = self
                .viewer_arrived
                .wait(n)
                .unwrap_or_else(|e| e.into_inner());
        }
    }

    /// The history so far, then every new frame.
    pub fn subscribe(&self) -> (Vec<String>, Receiver<String>) {
        let (tx, rx) = channel();
        let history = self
            .history
            .lock()
            .map(|h| h.iter().cloned().collect())
            .unwrap_or_default();
        if let Ok(mut subs) = self.subscribers.lock() {
            subs.push(tx);
        }
        *self.viewers.lock().unwrap_or_else(|e| e.into_inner()) += 1;
        self.viewer_arrived.notify_all();
        (history, rx)
    }

    /// The vehicles the frames carry (`Frame::vehicles`, in this order) and the World's
    /// scene (obstacles, rays; `NAME.world.json` without the collisions yet): `{"vehicles":
    /// [...], "world": ...}`.
    pub fn set_scene(&self, json: String) {
        *self.scene.lock().unwrap_or_else(|e| e.into_inner()) = Some(json);
    }

    /// The scene set, or none: one vehicle, no World.
    pub fn scene_json(&self) -> String {
        self.scene
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
            .unwrap_or_else(|| r#"{"vehicles": [], "world": null}"#.to_string())
    }

    pub fn stats_json(&self) -> String {
        serde_json::json!({
            "frames": self.frames.load(Ordering::Relaxed),
            "malformed": self.malformed.load(Ordering::Relaxed),
            "oversized": self.oversized.load(Ordering::Relaxed),
        })
        .to_string()
    }
}

/// Receives telemetry datagrams on 127.0.0.1:`port` and publishes the good ones; bad
/// ones are counted and dropped.
pub fn listen_udp(port: u16, hub: Arc<Hub>) -> std::io::Result<u16> {
    let socket = UdpSocket::bind(("127.0.0.1", port))?;
    let bound = socket.local_addr()?.port();
    std::thread::spawn(move || {
        let mut buf = [0u8; 2048];
        loop {
            let Ok(n) = socket.recv(&mut buf) else {
                continue;
            };
            match frames::decode(&buf[..n]) {
                Ok(frame) => hub.publish(&frame),
                Err(Rejected::Oversized) => {
                    hub.oversized.fetch_add(1, Ordering::Relaxed);
                }
                Err(Rejected::Malformed) => {
                    hub.malformed.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
    });
    Ok(bound)
}
