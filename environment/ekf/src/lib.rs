//! `Ekf`: an error-state Kalman filter ([`filter`]) that fuses the IMU with GPS position
//! and velocity, the barometer's altitude and the magnetometer's field, and outputs its
//! estimate under the plant's output names (`x, y, z, phi, theta, psi, vx, vy, vz, p, q,
//! r`, the quaternion), so any controller can fly on it in place of the true state.
//!
//! Measurements carry their time of validity (`gps_time`, …) and may arrive late (GPS
//! latency). As PX4's EKF2 does, the filter runs on a delayed time horizon,
//! `fusion_delay` behind now, where every measurement has arrived: IMU samples and
//! measurements are buffered and fused in time order there, and the outputs are that
//! estimate carried forward to now through the buffered IMU samples.

pub mod filter;
mod variables;

use std::collections::VecDeque;

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use airframe::{ContinuousYaw, euler_zyx};
use filter::{Cov, Imu, Nominal, ProcessNoise};
use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};
use sensors::noise::slack;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub g: f64,
    pub noise: ProcessNoise,
    pub gps_noise_horizontal: f64,
    pub gps_noise_vertical: f64,
    pub gps_velocity_noise: f64,
    pub baro_noise: f64,
    pub pressure_at_origin: f64,
    pub mag_noise: f64,
    pub mag_field: [f64; 3],
    pub fusion_delay: f64,
    pub use_gps: bool,
    pub use_baro: bool,
    pub use_mag: bool,
    pub position0: [f64; 3],
    pub attitude0: [f64; 3],
    pub velocity0: [f64; 3],
    pub sigma_position0: f64,
    pub sigma_velocity0: f64,
    pub sigma_attitude0: f64,
    pub sigma_accel_bias0: f64,
    pub sigma_gyro_bias0: f64,
}

impl Default for Parameters {
    /// The noise of the Sensors FMU's defaults, the IMU's white noise taken 1.5 times its
    /// density: the accelerometer samples a specific force that steps with every rotor
    /// command, which the propagation does not model (with the bare densities the NEES
    /// sits at the top of its band through the take-off). Initial bias spreads that cover
    /// the turn-on and stationary drift spreads.
    fn default() -> Self {
        Parameters {
            g: 9.81,
            noise: ProcessNoise {
                accel: 1.5 * 0.004,
                gyro: 1.5 * 3.394e-4,
                accel_walk: 0.006,
                gyro_walk: 3.8785e-5,
            },
            gps_noise_horizontal: 0.01,
            gps_noise_vertical: 0.02,
            gps_velocity_noise: 0.05,
            baro_noise: 1.2,
            pressure_at_origin: 101_325.0,
            mag_noise: 0.32,
            mag_field: [20.0, 0.0, -45.0],
            fusion_delay: 0.12,
            use_gps: true,
            use_baro: true,
            use_mag: true,
            position0: [0.0; 3],
            attitude0: [0.0; 3],
            velocity0: [0.0; 3],
            sigma_position0: 0.05,
            sigma_velocity0: 0.05,
            sigma_attitude0: 0.05,
            sigma_accel_bias0: 0.21,
            sigma_gyro_bias0: 0.0088,
        }
    }
}

/// What the Sensors FMU gives (the inputs): the bus's SensorReadings.
pub type Inputs = bus::SensorReadings;

/// The estimate (the outputs): the bus's Estimate.
pub type Outputs = bus::Estimate;

/// A measurement waiting for the fusion horizon to reach its time of validity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Pending {
    Gps {
        time: f64,
        position: [f64; 3],
        velocity: [f64; 3],
    },
    Baro {
        time: f64,
        pressure: f64,
    },
    Mag {
        time: f64,
        field: [f64; 3],
    },
}

impl Pending {
    fn time(&self) -> f64 {
        match self {
            Pending::Gps { time, .. } | Pending::Baro { time, .. } | Pending::Mag { time, .. } => {
                *time
            }
        }
    }
}

