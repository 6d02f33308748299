//! Live telemetry for viewers: the pose, rotor speeds and time as small UDP datagrams to
//! 127.0.0.1:`telemetry_port`, at most ~60 per second of wall clock, never blocking a step.
//! Also the optional pacing of a simulation to wall-clock time (`realtime_factor`).
//!
//! The format is defined once, here: the Quadrotor FMU sends it, the viewer decodes it,
//! and `quadfmu run --view` uses the same rate limit and pacing.
//!
//! Datagram (little-endian, 92 bytes): b"QFT1", then f64 time, x, y, z, phi, theta, psi,
//! omega[1..4].

use std::net::UdpSocket;
use std::sync::Arc;
use std::time::{Duration, Instant};

pub const MAGIC: &[u8; 4] = b"QFT1";
pub const DATAGRAM_LEN: usize = 4 + 11 * 8;
/// Wall-clock interval between datagrams (~60 Hz).
pub const INTERVAL: Duration = Duration::from_micros(16_667);

/// One telemetry sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub time: f64,
    pub position: [f64; 3],
    pub attitude: [f64; 3],
    pub omega: [f64; 4],
}

/// Why a datagram is not a frame.
#[derive(Debug, PartialEq)]
pub enum Rejected {
    Malformed,
    Oversized,
}

impl Frame {
    /// Decodes one datagram; anything but exactly one well-formed, finite frame is refused.
    pub fn decode(datagram: &[u8]) -> Result<Frame, Rejected> {
        if datagram.len() > DATAGRAM_LEN {
            return Err(Rejected::Oversized);
        }
        if datagram.len() != DATAGRAM_LEN || &datagram[..4] != MAGIC {
            return Err(Rejected::Malformed);
        }
        let mut v = [0.0; 11];
        for (slot, bytes) in v.iter_mut().zip(datagram[4..].chunks_exact(8)) {
            *slot = f64::from_le_bytes(bytes.try_into().map_err(|_| Rejected::Malformed)?);
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Rejected::Malformed);
        }
        Ok(Frame {
            time: v[0],
            position: [v[1], v[2], v[3]],
            attitude: [v[4], v[5], v[6]],
            omega: [v[7], v[8], v[9], v[10]],
        })
    }

    pub fn encode(&self) -> [u8; DATAGRAM_LEN] {
        let mut out = [0u8; DATAGRAM_LEN];
        out[..4].copy_from_slice(MAGIC);
        let values = std::iter::once(self.time)
            .chain(self.position)
            .chain(self.attitude)
            .chain(self.omega);
        for (i, v) in values.enumerate() {
            out[4 + 8 * i..12 + 8 * i].copy_from_slice(&v.to_le_bytes());
        }
        out
    }
}

/// Sends at most one datagram per `interval` of wall clock.
#[derive(Debug, Clone)]
pub struct RateLimiter {
    interval: Duration,
    last: Option<Instant>,
}

impl RateLimiter {
    pub fn new(interval: Duration) -> Self {
        RateLimiter {
            interval,
            last: None,
        }
    }

    /// Whether a datagram may go out at `now` (and, if so, counts it as sent).
    pub fn ready(&mut self, now: Instant) -> bool {
        match self.last {
            Some(last) if now.duration_since(last) < self.interval => false,
            _ => {
                self.last = Some(now);
                true
            }
        }
    }
}

/// The sender: a non-blocking socket shared by copies of the model (FMU states).
#[derive(Debug, Clone)]
pub struct Telemetry {
    socket: Arc<UdpSocket>,
    port: u16,
    limiter: RateLimiter,
    /// Datagrams the OS refused (e.g. nobody listening); they are dropped, never retried.
    pub dropped: u64,
}

impl Telemetry {
    pub fn open(port: u16) -> Result<Self, String> {
        let socket =
            UdpSocket::bind("127.0.0.1:0").map_err(|e| format!("telemetry socket: {e}"))?;
        socket
            .set_nonblocking(true)
            .map_err(|e| format!("telemetry socket: {e}"))?;
        Ok(Telemetry {
            socket: Arc::new(socket),
            port,
            limiter: RateLimiter::new(INTERVAL),
            dropped: 0,
        })
    }

    pub fn port(&self) -> u16 {
        self.port
    }

    /// Sends `frame` if the rate limit allows; `force` sends regardless (the last frame).
    pub fn offer(&mut self, frame: &Frame, force: bool) {
        let due = self.limiter.ready(Instant::now()) || force;
        if due
            && self
                .socket
                .send_to(&frame.encode(), ("127.0.0.1", self.port))
                .is_err()
        {
            self.dropped += 1;
        }
    }
}

/// Paces simulated time to wall-clock time: `factor` simulated seconds per wall second.
#[derive(Debug, Clone)]
pub struct Pacer {
    origin: Option<(Instant, f64)>,
}

