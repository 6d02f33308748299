//! `Sensors`: what the flight computer measures of the plant's true state — an IMU
//! (accelerometer on the specific force, gyroscope on the body rates), a GPS (position and
//! velocity, with latency), a barometer (static pressure) and a magnetometer (the Earth's
//! field in the body frame). Each samples at its own rate and holds the sample; each noise
//! process is seeded and deterministic.
//!
//! IMU, per axis: `y = sat((1 + s)·u + b₀ + b(t) + n)`, with the turn-on bias b₀ drawn at
//! initialization, the drifting bias b(t) a random walk (or Gauss–Markov with a correlation
//! time, [`noise::Drift`]) and n white of density N ([`noise::white_sigma`]).
//!
//! Each sensor also outputs the time of validity of its sample (`*_time`) and how many
//! samples it has given (`*_count`), so an estimator knows when a measurement is new and
//! what instant it describes: a GPS fix shows `gps_latency` after the instant it measured.

pub mod noise;
mod variables;

use std::collections::VecDeque;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};
use noise::{Drift, Sampler, isa_pressure, slack, white_sigma};

/// One inertial sensor's (accelerometer's or gyroscope's) error model.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Inertial {
    pub noise_density: f64,
    pub random_walk: f64,
    pub correlation_time: f64,
    pub turn_on_bias: f64,
    pub scale_error: f64,
    pub range: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub imu_rate: f64,
    pub accel: Inertial,
    pub gyro: Inertial,
    pub gps_rate: f64,
    pub gps_latency: f64,
    pub gps_noise_horizontal: f64,
    pub gps_noise_vertical: f64,
    pub gps_velocity_noise: f64,
    pub baro_rate: f64,
    pub baro_noise: f64,
    pub pressure_at_origin: f64,
    pub mag_rate: f64,
    pub mag_noise: f64,
    /// The Earth's magnetic field in the inertial frame, µT.
    pub mag_field: [f64; 3],
    pub seed: i32,
}

/// g as the datasheets count it (ranges in g, turn-on biases in mg).
const G0: f64 = 9.80665;

impl Default for Parameters {
    /// IMU: Analog Devices ADIS16448 (the values RotorS and PX4's Gazebo IMU plugin take
    /// from its datasheet); GPS: u-blox ZED-F9P in RTK (0.01 m CEP, 0.05 m/s), PX4's
    /// default GPS delay; barometer: TE MS5611 at OSR 4096 (0.012 mbar RMS); magnetometer:
    /// ST LIS3MDL in ultra-high-performance mode (3.2 mgauss RMS).
    fn default() -> Self {
        Parameters {
            imu_rate: 250.0,
            accel: Inertial {
                noise_density: 0.004,
                random_walk: 0.006,
                correlation_time: 300.0,
                turn_on_bias: 0.02 * G0,
                scale_error: 0.0,
                range: 18.0 * G0,
            },
            gyro: Inertial {
                noise_density: 3.394e-4,
                random_walk: 3.8785e-5,
                correlation_time: 1000.0,
                turn_on_bias: 0.0087,
                scale_error: 0.0,
                range: 1000f64.to_radians(),
            },
            gps_rate: 10.0,
            gps_latency: 0.11,
            gps_noise_horizontal: 0.01,
            gps_noise_vertical: 0.02,
            gps_velocity_noise: 0.05,
            baro_rate: 50.0,
            baro_noise: 1.2,
            pressure_at_origin: 101_325.0,
            mag_rate: 50.0,
            mag_noise: 0.32,
            mag_field: [20.0, 0.0, -45.0],
            seed: 1,
        }
    }
}

/// The plant's true state (the inputs): the bus's State, of which the Sensors read the
/// specific force, rates, position, velocity and quaternion.
pub type Truth = bus::State;

/// The attitude a Truth starts at before the plant's first outputs: level.
fn level() -> Truth {
    Truth {
        quaternion: [1.0, 0.0, 0.0, 0.0],
        ..Truth::default()
    }
}

/// A GPS fix as shown: the bus's.
pub use bus::GpsFix as Fix;

/// The samples shown (the outputs): the bus's SensorReadings.
pub type Outputs = bus::SensorReadings;

/// The standard normal draws of the next sample of each sensor, taken when the previous
/// sample is committed, so that outputs computed again at the same instant agree.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Draws {
    accel: [f64; 3],
    gyro: [f64; 3],
    gps: [f64; 6],
    baro: f64,
    mag: [f64; 3],
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sensors {
    pub params: Parameters,
    pub truth: Truth,
    pub out: Outputs,
    pub time: f64,
    pub accel_bias: [Drift; 3],
    pub gyro_bias: [Drift; 3],
    accel_turn_on: [f64; 3],
    gyro_turn_on: [f64; 3],
    draws: Draws,
    imu: Sampler,
    gps: Sampler,
    baro: Sampler,
    mag: Sampler,
    /// Fixes measured but not yet shown (latency), oldest first; the front may be shown.
    fixes: VecDeque<Fix>,
    rng: Pcg64Mcg,
}

