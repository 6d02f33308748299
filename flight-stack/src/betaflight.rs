//! Betaflight SITL over its UDP simulator interface.
//!
//! Ports from a base B (stock 9000; `HOST:B` is the bridge's address): the bridge sends
//! the flight dynamics (FDM) packet to B+3 and the RC packet to B+4, and takes the motor
//! packet on B+2 (all little-endian):
//!
//! - FDM, 18 doubles: timestamp (s); gyro (rad/s, FRD); specific force (m/s², FRD);
//!   quaternion w, x, y, z (FRD to NED); velocity, position (NED); pressure (Pa).
//! - RC: a double timestamp, then 16 channels (µs): roll, pitch, throttle, yaw, AUX1…
//! - motors: 4 floats in [0, 1], front right, rear left, front left, rear right.
//!
//! Lockstep (the firmware built with quadfmu's patch, `QUADFMU_LOCKSTEP=1`): the RC packet
//! goes first, then the FDM packet stamped with the end of the step, `t + h`; the
//! firmware runs its scheduler in virtual time up to that stamp on the samples taken at
//! `t` and answers with exactly one motor packet, which the bridge waits for. Stock
//! (real-time) SITL runs on the wall clock: the bridge sends the same packets and takes
//! the newest motor packet there is, so the master should pace the run (`quadfmu run
//! --realtime 1`).

use std::io;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::link::{self, Bridge, Frame, Process, Reply};

/// The stock port base.
pub const STOCK_BASE: u16 = 9000;
/// The environment variables quadfmu's firmware patch reads.
pub const LOCKSTEP_ENV: &str = "QUADFMU_LOCKSTEP";
pub const PORT_OFFSET_ENV: &str = "QUADFMU_SITL_PORT_OFFSET";

pub const FDM_BYTES: usize = 18 * 8;
pub const RC_BYTES: usize = 8 + 16 * 2;
pub const MOTOR_BYTES: usize = 4 * 4;

/// The FDM packet of `frame`, stamped `stamp`.
pub fn fdm_packet(frame: &Frame, stamp: f64) -> [u8; FDM_BYTES] {
    let values: [f64; 18] = [
        stamp,
        frame.gyro[0],
        frame.gyro[1],
        frame.gyro[2],
        frame.accel[0],
        frame.accel[1],
        frame.accel[2],
        frame.quaternion[0],
        frame.quaternion[1],
        frame.quaternion[2],
        frame.quaternion[3],
        frame.velocity[0],
        frame.velocity[1],
        frame.velocity[2],
        frame.position[0],
        frame.position[1],
        frame.position[2],
        frame.pressure,
    ];
    let mut out = [0u8; FDM_BYTES];
    for (chunk, v) in out.chunks_exact_mut(8).zip(values) {
        chunk.copy_from_slice(&v.to_le_bytes());
    }
    out
}

/// The RC packet: the sticks on channels 1–6, the other ten low.
pub fn rc_packet(frame: &Frame, stamp: f64) -> [u8; RC_BYTES] {
    let mut out = [0u8; RC_BYTES];
    out[..8].copy_from_slice(&stamp.to_le_bytes());
    for k in 0..16 {
        let value = frame.sticks.get(k).copied().unwrap_or(crate::pilot::LOW);
        out[8 + 2 * k..10 + 2 * k].copy_from_slice(&value.to_le_bytes());
    }
    out
}

/// The four motor outputs of a motor packet (longer packets: the first 16 bytes).
pub fn motor_outputs(packet: &[u8]) -> Result<[f64; 4], String> {
    if packet.len() < MOTOR_BYTES {
        return Err(format!(
            "a motor packet of {} bytes (expected {MOTOR_BYTES}): is another program sending to this port?",
            packet.len()
        ));
    }
    Ok(std::array::from_fn(|i| {
        let b = &packet[4 * i..4 * i + 4];
        f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }))
}

/// How to reach (or start) the SITL.
#[derive(Debug, Clone)]
pub struct Options {
    pub host: String,
    /// The port base; 0 with `launch`: a free one.
    pub base: u16,
    pub lockstep: bool,
    pub timeout: Duration,
    /// The SITL binary to start (none: connect to a running one).
    pub launch: Option<PathBuf>,
    /// The `eeprom.bin` to start it with.
    pub eeprom: Option<PathBuf>,
}

pub struct Betaflight {
    socket: UdpSocket,
    fdm_to: SocketAddr,
    rc_to: SocketAddr,
    lockstep: bool,
    timeout: Duration,
    process: Option<Process>,
    last: Reply,
    /// Real time: when the bridge last heard from the stack.
    heard: Instant,
    base: u16,
}

