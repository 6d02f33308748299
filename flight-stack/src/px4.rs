//! PX4 through simulator_mavlink: the bridge is the simulator PX4 connects to.
//!
//! PX4 SITL (`make px4_sitl none_iris`) connects to TCP 4560 (+ instance); a flight
//! controller in HIL speaks the same messages over its USB serial port
//! (`serial:/dev/ttyACM0:921600`). Each step the bridge sends HIL_SENSOR (time_usec = the
//! sample's time: PX4 sets its clock to it), HIL_GPS at the fix rate and
//! HIL_STATE_QUATERNION (ground truth, for the log), and — lockstep, once PX4 has sent its
//! first HIL_ACTUATOR_CONTROLS — waits for PX4's HIL_ACTUATOR_CONTROLS before the next
//! step. Until that first answer it sends without waiting, as PX4's own simulators do.
//! Motors are `controls[0..4]` in [0, 1]; armed is `mode & MAV_MODE_FLAG_SAFETY_ARMED`.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

use mavlink::dialects::common::{
    HEARTBEAT_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA, HIL_STATE_QUATERNION_DATA,
    HilSensorUpdatedFlags, MavAutopilot, MavMessage, MavModeFlag, MavState, MavType,
};
use mavlink::{MavHeader, MavlinkReader, MavlinkVersion};

use crate::link::{self, Bridge, Frame, Reply};

/// The simulator's MAVLink identity (PX4 takes HIL messages from any id but its own).
pub const SYSTEM: u32 = 1;
pub const COMPONENT: u8 = 200;

/// `fields_updated` bits: accelerometer and gyroscope (every message), magnetometer,
/// barometer (absolute pressure, pressure altitude, temperature).
pub const IMU_FIELDS: u32 = 0x3F;
pub const MAG_FIELDS: u32 = 0x1C0;
pub const BARO_FIELDS: u32 = 0x200 | 0x800 | 0x1000;

/// How PX4 is reached.
#[derive(Debug, Clone)]
pub enum Address {
    /// The bridge listens here for PX4's connection.
    Tcp(String, u16),
    /// A flight controller on a serial port (HIL).
    Serial(String, u32),
}

impl Address {
    pub fn parse(text: &str) -> Result<Address, String> {
        let text = if text.trim().is_empty() {
            "tcp:127.0.0.1:4560"
        } else {
            text.trim()
        };
        if let Some(rest) = text.strip_prefix("serial:") {
            let (path, baud) = rest
                .rsplit_once(':')
                .ok_or_else(|| format!("address \"{text}\": expected serial:PATH:BAUD"))?;
            let baud = baud.parse().map_err(|_| {
                format!("address \"{text}\": the baud rate \"{baud}\" is not a number")
            })?;
            return Ok(Address::Serial(path.to_string(), baud));
        }
        let (host, port) = link::host_port(text, "tcp", "")?;
        Ok(Address::Tcp(host, port))
    }
}