fn saturate(x: f64, range: f64) -> f64 {
    if range > 0.0 {
        x.clamp(-range, range)
    } else {
        x
    }
}

impl Sensors {
    /// The true accelerometer and gyroscope biases now (turn-on plus drift), for checking
    /// estimators against.
    pub fn biases(&self) -> ([f64; 3], [f64; 3]) {
        (
            std::array::from_fn(|i| self.accel_turn_on[i] + self.accel_bias[i].value),
            std::array::from_fn(|i| self.gyro_turn_on[i] + self.gyro_bias[i].value),
        )
    }

    fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }

    fn draw<const N: usize>(&mut self) -> [f64; N] {
        std::array::from_fn(|_| self.normal())
    }

    /// One inertial sensor's reading of `u`, per axis.
    fn inertial(
        e: &Inertial,
        rate: f64,
        u: &[f64; 3],
        turn_on: &[f64; 3],
        bias: &[Drift; 3],
        n: &[f64; 3],
    ) -> [f64; 3] {
        let sigma = white_sigma(e.noise_density, rate);
        std::array::from_fn(|i| {
            let y = (1.0 + e.scale_error) * u[i] + turn_on[i] + bias[i].value + sigma * n[i];
            saturate(y, e.range)
        })
    }

    /// The true attitude. A zero quaternion, which masters that start every connection at
    /// 0 pass before the first exchange (fmpy.ssp), reads as level.
    fn attitude(&self) -> UnitQuaternion<f64> {
        let [w, x, y, z] = self.truth.quaternion;
        let q = Quaternion::new(w, x, y, z);
        if q.norm() < 1e-9 {
            UnitQuaternion::identity()
        } else {
            UnitQuaternion::from_quaternion(q)
        }
    }

    fn measure_fix(&self) -> Fix {
        let p = &self.params;
        let t = &self.truth;
        let n = &self.draws.gps;
        let sigma = [
            p.gps_noise_horizontal,
            p.gps_noise_horizontal,
            p.gps_noise_vertical,
        ];
        Fix {
            time: self.time,
            count: self.gps.next as i32 + 1,
            position: std::array::from_fn(|i| t.position[i] + sigma[i] * n[i]),
            velocity: std::array::from_fn(|i| t.velocity[i] + p.gps_velocity_noise * n[3 + i]),
        }
    }

    /// Brings every sensor whose sample is due now up to date with the current inputs;
    /// the others hold their last sample. A fix past its latency is shown.
    fn refresh(&mut self) {
        let p = &self.params;
        let t = self.time;
        if self.imu.due(t, p.imu_rate) {
            let tr = &self.truth;
            let d = &self.draws;
            let accel = Self::inertial(
                &p.accel,
                p.imu_rate,
                &tr.specific_force,
                &self.accel_turn_on,
                &self.accel_bias,
                &d.accel,
            );
            let gyro = Self::inertial(
                &p.gyro,
                p.imu_rate,
                &tr.rates,
                &self.gyro_turn_on,
                &self.gyro_bias,
                &d.gyro,
            );
            let o = &mut self.out;
            (o.accel, o.gyro, o.imu_time) = (accel, gyro, t);
            o.imu_count = self.imu.next as i32 + 1;
        }
        if p.gps_latency == 0.0 && self.gps.due(t, p.gps_rate) {
            self.out.gps = self.measure_fix();
        } else if let Some(fix) = self.fixes.front()
            && fix.time + p.gps_latency <= t + slack(t)
        {
            self.out.gps = *fix;
        }
        if self.baro.due(t, p.baro_rate) {
            let sigma = white_sigma(p.baro_noise, 1.0);
            let o = &mut self.out;
            o.baro_pressure = isa_pressure(p.pressure_at_origin, self.truth.position[2])
                + sigma * self.draws.baro;
            o.baro_time = t;
            o.baro_count = self.baro.next as i32 + 1;
        }
        if self.mag.due(t, p.mag_rate) {
            let field = self
                .attitude()
                .inverse_transform_vector(&Vector3::from(p.mag_field));
            let n = self.draws.mag;
            let o = &mut self.out;
            o.mag = std::array::from_fn(|i| field[i] + p.mag_noise * n[i]);
            o.mag_time = t;
            o.mag_count = self.mag.next as i32 + 1;
        }
    }
}

