//! `Trajectory`: the reference the vehicle tracks, with analytic velocity
//! and acceleration. The default is the seed's circle `x = cos t, y = sin t, z = 1, psi = 0`.

mod variables;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};

pub use variables::SHAPE;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Hover = 1,
    Step = 2,
    Circle = 3,
    Lissajous = 4,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub shape: i32,
    pub shape_override: i32,
    pub center: [f64; 2],
    pub altitude: f64,
    pub yaw: f64,
    pub radius: f64,
    pub angular_rate: f64,
    pub phase: f64,
    pub step_time: f64,
    pub step: [f64; 3],
    pub amplitude: [f64; 2],
    pub frequency_ratio: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            shape: Shape::Circle as i32,
            shape_override: 0,
            center: [0.0, 0.0],
            altitude: 1.0,
            yaw: 0.0,
            radius: 1.0,
            angular_rate: 1.0,
            phase: 0.0,
            step_time: 1.0,
            step: [1.0, 0.0, 0.0],
            amplitude: [1.0, 0.5],
            frequency_ratio: 2.0,
        }
    }
}

impl Parameters {
    pub fn shape(&self) -> Shape {
        let chosen = if self.shape_override != 0 {
            self.shape_override
        } else {
            self.shape
        };
        match chosen {
            1 => Shape::Hover,
            2 => Shape::Step,
            4 => Shape::Lissajous,
            _ => Shape::Circle,
        }
    }
}

/// Position, velocity and acceleration of the reference, and its yaw.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    pub acceleration: [f64; 3],
    pub psi: f64,
}

/// One sinusoidal axis `c + a·sin(w·t + phase)` with its derivatives.
fn sine(c: f64, a: f64, w: f64, t: f64, phase: f64) -> (f64, f64, f64) {
    let (s, co) = (w * t + phase).sin_cos();
    (c + a * s, a * w * co, -a * w * w * s)
}

impl Parameters {
    /// The reference at time `t`.
    pub fn at(&self, t: f64) -> Reference {
        let [cx, cy] = self.center;
        let hold = [cx, cy, self.altitude];
        let mut r = Reference {
            position: hold,
            psi: self.yaw,
            ..Default::default()
        };
        match self.shape() {
            Shape::Hover => {}
            Shape::Step => {
                if t >= self.step_time {
                    for i in 0..3 {
                        r.position[i] += self.step[i];
                    }
                }
            }
            Shape::Circle => {
                // cos(θ) = sin(θ + π/2): the x axis is a sine a quarter turn ahead.
                let quarter = std::f64::consts::FRAC_PI_2;
                let (w, p) = (self.angular_rate, self.phase);
                let (x, vx, ax) = sine(cx, self.radius, w, t, p + quarter);
                let (y, vy, ay) = sine(cy, self.radius, w, t, p);
                r.position = [x, y, self.altitude];
                r.velocity = [vx, vy, 0.0];
                r.acceleration = [ax, ay, 0.0];
            }
            Shape::Lissajous => {
                let w = self.angular_rate;
                let (x, vx, ax) = sine(cx, self.amplitude[0], w, t, self.phase);
                let (y, vy, ay) = sine(cy, self.amplitude[1], w * self.frequency_ratio, t, 0.0);
                r.position = [x, y, self.altitude];
                r.velocity = [vx, vy, 0.0];
                r.acceleration = [ax, ay, 0.0];
            }
        }
        r
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Trajectory {
    pub params: Parameters,
    pub out: Reference,
    /// The time the outputs are for.
    pub time: f64,
}

impl Model for Trajectory {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Trajectory",
        model_identifier: "Trajectory",
        description: "Reference trajectory for the quadrotor: hover, step, circle (default: the seed's \
                      unit circle at 1 m, 1 rad/s) or Lissajous/figure-eight, with analytic \
                      velocity and acceleration",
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
        let out = params.at(0.0);
        Trajectory {
            params,
            out,
            time: 0.0,
        }
    }

    fn initialize(&mut self, start_time: f64, _log: &Logger) -> Result<(), ModelError> {
        self.time = start_time;
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, _log: &Logger) -> Result<(), ModelError> {
        self.time = time + step;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        self.out = self.params.at(self.time);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Velocity and acceleration are the derivatives of position (central differences).
    #[test]
    fn derivatives_are_consistent() {
        let mut p = Parameters::default();
        for shape in [Shape::Circle, Shape::Lissajous] {
            p.shape = shape as i32;
            p.center = [0.3, -0.2];
            p.phase = 0.4;
            let h = 1e-5;
            for &t in &[0.0, 0.7, 3.1, 9.0] {
                let (a, b, c) = (p.at(t - h), p.at(t), p.at(t + h));
                for i in 0..3 {
                    let v = (c.position[i] - a.position[i]) / (2.0 * h);
                    let acc = (c.velocity[i] - a.velocity[i]) / (2.0 * h);
                    assert!((v - b.velocity[i]).abs() < 1e-8, "{shape:?} v{i} at {t}");
                    assert!(
                        (acc - b.acceleration[i]).abs() < 1e-8,
                        "{shape:?} a{i} at {t}"
                    );
                }
            }
        }
    }

    #[test]
    fn default_is_the_seed_circle() {
        let p = Parameters::default();
        for &t in &[0.0, 1.0, 2.5, 10.0] {
            let r = p.at(t);
            assert!((r.position[0] - t.cos()).abs() < 1e-15);
            assert!((r.position[1] - t.sin()).abs() < 1e-15);
            assert_eq!(r.position[2], 1.0);
            assert_eq!(r.psi, 0.0);
            assert!((r.acceleration[0] + t.cos()).abs() < 1e-15);
        }
    }

    #[test]
    fn shape_override_wins_when_set() {
        let mut p = Parameters {
            shape_override: Shape::Hover as i32,
            ..Default::default()
        };
        assert_eq!(p.shape(), Shape::Hover);
        p.shape_override = 0;
        assert_eq!(p.shape(), Shape::Circle);
    }

    #[test]
    fn step_and_hover() {
        let mut p = Parameters {
            shape: Shape::Step as i32,
            ..Default::default()
        };
        assert_eq!(p.at(0.99).position, [0.0, 0.0, 1.0]);
        assert_eq!(p.at(1.0).position, [1.0, 0.0, 1.0]);
        p.shape = Shape::Hover as i32;
        assert_eq!(p.at(5.0).position, [0.0, 0.0, 1.0]);
        assert_eq!(p.at(5.0).velocity, [0.0; 3]);
    }
}
