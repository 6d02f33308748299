//! `FlightStack`: real flight software in the loop, as an FMU.
//!
//! The bridge takes the plant's true state (and, with `use_sensors`, the Sensors FMU's
//! readings), turns it into what the stack's simulator interface wants — frames
//! converted to NED/FRD ([`frames`]) — and gives the plant `omega_cmd[1..4]` from the
//! stack's motor outputs through the motor map `ω = omega_max·u`, with the motors
//! re-ordered to the plant's rotors. Three stacks (`stack`):
//!
//! - `betaflight`: Betaflight SITL over UDP ([`betaflight`]); the bridge can start the
//!   SITL itself (`launch`, `eeprom`), lockstep with quadfmu's firmware patch. Betaflight
//!   closes the attitude and rate loops (ANGLE mode) and mixes; the position loop is the
//!   [`pilot`], fed by CascadedPid's outer-loop outputs.
//! - `px4`: PX4 through simulator_mavlink, over TCP (SITL) or a serial port (HIL) ([`px4`]).
//! - `ardupilot`: ArduPilot's JSON backend over UDP ([`ardupilot`]).
//!
//! The stack's state lives outside the FMU, so the FMU cannot save or restore its state
//! (`canGetAndSetFMUstate = false`). In Model Exchange it is a sampled-data model: one
//! exchange with the stack per step.

pub mod ardupilot;
pub mod betaflight;
pub mod frames;
pub mod link;
pub mod pilot;
pub mod px4;
mod variables;

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};

use link::{Bridge, Frame};
use pilot::{Demand, Pilot};

pub use variables::STACK;

/// `stack`'s values.
pub const BETAFLIGHT: i32 = 1;
pub const PX4: i32 = 2;
pub const ARDUPILOT: i32 = 3;

fn stack_name(stack: i32) -> &'static str {
    match stack {
        BETAFLIGHT => "Betaflight",
        PX4 => "PX4",
        _ => "ArduPilot",
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub stack: i32,
    pub address: String,
    pub launch: String,
    pub eeprom: String,
    pub lockstep: bool,
    pub timeout: f64,
    pub omega_max: f64,
    /// Betaflight's sticks from the pilot (else from the stick inputs).
    pub pilot: bool,
    pub pilot_params: Pilot,
    pub use_sensors: bool,
    /// Latitude, longitude (deg) and altitude (m) of the plant's origin.
    pub home: [f64; 3],
    pub pressure_at_origin: f64,
    /// The Earth's field in the plant's inertial frame (µT), where no Sensors FMU gives it.
    pub mag_field: [f64; 3],
    pub gps_rate: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            stack: BETAFLIGHT,
            address: String::new(),
            launch: String::new(),
            eeprom: String::new(),
            lockstep: true,
            timeout: 10.0,
            omega_max: 1000.0,
            pilot: true,
            pilot_params: Pilot::default(),
            use_sensors: false,
            // Zurich, as PX4's SITL worlds.
            home: [47.397742, 8.545594, 488.0],
            pressure_at_origin: 101_325.0,
            mag_field: [20.0, 0.0, -45.0],
            gps_rate: 10.0,
        }
    }
}

/// What the bridge outputs.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Outputs {
    pub omega_cmd: bus::RotorCommand,
    /// The stack's motor outputs in [0, 1], in the plant's rotor order.
    pub motor: [f64; 4],
    pub armed: bool,
    /// The RC channels sent (µs): roll, pitch, throttle, yaw, AUX1 (ARM), AUX2 (ANGLE).
    pub rc: [i32; 6],
}

/// The bridge to the stack: opened at the first step, shared by copies of the model,
/// closed (and a started stack stopped) with the last copy.
#[derive(Clone, Default)]
pub struct Link(Option<Arc<Mutex<Box<dyn Bridge>>>>);

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Link(open)"
        } else {
            "Link(closed)"
        })
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FlightStack {
    pub params: Parameters,
    pub truth: bus::State,
    pub readings: bus::SensorReadings,
    pub demand: Demand,
    /// Stick inputs when `pilot` is off: roll, pitch, yaw in [−1, 1], throttle in [0, 1].
    pub sticks: [f64; 4],
    /// The pilot's switch: lowers ARM (an unconnected input reads false in every master).
    pub disarm: bool,
    pub out: Outputs,
    /// When the next GPS fix is due (from the true state), and the Sensors' last counts.
    next_gps: f64,
    counts: [i32; 3],
    #[serde(skip)]
    link: Link,
}

impl FlightStack {
    fn resolve(path: &str) -> Option<PathBuf> {
        let p = path.trim();
        (!p.is_empty()).then(|| PathBuf::from(p))
    }

