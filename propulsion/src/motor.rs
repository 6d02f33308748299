//! A brushed-equivalent DC motor per rotor (the usual model of a BLDC motor with its
//! commutation averaged, as in M. Drela's "First-order DC electric motor model", 2007):
//!
//! ```text
//! L di/dt = V − R i − ω/K_v'           back EMF from the speed constant K_v' (rad/s per V)
//! Q_m     = K_t (i − i_0),  K_t = 1/K_v'    shaft torque; i_0 the no-load current
//! J ω̇     = Q_m − Q_prop(ω)             rotor inertia J (the plant's rotor_inertia)
//! ```
//!
//! With `L = 0` the current follows the voltage at once: `i = (V − ω/K_v')/R`.
//! `kv` is given in rpm per volt, as motor tables list it.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Motor {
    /// Speed constant (rpm/V).
    pub kv: f64,
    /// Winding resistance (Ω).
    pub resistance: f64,
    /// No-load current (A): the friction and iron losses, as a current.
    pub no_load_current: f64,
    /// Winding inductance (H); 0 = the current follows the voltage at once.
    pub inductance: f64,
}

/// How the ESC sets the motor's voltage from the bus voltage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Esc {
    /// Averaged PWM: the voltage is `throttle · V_bus`, throttle in [0, 1].
    Throttle,
}

impl Motor {
    /// Torque constant `K_t = 1/K_v'` (N·m/A, = V·s/rad).
    pub fn torque_constant(&self) -> f64 {
        60.0 / (2.0 * std::f64::consts::PI * self.kv)
    }

    /// The rate of the current `di/dt` (A/s) at voltage `v`, current `i`, speed `omega`;
    /// with no inductance, the current is [`Motor::current`] instead.
    pub fn current_rate(&self, v: f64, i: f64, omega: f64) -> f64 {
        (v - self.resistance * i - omega * self.torque_constant()) / self.inductance
    }

    /// The current with no inductance (A).
    pub fn current(&self, v: f64, omega: f64) -> f64 {
        (v - omega * self.torque_constant()) / self.resistance
    }

    /// The shaft torque at current `i` (N·m).
    pub fn torque(&self, i: f64) -> f64 {
        self.torque_constant() * (i - self.no_load_current)
    }

    /// The steady speed (rad/s) and current (A) at voltage `v` driving a load torque
    /// `kq ω²` (a propeller in hover): the positive root of
    /// `(R kq/K_t) ω² + K_t ω + R i_0 − V = 0`.
    pub fn steady_state(&self, v: f64, kq: f64) -> (f64, f64) {
        let kt = self.torque_constant();
        let (a, b, c) = (
            self.resistance * kq / kt,
            kt,
            self.resistance * self.no_load_current - v,
        );
        let omega = if a == 0.0 {
            -c / b
        } else {
            (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
        };
        (omega, self.no_load_current + kq * omega * omega / kt)
    }

    /// Checks the numbers a user gave.
    pub fn check(&self) -> Result<(), String> {
        let rows = [
            ("kv", self.kv, true),
            ("resistance", self.resistance, true),
            ("no_load_current", self.no_load_current, false),
            ("inductance", self.inductance, false),
        ];
        for (name, v, positive) in rows {
            if !v.is_finite() || v < 0.0 || (positive && v == 0.0) {
                return Err(format!(
                    "the motor's {name} is {v}; it must be {}",
                    if positive { "> 0" } else { ">= 0" }
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 920 kV motor of the size that turns a 10-inch propeller (0.11 Ω, 0.5 A, 40 µH).
    fn motor() -> Motor {
        Motor {
            kv: 920.0,
            resistance: 0.11,
            no_load_current: 0.5,
            inductance: 40e-6,
        }
    }

    #[test]
    fn integrated_to_rest_it_reaches_the_closed_form_steady_state() {
        let m = motor();
        let (kq, j, v) = (1.9e-7, 2e-5, 11.1);
        let (omega_ss, i_ss) = m.steady_state(v, kq);
        // RK4 on (i, ω) from rest, 1 µs steps (the electrical time constant is 0.36 ms).
        let f = |[i, w]: [f64; 2]| [m.current_rate(v, i, w), (m.torque(i) - kq * w * w) / j];
        let mut x = [0.0, 0.0];
        let h = 1e-6;
        for _ in 0..2_000_000 {
            let k1 = f(x);
            let k2 = f([x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]]);
            let k3 = f([x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]]);
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
            for n in 0..2 {
                x[n] += h / 6.0 * (k1[n] + 2.0 * k2[n] + 2.0 * k3[n] + k4[n]);
            }
        }
        assert!(
            (x[1] - omega_ss).abs() < 1e-6 * omega_ss,
            "{} vs {omega_ss}",
            x[1]
        );
        assert!((x[0] - i_ss).abs() < 1e-6 * i_ss, "{} vs {i_ss}", x[0]);
        // Unloaded, it spins at Kv·(V − R i_0).
        let (free, _) = m.steady_state(v, 0.0);
        let kv = 920.0 * 2.0 * std::f64::consts::PI / 60.0;
        assert!((free - kv * (v - 0.11 * 0.5)).abs() < 1e-9 * free);
    }

    #[test]
    fn bad_numbers_are_refused_by_name() {
        assert!(
            Motor { kv: 0.0, ..motor() }
                .check()
                .unwrap_err()
                .contains("kv")
        );
        assert!(
            Motor {
                inductance: -1.0,
                ..motor()
            }
            .check()
            .unwrap_err()
            .contains("inductance")
        );
    }
}
