//! ArduPilot through its JSON physics backend (`sim_vehicle.py --model JSON`).
//!
//! ArduPilot SITL sends a binary servo packet to UDP 9002 and waits for the physics'
//! answer (lockstep): 40 bytes little-endian, `u16 magic = 18458, u16 frame_rate, u32
//! frame_count, u16 pwm[16]` (with `SERVO_32_ENABLE`: magic 29569 and `pwm[32]`). The
//! physics answers to the packet's source with one JSON object per datagram,
//! `\n{…}\n`: `timestamp` (s), `imu.gyro` (rad/s, FRD), `imu.accel_body` (m/s², FRD),
//! `position` (m, NED), `velocity` (m/s, NED), `quaternion` (w, x, y, z, FRD to NED).
//!
//! Each step the bridge answers the servo packet it holds with the state at the step's
//! start, then waits for the next servo packet, whose PWM (µs) drives the step: motor
//! `i` is `(pwm[i] − 1000)/1000`. A frame count that goes backwards is a restarted SITL
//! (an error); the same count again is ArduPilot re-sending after silence (answered again).

use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use serde_json::json;

use crate::link::{self, Bridge, Frame, Reply};

pub const MAGIC_16: u16 = 18458;
pub const MAGIC_32: u16 = 29569;

/// A servo packet, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct Servos {
    pub frame_rate: u16,
    pub frame_count: u32,
    pub pwm: Vec<u16>,
}

pub fn decode(packet: &[u8]) -> Result<Servos, String> {
    let u16_at = |i: usize| u16::from_le_bytes([packet[i], packet[i + 1]]);
    if packet.len() < 8 {
        return Err(format!(
            "a servo packet of {} bytes is too short",
            packet.len()
        ));
    }
    let channels = match u16_at(0) {
        MAGIC_16 => 16,
        MAGIC_32 => 32,
        other => {
            return Err(format!(
                "a packet with magic {other} (ArduPilot's JSON servo packets have {MAGIC_16} or {MAGIC_32})"
            ));
        }
    };
    let want = 8 + 2 * channels;
    if packet.len() < want {
        return Err(format!(
            "a servo packet of {} bytes; {channels} channels need {want}",
            packet.len()
        ));
    }
    Ok(Servos {
        frame_rate: u16_at(2),
        frame_count: u32::from_le_bytes([packet[4], packet[5], packet[6], packet[7]]),
        pwm: (0..channels).map(|k| u16_at(8 + 2 * k)).collect(),
    })
}

/// A servo packet (the SITL's side; for tests and tools).
pub fn encode(servos: &Servos) -> Vec<u8> {
    let magic = if servos.pwm.len() > 16 {
        MAGIC_32
    } else {
        MAGIC_16
    };
    let channels = if magic == MAGIC_32 { 32 } else { 16 };
    let mut out = Vec::with_capacity(8 + 2 * channels);
    out.extend(magic.to_le_bytes());
    out.extend(servos.frame_rate.to_le_bytes());
    out.extend(servos.frame_count.to_le_bytes());
    for k in 0..channels {
        out.extend(servos.pwm.get(k).copied().unwrap_or(0).to_le_bytes());
    }
    out
}

/// The physics' answer for `frame`.
pub fn state_json(frame: &Frame) -> String {
    let state = json!({
        "timestamp": frame.time,
        "imu": {"gyro": frame.gyro, "accel_body": frame.accel},
        "position": frame.position,
        "velocity": frame.velocity,
        "quaternion": frame.quaternion,
    });
    format!("\n{state}\n")
}

/// The motor outputs of the first four channels.
pub fn outputs(servos: &Servos) -> [f64; 4] {
    std::array::from_fn(|i| {
        let pwm = f64::from(servos.pwm.get(i).copied().unwrap_or(0));
        ((pwm - 1000.0) / 1000.0).clamp(0.0, 1.0)
    })
}

pub struct ArduPilot {
    socket: UdpSocket,
    timeout: Duration,
    /// Where the last servo packet came from, and its frame count.
    peer: Option<(SocketAddr, u32)>,
    last_answer: String,
    describe: String,
}