    fn open(&self) -> Result<Box<dyn Bridge>, String> {
        let p = &self.params;
        let timeout = Duration::from_secs_f64(p.timeout);
        Ok(match p.stack {
            BETAFLIGHT => {
                let (host, base) = link::host_port(&p.address, "udp", "udp:127.0.0.1:9000")?;
                // Absolute before the SITL starts in a directory of its own.
                let absolute = |path: &str| -> Result<Option<PathBuf>, String> {
                    let Some(file) = Self::resolve(path) else {
                        return Ok(None);
                    };
                    std::fs::canonicalize(&file).map(Some).map_err(|e| {
                        format!(
                            "{}: {e} (relative paths are taken from the directory the master \
                             runs in, {}); build it with `make betaflight`",
                            file.display(),
                            std::env::current_dir()
                                .map(|d| d.display().to_string())
                                .unwrap_or_default()
                        )
                    })
                };
                let launch = absolute(&p.launch)?;
                let eeprom = absolute(&p.eeprom)?;
                Box::new(betaflight::Betaflight::open(&betaflight::Options {
                    host,
                    base,
                    lockstep: p.lockstep,
                    timeout,
                    launch,
                    eeprom,
                })?)
            }
            PX4 => Box::new(px4::Px4::open(
                &px4::Address::parse(&p.address)?,
                p.lockstep,
                timeout,
            )?),
            _ => Box::new(ardupilot::ArduPilot::open(&p.address, timeout)?),
        })
    }

    /// The frame the stack gets for the step from `time`.
    fn frame(&mut self, time: f64, step: f64) -> Frame {
        use frames::{flip, flip_quaternion};
        let p = &self.params;
        let t = &self.truth;
        let q = flip_quaternion(t.quaternion);
        let position = flip(t.position);
        let velocity = flip(t.velocity);
        let mut frame = Frame {
            time,
            step,
            quaternion: q,
            velocity,
            position,
            ..Frame::default()
        };
        if p.use_sensors {
            let r = &self.readings;
            frame.gyro = flip(r.gyro);
            frame.accel = flip(r.accel);
            frame.mag = flip(r.mag).map(|b| b / 100.0);
            frame.pressure = r.baro_pressure;
            frame.geodetic = frames::geodetic(flip(r.gps.position), p.home);
            frame.gps_velocity = flip(r.gps.velocity);
            let counts = [r.gps.count, r.baro_count, r.mag_count];
            [frame.new_gps, frame.new_baro, frame.new_mag] =
                std::array::from_fn(|i| counts[i] != self.counts[i]);
            self.counts = counts;
        } else {
            frame.gyro = flip(t.rates);
            frame.accel = flip(t.specific_force);
            frame.mag = flip(body_field(t.quaternion, p.mag_field)).map(|b| b / 100.0);
            frame.pressure = frames::pressure_at(t.position[2], p.pressure_at_origin);
            frame.geodetic = frames::geodetic(position, p.home);
            frame.gps_velocity = velocity;
            frame.new_baro = true;
            frame.new_mag = true;
            // Fixes at gps_rate from the first step (a little tolerance for sums of steps).
            if time + 1e-9 >= self.next_gps {
                frame.new_gps = true;
                self.next_gps += 1.0 / p.gps_rate;
            }
        }
        frame
    }

    fn sticks(&self, time: f64) -> pilot::Sticks {
        let p = &self.params;
        if p.pilot {
            let mut pilot = p.pilot_params.clone();
            pilot.omega_max = p.omega_max;
            let demand = Demand {
                psi: self.truth.attitude[2],
                ..self.demand
            };
            return pilot.sticks(&demand, time, !self.disarm, self.out.armed);
        }
        let [roll, pitch, yaw, throttle] = self.sticks;
        let centred = |d: f64| (1500.0 + 500.0 * d.clamp(-1.0, 1.0)).round() as u16;
        let arm = if !self.disarm && time >= p.pilot_params.arm_delay {
            pilot::HIGH
        } else {
            pilot::LOW
        };
        let throttle = (1000.0 + 1000.0 * throttle.clamp(0.0, 1.0)).round() as u16;
        [
            centred(roll),
            centred(pitch),
            throttle,
            centred(yaw),
            arm,
            pilot::HIGH,
        ]
    }
}

/// The field `m` (inertial frame) in the body frame: `Rᵀ·m`, R of quaternion `q`.
fn body_field(q: [f64; 4], m: [f64; 3]) -> [f64; 3] {
    let r = frames::matrix(q);
    std::array::from_fn(|j| (0..3).map(|i| r[i][j] * m[i]).sum())
}