impl Model for Sensors {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Sensors",
        model_identifier: "Sensors",
        description: "IMU (noise density, bias random walk, turn-on bias, scale, saturation, \
                      rate), GPS with latency, barometer and magnetometer on the plant's true \
                      state; seeded and deterministic",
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
        let rng = Pcg64Mcg::seed_from_u64(params.seed as u64);
        let mut s = Sensors {
            params,
            truth: level(),
            out: Outputs::default(),
            time: 0.0,
            accel_bias: [Drift::default(); 3],
            gyro_bias: [Drift::default(); 3],
            accel_turn_on: [0.0; 3],
            gyro_turn_on: [0.0; 3],
            draws: Draws::default(),
            imu: Sampler::new(0.0),
            gps: Sampler::new(0.0),
            baro: Sampler::new(0.0),
            mag: Sampler::new(0.0),
            fixes: VecDeque::new(),
            rng,
        };
        s.initialize(0.0, &Logger::silent())
            .expect("the defaults are valid");
        s.refresh();
        s
    }

    fn validate(&self) -> Result<(), ModelError> {
        let p = &self.params;
        for (name, rate) in [
            ("imu_rate", p.imu_rate),
            ("gps_rate", p.gps_rate),
            ("baro_rate", p.baro_rate),
            ("mag_rate", p.mag_rate),
        ] {
            if rate.is_nan() || rate <= 0.0 || rate.is_infinite() {
                return Err(format!("{name} = {rate} must be a positive sample rate").into());
            }
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.time = start_time;
        self.rng = Pcg64Mcg::seed_from_u64(self.params.seed as u64);
        let (a, g) = (
            self.params.accel.turn_on_bias,
            self.params.gyro.turn_on_bias,
        );
        self.accel_turn_on = self.draw::<3>().map(|w| a * w);
        self.gyro_turn_on = self.draw::<3>().map(|w| g * w);
        // The drifting biases start in their stationary distribution (0 for a random walk).
        let start = |e: &Inertial, w: f64| Drift {
            value: e.random_walk * (0.5 * e.correlation_time).sqrt() * w,
        };
        let (pa, pg) = (self.params.accel, self.params.gyro);
        self.accel_bias = self.draw::<3>().map(|w| start(&pa, w));
        self.gyro_bias = self.draw::<3>().map(|w| start(&pg, w));
        self.draws = Draws {
            accel: self.draw(),
            gyro: self.draw(),
            gps: self.draw(),
            baro: self.normal(),
            mag: self.draw(),
        };
        for s in [&mut self.imu, &mut self.gps, &mut self.baro, &mut self.mag] {
            *s = Sampler::new(start_time);
        }
        self.fixes.clear();
        self.out = Outputs::default();
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, _log: &Logger) -> Result<(), ModelError> {
        // Commit the samples due now, with the inputs of now, and draw the next ones' noise.
        self.time = time;
        self.refresh();
        let p = self.params.clone();
        if self.imu.due(time, p.imu_rate) {
            self.imu.taken(time, p.imu_rate);
            self.draws.accel = self.draw();
            self.draws.gyro = self.draw();
        }
        if self.gps.due(time, p.gps_rate) {
            if p.gps_latency > 0.0 {
                let fix = self.measure_fix();
                self.fixes.push_back(fix);
            }
            self.gps.taken(time, p.gps_rate);
            self.draws.gps = self.draw();
        }
        if self.baro.due(time, p.baro_rate) {
            self.baro.taken(time, p.baro_rate);
            self.draws.baro = self.normal();
        }
        if self.mag.due(time, p.mag_rate) {
            self.mag.taken(time, p.mag_rate);
            self.draws.mag = self.draw();
        }
        // The biases drift over the step.
        for i in 0..3 {
            let (wa, wg) = (self.normal(), self.normal());
            let (a, g) = (&p.accel, &p.gyro);
            self.accel_bias[i].advance(step, a.random_walk, a.correlation_time, wa);
            self.gyro_bias[i].advance(step, g.random_walk, g.correlation_time, wg);
        }
        self.time = time + step;
        // Keep the newest fix that can be shown at the new time, and the ones still to come.
        let now = self.time + slack(self.time);
        while self.fixes.len() >= 2 && self.fixes[1].time + p.gps_latency <= now {
            self.fixes.pop_front();
        }
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.refresh();
        check(&self.out, self.time)
    }
}

/// Every measurement a number — or why not: a true state (or a parameter) so large
/// that the sensor model overflows.
fn check(out: &Outputs, time: f64) -> Result<(), ModelError> {
    let xyz =
        |prefix: &'static str| -> [String; 3] { ["x", "y", "z"].map(|a| format!("{prefix}{a}")) };
    let named = xyz("accel_")
        .into_iter()
        .zip(out.accel)
        .chain(xyz("gyro_").into_iter().zip(out.gyro))
        .chain(xyz("gps_").into_iter().zip(out.gps.position))
        .chain(xyz("gps_v").into_iter().zip(out.gps.velocity))
        .chain(xyz("mag_").into_iter().zip(out.mag))
        .chain([
            ("baro_pressure".to_string(), out.baro_pressure),
            ("imu_time".to_string(), out.imu_time),
            ("gps_time".to_string(), out.gps.time),
            ("baro_time".to_string(), out.baro_time),
            ("mag_time".to_string(), out.mag_time),
        ]);
    match named.into_iter().find(|(_, x)| !x.is_finite()) {
        None => Ok(()),
        Some((name, x)) => Err(format!(
            "{name} = {x} at t = {time}: the true state or the sensor parameters are too \
             large for the measurement to be a number"
        )
        .into()),
    }
}