impl ArduPilot {
    pub fn open(address: &str, timeout: Duration) -> Result<ArduPilot, String> {
        let (host, port) = link::host_port(address, "udp", "udp:127.0.0.1:9002")?;
        let socket = UdpSocket::bind((host.as_str(), port)).map_err(|e| {
            format!("cannot take ArduPilot's servo packets on UDP {host}:{port}: {e}")
        })?;
        socket
            .set_read_timeout(Some(link::POLL))
            .map_err(|e| e.to_string())?;
        Ok(ArduPilot {
            socket,
            timeout,
            peer: None,
            last_answer: String::new(),
            describe: format!("ArduPilot's servo packet on UDP {host}:{port}"),
        })
    }

    fn receive(socket: &UdpSocket) -> io::Result<Option<(Vec<u8>, SocketAddr)>> {
        let mut buf = [0u8; 256];
        match socket.recv_from(&mut buf) {
            Ok((n, from)) => Ok(Some((buf[..n].to_vec(), from))),
            Err(e) if link::timed_out(&e) || e.kind() == io::ErrorKind::ConnectionRefused => {
                Ok(None)
            }
            Err(e) => Err(e),
        }
    }
}

impl Bridge for ArduPilot {
    fn exchange(&mut self, frame: &Frame) -> Result<Reply, String> {
        if let Some((peer, _)) = self.peer {
            self.last_answer = state_json(frame);
            self.socket
                .send_to(self.last_answer.as_bytes(), peer)
                .map_err(|e| format!("cannot answer ArduPilot at {peer}: {e}"))?;
        }
        loop {
            let socket = &self.socket;
            let (packet, from) =
                link::wait_for(self.timeout, None, &|| self.describe.clone(), || {
                    Self::receive(socket)
                })?;
            let servos = decode(&packet)?;
            match self.peer {
                Some((_, count)) if servos.frame_count < count => {
                    return Err(format!(
                        "ArduPilot restarted: its frame count went from {count} back to {}",
                        servos.frame_count
                    ));
                }
                Some((peer, count))
                    if servos.frame_count == count && !self.last_answer.is_empty() =>
                {
                    // Our answer was lost: ArduPilot asks again.
                    self.socket
                        .send_to(self.last_answer.as_bytes(), peer)
                        .map_err(|e| format!("cannot answer ArduPilot at {peer}: {e}"))?;
                    continue;
                }
                _ => {}
            }
            self.peer = Some((from, servos.frame_count));
            let outputs = outputs(&servos);
            return Ok(Reply {
                outputs,
                // The servo packet does not say; armed motors turn at least at their
                // MOT_SPIN_ARM, disarmed ones get the minimum PWM (or none).
                armed: outputs.iter().any(|&u| u > 0.0),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn servo_packets_round_trip_and_bad_ones_are_named() {
        let s = Servos {
            frame_rate: 1000,
            frame_count: 42,
            pwm: (0..16).map(|k| 1000 + 50 * k).collect(),
        };
        let bytes = encode(&s);
        assert_eq!(bytes.len(), 40);
        assert_eq!(&bytes[..2], &MAGIC_16.to_le_bytes());
        assert_eq!(decode(&bytes).unwrap(), s);
        assert_eq!(outputs(&s), [0.0, 0.05, 0.1, 0.15]);
        let wide = Servos {
            pwm: vec![1500; 32],
            ..s.clone()
        };
        assert_eq!(encode(&wide).len(), 72);
        assert_eq!(decode(&encode(&wide)).unwrap(), wide);
        assert!(
            decode(&[1, 2, 3, 4, 5, 6, 7, 8])
                .unwrap_err()
                .contains("magic")
        );
        assert!(decode(&bytes[..20]).unwrap_err().contains("need 40"));
    }

    #[test]
    fn the_answer_is_one_json_object_between_newlines() {
        let frame = Frame {
            time: 1.5,
            accel: [0.0, 0.0, -9.81],
            quaternion: [1.0, 0.0, 0.0, 0.0],
            ..Frame::default()
        };
        let text = state_json(&frame);
        assert!(text.starts_with('\n') && text.ends_with('\n') && !text.trim().contains('\n'));
        let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
        assert_eq!(v["timestamp"], 1.5);
        assert_eq!(v["imu"]["accel_body"][2], -9.81);
        assert_eq!(v["quaternion"][0], 1.0);
    }
}