/// A state estimate at `time`, with the IMU sample that carries it on from there.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Estimate {
    pub x: Nominal,
    pub time: f64,
    pub imu: Option<Imu>,
}

#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct Counts {
    imu: i32,
    gps: i32,
    baro: i32,
    mag: i32,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Ekf {
    pub params: Parameters,
    pub input: Inputs,
    pub out: Outputs,
    /// The filter at the fusion horizon: its estimate and covariance.
    pub filter: Estimate,
    pub covariance: Cov,
    /// The estimate at the newest IMU sample, carried forward from the horizon.
    pub head: Estimate,
    /// IMU samples newer than the horizon, oldest first.
    imu: VecDeque<Imu>,
    /// Measurements not fused yet, in order of arrival.
    pending: Vec<Pending>,
    seen: Counts,
    yaw: ContinuousYaw,
    time: f64,
}

impl Ekf {
    /// The estimate and covariance the parameters start from.
    fn initial(p: &Parameters, start_time: f64) -> (Estimate, Cov) {
        let [phi, theta, psi] = p.attitude0;
        let x = Nominal {
            p: Vector3::from(p.position0),
            v: Vector3::from(p.velocity0),
            q: UnitQuaternion::from_euler_angles(phi, theta, psi),
            ba: Vector3::zeros(),
            bg: Vector3::zeros(),
        };
        let sigmas = [
            p.sigma_position0,
            p.sigma_velocity0,
            p.sigma_attitude0,
            p.sigma_accel_bias0,
            p.sigma_gyro_bias0,
        ];
        let mut cov = Cov::zeros();
        for (block, s) in sigmas.iter().enumerate() {
            for i in 0..3 {
                cov[(3 * block + i, 3 * block + i)] = s * s;
            }
        }
        let estimate = Estimate {
            x,
            time: start_time,
            imu: None,
        };
        (estimate, cov)
    }

    /// Takes what is new in the inputs into the buffers.
    fn commit(&mut self) -> Result<(), ModelError> {
        let i = &self.input;
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if i.imu_count != self.seen.imu {
            if !finite(&i.accel) || !finite(&i.gyro) || !i.imu_time.is_finite() {
                return Err(format!(
                    "IMU sample {} is not finite (accel {:?}, gyro {:?})",
                    i.imu_count, i.accel, i.gyro
                )
                .into());
            }
            self.imu.push_back(Imu {
                time: i.imu_time,
                accel: Vector3::from(i.accel),
                gyro: Vector3::from(i.gyro),
            });
            self.seen.imu = i.imu_count;
        }
        let p = &self.params;
        if i.gps.count != self.seen.gps {
            if p.use_gps && finite(&i.gps.position) && finite(&i.gps.velocity) {
                self.pending.push(Pending::Gps {
                    time: i.gps.time,
                    position: i.gps.position,
                    velocity: i.gps.velocity,
                });
            }
            self.seen.gps = i.gps.count;
        }
        if i.baro_count != self.seen.baro {
            if p.use_baro && i.baro_pressure > 0.0 {
                self.pending.push(Pending::Baro {
                    time: i.baro_time,
                    pressure: i.baro_pressure,
                });
            }
            self.seen.baro = i.baro_count;
        }
        if i.mag_count != self.seen.mag {
            if p.use_mag && finite(&i.mag) {
                self.pending.push(Pending::Mag {
                    time: i.mag_time,
                    field: i.mag,
                });
            }
            self.seen.mag = i.mag_count;
        }
        Ok(())
    }

