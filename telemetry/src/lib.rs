//! Live telemetry for viewers: the pose, rotor speeds, rotor thrusts, battery and time as
//! small UDP datagrams to 127.0.0.1:`telemetry_port`, at most ~60 per second of wall
//! clock, never blocking a step. Also the optional pacing of a simulation to wall-clock
//! time (`realtime_factor`).
//!
//! The format is defined once, here: the Quadrotor FMU sends it, the viewer decodes it,
//! and `quadfmu run --view` uses the same rate limit and pacing.
//!
//! Datagram (little-endian), [`encode`](Frame::encode) writes the second format:
//! - `QFT2`, 148 bytes: b"QFT2", then 18 f64: time, x, y, z, phi, theta, psi,
//!   omega[1..4], thrust[1..4], battery_voltage, battery_current, battery_soc;
//! - `QFT1`, 92 bytes (the first format, still decoded, the new fields zero): b"QFT1", then
//!   11 f64: time, x, y, z, phi, theta, psi, omega[1..4].

use std::net::UdpSocket;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The format [`Frame::encode`] writes: the pose, rotor speeds, thrusts and battery.
pub const MAGIC: &[u8; 4] = b"QFT2";
pub const DATAGRAM_LEN: usize = 4 + VALUES * 8;
/// The first format (pose and rotor speeds only), still decoded.
pub const MAGIC_V1: &[u8; 4] = b"QFT1";
pub const DATAGRAM_LEN_V1: usize = 4 + VALUES_V1 * 8;
const VALUES: usize = 18;
const VALUES_V1: usize = 11;
/// Wall-clock interval between datagrams (~60 Hz).
pub const INTERVAL: Duration = Duration::from_micros(16_667);

/// One telemetry sample. A sender without a propulsion model leaves `thrust` and
/// `battery` zero (`..Default::default()`), as a `QFT1` datagram decodes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Frame {
    pub time: f64,
    pub position: [f64; 3],
    pub attitude: [f64; 3],
    pub omega: [f64; 4],
    /// Each rotor's thrust along its axis, N (rotors numbered as docs/conventions.md).
    pub thrust: [f64; 4],
    /// The battery's terminal voltage (V), current (A) and state of charge (0..1); all
    /// zero when the battery model is off.
    pub battery: [f64; 3],
}

/// Why a datagram is not a frame.
#[derive(Debug, PartialEq)]
pub enum Rejected {
    Malformed,
    Oversized,
}

