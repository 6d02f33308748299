//! `Wind`: the wind velocity at the vehicle — a constant mean, Dryden turbulence
//! (MIL-F-8785C / MIL-HDBK-1797 low-altitude forms, [`dryden`]) and a 1-cosine discrete
//! gust, seeded and deterministic. Input: the vehicle position (`x, y, z`, the
//! Quadrotor's outputs); outputs `wind_x, wind_y, wind_z` (inertial, m/s).
//!
//! Dryden's forms are spatial: they become temporal through the airspeed V at which the
//! vehicle crosses the frozen turbulence field (Taylor's hypothesis). A quadrotor may
//! hover (V → 0), so V is a parameter, `turbulence_airspeed`, with the mean wind speed as
//! a sensible choice. The discrete gust (MIL-F-8785C): `v = (V_m/2)(1 − cos(π t'/d))` for
//! `0 ≤ t' = t − gust_start ≤ d = gust_duration`, then `V_m` held.

pub mod dryden;
mod variables;

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub mean: [f64; 3],
    pub w20: f64,
    pub turbulence_airspeed: f64,
    pub gust: [f64; 3],
    pub gust_start: f64,
    pub gust_duration: f64,
    pub seed: i32,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            mean: [0.0; 3],
            w20: 0.0,
            turbulence_airspeed: 5.0,
            gust: [0.0; 3],
            gust_start: 1.0,
            gust_duration: 1.0,
            seed: 1,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Wind {
    pub params: Parameters,
    /// The vehicle (inputs: the bus's State, of which the Wind reads the position).
    pub vehicle: bus::State,
    /// The wind velocity (outputs).
    pub out: bus::Wind,
    pub time: f64,
    pub filters: dryden::Filters,
    rng: Pcg64Mcg,
}

impl Wind {
    fn gust(&self, t: f64) -> [f64; 3] {
        let p = &self.params;
        let s = t - p.gust_start;
        let shape = if s < 0.0 {
            0.0
        } else if s <= p.gust_duration {
            0.5 * (1.0 - (std::f64::consts::PI * s / p.gust_duration).cos())
        } else {
            1.0
        };
        p.gust.map(|v| v * shape)
    }

    fn turbulence(&self) -> [f64; 3] {
        let p = &self.params;
        if p.w20 == 0.0 {
            return [0.0; 3];
        }
        let (sigma, length) = dryden::intensities(self.vehicle.position[2], p.w20);
        self.filters.output(&sigma, &length, p.turbulence_airspeed)
    }
}

/// The most turbulence sub-steps one step may take.
const MAX_SUBSTEPS: f64 = 1e7;

