//! `Avoidance`: a safety filter between a vehicle's Trajectory and its controller that
//! keeps a clearance from obstacles and from the other vehicles ([`filter`] has the
//! mathematics and its sources).
//!
//! Inputs: the reference (the bus's Reference, from the Trajectory), the vehicle's
//! position and velocity (the Quadrotor's), and what the World perceives for it (the
//! bus's Perception: the nearest obstacle's clearance and outward normal, the nearest
//! vehicle's clearance and relative position and velocity). Outputs: the same reference,
//! its acceleration shifted by the correction the filter needs, which the controller
//! then tracks.
//!
//! The filter models the controller's position loop as the PD law `a_nom = a_ref +
//! K_p·(p_ref − p) + K_d·(v_ref − v)` (CascadedPid's gains by default), finds the safe
//! acceleration `a_safe` nearest `a_nom` and adds `Δ = a_safe − a_nom` to `a_ref`: a
//! controller with acceleration feed-forward and those gains then commands `a_safe`.
//! Far from everything, `Δ = 0` and the reference passes through untouched, bit for bit.

pub mod filter;
mod variables;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};

use filter::{Constraint, Gains};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    /// Khatib's potential field instead of the CBF filter.
    pub potential_field: bool,
    /// Clearance kept beyond the World's vehicle spheres.
    pub margin: f64,
    pub alpha1: f64,
    pub alpha2: f64,
    /// The controller's position loop, as the filter models it.
    pub kp_xy: f64,
    pub kd_xy: f64,
    pub kp_z: f64,
    pub kd_z: f64,
    pub avoid_vehicles: bool,
    /// This vehicle's part of each vehicle–vehicle constraint.
    pub share: f64,
    /// Bound on the correction's magnitude.
    pub max_correction: f64,
    pub apf_gain: f64,
    pub apf_range: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            potential_field: false,
            margin: 0.15,
            alpha1: 2.0,
            alpha2: 2.0,
            kp_xy: 2.5,
            kd_xy: 1.8,
            kp_z: 25.0,
            kd_z: 8.0,
            avoid_vehicles: true,
            share: 0.5,
            max_correction: 10.0,
            apf_gain: 0.2,
            apf_range: 1.0,
        }
    }
}

/// What the filter reads of the vehicle: the bus's State, of which it takes position
/// and velocity.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Avoidance {
    pub params: Parameters,
    pub reference: bus::Reference,
    pub vehicle: bus::State,
    pub perception: bus::Perception,
    /// The reference out: the input's, with the acceleration corrected.
    pub out: bus::Reference,
    pub correction: [f64; 3],
    /// The correction is not zero.
    pub active: bool,
    /// The smaller barrier value h (clearance beyond the margin) of the two.
    pub barrier: f64,
    pub time: f64,
    /// Whether the filter was correcting at the last step (to log when it starts).
    was_active: bool,
}

impl Avoidance {
    /// The acceleration the controller would command to track the reference.
    fn nominal(&self) -> [f64; 3] {
        let p = &self.params;
        let (r, s) = (&self.reference, &self.vehicle);
        let gains = [(p.kp_xy, p.kd_xy), (p.kp_xy, p.kd_xy), (p.kp_z, p.kd_z)];
        std::array::from_fn(|i| {
            let (kp, kd) = gains[i];
            r.acceleration[i]
                + kp * (r.position[i] - s.position[i])
                + kd * (r.velocity[i] - s.velocity[i])
        })
    }