/// The messages the bridge sends for `frame`: HIL_SENSOR, HIL_GPS when the frame has a
/// new fix, HIL_STATE_QUATERNION.
pub fn messages(frame: &Frame) -> Vec<MavMessage> {
    let time_usec = (frame.time * 1e6).round() as u64;
    let mut fields = IMU_FIELDS;
    if frame.new_mag {
        fields |= MAG_FIELDS;
    }
    if frame.new_baro {
        fields |= BARO_FIELDS;
    }
    let f = |v: f64| v as f32;
    let sensor = HIL_SENSOR_DATA {
        time_usec,
        xacc: f(frame.accel[0]),
        yacc: f(frame.accel[1]),
        zacc: f(frame.accel[2]),
        xgyro: f(frame.gyro[0]),
        ygyro: f(frame.gyro[1]),
        zgyro: f(frame.gyro[2]),
        xmag: f(frame.mag[0]),
        ymag: f(frame.mag[1]),
        zmag: f(frame.mag[2]),
        abs_pressure: f(frame.pressure / 100.0),
        diff_pressure: 0.0,
        pressure_alt: f(frame.geodetic[2]),
        temperature: 20.0,
        fields_updated: HilSensorUpdatedFlags::from_bits_truncate(fields),
    };
    let mut out = vec![MavMessage::HIL_SENSOR(sensor)];
    let [lat, lon, alt] = frame.geodetic;
    let cms = |v: f64| (v * 100.0).round().clamp(-32767.0, 32767.0) as i16;
    let deg_e7 = |d: f64| (d * 1e7).round() as i32;
    if frame.new_gps {
        let [vn, ve, vd] = frame.gps_velocity;
        let ground = vn.hypot(ve);
        out.push(MavMessage::HIL_GPS(HIL_GPS_DATA {
            time_usec,
            lat: deg_e7(lat),
            lon: deg_e7(lon),
            alt: (alt * 1000.0).round() as i32,
            eph: 30,
            epv: 40,
            vel: (ground * 100.0).round().min(65534.0) as u16,
            vn: cms(vn),
            ve: cms(ve),
            vd: cms(vd),
            // Course over ground, centidegrees in [0, 36000); 65535 when standing still.
            cog: if ground < 0.01 {
                u16::MAX
            } else {
                (ve.atan2(vn).to_degrees().rem_euclid(360.0) * 100.0).round() as u16 % 36000
            },
            fix_type: 3,
            satellites_visible: 10,
        }));
    }
    let q = frame.quaternion;
    let [vx, vy, vz] = frame.velocity;
    let mg = |a: f64| (a / 9.80665 * 1000.0).round().clamp(-32767.0, 32767.0) as i16;
    out.push(MavMessage::HIL_STATE_QUATERNION(
        HIL_STATE_QUATERNION_DATA {
            time_usec,
            attitude_quaternion: [f(q[0]), f(q[1]), f(q[2]), f(q[3])],
            rollspeed: f(frame.gyro[0]),
            pitchspeed: f(frame.gyro[1]),
            yawspeed: f(frame.gyro[2]),
            lat: deg_e7(lat),
            lon: deg_e7(lon),
            alt: (alt * 1000.0).round() as i32,
            vx: cms(vx),
            vy: cms(vy),
            vz: cms(vz),
            ind_airspeed: 0,
            true_airspeed: 0,
            xacc: mg(frame.accel[0]),
            yacc: mg(frame.accel[1]),
            zacc: mg(frame.accel[2]),
        },
    ));
    out
}

/// The simulator's heartbeat.
pub fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GENERIC,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// What PX4's HIL_ACTUATOR_CONTROLS commands, and for which time_usec, if `message` is one.
pub fn reply(message: &MavMessage) -> Option<(u64, Reply)> {
    match message {
        MavMessage::HIL_ACTUATOR_CONTROLS(a) => Some((
            a.time_usec,
            Reply {
                outputs: std::array::from_fn(|i| f64::from(a.controls[i])),
                armed: a.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            },
        )),
        _ => None,
    }
}

/// Whether an I/O error means the other end went away.
fn closed(e: &std::io::Error) -> bool {
    use std::io::ErrorKind::*;
    matches!(
        e.kind(),
        UnexpectedEof | ConnectionReset | ConnectionAborted | BrokenPipe
    )
}

pub struct Px4 {
    reader: MavlinkReader<Box<dyn Read + Send>>,
    writer: Box<dyn Write + Send>,
    lockstep: bool,
    timeout: Duration,
    sequence: u8,
    /// PX4 has answered at least once (lockstep waits from then on).
    answered: bool,
    connected: Instant,
    last: Reply,
    describe: String,
    /// The TCP stream's handle, to read without waiting while draining.
    control: Option<TcpStream>,
}

impl Px4 {
    pub fn open(address: &Address, lockstep: bool, timeout: Duration) -> Result<Px4, String> {
        let mut control = None;
        let (reader, writer, describe): (Box<dyn Read + Send>, Box<dyn Write + Send>, String) =
            match address {
                Address::Tcp(host, port) => {
                    let listener = TcpListener::bind((host.as_str(), *port))
                        .map_err(|e| format!("cannot listen for PX4 on TCP {host}:{port}: {e}"))?;
                    listener.set_nonblocking(true).map_err(|e| e.to_string())?;
                    let stream: TcpStream = link::wait_for(
                        timeout,
                        None,
                        &|| format!("PX4's connection to TCP {host}:{port}"),
                        || match listener.accept() {
                            Ok((s, _)) => Ok(Some(s)),
                            Err(e) if link::timed_out(&e) => {
                                std::thread::sleep(link::POLL);
                                Ok(None)
                            }
                            Err(e) => Err(e),
                        },
                    )?;
                    let setup = |s: &TcpStream| -> std::io::Result<()> {
                        s.set_nonblocking(false)?;
                        s.set_nodelay(true)?;
                        s.set_read_timeout(Some(link::POLL))
                    };
                    setup(&stream).map_err(|e| e.to_string())?;
                    let writer = stream.try_clone().map_err(|e| e.to_string())?;
                    control = Some(stream.try_clone().map_err(|e| e.to_string())?);
                    (
                        Box::new(stream),
                        Box::new(writer),
                        format!("PX4 on TCP {host}:{port}"),
                    )
                }
                Address::Serial(path, baud) => {
                    let port = serialport::new(path, *baud)
                        .timeout(link::POLL)
                        .open()
                        .map_err(|e| format!("cannot open {path} at {baud} baud: {e}"))?;
                    let writer = port.try_clone().map_err(|e| e.to_string())?;
                    (Box::new(port), Box::new(writer), format!("PX4 on {path}"))
                }
            };
        let mut px4 = Px4 {
            reader: MavlinkReader::new(reader),
            writer,
            lockstep,
            timeout,
            sequence: 0,
            answered: false,
            connected: Instant::now(),
            last: Reply::default(),
            describe,
            control,
        };
        px4.send(&heartbeat())?;
        Ok(px4)
    }

