//! The noise processes of the sensor models, each in its exact discrete form.

use serde::{Deserialize, Serialize};

/// White noise of density `density` (unit/√Hz) seen by a sensor sampled at `rate`: the
/// standard deviation of one sample, `N·√rate` (the noise's bandwidth is rate/2). Its
/// Allan deviation is `N/√τ`.
pub fn white_sigma(density: f64, rate: f64) -> f64 {
    density * rate.sqrt()
}

/// A drifting bias: a random walk of density `K` (unit·s⁻¹/√Hz), `db = K dW`, or with a
/// correlation time τ > 0 the first-order Gauss–Markov process `db = −b/τ dt + K dW`
/// (bounded: its standard deviation settles at `K·√(τ/2)`). Its Allan deviation rises as
/// `K·√(τ/3)` for averaging times well below τ.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Drift {
    pub value: f64,
}

impl Drift {
    /// Advances by `h` with a standard normal draw `w`.
    pub fn advance(&mut self, h: f64, k: f64, tau: f64, w: f64) {
        if tau > 0.0 {
            let a = (-h / tau).exp();
            self.value = a * self.value + k * (0.5 * tau * (1.0 - a * a)).sqrt() * w;
        } else {
            self.value += k * h.sqrt() * w;
        }
    }
}

/// When a sensor sampled at `rate` from `start` is due: sample k is at `start + k/rate`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Sampler {
    pub start: f64,
    /// Index of the next sample.
    pub next: u64,
}

/// Communication points are sums of floating-point steps: compare with a tolerance.
pub fn slack(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

impl Sampler {
    pub fn new(start: f64) -> Self {
        Sampler { start, next: 0 }
    }

    pub fn time_of(&self, k: u64, rate: f64) -> f64 {
        self.start + k as f64 / rate
    }

    /// A sample is due at `t`: its time has come and it has not been taken.
    pub fn due(&self, t: f64, rate: f64) -> bool {
        t >= self.time_of(self.next, rate) - slack(t)
    }

    /// The sample at `t` was taken: the next is the first after `t` (samples a slower master
    /// steps over are dropped, as a real sensor's are when nobody reads them).
    pub fn taken(&mut self, t: f64, rate: f64) {
        let k = ((t + slack(t) - self.start) * rate).floor();
        self.next = (k.max(0.0) as u64 + 1).max(self.next + 1);
    }
}

/// `p(z)` of the International Standard Atmosphere's troposphere, from the pressure at z = 0
/// (15 °C at the origin, lapse rate 6.5 K/km).
pub fn isa_pressure(p0: f64, z: f64) -> f64 {
    // Above 44.3 km the troposphere's formula reaches 0 and then has no real value.
    p0 * (1.0 - 2.25577e-5 * z).max(0.0).powf(5.25588)
}

/// The altitude at which the ISA pressure is `p` (the inverse of [`isa_pressure`]).
pub fn isa_altitude(p0: f64, p: f64) -> f64 {
    (1.0 - (p / p0).powf(1.0 / 5.25588)) / 2.25577e-5
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Above 44.3 km the troposphere's formula reaches 0: the pressure stays 0 there (it
    /// was NaN, a negative number to a fractional power).
    #[test]
    fn the_isa_pressure_is_zero_above_the_formula_s_reach() {
        assert_eq!(isa_pressure(101_325.0, 50_000.0), 0.0);
        assert_eq!(isa_pressure(101_325.0, 1e308), 0.0);
        let p = isa_pressure(101_325.0, 1000.0);
        assert!((p - 89_874.6).abs() < 1.0, "{p}");
    }

    #[test]
    fn samples_fall_on_the_rate_grid() {
        let mut s = Sampler::new(0.0);
        let rate = 250.0;
        let mut taken = Vec::new();
        for k in 0..=20 {
            let t = k as f64 * 1e-3;
            if s.due(t, rate) {
                taken.push(k);
                s.taken(t, rate);
            }
        }
        assert_eq!(taken, vec![0, 4, 8, 12, 16, 20]);
        // A master slower than the sensor: one sample per step.
        let mut s = Sampler::new(0.0);
        let due: Vec<bool> = (0..4)
            .map(|k| {
                let t = k as f64 * 0.01;
                let d = s.due(t, rate);
                s.taken(t, rate);
                d
            })
            .collect();
        assert_eq!(due, vec![true; 4]);
    }

    #[test]
    fn the_gauss_markov_variance_settles_at_k_squared_tau_over_two() {
        // The exact discretisation holds for any step: one huge step samples the limit.
        let (k, tau) = (0.006, 300.0);
        let mut d = Drift { value: 0.0 };
        d.advance(1e9, k, tau, 1.0);
        assert!((d.value - k * (tau / 2.0).sqrt()).abs() < 1e-15);
        let mut d = Drift { value: 0.0 };
        d.advance(4.0, k, 0.0, 1.0);
        assert_eq!(d.value, 2.0 * k);
    }

    #[test]
    fn the_atmosphere_inverts() {
        assert!((isa_pressure(101_325.0, 0.0) - 101_325.0).abs() < 1e-9);
        // ISA at 1000 m: 89 874.6 Pa.
        assert!((isa_pressure(101_325.0, 1000.0) - 89_874.6).abs() < 1.0);
        for z in [-10.0, 0.0, 1.0, 123.0] {
            assert!((isa_altitude(101_325.0, isa_pressure(101_325.0, z)) - z).abs() < 1e-9);
        }
    }
}