impl Betaflight {
    pub fn open(options: &Options) -> Result<Betaflight, String> {
        let mut base = options.base;
        let mut process = None;
        if let Some(binary) = &options.launch {
            if base == 0 {
                base = free_base(&options.host)?;
            }
            let offset = i32::from(base) - i32::from(STOCK_BASE);
            let mut env = vec![(PORT_OFFSET_ENV.to_string(), offset.to_string())];
            if options.lockstep {
                env.push((LOCKSTEP_ENV.to_string(), "1".to_string()));
            }
            let files: Vec<(PathBuf, &str)> = options
                .eeprom
                .iter()
                .map(|e| (e.clone(), "eeprom.bin"))
                .collect();
            let mut p = Process::start(
                "Betaflight SITL",
                binary,
                std::slice::from_ref(&options.host),
                &env,
                &files,
            )?;
            // Ready when it holds its FDM port (packets sent before would be lost).
            let fdm_port = base + 3;
            let host = options.host.clone();
            link::wait_for(
                options.timeout,
                Some(&mut p),
                &|| format!("Betaflight SITL listening on UDP {host}:{fdm_port}"),
                || {
                    if udp_port_bound(fdm_port)? {
                        return Ok(Some(()));
                    }
                    std::thread::sleep(link::POLL);
                    Ok(None)
                },
            )?;
            process = Some(p);
        } else if base == 0 {
            return Err("port 0 (a free port base) needs launch: the bridge must start the SITL to tell it the ports".into());
        }
        let resolve = |port: u16| -> Result<SocketAddr, String> {
            (options.host.as_str(), port)
                .to_socket_addrs()
                .map_err(|e| format!("address {}:{port}: {e}", options.host))?
                .next()
                .ok_or_else(|| format!("address {}:{port} resolves to nothing", options.host))
        };
        let motor_port = base + 2;
        let socket = UdpSocket::bind(resolve(motor_port)?).map_err(|e| {
            format!(
                "cannot take Betaflight's motor packets on UDP {}:{motor_port}: {e} (another bridge \
                 on this port base? give each its own)",
                options.host
            )
        })?;
        socket
            .set_read_timeout(Some(link::POLL))
            .map_err(|e| e.to_string())?;
        Ok(Betaflight {
            socket,
            fdm_to: resolve(base + 3)?,
            rc_to: resolve(base + 4)?,
            lockstep: options.lockstep,
            timeout: options.timeout,
            process,
            last: Reply::default(),
            heard: Instant::now(),
            base,
        })
    }

    fn reply(packet: &[u8]) -> Result<Reply, String> {
        let outputs = motor_outputs(packet)?;
        Ok(Reply {
            outputs,
            // Betaflight puts 0 on every motor while disarmed, at least its idle when armed.
            armed: outputs.iter().any(|&u| u > 0.0),
        })
    }
}

impl Bridge for Betaflight {
    fn exchange(&mut self, frame: &Frame) -> Result<Reply, String> {
        // On the microsecond the firmware counts in: masters that sum their steps (t += h)
        // and those that multiply (t0 + k·h) differ in the last bit of t, which must not
        // move a lockstep run.
        let stamp = ((frame.time + frame.step) * 1e6).round() / 1e6;
        let send = |packet: &[u8], to: SocketAddr| {
            self.socket
                .send_to(packet, to)
                .map_err(|e| format!("cannot send to Betaflight at {to}: {e}"))
        };
        send(&rc_packet(frame, stamp), self.rc_to)?;
        send(&fdm_packet(frame, stamp), self.fdm_to)?;
        if self.lockstep {
            let socket = &self.socket;
            let packet = link::wait_for(
                self.timeout,
                self.process.as_mut(),
                &|| format!("Betaflight's motor packet for t = {stamp:.6} s"),
                || receive(socket, false),
            )?;
            self.last = Self::reply(&packet)?;
            return Ok(self.last);
        }
        // Real time: the newest motor packet, if any came.
        let mut newest = None;
        while let Some(packet) = receive(&self.socket, true).map_err(|e| e.to_string())? {
            newest = Some(packet);
        }
        match newest {
            Some(packet) => {
                self.last = Self::reply(&packet)?;
                self.heard = Instant::now();
            }
            None => {
                if let Some(p) = self.process.as_mut() {
                    p.alive()?;
                }
                if self.heard.elapsed() > self.timeout {
                    return Err(format!(
                        "no motor packet from Betaflight on UDP port {} for {:.3} s (the timeout): \
                         is the SITL running with this port base?",
                        self.base + 2,
                        self.timeout.as_secs_f64()
                    ));
                }
            }
        }
        Ok(self.last)
    }
}