    /// The correction Δ the filter adds to the reference acceleration, and the barrier.
    pub fn correction(&self) -> ([f64; 3], f64) {
        let p = &self.params;
        let (w, v) = (&self.perception, self.vehicle.velocity);
        let h_obstacle = w.obstacle_clearance - p.margin;
        let h_vehicle = w.vehicle_clearance - p.margin;
        let barrier = if p.avoid_vehicles {
            h_obstacle.min(h_vehicle)
        } else {
            h_obstacle
        };
        let delta = if p.potential_field {
            let mut push =
                filter::repulsion(h_obstacle, w.obstacle_normal, p.apf_gain, p.apf_range, 0.05);
            if p.avoid_vehicles {
                let away = w.neighbor_position.map(|x| -x);
                let r = filter::repulsion(h_vehicle, away, p.apf_gain, p.apf_range, 0.05);
                for i in 0..3 {
                    push[i] += p.share * r[i];
                }
            }
            push
        } else {
            let k = Gains {
                alpha1: p.alpha1,
                alpha2: p.alpha2,
            };
            let mut constraints: Vec<Constraint> =
                Constraint::obstacle(h_obstacle, w.obstacle_normal, v, k)
                    .into_iter()
                    .collect();
            if p.avoid_vehicles {
                constraints.extend(Constraint::vehicle(
                    h_vehicle,
                    w.neighbor_position,
                    w.neighbor_velocity,
                    p.share,
                    k,
                ));
            }
            let nominal = self.nominal();
            let safe = filter::project(nominal, &constraints);
            std::array::from_fn(|i| safe[i] - nominal[i])
        };
        // Within the bound, in the direction the filter chose.
        let size = delta.iter().map(|x| x * x).sum::<f64>().sqrt();
        let scale = if size > p.max_correction {
            p.max_correction / size
        } else {
            1.0
        };
        (delta.map(|x| x * scale), barrier)
    }
}