impl Model for Wind {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Wind",
        model_identifier: "Wind",
        description: "Wind at the vehicle: constant mean, Dryden turbulence (MIL-F-8785C / \
                      MIL-HDBK-1797 low altitude, from W20 and altitude) and a 1-cosine gust; \
                      seeded and deterministic",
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
        let mut w = Wind {
            params,
            vehicle: bus::State::default(),
            out: [0.0; 3],
            time: 0.0,
            filters: dryden::Filters::default(),
            rng,
        };
        w.calculate_outputs().expect("default outputs");
        w
    }

    fn validate(&self) -> Result<(), ModelError> {
        let p = &self.params;
        if p.turbulence_airspeed.is_nan() || p.turbulence_airspeed <= 0.0 {
            return Err(format!(
                "turbulence_airspeed = {} must be positive: it turns Dryden's spatial scales into time",
                p.turbulence_airspeed
            )
            .into());
        }
        if p.gust_duration.is_nan() || p.gust_duration <= 0.0 {
            return Err(format!("gust_duration = {} must be positive", p.gust_duration).into());
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.time = start_time;
        self.rng = Pcg64Mcg::seed_from_u64(self.params.seed as u64);
        // Start in the stationary distribution: one long step from rest.
        self.filters = dryden::Filters::default();
        if self.params.w20 != 0.0 {
            let (_, length) = dryden::intensities(self.vehicle.position[2], self.params.w20);
            let rng = &mut self.rng;
            let mut noise = || StandardNormal.sample(rng);
            for _ in 0..2 {
                self.filters
                    .advance(1e6, &length, self.params.turbulence_airspeed, &mut noise);
            }
        }
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, _log: &Logger) -> Result<(), ModelError> {
        if self.params.w20 != 0.0 {
            let (_, length) = dryden::intensities(self.vehicle.position[2], self.params.w20);
            // Sub-steps of at most 1 ms; a step a rounding error longer than a whole number
            // of them (a master's t1 − t0) takes no extra one.
            let n = (step / 1e-3 * (1.0 - 1e-9)).ceil().max(1.0);
            // As the Quadrotor: a step that would take ten million sub-steps (an hour of
            // simulated air at once, or 1e300 s) is refused rather than run for ever.
            if n > MAX_SUBSTEPS {
                return Err(format!(
                    "a step of {step:e} s would need {n:.0e} turbulence sub-steps of 1 ms (at \
                     most {MAX_SUBSTEPS:e}); take shorter steps"
                )
                .into());
            }
            let n = n as usize;
            let h = step / n as f64;
            let rng = &mut self.rng;
            let mut noise = || StandardNormal.sample(rng);
            for _ in 0..n {
                self.filters
                    .advance(h, &length, self.params.turbulence_airspeed, &mut noise);
            }
        }
        self.time = time + step;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        let (turbulence, gust) = (self.turbulence(), self.gust(self.time));
        self.out = std::array::from_fn(|i| self.params.mean[i] + turbulence[i] + gust[i]);
        match ["wind_x", "wind_y", "wind_z"]
            .iter()
            .zip(self.out)
            .find(|(_, w)| !w.is_finite())
        {
            None => Ok(()),
            Some((name, w)) => Err(format!(
                "{name} = {w} at t = {}: the mean, gust and turbulence (w20 = {}) add up \
                 beyond what a number holds",
                self.time, self.params.w20
            )
            .into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step of 1e300 s looped over 1e303 sub-steps (for ever); one that needs more
    /// than ten million is refused, saying so, and a long one that fits still runs.
    #[test]
    fn a_step_beyond_ten_million_sub_steps_is_refused() {
        let mut w = Wind::new();
        w.params.w20 = 15.0;
        w.initialize(0.0, &Logger::silent()).unwrap();
        let err = w.do_step(0.0, 1e300, &Logger::silent()).unwrap_err();
        assert!(
            err.0
                .contains("a step of 1e300 s would need 1e303 turbulence sub-steps"),
            "{err}"
        );
        assert!(w.clone().do_step(0.0, 1e5, &Logger::silent()).is_err());
        w.do_step(0.0, 100.0, &Logger::silent()).unwrap();
        w.calculate_outputs().unwrap();
        assert!(w.out.iter().all(|x| x.is_finite()));
    }

    fn run(setup: impl FnOnce(&mut Wind), steps: usize, h: f64) -> Vec<[f64; 3]> {
        let mut w = Wind::new();
        setup(&mut w);
        w.initialize(0.0, &Logger::silent()).unwrap();
        let mut out = Vec::new();
        for k in 0..steps {
            w.calculate_outputs().unwrap();
            out.push(w.out);
            w.do_step(k as f64 * h, h, &Logger::silent()).unwrap();
        }
        out
    }

    #[test]
    fn calm_by_default_and_the_mean_is_constant() {
        assert!(run(|_| {}, 100, 0.01).iter().all(|o| *o == [0.0; 3]));
        let out = run(|w| w.params.mean = [3.0, -1.0, 0.2], 100, 0.01);
        assert!(out.iter().all(|o| *o == [3.0, -1.0, 0.2]));
    }

    /// MIL-F-8785C's discrete gust: half a cosine up over d, then held.
    #[test]
    fn the_gust_is_one_minus_cosine() {
        let out = run(
            |w| {
                w.params.gust = [4.0, 0.0, -2.0];
                w.params.gust_start = 1.0;
                w.params.gust_duration = 0.5;
            },
            300,
            0.01,
        );
        assert_eq!(out[50], [0.0; 3]);
        assert!((out[125][0] - 2.0).abs() < 1e-12 && (out[125][2] + 1.0).abs() < 1e-12);
        assert!((out[150][0] - 4.0).abs() < 1e-12 && (out[299][0] - 4.0).abs() < 1e-12);
    }

    /// The low-altitude intensities and scales at 100 ft: k = 0.177 + 0.0823.
    #[test]
    fn intensities_follow_mil_hdbk_1797() {
        let (sigma, length) = dryden::intensities(100.0 * dryden::FT, 15.4);
        let k: f64 = 0.177 + 0.000823 * 100.0;
        assert!((sigma[2] - 1.54).abs() < 1e-12);
        assert!((sigma[0] - 1.54 / k.powf(0.4)).abs() < 1e-12 && sigma[1] == sigma[0]);
        assert!((length[2] - 100.0 * dryden::FT).abs() < 1e-12);
        assert!((length[0] - 100.0 / k.powf(1.2) * dryden::FT).abs() < 1e-9);
        // Held at 10 ft below.
        assert_eq!(
            dryden::intensities(0.5, 15.4),
            dryden::intensities(10.0 * dryden::FT, 15.4)
        );
    }

    /// A master that steps by differences of times (0.009000000000000001 − 0.008) gets the
    /// same wind as one stepping by 1 ms: no extra random draw for the rounding.
    #[test]
    fn a_step_a_rounding_error_long_is_one_sub_step() {
        let go = |steps: &[(f64, f64)]| {
            let mut w = Wind::new();
            w.params.w20 = 15.4;
            w.vehicle.position[2] = 10.0;
            w.initialize(0.0, &Logger::silent()).unwrap();
            for &(t, h) in steps {
                w.do_step(t, h, &Logger::silent()).unwrap();
            }
            w.calculate_outputs().unwrap();
            w.out
        };
        let t8 = 0.008;
        let t9 = 0.009000000000000001;
        assert_eq!(go(&[(t8, 1e-3)]), go(&[(t8, t9 - t8)]));
    }

    #[test]
    fn turbulence_is_seeded_and_deterministic() {
        let turbulent = |seed| {
            run(
                |w| {
                    w.params.w20 = 15.4;
                    w.params.seed = seed;
                    w.vehicle.position[2] = 10.0
                },
                500,
                0.01,
            )
        };
        assert_eq!(turbulent(3), turbulent(3));
        assert_ne!(turbulent(3), turbulent(4));
    }

    /// A long run has the Dryden variances σ² (within the statistical spread).
    #[test]
    fn long_run_variance_is_the_intensity_squared() {
        let h = 0.05;
        let out = run(
            |w| {
                w.params.w20 = 15.4;
                w.vehicle.position[2] = 30.0;
                w.params.turbulence_airspeed = 10.0
            },
            400_000,
            h,
        );
        let (sigma, _) = dryden::intensities(30.0, 15.4);
        for i in 0..3 {
            let mean = out.iter().map(|o| o[i]).sum::<f64>() / out.len() as f64;
            let var = out.iter().map(|o| (o[i] - mean).powi(2)).sum::<f64>() / out.len() as f64;
            let ratio = var / (sigma[i] * sigma[i]);
            assert!(
                (0.9..1.1).contains(&ratio),
                "component {i}: variance ratio {ratio}"
            );
        }
    }
}
