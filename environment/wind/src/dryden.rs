//! Dryden turbulence, MIL-F-8785C / MIL-HDBK-1797, low-altitude model (h < 1000 ft):
//!
//! ```text
//! σ_w = 0.1·W20,  σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4
//! L_w = h,        L_u = L_v = h / (0.177 + 0.000823 h)^1.2          (h, L in ft)
//! H_u(s) = σ_u √(2L_u/(πV)) · 1/(1 + (L_u/V) s)
//! H_v(s) = σ_v √(L_v/(πV)) · (1 + √3 (L_v/V) s)/(1 + (L_v/V) s)²    (w alike with L_w, σ_w)
//! Φ_u(ω) = σ_u² (2L_u/(πV)) / (1 + (L_u ω/V)²)
//! Φ_v(ω) = σ_v² (L_v/(πV)) (1 + 3(L_v ω/V)²) / (1 + (L_v ω/V)²)²
//! ```
//!
//! Φ is one-sided in ω (rad/s): `∫₀^∞ Φ dω = σ²`. The components are along the inertial
//! x, y, z axes (u, v, w). The filters run on white noise scaled so that each component's
//! variance is σ² (the MIL forms assume a noise of spectral density π); the first-order
//! stage is discretised exactly (an Ornstein–Uhlenbeck step), the second stage of
//! (1 + τs)⁻² with its input held over a sub-step of at most 1 ms, the numerator's zero
//! applied to the second stage's derivative.

use serde::{Deserialize, Serialize};

pub const FT: f64 = 0.3048;

/// Intensities (m/s) and length scales (m) at altitude `altitude` (m) for the wind speed
/// `w20` (m/s) at 20 ft. The model is for 10 ft ≤ h ≤ 1000 ft: h is held in that range.
pub fn intensities(altitude: f64, w20: f64) -> ([f64; 3], [f64; 3]) {
    let h = (altitude / FT).clamp(10.0, 1000.0);
    let k = 0.177 + 0.000823 * h;
    let sigma_w = 0.1 * w20;
    let sigma_uv = sigma_w / k.powf(0.4);
    let l_uv = h / k.powf(1.2) * FT;
    let l_w = h * FT;
    ([sigma_uv, sigma_uv, sigma_w], [l_uv, l_uv, l_w])
}

/// The Dryden PSD Φ(ω) of component `i` (0 = u, else the v/w form), one-sided per rad/s.
pub fn psd(i: usize, omega: f64, sigma: f64, length: f64, airspeed: f64) -> f64 {
    let x = length * omega / airspeed;
    if i == 0 {
        sigma * sigma * 2.0 * length / (std::f64::consts::PI * airspeed) / (1.0 + x * x)
    } else {
        sigma * sigma * length / (std::f64::consts::PI * airspeed) * (1.0 + 3.0 * x * x)
            / ((1.0 + x * x) * (1.0 + x * x))
    }
}

/// The filter states of the three components.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Filters {
    /// u: one state; v, w: the two states of (1 + τs)⁻² each.
    pub u: f64,
    pub v: [f64; 2],
    pub w: [f64; 2],
}

impl Filters {
    /// The velocities (u, v, w) of the current states.
    pub fn output(&self, sigma: &[f64; 3], length: &[f64; 3], airspeed: f64) -> [f64; 3] {
        use std::f64::consts::PI;
        // y = gain·(1 + √3 τ s)/(1 + τ s)²·n with x[0] = n/(1 + τs), x[1] = x[0]/(1 + τs):
        // τ·ẋ[1] = x[0] − x[1], so y = gain·(x[1] + √3·(x[0] − x[1])).
        let second = |x: &[f64; 2], s: f64, l: f64| {
            let gain = s * (l / (PI * airspeed)).sqrt() * PI.sqrt();
            gain * (x[1] + 3f64.sqrt() * (x[0] - x[1]))
        };
        [
            sigma[0] * (2.0 * length[0] / (PI * airspeed)).sqrt() * PI.sqrt() * self.u,
            second(&self.v, sigma[1], length[1]),
            second(&self.w, sigma[2], length[2]),
        ]
    }

    /// Advances the filters by `h` on white noise: `noise` draws standard normals.
    pub fn advance(
        &mut self,
        h: f64,
        length: &[f64; 3],
        airspeed: f64,
        noise: &mut impl FnMut() -> f64,
    ) {
        // A first-order lag 1/(1 + τs) on unit white noise, exactly over h: stationary
        // variance 1/(2τ), autocorrelation e^(−|t|/τ).
        let lag = |x: &mut f64, tau: f64, n: f64| {
            let a = (-h / tau).exp();
            *x = a * *x + ((1.0 - a * a) / (2.0 * tau)).sqrt() * n;
        };
        lag(&mut self.u, length[0] / airspeed, noise());
        for (x, l) in [(&mut self.v, length[1]), (&mut self.w, length[2])] {
            let tau = l / airspeed;
            lag(&mut x[0], tau, noise());
            // The second stage is driven by the first (no noise of its own): exact for a
            // held input over h.
            let a = (-h / tau).exp();
            x[1] = a * x[1] + (1.0 - a) * x[0];
        }
    }
}