impl Frame {
    /// Decodes one datagram, `QFT2` or `QFT1`; anything but exactly one well-formed,
    /// finite frame is refused: longer than a `QFT2` datagram is `Oversized`, any other
    /// length, or a magic that does not match the length, or a value that is not finite is
    /// `Malformed`.
    pub fn decode(datagram: &[u8]) -> Result<Frame, Rejected> {
        if datagram.len() > DATAGRAM_LEN {
            return Err(Rejected::Oversized);
        }
        let count = match (datagram.len(), datagram.get(..4)) {
            (DATAGRAM_LEN, Some(m)) if m == MAGIC => VALUES,
            (DATAGRAM_LEN_V1, Some(m)) if m == MAGIC_V1 => VALUES_V1,
            _ => return Err(Rejected::Malformed),
        };
        let mut v = [0.0; VALUES];
        for (slot, bytes) in v[..count].iter_mut().zip(datagram[4..].chunks_exact(8)) {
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
            thrust: [v[11], v[12], v[13], v[14]],
            battery: [v[15], v[16], v[17]],
        })
    }

    /// The `QFT2` datagram of this frame.
    pub fn encode(&self) -> [u8; DATAGRAM_LEN] {
        let mut out = [0u8; DATAGRAM_LEN];
        out[..4].copy_from_slice(MAGIC);
        let values = std::iter::once(self.time)
            .chain(self.position)
            .chain(self.attitude)
            .chain(self.omega)
            .chain(self.thrust)
            .chain(self.battery);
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

    /// A frame with every field set, each value distinct.
    fn full() -> Frame {
        Frame {
            time: 1.5,
            position: [1.0, 2.0, 3.0],
            attitude: [0.1, 0.2, 0.3],
            omega: [400.0, 401.0, 402.0, 403.0],
            thrust: [2.5, 2.6, 2.7, 2.8],
            battery: [15.2, 12.5, 0.875],
        }
    }

    /// A datagram written by hand: `magic`, then `values` as little-endian f64.
    fn datagram(magic: &[u8; 4], values: &[f64]) -> Vec<u8> {
        let mut d = magic.to_vec();
        for v in values {
            d.extend_from_slice(&v.to_le_bytes());
        }
        d
    }

    #[test]
    fn datagram_layout() {
        let d = full().encode();
        assert_eq!(d.len(), 148);
        assert_eq!(&d[..4], b"QFT2");
        let at = |i: usize| f64::from_le_bytes(d[4 + 8 * i..12 + 8 * i].try_into().unwrap());
        let values: Vec<f64> = (0..18).map(at).collect();
        assert_eq!(
            values,
            [
                1.5, 1.0, 2.0, 3.0, 0.1, 0.2, 0.3, 400.0, 401.0, 402.0, 403.0, 2.5, 2.6, 2.7, 2.8,
                15.2, 12.5, 0.875
            ]
        );
        assert_eq!(d.to_vec(), datagram(b"QFT2", &values));
    }

    #[test]
    fn decode_inverts_encode_and_refuses_the_rest() {
        let f = Frame {
            time: 2.0,
            position: [1.0, -2.0, 3.0],
            ..full()
        };
        let d = f.encode();
        assert_eq!(Frame::decode(&d), Ok(f));
        assert_eq!(Frame::decode(&d[..50]), Err(Rejected::Malformed));
        assert_eq!(Frame::decode(&d[..147]), Err(Rejected::Malformed));
        assert_eq!(Frame::decode(&[]), Err(Rejected::Malformed));
        let mut wrong = d;
        wrong[0] = b'X';
        assert_eq!(Frame::decode(&wrong), Err(Rejected::Malformed));
        assert_eq!(Frame::decode(&[0u8; 149]), Err(Rejected::Oversized));
        assert_eq!(Frame::decode(&[0u8; 500]), Err(Rejected::Oversized));
        // Not finite anywhere, the new fields too, is refused.
        for i in [0, 11, 17] {
            let mut bad = d;
            bad[4 + 8 * i..12 + 8 * i].copy_from_slice(&f64::NAN.to_le_bytes());
            assert_eq!(Frame::decode(&bad), Err(Rejected::Malformed), "NaN at {i}");
            bad[4 + 8 * i..12 + 8 * i].copy_from_slice(&f64::INFINITY.to_le_bytes());
            assert_eq!(Frame::decode(&bad), Err(Rejected::Malformed), "inf at {i}");
        }
    }

    /// The first format still decodes, with zero thrust and battery; a magic that does not
    /// match the length is refused.
    #[test]
    fn decodes_the_first_format() {
        let values = [2.0, 1.0, -2.0, 3.0, 0.1, 0.2, 0.3, 1.0, 2.0, 3.0, 4.0];
        let v1 = datagram(b"QFT1", &values);
        assert_eq!(v1.len(), DATAGRAM_LEN_V1);
        assert_eq!(v1.len(), 92);
        let f = Frame::decode(&v1).unwrap();
        assert_eq!(
            f,
            Frame {
                time: 2.0,
                position: [1.0, -2.0, 3.0],
                attitude: [0.1, 0.2, 0.3],
                omega: [1.0, 2.0, 3.0, 4.0],
                ..Default::default()
            }
        );
        assert_eq!((f.thrust, f.battery), ([0.0; 4], [0.0; 3]));
        // Re-encoded, it is a QFT2 datagram with zeros for the new fields.
        let mut zeros = values.to_vec();
        zeros.extend([0.0; 7]);
        assert_eq!(f.encode().to_vec(), datagram(b"QFT2", &zeros));
        // A QFT1 magic on a QFT2-sized datagram, and the reverse: malformed.
        let mut long = full().encode();
        long[..4].copy_from_slice(b"QFT1");
        assert_eq!(Frame::decode(&long), Err(Rejected::Malformed));
        let mut short = v1.clone();
        short[..4].copy_from_slice(b"QFT2");
        assert_eq!(Frame::decode(&short), Err(Rejected::Malformed));
        let mut nan = v1;
        nan[84..92].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(Frame::decode(&nan), Err(Rejected::Malformed));
    }

    #[test]
    fn default_frame_is_all_zeros() {
        let f = Frame::default();
        assert_eq!(f.encode().to_vec(), datagram(b"QFT2", &[0.0; 18]));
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
            omega: [1.0; 4],
            ..Default::default()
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
