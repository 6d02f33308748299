//! One PID channel with a clamped integrator (anti-windup).

use airframe::real;
use nalgebra::RealField;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

impl Gains {
    pub const fn new(kp: f64, ki: f64, kd: f64) -> Self {
        Gains { kp, ki, kd }
    }
}

/// `u = Kp·e + Ki·∫e + Kd·ė`; the caller supplies `ė` (from measured rates or velocities).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Pid {
    pub integral: f64,
}

impl Pid {
    pub fn output(&self, g: &Gains, error: f64, error_rate: f64) -> f64 {
        output(g, self.integral, error, error_rate)
    }

    /// Integrates `error` held over `h`, keeping `|∫e| <= limit`.
    pub fn integrate(&mut self, error: f64, h: f64, limit: f64) {
        self.integral = (self.integral + error * h).clamp(-limit, limit);
    }
}

/// `Kp·e + Ki·∫e + Kd·ė` in any scalar (dual numbers for exact derivatives).
pub fn output<T: RealField + Copy>(g: &Gains, integral: T, error: T, error_rate: T) -> T {
    let (kp, ki, kd): (T, T, T) = (real(g.kp), real(g.ki), real(g.kd));
    kp * error + ki * integral + kd * error_rate
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrator_is_clamped() {
        let mut pid = Pid::default();
        for _ in 0..1000 {
            pid.integrate(1.0, 0.01, 0.5);
        }
        assert_eq!(pid.integral, 0.5);
        pid.integrate(-100.0, 1.0, 0.5);
        assert_eq!(pid.integral, -0.5);
    }

    #[test]
    fn output_is_the_pid_sum() {
        let pid = Pid { integral: 2.0 };
        assert_eq!(
            pid.output(&Gains::new(3.0, 0.5, 0.25), 1.0, -4.0),
            3.0 + 1.0 - 1.0
        );
    }
}
