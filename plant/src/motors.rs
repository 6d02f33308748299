//! Motors: ideal (`ω = ω_cmd`) or a first-order lag `τ·ω̇ = ω_cmd − ω`, speeds clamped
//! to `[0, omega_max]`.
//!
//! Over one solver step the command is held, so the lag has the closed form
//! `ω(s) = ω_c + (ω_0 − ω_c)·e^(−s/τ)`. Using it inside the RK4 stages is exact and stays
//! stable however small `τ` is compared to the step.

#[derive(Debug, Clone, Copy)]
pub struct MotorResponse {
    start: [f64; 4],
    target: [f64; 4],
    time_constant: f64,
}

impl MotorResponse {
    pub fn new(start: [f64; 4], command: [f64; 4], omega_max: f64, time_constant: f64) -> Self {
        MotorResponse {
            start,
            target: command.map(|w| w.clamp(0.0, omega_max)),
            time_constant,
        }
    }

    /// Rotor speeds and accelerations `s` seconds into the step.
    pub fn at(&self, s: f64) -> ([f64; 4], [f64; 4]) {
        if self.time_constant <= 0.0 {
            return (self.target, [0.0; 4]);
        }
        let decay = (-s / self.time_constant).exp();
        let mut speed = [0.0; 4];
        let mut accel = [0.0; 4];
        for i in 0..4 {
            let gap = self.start[i] - self.target[i];
            speed[i] = self.target[i] + gap * decay;
            accel[i] = -gap * decay / self.time_constant;
        }
        (speed, accel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_motors_follow_the_clamped_command() {
        let m = MotorResponse::new([0.0; 4], [100.0, -5.0, 2000.0, 300.0], 1000.0, 0.0);
        assert_eq!(m.at(0.0).0, [100.0, 0.0, 1000.0, 300.0]);
    }

    #[test]
    fn lag_reaches_63_percent_after_one_time_constant() {
        let m = MotorResponse::new([0.0; 4], [400.0; 4], 1000.0, 0.05);
        let (w, dw) = m.at(0.05);
        assert!((w[0] - 400.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-9);
        assert!((dw[0] - (400.0 - w[0]) / 0.05).abs() < 1e-6);
    }
}
