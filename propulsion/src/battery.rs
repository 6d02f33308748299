//! A battery as an equivalent circuit: per cell an open-circuit voltage against the state
//! of charge, a series resistance `R_0` and one RC pair `R_1 ‖ C_1` (the Thevenin model of
//! M. Chen and G. A. Rincón-Mora, "Accurate electrical battery model capable of predicting
//! runtime and I–V performance", IEEE Trans. Energy Conversion 21(2), 2006), `s` cells in
//! series and `p` in parallel, capacity `Q` (Ah) per cell. With pack current `I`
//! (discharging > 0) each cell carries `I/p`:
//!
//! ```text
//! d soc/dt = −(I/p)/(3600 Q)
//! d v_1/dt = (I/p)/C_1 − v_1/(R_1 C_1)
//! V        = s (OCV(soc) − v_1 − R_0 I/p)
//! ```
//!
//! Below `cutoff` volts per cell the pack is cut off (the ESCs' low-voltage cut-off).

use nalgebra::RealField;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Battery {
    pub series: u32,
    pub parallel: u32,
    /// Capacity of one cell (Ah).
    pub capacity: f64,
    /// Series resistance of one cell (Ω).
    pub r0: f64,
    /// The RC pair of one cell (Ω, F).
    pub r1: f64,
    pub c1: f64,
    /// Open-circuit voltage of one cell: `[soc, volts]` rows, soc increasing over [0, 1].
    pub ocv: Vec<[f64; 2]>,
    /// Cut-off voltage of one cell (V).
    pub cutoff: f64,
}

/// The battery's states: charge (0..1) and the RC pair's voltage of one cell (V).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BatteryState {
    pub soc: f64,
    pub v1: f64,
}

impl Battery {
    /// A lithium-polymer pack of `series`×`parallel` cells of `capacity` Ah: the
    /// open-circuit voltage of Chen and Rincón-Mora's fit for their 850 mAh cell,
    /// `OCV = −1.031 e^(−35 soc) + 3.685 + 0.2156 soc − 0.1178 soc² + 0.3201 soc³`, sampled
    /// every 2.5 %; their resistances at mid charge (R_0 ≈ 0.0745 Ω, R_1 ≈ 0.0467 Ω,
    /// C_1 ≈ 703 F) scaled to the capacity (R ∝ 1/Q, C ∝ Q); cut-off 3.3 V per cell.
    pub fn lipo(series: u32, parallel: u32, capacity: f64) -> Battery {
        let scale = capacity / 0.85;
        let ocv = (0..=40)
            .map(|k| {
                let s = k as f64 / 40.0;
                let v = -1.031 * (-35.0 * s).exp() + 3.685 + 0.2156 * s - 0.1178 * s * s
                    + 0.3201 * s * s * s;
                [s, v]
            })
            .collect();
        Battery {
            series,
            parallel,
            capacity,
            r0: 0.07446 / scale,
            r1: 0.04669 / scale,
            c1: 703.6 * scale,
            ocv,
            cutoff: 3.3,
        }
    }

    /// Open-circuit voltage of one cell at `soc` (linear between rows, held beyond), in
    /// any scalar: the rows are found by comparisons, so dual numbers run it too (at a row
    /// the segment above it is taken: its one-sided derivative).
    pub fn cell_ocv<T: RealField + Copy>(&self, soc: T) -> T {
        let real = |v: f64| T::from_f64(v).expect("f64 converts");
        let rows = &self.ocv;
        let mut k = 0;
        while k + 2 < rows.len() && soc >= real(rows[k + 1][0]) {
            k += 1;
        }
        let ([s0, v0], [s1, v1]) = (rows[k], rows[k + 1]);
        let t = ((soc - real(s0)) / real(s1 - s0))
            .max(T::zero())
            .min(T::one());
        real(v0) + t * real(v1 - v0)
    }

    /// The pack's terminal voltage at pack current `current` (A, discharging > 0).
    pub fn voltage(&self, x: &BatteryState, current: f64) -> f64 {
        let cell = current / f64::from(self.parallel);
        f64::from(self.series) * (self.cell_ocv(x.soc) - x.v1 - self.r0 * cell)
    }

    /// The states' rates at pack current `current`.
    pub fn rates(&self, x: &BatteryState, current: f64) -> BatteryState {
        let cell = current / f64::from(self.parallel);
        BatteryState {
            soc: -cell / (3600.0 * self.capacity),
            v1: cell / self.c1 - x.v1 / (self.r1 * self.c1),
        }
    }

    /// Whether a cell is below the cut-off at pack current `current`.
    pub fn cut_off(&self, x: &BatteryState, current: f64) -> bool {
        self.voltage(x, current) < f64::from(self.series) * self.cutoff
    }

