//! The pilot: our position loop's outputs as a Betaflight pilot's sticks.
//!
//! Betaflight in ANGLE mode closes attitude and rate loops and mixes; it has no position
//! or altitude hold. CascadedPid's outer loops give what a pilot would want — a tilt
//! (`phi_des`, `theta_des`), a total thrust `u1` and the heading `psi_ref` — and the pilot
//! turns them into stick positions (RC channels in µs, 1000–2000):
//!
//! - roll and pitch: the angle Betaflight levels to is `angle_limit · (rc − 1500)/500`
//!   with linear rates (the configuration's centre sensitivity equals its maximum rate),
//!   so `rc = 1500 + 500·angle/angle_limit`. A positive `theta` (nose down about the
//!   plant's y, left) is a forward pitch stick.
//! - yaw: ANGLE mode rate-controls yaw; the pilot asks for `r = kp_yaw·(psi_ref − psi)`,
//!   a clockwise (FRD) rate for a right stick: `rc = 1500 − 500·r/yaw_rate_max`.
//! - throttle: the motor output `u` each rotor needs for `u1/4` of thrust through the
//!   motor map (`ω = ω_max·u`, `F = kb·ω²`), then Betaflight's throttle path inverted:
//!   the mixer puts `idle + (1 − idle)·t` on the motors, `t = (rc − min_check)/(2000 −
//!   min_check)`.
//! - AUX1 (ARM) high from `arm_delay` on while `arm` is set; AUX2 (ANGLE) always high.

use serde::{Deserialize, Serialize};

/// What the pilot knows of the vehicle and of the stack's configuration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Pilot {
    /// Betaflight's `angle_limit` (rad): the tilt at full stick.
    pub angle_limit: f64,
    /// The yaw rate at full stick (rad/s).
    pub yaw_rate_max: f64,
    /// Heading gain (1/s).
    pub kp_yaw: f64,
    /// Betaflight's `min_check` (µs): where the throttle stick starts to count.
    pub min_check: f64,
    /// Betaflight's motor idle (`dshot_idle_value`/100), a fraction of full output.
    pub motor_idle: f64,
    /// The vehicle's thrust coefficient (N·s²/rad²) and the motor map's top speed.
    pub kb: f64,
    pub omega_max: f64,
    /// When the pilot raises the ARM switch (s): after the SITL's sensor calibration
    /// (its barometer's ends 1.27 s after the first sample; a switch raised earlier is
    /// refused until lowered and raised again).
    pub arm_delay: f64,
}

impl Default for Pilot {
    fn default() -> Self {
        Pilot {
            angle_limit: 60f64.to_radians(),
            yaw_rate_max: 670f64.to_radians(),
            kp_yaw: 2.0,
            min_check: 1050.0,
            motor_idle: 0.055,
            kb: 1.5e-5,
            omega_max: 1000.0,
            arm_delay: 1.5,
        }
    }
}

/// What the pilot is told.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Demand {
    pub phi_des: f64,
    pub theta_des: f64,
    /// Total thrust (N).
    pub thrust: f64,
    pub psi_ref: f64,
    /// The vehicle's heading (the plant's ψ).
    pub psi: f64,
}

/// RC channels (µs): roll, pitch, throttle, yaw (AETR), AUX1 (ARM), AUX2 (ANGLE).
pub type Sticks = [u16; 6];

/// Stick centre and travel (µs).
const CENTRE: f64 = 1500.0;
const TRAVEL: f64 = 500.0;
pub const LOW: u16 = 1000;
pub const HIGH: u16 = 2000;

fn stick(deflection: f64) -> u16 {
    let d = if deflection.is_nan() {
        0.0
    } else {
        deflection.clamp(-1.0, 1.0)
    };
    (CENTRE + TRAVEL * d).round() as u16
}

impl Pilot {
    /// The sticks for `demand` at time `t`, the ARM switch wanted (`arm`) and whether the
    /// stack is armed (until it is, the throttle stays low: Betaflight arms only so).
    pub fn sticks(&self, demand: &Demand, t: f64, arm: bool, armed: bool) -> Sticks {
        let roll = stick(demand.phi_des / self.angle_limit);
        let pitch = stick(demand.theta_des / self.angle_limit);
        let rate = self.kp_yaw * (demand.psi_ref - demand.psi);
        let yaw = stick(-rate / self.yaw_rate_max);
        let throttle = if armed {
            self.throttle(demand.thrust)
        } else {
            LOW
        };
        let arm_switch = if arm && t >= self.arm_delay {
            HIGH
        } else {
            LOW
        };
        [roll, pitch, throttle, yaw, arm_switch, HIGH]
    }

    /// The throttle stick for a total thrust (N).
    pub fn throttle(&self, thrust: f64) -> u16 {
        let omega = (thrust.max(0.0) / (4.0 * self.kb)).sqrt();
        let output = omega / self.omega_max;
        let t = ((output - self.motor_idle) / (1.0 - self.motor_idle)).clamp(0.0, 1.0);
        let rc = self.min_check + (f64::from(HIGH) - self.min_check) * t;
        if rc.is_nan() { LOW } else { rc.round() as u16 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_thrust_gives_the_throttle_whose_output_holds_it() {
        let p = Pilot::default();
        // Table 1: m = 1.2 kg, g = 9.81: ω = 443 rad/s, u = 0.443.
        let rc = p.throttle(1.2 * 9.81);
        let t = (f64::from(rc) - p.min_check) / (2000.0 - p.min_check);
        let output = p.motor_idle + (1.0 - p.motor_idle) * t;
        assert!((output - 0.4429).abs() < 1e-3, "{rc} µs → {output}");
        assert_eq!(p.throttle(0.0), 1050);
        assert_eq!(p.throttle(1e9), 2000);
    }

    #[test]
    fn tilts_and_heading_become_centred_sticks() {
        let p = Pilot::default();
        let d = Demand {
            phi_des: 30f64.to_radians(),
            theta_des: -15f64.to_radians(),
            thrust: 11.772,
            psi_ref: 0.1,
            psi: 0.0,
        };
        let [roll, pitch, throttle, yaw, arm, angle] = p.sticks(&d, 0.5, true, false);
        assert_eq!((roll, pitch), (1750, 1375));
        // A CCW heading error asks for a CCW (left) yaw.
        assert!(yaw < 1500);
        // Not armed yet: throttle low, ARM low until arm_delay.
        assert_eq!((throttle, arm, angle), (LOW, LOW, HIGH));
        let s = p.sticks(&d, 1.5, true, true);
        assert_eq!(s[4], HIGH);
        assert!(s[2] > 1400);
        assert_eq!(p.sticks(&d, 2.0, false, true)[4], LOW);
        // Beyond the limit the stick stops at its end.
        let far = Demand { phi_des: 2.0, ..d };
        assert_eq!(p.sticks(&far, 0.0, true, true)[0], 2000);
    }
}