impl Model for FlightStack {
    const INFO: ModelInfo = ModelInfo {
        directional_derivatives: false,
        fmu_state: false,
        // Model Exchange too, as every quadfmu FMU: a sampled-data model, one exchange with
        // the stack per time event.
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "FlightStack",
        model_identifier: "FlightStack",
        description: "Real flight software in the loop: Betaflight SITL, PX4 (SITL or HIL) or \
                      ArduPilot through their simulator interfaces; the plant's state in, rotor \
                      speed commands out",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        FlightStack {
            params: Parameters::default(),
            truth: bus::State {
                quaternion: [1.0, 0.0, 0.0, 0.0],
                specific_force: [0.0, 0.0, 9.81],
                ..bus::State::default()
            },
            readings: bus::SensorReadings::default(),
            demand: Demand::default(),
            sticks: [0.0; 4],
            disarm: false,
            out: Outputs {
                rc: [1500, 1500, 1000, 1500, 1000, 2000],
                ..Outputs::default()
            },
            next_gps: 0.0,
            counts: [0; 3],
            link: Link::default(),
        }
    }

    fn validate(&self) -> Result<(), ModelError> {
        let p = &self.params;
        if !(BETAFLIGHT..=ARDUPILOT).contains(&p.stack) {
            return Err(format!(
                "stack = {} must be 1 (betaflight), 2 (px4) or 3 (ardupilot)",
                p.stack
            )
            .into());
        }
        if !(p.timeout.is_finite() && p.timeout > 0.0 && p.timeout <= 3600.0) {
            return Err(format!("timeout = {} s must be in (0, 3600]", p.timeout).into());
        }
        let a = &p.pilot_params;
        if !(a.angle_limit > 0.0 && a.yaw_rate_max > 0.0 && a.kb > 0.0) {
            return Err("angle_limit, yaw_rate_max and kb must be positive".into());
        }
        if !(0.0..1.0).contains(&a.motor_idle) || !(1000.0..2000.0).contains(&a.min_check) {
            return Err(format!(
                "motor_idle = {} must be in [0, 1) and min_check = {} µs in [1000, 2000)",
                a.motor_idle, a.min_check
            )
            .into());
        }
        if p.stack != BETAFLIGHT && !p.launch.trim().is_empty() {
            return Err(format!(
                "launch starts Betaflight SITL only; start {} yourself and give its address",
                stack_name(p.stack)
            )
            .into());
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.next_gps = start_time;
        self.counts = [
            self.readings.gps.count,
            self.readings.baro_count,
            self.readings.mag_count,
        ];
        self.out.rc = self.sticks(start_time).map(i32::from);
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, log: &Logger) -> Result<(), ModelError> {
        let name = stack_name(self.params.stack);
        let fail = |e: String| ModelError(format!("{name} at t = {time:.6} s: {e}"));
        if self.link.0.is_none() {
            let bridge = self.open().map_err(fail)?;
            log.event(&format!(
                "connected to {name} ({}, lockstep {})",
                if self.params.address.is_empty() {
                    "default address"
                } else {
                    &self.params.address
                },
                if self.params.lockstep { "on" } else { "off" }
            ));
            self.link = Link(Some(Arc::new(Mutex::new(bridge))));
        }
        // The stacks count in microseconds; on them, masters that sum their steps and
        // masters that multiply agree (their t differ in the last bit, which must not move
        // the arming by a step).
        let at = (time * 1e6).round() / 1e6;
        let mut frame = self.frame(at, step);
        frame.sticks = self.sticks(at);
        let reply = {
            let link = self.link.0.as_ref().expect("opened above");
            let mut bridge = link
                .lock()
                .map_err(|_| fail("the bridge failed in another call".into()))?;
            bridge.exchange(&frame).map_err(fail)?
        };
        let order = match self.params.stack {
            BETAFLIGHT => frames::order::BETAFLIGHT,
            PX4 => frames::order::PX4,
            _ => frames::order::ARDUPILOT,
        };
        if reply.armed != self.out.armed {
            log.event(&format!(
                "{name} {} at t = {:.3} s",
                if reply.armed { "armed" } else { "disarmed" },
                time + step
            ));
        }
        self.out.omega_cmd = frames::rotor_speeds(reply.outputs, order, self.params.omega_max);
        self.out.motor = frames::in_rotor_order(reply.outputs, order);
        self.out.armed = reply.armed;
        self.out.rc = frame.sticks.map(i32::from);
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        // Every output is what the stack answered at the last step.
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_body_field_of_a_level_vehicle_is_the_world_field() {
        let m = [20.0, 0.0, -45.0];
        assert_eq!(body_field([1.0, 0.0, 0.0, 0.0], m), m);
        // Yawed 90° left: north is now to the vehicle's right (−y_b).
        let h = std::f64::consts::FRAC_PI_4;
        let b = body_field([h.cos(), 0.0, 0.0, h.sin()], m);
        assert!((b[0]).abs() < 1e-12 && (b[1] + 20.0).abs() < 1e-12 && (b[2] + 45.0).abs() < 1e-12);
    }

    #[test]
    fn gps_fixes_come_at_the_gps_rate() {
        let mut s = FlightStack::new();
        s.params.stack = PX4;
        let fixes = (0..1000)
            .filter(|&k| s.frame(k as f64 * 1e-3, 1e-3).new_gps)
            .count();
        assert_eq!(fixes, 10);
    }
}