/// Whether some process has bound UDP `port` (Linux: /proc/net/udp; elsewhere, where the
/// SITL is not built, a second's grace). Binding the port to find out would race the
/// SITL's own bind.
fn udp_port_bound(port: u16) -> io::Result<bool> {
    let mut seen_table = false;
    for table in ["/proc/net/udp", "/proc/net/udp6"] {
        let Ok(text) = std::fs::read_to_string(table) else {
            continue;
        };
        seen_table = true;
        let bound = text.lines().skip(1).any(|line| {
            let local = line.split_whitespace().nth(1).unwrap_or("");
            let hex = local.rsplit(':').next().unwrap_or("");
            u16::from_str_radix(hex, 16) == Ok(port)
        });
        if bound {
            return Ok(true);
        }
    }
    if !seen_table {
        std::thread::sleep(Duration::from_secs(1));
        return Ok(true);
    }
    Ok(false)
}

/// A datagram, if one comes within the socket's timeout (or at once, `nonblocking`).
fn receive(socket: &UdpSocket, nonblocking: bool) -> io::Result<Option<Vec<u8>>> {
    socket.set_nonblocking(nonblocking)?;
    let mut buf = [0u8; 512];
    match socket.recv(&mut buf) {
        Ok(n) => Ok(Some(buf[..n].to_vec())),
        Err(e) if link::timed_out(&e) => Ok(None),
        // A port nobody holds yet answers with ICMP on some systems: keep waiting.
        Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(None),
        Err(e) => Err(e),
    }
}

/// A port base whose UDP ports B+1…B+4 and TCP UART ports (5760 + B − 9000 + 1…8) are free
/// now (the SITL binds them right after; a race with another program is unlikely).
fn free_base(host: &str) -> Result<u16, String> {
    let start = 20_000 + (std::process::id() % 2_000) as u16 * 10;
    for k in 0..2_000u16 {
        let base = 20_000 + (start - 20_000 + 10 * k) % 20_000;
        let udp_free = (1..=4).all(|i| UdpSocket::bind((host, base + i)).is_ok());
        let tcp_base = base - (STOCK_BASE - 5760);
        let tcp_free = (1..=8).all(|i| std::net::TcpListener::bind((host, tcp_base + i)).is_ok());
        if udp_free && tcp_free {
            return Ok(base);
        }
    }
    Err(format!("no free port base for Betaflight on {host}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packets_have_the_sitl_layout() {
        let frame = Frame {
            gyro: [0.1, 0.2, 0.3],
            accel: [0.0, 0.0, -9.80665],
            quaternion: [1.0, 0.0, 0.0, 0.0],
            pressure: 101_325.0,
            sticks: [1500, 1400, 1000, 1600, 2000, 2000],
            ..Frame::default()
        };
        let fdm = fdm_packet(&frame, 0.25);
        let at = |i: usize| f64::from_le_bytes(fdm[8 * i..8 * i + 8].try_into().unwrap());
        assert_eq!(
            (at(0), at(1), at(6), at(7), at(17)),
            (0.25, 0.1, -9.80665, 1.0, 101_325.0)
        );
        let rc = rc_packet(&frame, 0.25);
        let ch = |k: usize| u16::from_le_bytes([rc[8 + 2 * k], rc[9 + 2 * k]]);
        assert_eq!(
            (ch(0), ch(1), ch(2), ch(3), ch(4), ch(5), ch(15)),
            (1500, 1400, 1000, 1600, 2000, 2000, 1000)
        );
        let motors: Vec<u8> = [0.5f32, 0.0, 1.0, 0.25]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        assert_eq!(motor_outputs(&motors).unwrap(), [0.5, 0.0, 1.0, 0.25]);
        assert!(motor_outputs(&motors[..8]).unwrap_err().contains("8 bytes"));
    }

    #[test]
    fn a_stack_that_never_answers_is_an_error_within_the_timeout() {
        // Nothing listens on these ports: the lockstep wait ends with a clear error.
        let base = free_base("127.0.0.1").unwrap();
        let mut b = Betaflight::open(&Options {
            host: "127.0.0.1".into(),
            base,
            lockstep: true,
            timeout: Duration::from_millis(200),
            launch: None,
            eeprom: None,
        })
        .unwrap();
        let err = b
            .exchange(&Frame {
                step: 1e-3,
                ..Frame::default()
            })
            .unwrap_err();
        assert!(
            err.contains("motor packet for t = 0.001000 s") && err.contains("timeout"),
            "{err}"
        );
    }
}