    /// Fuses every pending measurement valid at or before the horizon, in time order.
    fn fuse_due(&mut self) {
        let horizon = self.filter.time + slack(self.filter.time);
        let mut due: Vec<Pending> = Vec::new();
        self.pending.retain(|m| {
            let now = m.time() <= horizon;
            if now {
                due.push(*m);
            }
            !now
        });
        due.sort_by(|a, b| a.time().total_cmp(&b.time()));
        let p = self.params.clone();
        let (x, cov) = (&mut self.filter.x, &mut self.covariance);
        for m in due {
            match m {
                Pending::Gps {
                    position, velocity, ..
                } => {
                    let h = p.gps_noise_horizontal;
                    let sigma = [h, h, p.gps_noise_vertical];
                    let m = filter::gps(
                        x,
                        Vector3::from(position),
                        Vector3::from(velocity),
                        sigma,
                        p.gps_velocity_noise,
                    );
                    filter::update(x, cov, &m);
                }
                Pending::Baro { pressure, .. } => {
                    let z = sensors::noise::isa_altitude(p.pressure_at_origin, pressure);
                    // σ_z = σ_p·|dz/dp| at this pressure.
                    let dzdp =
                        sensors::noise::isa_altitude(p.pressure_at_origin, pressure + 1.0) - z;
                    let m = filter::altitude(x, z, p.baro_noise * dzdp.abs());
                    filter::update(x, cov, &m);
                }
                Pending::Mag { field, .. } => {
                    let m = filter::magnetometer(
                        x,
                        Vector3::from(field),
                        Vector3::from(p.mag_field),
                        p.mag_noise,
                    );
                    filter::update(x, cov, &m);
                }
            }
        }
    }

    /// Moves the horizon to `now − fusion_delay`: propagates through the IMU samples up to
    /// it, fusing each measurement at its time of validity; then carries the estimate to
    /// the newest sample.
    fn advance(&mut self, now: f64) {
        let horizon = now - self.params.fusion_delay;
        let g = self.params.g;
        if self.filter.imu.is_none() {
            // The first sample starts the filter where it was initialized.
            if let Some(first) = self.imu.pop_front() {
                self.filter.time = first.time;
                self.filter.imu = Some(first);
                self.fuse_due();
            }
        }
        while let (Some(next), Some(held)) = (self.imu.front().copied(), self.filter.imu) {
            if next.time > horizon + slack(horizon) {
                break;
            }
            let dt = next.time - self.filter.time;
            if dt > 0.0 {
                // On the horizon both ends of the interval are known: their mean follows a
                // changing specific force and rate better than the held sample.
                let mean = Imu {
                    time: held.time,
                    accel: 0.5 * (held.accel + next.accel),
                    gyro: 0.5 * (held.gyro + next.gyro),
                };
                self.covariance = filter::propagate_covariance(
                    &self.filter.x,
                    &self.covariance,
                    &mean,
                    &self.params.noise,
                    dt,
                );
                self.filter.x = self.filter.x.propagate(&mean, g, dt);
            }
            self.filter.time = next.time;
            self.filter.imu = Some(next);
            self.imu.pop_front();
            self.fuse_due();
        }
        let mut head = self.filter;
        for s in &self.imu {
            if let Some(held) = head.imu {
                head.x = head.x.propagate(&held, g, s.time - head.time);
            }
            head.time = s.time;
            head.imu = Some(*s);
        }
        self.head = head;
    }

    /// The estimate carried from the newest IMU sample to now.
    fn now(&self) -> Nominal {
        match self.head.imu {
            Some(held) if self.time > self.head.time => {
                self.head
                    .x
                    .propagate(&held, self.params.g, self.time - self.head.time)
            }
            _ => self.head.x,
        }
    }

    fn update_outputs(&mut self) {
        let x = self.now();
        let (phi, theta, psi) = euler_zyx(x.q.to_rotation_matrix().matrix());
        let mut yaw = self.yaw;
        yaw.update(psi, theta);
        let gyro = Vector3::from(self.input.gyro);
        let sigma = |at: usize| std::array::from_fn(|i| self.covariance[(at + i, at + i)].sqrt());
        let o = &mut self.out;
        o.position = x.p.into();
        o.velocity = x.v.into();
        o.attitude = [phi, theta, yaw.value()];
        o.rates = if self.seen.imu == 0 && self.input.imu_count == 0 {
            [0.0; 3]
        } else {
            (gyro - x.bg).into()
        };
        o.quaternion = [x.q.w, x.q.i, x.q.j, x.q.k];
        o.accel_bias = x.ba.into();
        o.gyro_bias = x.bg.into();
        o.sigma_position = sigma(0);
        o.sigma_velocity = sigma(3);
        o.sigma_attitude = sigma(6);
    }
}

