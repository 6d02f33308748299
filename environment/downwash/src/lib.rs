//! `Downwash`: the wake of each vehicle above pushing down on the vehicles below it, as
//! the vertical wind that makes each plant feel that push.
//!
//! The force is gym-pybullet-drones' (utiasDSL/gym-pybullet-drones,
//! `gym_pybullet_drones/envs/BaseAviary.py`, `BaseAviary._downwash`; the coefficients from
//! `gym_pybullet_drones/assets/cf2x.urdf`'s `<properties>`): for every other vehicle i
//! above vehicle n, `Δz = z_i − z_n > 0` and `Δxy = |p_i − p_n|_xy < cutoff`,
//!
//! ```text
//! α = C1 · (R / (4 Δz))²        β = C2 · Δz + C3
//! F_z = −α · exp(−½ (Δxy / β)²)    summed over the vehicles above
//! ```
//!
//! with C1 = 2267.18 N, C2 = 0.16, C3 = −0.11 m, R = 2.31348e-2 m (the Crazyflie 2.x's
//! propeller radius) and cutoff = 10 m ([`Coefficients::force`]).
//!
//! The plants take no force input: the force enters through their wind inputs. The wind
//! is the vertical wind `w` for which a plant hovering level feels the vertical
//! aerodynamic force `F_z` ([`Conversion`]): its axial rotor drag and parasitic body drag
//! give `F_z(w) = 4 ω_h k_z w + c_Dz w |w|` (aero.rs of the plant with `v = 0`, `R = I`,
//! every rotor at the hover speed `ω_h = √(m g / (4 k_b))`), which
//! [`Conversion::wind_for`] inverts exactly. Inputs: each vehicle's position `x_k, y_k,
//! z_k`; outputs: `wind_x_k, wind_y_k` (0), `wind_z_k` and `downwash_force_k` (the model's
//! `F_z`, N). docs/downwash.md says what is and is not validated.

mod variables;

use serde::{Deserialize, Serialize};

use fmu::model_description::{DefaultExperiment, ModelInfo};
use fmu::{Logger, Model, ModelError};

/// How many vehicles one Downwash takes (its slots); `vehicles` says how many are in use.
pub const MAX_VEHICLES: usize = fmu::model_description::VEHICLE_SLOTS;

/// The downwash model's coefficients (gym-pybullet-drones' names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coefficients {
    /// Propeller radius `PROP_RADIUS` (m).
    pub prop_radius: f64,
    /// `DW_COEFF_1` (N): the force scale.
    pub dw_coeff_1: f64,
    /// `DW_COEFF_2` (1): how fast the wake widens with the height difference.
    pub dw_coeff_2: f64,
    /// `DW_COEFF_3` (m): the wake's width at the height difference 0.
    pub dw_coeff_3: f64,
    /// Vehicles farther apart than this horizontally (m) do not interact (the source's 10 m).
    pub cutoff: f64,
    /// Height differences below this (m) count as this much; 0 = the source's law, which
    /// grows as 1/Δz² without bound.
    pub min_delta_z: f64,
}

impl Coefficients {
    /// gym-pybullet-drones' cf2x.urdf and `_downwash`.
    pub const SOURCE: Coefficients = Coefficients {
        prop_radius: 2.31348e-2,
        dw_coeff_1: 2267.18,
        dw_coeff_2: 0.16,
        dw_coeff_3: -0.11,
        cutoff: 10.0,
        min_delta_z: 0.0,
    };

    /// The vertical force (N, z up: negative pushes down) on a vehicle from one vehicle
    /// `delta_z` above it and `delta_xy` away horizontally; 0 unless `delta_z > 0` and
    /// `delta_xy < cutoff`.
    ///
    /// Where the wake's width β is 0 (Δz = −C3/C2, 0.6875 m for the source's) the force
    /// is −α directly below and 0 beside (the source divides 0 by 0 directly below).
    pub fn force(&self, delta_z: f64, delta_xy: f64) -> f64 {
        if !(delta_z > 0.0 && delta_xy < self.cutoff) {
            return 0.0;
        }
        let dz = delta_z.max(self.min_delta_z);
        let alpha = self.dw_coeff_1 * (self.prop_radius / (4.0 * dz)).powi(2);
        let beta = self.dw_coeff_2 * dz + self.dw_coeff_3;
        let spread = if delta_xy == 0.0 {
            1.0
        } else {
            (-0.5 * (delta_xy / beta).powi(2)).exp()
        };
        -alpha * spread
    }
}