impl Pacer {
    pub fn new() -> Self {
        Pacer { origin: None }
    }

    /// Sleeps until wall clock catches up with simulated time `t` (no-op when `factor` <= 0).
    /// Fails, without sleeping, when the wait cannot be represented (a tiny factor).
    #[inline]
    pub fn wait(&mut self, t: f64, factor: f64) -> Result<(), String> {
        if factor <= 0.0 {
            return Ok(());
        }
        self.wait_paced(t, factor)
    }

    /// [`Pacer::wait`] with a factor > 0.
    fn wait_paced(&mut self, t: f64, factor: f64) -> Result<(), String> {
        let (start, t0) = *self.origin.get_or_insert((Instant::now(), t));
        let seconds = ((t - t0) / factor).max(0.0);
        let due = Duration::try_from_secs_f64(seconds)
            .ok()
            .and_then(|d| start.checked_add(d))
            .ok_or_else(|| {
                format!(
                    "realtime_factor = {factor:?}: {:?} s of simulated time would take {seconds:e} s \
                     of wall clock, more than can be waited for; use a larger factor, or 0 for \
                     no pacing",
                    t - t0
                )
            })?;
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
        Ok(())
    }
}

impl Default for Pacer {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn datagram_layout() {
        let f = Frame {
            time: 1.5,
            position: [1.0, 2.0, 3.0],
            attitude: [0.1, 0.2, 0.3],
            omega: [400.0, 401.0, 402.0, 403.0],
        };
        let d = f.encode();
        assert_eq!(&d[..4], b"QFT1");
        assert_eq!(f64::from_le_bytes(d[4..12].try_into().unwrap()), 1.5);
        assert_eq!(f64::from_le_bytes(d[28..36].try_into().unwrap()), 3.0);
        assert_eq!(f64::from_le_bytes(d[84..92].try_into().unwrap()), 403.0);
    }

    #[test]
    fn decode_inverts_encode_and_refuses_the_rest() {
        let f = Frame {
            time: 2.0,
            position: [1.0, -2.0, 3.0],
            attitude: [0.1, 0.2, 0.3],
            omega: [1.0, 2.0, 3.0, 4.0],
        };
        let d = f.encode();
        assert_eq!(Frame::decode(&d), Ok(f));
        assert_eq!(Frame::decode(&d[..50]), Err(Rejected::Malformed));
        let mut wrong = d;
        wrong[0] = b'X';
        assert_eq!(Frame::decode(&wrong), Err(Rejected::Malformed));
        assert_eq!(Frame::decode(&[0u8; 500]), Err(Rejected::Oversized));
        let mut nan = d;
        nan[4..12].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(Frame::decode(&nan), Err(Rejected::Malformed));
    }

    #[test]
    fn rate_limiter_lets_one_through_per_interval() {
        let mut r = RateLimiter::new(Duration::from_millis(10));
        let t0 = Instant::now();
        assert!(r.ready(t0));
        assert!(!r.ready(t0 + Duration::from_millis(5)));
        assert!(r.ready(t0 + Duration::from_millis(10)));
        assert!(!r.ready(t0 + Duration::from_millis(19)));
        assert!(r.ready(t0 + Duration::from_millis(25)));
    }

    #[test]
    fn telemetry_reaches_a_listener() {
        let listener = UdpSocket::bind("127.0.0.1:0").unwrap();
        listener
            .set_read_timeout(Some(Duration::from_secs(2)))
            .unwrap();
        let mut t = Telemetry::open(listener.local_addr().unwrap().port()).unwrap();
        let f = Frame {
            time: 0.25,
            position: [0.0; 3],
            attitude: [0.0; 3],
            omega: [1.0; 4],
        };
        t.offer(&f, false);
        t.offer(&f, false); // rate-limited away
        let mut buf = [0u8; 200];
        let n = listener.recv(&mut buf).unwrap();
        assert_eq!(n, DATAGRAM_LEN);
        assert_eq!(&buf[..n], &f.encode());
    }

    #[test]
    fn pacer_keeps_simulated_time_behind_wall_clock() {
        let mut p = Pacer::new();
        let start = Instant::now();
        p.wait(0.0, 2.0).unwrap();
        p.wait(0.1, 2.0).unwrap(); // 0.1 s simulated at 2x = 50 ms of wall clock
        assert!(start.elapsed() >= Duration::from_millis(49));
    }

    #[test]
    fn a_wait_too_long_to_represent_is_an_error_not_a_panic() {
        let mut p = Pacer::new();
        p.wait(0.0, 1e-300).unwrap();
        let err = p.wait(1e-3, 1e-300).unwrap_err();
        assert!(
            err.starts_with("realtime_factor = 1e-300: 0.001 s"),
            "{err}"
        );
        assert!(err.contains("more than can be waited for"), "{err}");
    }
}