    fn send(&mut self, message: &MavMessage) -> Result<(), String> {
        let header = MavHeader {
            system_id: SYSTEM,
            component_id: COMPONENT,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        mavlink::write_v2_msg(&mut self.writer, header, message).map_err(|e| match e {
            mavlink::error::MessageWriteError::Io(e) if closed(&e) => {
                format!("{}: the connection closed (PX4 stopped?)", self.describe)
            }
            e => format!("cannot send to {}: {e}", self.describe),
        })?;
        Ok(())
    }

    /// The next message, if one comes within the poll interval.
    fn next(&mut self) -> std::io::Result<Option<MavMessage>> {
        match self.reader.read_message::<MavMessage>(MavlinkVersion::V2) {
            Ok((_, m)) => Ok(Some(m)),
            Err(mavlink::error::MessageReadError::Io(e)) if link::timed_out(&e) => Ok(None),
            Err(mavlink::error::MessageReadError::Io(e)) if closed(&e) => Err(
                std::io::Error::other("the connection closed (PX4 stopped?)"),
            ),
            Err(mavlink::error::MessageReadError::Io(e)) => Err(e),
            // A message this dialect does not know, or a corrupt frame: skipped.
            Err(mavlink::error::MessageReadError::Parse(_)) => Ok(None),
        }
    }

    /// Reads without waiting (TCP), or with the poll interval (serial).
    fn set_waiting(&self, wait: bool) -> Result<(), String> {
        match &self.control {
            Some(s) => s.set_nonblocking(!wait).map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }
}

impl Bridge for Px4 {
    fn exchange(&mut self, frame: &Frame) -> Result<Reply, String> {
        for m in messages(frame) {
            self.send(&m)?;
        }
        let time_usec = (frame.time * 1e6).round() as u64;
        if self.lockstep && self.answered {
            let timeout = self.timeout;
            let describe = self.describe.clone();
            // PX4 stamps its answer with the clock the sample set; older answers (sent
            // before the bridge began to wait) are passed over.
            let reply = link::wait_for(
                timeout,
                None,
                &|| format!("{describe}'s HIL_ACTUATOR_CONTROLS for time_usec = {time_usec}"),
                || {
                    Ok(match self.next()?.as_ref().and_then(reply) {
                        Some((t, r)) if t >= time_usec => Some(r),
                        Some((_, r)) => {
                            self.last = r;
                            None
                        }
                        None => None,
                    })
                },
            )?;
            self.last = reply;
            return Ok(reply);
        }
        // Before PX4's first answer (and in real time): whatever came, newest last.
        self.set_waiting(false)?;
        let drained = loop {
            match self.next() {
                Ok(Some(m)) => {
                    if let Some((_, r)) = reply(&m) {
                        self.last = r;
                        self.answered = true;
                    }
                }
                Ok(None) => break Ok(()),
                Err(e) => break Err(format!("{}: {e}", self.describe)),
            }
        };
        self.set_waiting(true)?;
        drained?;
        if !self.answered && self.connected.elapsed() > self.timeout {
            return Err(format!(
                "{} sent no HIL_ACTUATOR_CONTROLS within the timeout ({:.3} s) of connecting",
                self.describe,
                self.timeout.as_secs_f64()
            ));
        }
        Ok(self.last)
    }
}