/// What turns a force into the wind that makes the plant feel it: the plant's mass,
/// thrust coefficient and gravity (its hover rotor speed) and its vertical aerodynamic
/// coefficients (the plant's parameters of the same names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Conversion {
    /// Mass `m` (kg).
    pub m: f64,
    /// Thrust coefficient `kb` (N/(rad/s)²).
    pub kb: f64,
    /// Gravity `g` (m/s²).
    pub g: f64,
    /// The plant's `rotor_drag_axial`, `k_z` (N per rad/s per m/s).
    pub rotor_drag_axial: f64,
    /// The plant's `drag_z`, `c_Dz` (N/(m/s)²).
    pub drag_z: f64,
}

impl Default for Conversion {
    /// The seed's Table 1 airframe with the aerodynamics the demos fly (the Makefile's
    /// AERO: rotor_drag_axial = 5.9e-4, drag_z = 0.018).
    fn default() -> Self {
        Conversion {
            m: 1.2,
            kb: 1.5e-5,
            g: 9.81,
            rotor_drag_axial: 5.9e-4,
            drag_z: 0.018,
        }
    }
}

impl Conversion {
    /// Every rotor's speed in hover, `√(m g / (4 k_b))` (rad/s).
    pub fn hover_rotor_speed(&self) -> f64 {
        (self.m * self.g / (4.0 * self.kb)).sqrt()
    }

    /// The plant's vertical force per m/s of vertical wind at hover, `dF_z/dw` at w = 0:
    /// `4 ω_h k_z` (N/(m/s)); the body drag adds nothing at w = 0.
    pub fn sensitivity(&self) -> f64 {
        4.0 * self.hover_rotor_speed() * self.rotor_drag_axial
    }

    /// The plant's vertical aerodynamic force (N) hovering level in a vertical wind
    /// `wind_z`: `4 ω_h k_z w + c_Dz w |w|`.
    pub fn vertical_force(&self, wind_z: f64) -> f64 {
        self.sensitivity() * wind_z + self.drag_z * wind_z * wind_z.abs()
    }

    /// The vertical wind (m/s) for which [`Conversion::vertical_force`] is `force`: the
    /// root of `a s + c s² = |F|` (s = |w|, w of the sign of F), written so that neither
    /// `c = 0` nor large forces lose it.
    pub fn wind_for(&self, force: f64) -> f64 {
        let f = force.abs();
        if f == 0.0 {
            return 0.0;
        }
        let (a, c) = (self.sensitivity(), self.drag_z);
        let root = a.hypot(2.0 * c.sqrt() * f.sqrt());
        let speed = f / (0.5 * (a + root));
        speed.copysign(force)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Parameters {
    pub vehicles: i32,
    pub enabled: bool,
    pub coefficients: Coefficients,
    pub conversion: Conversion,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            vehicles: 1,
            enabled: true,
            coefficients: Coefficients::SOURCE,
            conversion: Conversion::default(),
        }
    }
}

/// One vehicle's place: its position (inputs) and the wake's effect on it (outputs).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Slot {
    pub position: [f64; 3],
    /// The wind that carries the force into the plant (inertial, m/s).
    pub wind: [f64; 3],
    /// The model's vertical force on the vehicle (N, z up).
    pub force: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Downwash {
    pub params: Parameters,
    pub slots: [Slot; MAX_VEHICLES],
    pub time: f64,
}

impl Downwash {
    fn active(&self) -> usize {
        (self.params.vehicles.max(0) as usize).min(MAX_VEHICLES)
    }

    /// The downwash force on each of `positions` from all the others (N, z up).
    pub fn forces(coefficients: &Coefficients, positions: &[[f64; 3]]) -> Vec<f64> {
        positions
            .iter()
            .enumerate()
            .map(|(n, p)| {
                positions
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != n)
                    .map(|(_, q)| {
                        let delta_xy = (q[0] - p[0]).hypot(q[1] - p[1]);
                        coefficients.force(q[2] - p[2], delta_xy)
                    })
                    .sum()
            })
            .collect()
    }
}