    /// The states after discharging at constant pack current `current` for `t` seconds
    /// from `x`: the circuit's closed form.
    pub fn discharged(&self, x: &BatteryState, current: f64, t: f64) -> BatteryState {
        let cell = current / f64::from(self.parallel);
        let tau = self.r1 * self.c1;
        let end = cell * self.r1;
        BatteryState {
            soc: x.soc - cell * t / (3600.0 * self.capacity),
            v1: end + (x.v1 - end) * (-t / tau).exp(),
        }
    }

    /// The energy (J) the pack gives from `soc` down to `soc_end` at no current (the
    /// open-circuit voltage integrated over the charge).
    pub fn energy(&self, soc: f64, soc_end: f64) -> f64 {
        let n = 1000;
        let ds = (soc - soc_end) / n as f64;
        let cells = f64::from(self.series * self.parallel);
        (0..n)
            .map(|k| self.cell_ocv(soc_end + (k as f64 + 0.5) * ds) * ds)
            .sum::<f64>()
            * self.capacity
            * 3600.0
            * cells
    }

    /// Checks the numbers a user gave.
    pub fn check(&self) -> Result<(), String> {
        if self.series == 0 || self.parallel == 0 {
            return Err(format!(
                "a battery of {}S{}P has no cells",
                self.series, self.parallel
            ));
        }
        for (name, v) in [
            ("capacity", self.capacity),
            ("r1", self.r1),
            ("c1", self.c1),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("the battery's {name} is {v}; it must be > 0"));
            }
        }
        for (name, v) in [("r0", self.r0), ("cutoff", self.cutoff)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("the battery's {name} is {v}; it must be >= 0"));
            }
        }
        if self.ocv.len() < 2 || self.ocv.windows(2).any(|w| w[1][0] <= w[0][0]) {
            return Err("the open-circuit voltage needs two or more rows, soc increasing".into());
        }
        if self.ocv.iter().flatten().any(|v| !v.is_finite()) {
            return Err("the open-circuit voltage table has a non-finite number".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_current_discharge_integrates_to_the_closed_form() {
        let b = Battery::lipo(4, 1, 2.2);
        let (current, h) = (20.0, 1e-3);
        let mut x = BatteryState { soc: 1.0, v1: 0.0 };
        let start = x;
        for _ in 0..300_000 {
            let f = |x: BatteryState| b.rates(&x, current);
            let add = |x: BatteryState, d: BatteryState, s: f64| BatteryState {
                soc: x.soc + s * d.soc,
                v1: x.v1 + s * d.v1,
            };
            let k1 = f(x);
            let k2 = f(add(x, k1, h / 2.0));
            let k3 = f(add(x, k2, h / 2.0));
            let k4 = f(add(x, k3, h));
            x = BatteryState {
                soc: x.soc + h / 6.0 * (k1.soc + 2.0 * k2.soc + 2.0 * k3.soc + k4.soc),
                v1: x.v1 + h / 6.0 * (k1.v1 + 2.0 * k2.v1 + 2.0 * k3.v1 + k4.v1),
            };
        }
        let exact = b.discharged(&start, current, 300.0);
        // 300 000 steps of rounding: ~1e-11.
        assert!(
            (x.soc - exact.soc).abs() < 1e-10,
            "{} vs {}",
            x.soc,
            exact.soc
        );
        assert!((x.v1 - exact.v1).abs() < 1e-10, "{} vs {}", x.v1, exact.v1);
        // 20 A for 300 s out of 2.2 Ah: 1 − 5/6.6.
        assert!((exact.soc - (1.0 - 20.0 * 300.0 / (3600.0 * 2.2))).abs() < 1e-15);
        // The voltage sags by R_0 I at once and by R_1 I once the RC pair has charged.
        let sag = b.voltage(&start, 0.0) - b.voltage(&start, current);
        assert!((sag - 4.0 * b.r0 * current).abs() < 1e-12);
    }

    #[test]
    fn a_full_lipo_cell_is_4_1_volts_and_an_empty_one_2_65() {
        let b = Battery::lipo(1, 1, 1.0);
        assert!((b.cell_ocv(1.0_f64) - 4.1032).abs() < 1e-3);
        assert!((b.cell_ocv(0.0_f64) - 2.654).abs() < 1e-3);
        assert!(b.cut_off(&BatteryState { soc: 0.02, v1: 0.0 }, 0.0));
        assert!(!b.cut_off(&BatteryState { soc: 0.5, v1: 0.0 }, 0.0));
        b.check().unwrap();
        assert!(
            Battery {
                parallel: 0,
                ..b.clone()
            }
            .check()
            .unwrap_err()
            .contains("no cells")
        );
    }
}