impl Model for Ekf {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Ekf",
        model_identifier: "Ekf",
        description: "Error-state Kalman filter (position, velocity, attitude, accelerometer \
                      and gyroscope biases) fusing IMU, GPS, barometer and magnetometer on a \
                      delayed horizon; the estimate under the plant's output names",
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
        let params = Parameters::default();
        let (estimate, covariance) = Self::initial(&params, 0.0);
        let mut ekf = Ekf {
            params,
            input: Inputs::default(),
            out: Outputs::default(),
            filter: estimate,
            covariance,
            head: estimate,
            imu: VecDeque::new(),
            pending: Vec::new(),
            seen: Counts::default(),
            yaw: ContinuousYaw::new(0.0),
            time: 0.0,
        };
        ekf.initialize(0.0, &Logger::silent())
            .expect("the defaults are valid");
        ekf.update_outputs();
        ekf
    }

    fn validate(&self) -> Result<(), ModelError> {
        let p = &self.params;
        if p.fusion_delay.is_nan() || p.fusion_delay < 0.0 {
            return Err(format!("fusion_delay = {} must be >= 0", p.fusion_delay).into());
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        let (estimate, cov) = Self::initial(&self.params, start_time);
        self.filter = estimate;
        self.head = estimate;
        self.covariance = cov;
        self.imu.clear();
        self.pending.clear();
        self.seen = Counts::default();
        self.yaw = ContinuousYaw::new(self.params.attitude0[2]);
        self.time = start_time;
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, log: &Logger) -> Result<(), ModelError> {
        self.time = time;
        self.commit()?;
        let late = self
            .pending
            .iter()
            .filter(|m| m.time() < self.filter.time - slack(self.filter.time))
            .count();
        if late > 0 {
            log.warning(&format!(
                "{late} measurement(s) arrived more than fusion_delay = {} s after their time \
                 of validity: fused at the horizon, {} s",
                self.params.fusion_delay, self.filter.time
            ));
        }
        self.advance(time);
        let x = self.head.x;
        let (_, theta, psi) = euler_zyx(x.q.to_rotation_matrix().matrix());
        self.yaw.update(psi, theta);
        if !self.covariance.iter().all(|v| v.is_finite()) {
            return Err("the covariance became non-finite; check the noise parameters".into());
        }
        self.time = time + step;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.update_outputs();
        check(&self.out, self.time)
    }
}

/// The fields of the outputs, in the order [`values`] gives them (the bus names them).
const FIELDS: [&str; 10] = [
    "position",
    "attitude",
    "velocity",
    "rates",
    "quaternion",
    "accel_bias",
    "gyro_bias",
    "sigma_position",
    "sigma_velocity",
    "sigma_attitude",
];

fn values(out: &Outputs) -> impl Iterator<Item = f64> + '_ {
    out.position
        .iter()
        .chain(&out.attitude)
        .chain(&out.velocity)
        .chain(&out.rates)
        .chain(&out.quaternion)
        .chain(&out.accel_bias)
        .chain(&out.gyro_bias)
        .chain(&out.sigma_position)
        .chain(&out.sigma_velocity)
        .chain(&out.sigma_attitude)
        .copied()
}

/// Every output a number — or why not: measurements or noise parameters so extreme
/// that the filter overflowed.
fn check(out: &Outputs, time: f64) -> Result<(), ModelError> {
    let Some((i, x)) = values(out).enumerate().find(|(_, x)| !x.is_finite()) else {
        return Ok(());
    };
    let names = bus::names::<Outputs>(&FIELDS);
    let name = names.get(i).copied().unwrap_or("an output");
    Err(format!(
        "{name} = {x} at t = {time}: the estimate overflowed; the measurements or the \
         noise parameters are beyond what the filter can compute"
    )
    .into())
}