impl Model for Downwash {
    const INFO: ModelInfo = ModelInfo {
        // Model Exchange too: no states, outputs straight from the inputs.
        directional_derivatives: false,
        fmu_state: true,
        model_exchange: Some(fmu::model_description::ModelExchange::SAMPLED),
        model_name: "Downwash",
        model_identifier: "Downwash",
        description: "The wake of each vehicle above pushing down on the vehicles below \
                      (gym-pybullet-drones' downwash model), given to each plant as the \
                      vertical wind that makes it feel that force",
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
        let mut d = Downwash {
            params: Parameters::default(),
            slots: [Slot::default(); MAX_VEHICLES],
            time: 0.0,
        };
        d.calculate_outputs().expect("default outputs");
        d
    }

    fn validate(&self) -> Result<(), ModelError> {
        let p = &self.params;
        if !(1..=MAX_VEHICLES as i32).contains(&p.vehicles) {
            return Err(format!(
                "vehicles = {} must be 1 to {MAX_VEHICLES} (the Downwash's slots)",
                p.vehicles
            )
            .into());
        }
        let c = &p.coefficients;
        let v = &p.conversion;
        let positive = [
            ("prop_radius", c.prop_radius),
            ("cutoff", c.cutoff),
            ("m", v.m),
            ("kb", v.kb),
            ("g", v.g),
        ];
        let non_negative = [
            ("dw_coeff_1", c.dw_coeff_1),
            ("min_delta_z", c.min_delta_z),
            ("rotor_drag_axial", v.rotor_drag_axial),
            ("drag_z", v.drag_z),
        ];
        let finite = [("dw_coeff_2", c.dw_coeff_2), ("dw_coeff_3", c.dw_coeff_3)];
        for (name, x) in positive {
            if !(x.is_finite() && x > 0.0) {
                return Err(format!("{name} = {x} must be positive").into());
            }
        }
        for (name, x) in non_negative {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!("{name} = {x} must be ≥ 0").into());
            }
        }
        for (name, x) in finite {
            if !x.is_finite() {
                return Err(format!("{name} = {x} must be a number").into());
            }
        }
        if p.enabled && v.rotor_drag_axial == 0.0 && v.drag_z == 0.0 {
            return Err(
                "rotor_drag_axial = 0 and drag_z = 0: the plant feels no vertical \
                        wind, so no wind carries the downwash into it; set them to the \
                        plant's (and set the plant's aerodynamics on), or enabled = false"
                    .to_string()
                    .into(),
            );
        }
        if !v.sensitivity().is_finite() {
            return Err(format!(
                "the plant's hover rotor speed sqrt(m g / (4 kb)) with m = {}, g = {}, kb = {} \
                 is too large to be a number",
                v.m, v.g, v.kb
            )
            .into());
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64, log: &Logger) -> Result<(), ModelError> {
        self.time = start_time;
        self.calculate_outputs()?;
        let v = &self.params.conversion;
        if self.params.enabled {
            log.event(&format!(
                "downwash among {} vehicles: at hover (rotors at {:.1} rad/s) 1 m/s of \
                 vertical wind is {:.4} N of vertical force",
                self.active(),
                v.hover_rotor_speed(),
                v.sensitivity()
            ));
        } else {
            log.event("downwash off (enabled = false): every wind and force is 0");
        }
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64, _log: &Logger) -> Result<(), ModelError> {
        self.time = time + step;
        Ok(())
    }

    fn calculate_outputs(&mut self) -> Result<(), ModelError> {
        let n = self.active();
        let forces = if self.params.enabled {
            let positions: Vec<[f64; 3]> = self.slots[..n].iter().map(|s| s.position).collect();
            Downwash::forces(&self.params.coefficients, &positions)
        } else {
            vec![0.0; n]
        };
        for (k, slot) in self.slots.iter_mut().enumerate() {
            let force = forces.get(k).copied().unwrap_or(0.0);
            slot.force = force;
            slot.wind = [0.0, 0.0, self.params.conversion.wind_for(force)];
        }
        self.check()
    }
}

impl Downwash {
    /// Every output a number — or why not: vehicles so nearly level, one above the other,
    /// that the 1/Δz² force overflows.
    fn check(&self) -> Result<(), ModelError> {
        for (k, slot) in self.slots.iter().enumerate() {
            for (name, x) in [("downwash_force", slot.force), ("wind_z", slot.wind[2])] {
                if !x.is_finite() {
                    return Err(format!(
                        "{name}_{} = {x} at t = {}: a vehicle is so little above vehicle {} \
                         that the downwash (growing as 1/delta_z^2) is beyond what a number \
                         holds; min_delta_z > 0 bounds it",
                        k + 1,
                        self.time,
                        k + 1
                    )
                    .into());
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