impl Model for Avoidance {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: a sampled-data model, one step per time event.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Avoidance",
        model_identifier: "Avoidance",
        description: "Safety filter between Trajectory and controller: keeps a clearance from \
                      obstacles and other vehicles by correcting the reference acceleration \
                      (exponential control barrier function, or Khatib's potential field); \
                      passes the reference through untouched when far from everything",
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
    };

    // When the correction starts is logged from the outputs at the step's start.
    const STEPS_FROM_OUTPUTS: bool = true;

    fn variables() -> Vec<fmu::model_description::Variable<Self>> {
        variables::table()
    }

    fn new() -> Self {
        let mut a = Avoidance {
            params: Parameters::default(),
            reference: bus::Reference::default(),
            vehicle: bus::State::default(),
            // Nothing near: the World's default range.
            perception: bus::Perception {
                obstacle_clearance: 100.0,
                vehicle_clearance: 100.0,
                ..bus::Perception::default()
            },
            out: bus::Reference::default(),
            correction: [0.0; 3],
            active: false,
            barrier: 0.0,
            time: 0.0,
            was_active: false,
        };
        a.calculate_outputs().expect("default outputs");
        a
    }

    fn validate(&self) -> Result<(), ModelError> {
        let p = &self.params;
        let named = [
            ("alpha1", p.alpha1),
            ("alpha2", p.alpha2),
            ("apf_range", p.apf_range),
        ];
        for (name, x) in named {
            if !(x.is_finite() && x > 0.0) {
                return Err(format!("{name} = {x} must be positive").into());
            }
        }
        let gains = [
            ("margin", p.margin),
            ("kp_xy", p.kp_xy),
            ("kd_xy", p.kd_xy),
            ("kp_z", p.kp_z),
            ("kd_z", p.kd_z),
            ("max_correction", p.max_correction),
            ("apf_gain", p.apf_gain),
        ];
        for (name, x) in gains {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!("{name} = {x} must be ≥ 0").into());
            }
        }
        if !(0.0..=1.0).contains(&p.share) {
            return Err(format!("share = {} must be within 0 and 1", p.share).into());
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, log: &Logger) -> Result<(), ModelError> {
        self.time = start_time;
        self.was_active = false;
        self.calculate_outputs()?;
        let p = &self.params;
        log.event(&if p.potential_field {
            format!(
                "potential field: gain {} m3/s2 within {} m, margin {} m",
                p.apf_gain, p.apf_range, p.margin
            )
        } else {
            format!(
                "control barrier function: alpha {} and {} 1/s, margin {} m, vehicles {}",
                p.alpha1,
                p.alpha2,
                p.margin,
                if p.avoid_vehicles {
                    format!("on (share {})", p.share)
                } else {
                    "off".into()
                }
            )
        });
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, log: &Logger) -> Result<(), ModelError> {
        if self.active && !self.was_active {
            let c = self.correction;
            log.event(&format!(
                "t = {time} s: correcting the reference acceleration by ({:.2}, {:.2}, {:.2}) m/s2 \
                 (barrier {:.3} m)",
                c[0], c[1], c[2], self.barrier
            ));
        }
        self.was_active = self.active;
        self.time = time + step;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        let (delta, barrier) = self.correction();
        if let Some(x) = delta.iter().chain([&barrier]).find(|x| !x.is_finite()) {
            return Err(format!(
                "the correction is {x} at t = {}: the inputs (clearances, normals, velocities) \
                 must be finite",
                self.time
            )
            .into());
        }
        self.out = self.reference;
        for (a, d) in self.out.acceleration.iter_mut().zip(delta) {
            *a += d;
        }
        self.correction = delta;
        self.active = delta != [0.0; 3];
        self.barrier = barrier;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filter() -> Avoidance {
        let mut a = Avoidance::new();
        a.validate().unwrap();
        a.initialize(0.0, &Logger::silent()).unwrap();
        a
    }

    #[test]
    fn far_from_everything_the_reference_passes_bit_for_bit() {
        let mut a = filter();
        a.reference.position = [1.0, 2.0, 1.0];
        a.reference.acceleration = [0.3, -0.2, 0.1];
        a.reference.jerk = [1.0, 2.0, 3.0];
        a.vehicle.velocity = [1.0, 0.0, 0.0];
        a.perception.obstacle_clearance = 3.0;
        a.perception.obstacle_normal = [-1.0, 0.0, 0.0];
        a.calculate_outputs().unwrap();
        assert_eq!(a.out, a.reference);
        assert!(!a.active);
    }

    #[test]
    fn near_a_wall_the_controllers_command_becomes_the_safe_one() {
        let mut a = filter();
        // The reference runs through a wall 0.3 m ahead (beyond the margin: h = 0.15),
        // the vehicle at 1 m/s towards it.
        a.reference.position = [2.0, 0.0, 1.0];
        a.reference.velocity = [1.0, 0.0, 0.0];
        a.vehicle.position = [0.0, 0.0, 1.0];
        a.vehicle.velocity = [1.0, 0.0, 0.0];
        a.perception.obstacle_clearance = 0.3;
        a.perception.obstacle_normal = [-1.0, 0.0, 0.0];
        a.calculate_outputs().unwrap();
        assert!(a.active);
        // What CascadedPid then commands: a_ref + kp e + kd ė, with a_ref the output's.
        let a_cmd = a.out.acceleration[0] + 2.5 * 2.0 + 1.8 * 0.0;
        // The CBF bound: n·a ≥ −4·(n·v) − 4·h, n = −x: −a ≥ 4 − 0.6, a ≤ −3.4.
        assert!((a_cmd + 3.4).abs() < 1e-12, "{a_cmd}");
        assert_eq!(a.out.position, a.reference.position);
        assert!((a.barrier - 0.15).abs() < 1e-12);
    }

    #[test]
    fn a_neighbour_closing_in_is_avoided_by_this_vehicles_share() {
        let mut a = filter();
        a.perception.vehicle_clearance = 0.25;
        a.perception.neighbor_position = [0.0, 1.0, 0.0];
        a.perception.neighbor_velocity = [0.0, -2.0, 0.0];
        a.calculate_outputs().unwrap();
        // −e·a ≥ ½(−4·(−2) − 4·0.1) = 3.8: away from the neighbour, along −y.
        assert!((a.out.acceleration[1] + 3.8).abs() < 1e-12, "{:?}", a.out);
        a.params.avoid_vehicles = false;
        a.calculate_outputs().unwrap();
        assert!(!a.active);
    }

    #[test]
    fn the_potential_field_pushes_out_along_the_normal_and_is_bounded() {
        let mut a = filter();
        a.params.potential_field = true;
        a.perception.obstacle_clearance = 0.65;
        a.perception.obstacle_normal = [0.0, 0.0, -1.0];
        a.calculate_outputs().unwrap();
        // h = 0.5: 0.2·(2 − 1)/0.25 = 0.8 m/s² downwards.
        assert!((a.correction[2] + 0.8).abs() < 1e-12, "{:?}", a.correction);
        a.perception.obstacle_clearance = -1.0;
        a.calculate_outputs().unwrap();
        let size = a.correction.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((size - 10.0).abs() < 1e-9, "bounded by max_correction");
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut a = Avoidance::new();
        a.params.alpha1 = 0.0;
        assert!(a.validate().unwrap_err().0.contains("alpha1"));
        let mut a = Avoidance::new();
        a.params.share = 1.5;
        assert!(a.validate().unwrap_err().0.contains("share"));
    }
}
