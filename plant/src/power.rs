//! Propulsion beyond the ideal rotor map, each part off by default: each rotor's thrust
//! and torque by blade-element momentum theory (`bemt`; the `propulsion` crate's
//! [`RotorTable`] of the propeller file), a DC motor per rotor driven by its ESC
//! (`electric`), and the battery that feeds them (`battery`; else an ideal supply).
//!
//! With `electric` on, each rotor's speed is a state of the motor equation
//! `J_r ω̇ = K_t (i − i_0) − Q_prop`, the current the quasi-static one of its winding,
//! `i = (V_m − K_t ω)/R` (the electrical time constant L/R, ~0.3 ms for this size of motor,
//! is far below any step a master takes, and an explicit solver could not follow it).
//! The ESC sets the motor voltage `V_m`:
//!
//! - throttle control (`throttle_control`): averaged PWM, `V_m = d·V`, duty `d` the
//!   `throttle[i]` input clamped to [0, 1], `V` the bus voltage; the bus carries
//!   `I = Σ d_i i_i`.
//! - speed control (default): a governor holding `omega_cmd`,
//!   `V_m = K_t ω_c + R (i_0 + Q_prop/K_t) + G (ω_c − ω)`, clamped to [0, V]: the voltage that
//!   holds the present load at the commanded speed, plus a proportional term whose gain `G`
//!   gives the closed speed loop the time constant `motor_time_constant`
//!   (`G = J_r R/(K_t τ) − K_t`; with τ = 0, `G = 0`: the motor's own mechanical time
//!   constant `J_r R/K_t²`). The bus carries `I = Σ V_m,i i_i / V` (a lossless ESC).
//!
//! The bus voltage is the battery's `V = E − R_b I` (`E = s (OCV(soc) − v_1)`,
//! `R_b = s R_0/p`) with the current above, solved in closed form (linear in V under
//! throttle control; a quadratic under speed control, where a demand beyond the
//! battery's maximum power `E²/(4 R_b)` is scaled down to it, the bus at `E/2`). When a cell's voltage behind its
//! series resistance falls below `battery_cutoff` the ESCs cut the motors off (latched),
//! and the rotors run down.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use nalgebra::RealField;
use serde::{Deserialize, Serialize};

use airframe::real;
use propulsion::{Battery, Motor, Propeller, RotorTable};

/// The propulsion parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Power {
    pub bemt: bool,
    /// The propeller (TOML), in the FMU's resources unless absolute.
    pub propeller_file: String,
    pub air_density: f64,
    pub electric: bool,
    pub throttle_control: bool,
    pub motor: Motor,
    pub battery: bool,
    pub supply_voltage: f64,
    pub cells: i32,
    pub parallel: i32,
    pub capacity: f64,
    pub soc0: f64,
    pub r0: f64,
    pub r1: f64,
    pub c1: f64,
    pub cutoff: f64,
    /// The propeller file's text, read at initialization (kept in the FMU state so that a
    /// restored state finds its table).
    pub propeller_text: String,
    /// The table of `propeller_text`, found once: the cache below is a locked map keyed
    /// by the whole text, too slow for every stage. (Not part of the FMU state: a restored
    /// state finds it again.)
    #[serde(skip)]
    table: OnceLock<Option<&'static RotorTable>>,
}

impl Default for Power {
    fn default() -> Self {
        let lipo = Battery::lipo(4, 1, 2.2);
        Power {
            bemt: false,
            propeller_file: "apcsf-10x4.7.toml".into(),
            air_density: 1.225,
            electric: false,
            throttle_control: false,
            // A 920 kV motor of the size that turns a 10-inch propeller.
            motor: Motor {
                kv: 920.0,
                resistance: 0.11,
                no_load_current: 0.5,
                inductance: 0.0,
            },
            battery: false,
            supply_voltage: 14.8,
            cells: 4,
            parallel: 1,
            capacity: 2.2,
            soc0: 1.0,
            r0: lipo.r0,
            r1: lipo.r1,
            c1: lipo.c1,
            cutoff: lipo.cutoff,
            propeller_text: String::new(),
            table: OnceLock::new(),
        }
    }
}

/// Tables built once per propeller text for the whole process (a sweep's runs share
/// them): each lives as long as the process.
fn cached_table(text: &str) -> Result<&'static RotorTable, String> {
    static CACHE: OnceLock<Mutex<HashMap<String, &'static RotorTable>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(t) = cache.lock().map_err(|e| e.to_string())?.get(text) {
        return Ok(t);
    }
    let prop = Propeller::parse(text)?;
    let table: &'static RotorTable = Box::leak(Box::new(RotorTable::build(&prop)?));
    cache
        .lock()
        .map_err(|e| e.to_string())?
        .insert(text.to_string(), table);
    Ok(table)
}

/// One cell of Chen and Rincón-Mora's LiPo: its open-circuit voltage curve, the same at
/// every capacity (built once, not at every stage).
static LIPO_CELL: std::sync::LazyLock<Battery> =
    std::sync::LazyLock::new(|| Battery::lipo(1, 1, 1.0));

impl Power {
    /// The battery these parameters describe (Chen and Rincón-Mora's LiPo curve).
    pub fn battery_model(&self) -> Battery {
        Battery {
            series: self.cells.max(1) as u32,
            parallel: self.parallel.max(1) as u32,
            capacity: self.capacity,
            r0: self.r0,
            r1: self.r1,
            c1: self.c1,
            cutoff: self.cutoff,
            ocv: LIPO_CELL.ocv.clone(),
        }
    }

    /// Reads the propeller and builds (or finds) its table; checks the numbers.
    pub fn prepare(&mut self, resources: Option<&std::path::Path>) -> Result<(), String> {
        if self.electric {
            self.motor.check()?;
            if self.battery {
                if self.cells < 1 || self.parallel < 1 {
                    return Err(format!(
                        "battery_cells = {}, battery_parallel = {}: a battery needs at least one of each",
                        self.cells, self.parallel
                    ));
                }
                self.battery_model().check()?;
                if !(0.0..=1.0).contains(&self.soc0) {
                    return Err(format!(
                        "battery_soc0 = {}: it must be in [0, 1]",
                        self.soc0
                    ));
                }
            }
        }
        if !self.bemt {
            return Ok(());
        }
        let file = std::path::Path::new(&self.propeller_file);
        let path = if file.is_absolute() {
            file.to_path_buf()
        } else {
            resources
                .ok_or_else(|| {
                    format!(
                        "propeller_file = \"{}\" cannot be read: the master gave no resources \
                         folder (give an absolute path)",
                        self.propeller_file
                    )
                })?
                .join(file)
        };
        self.propeller_text = std::fs::read_to_string(&path)
            .map_err(|e| format!("propeller_file {}: {e}", path.display()))?;
        let table = cached_table(&self.propeller_text)
            .map_err(|e| format!("propeller_file {}: {e}", path.display()))?;
        self.table = OnceLock::from(Some(table));
        Ok(())
    }

    /// The propeller's table, once [`Power::prepare`] has read it.
    pub fn table(&self) -> Option<&'static RotorTable> {
        if !self.bemt || self.propeller_text.is_empty() {
            return None;
        }
        *self
            .table
            .get_or_init(|| cached_table(&self.propeller_text).ok())
    }

    /// The speed governor's gain `G` (V per rad/s) for the closed-loop time constant
    /// `tau` with rotor inertia `jr`.
    fn governor_gain(&self, jr: f64, tau: f64) -> f64 {
        let kt = self.motor.torque_constant();
        if tau <= 0.0 {
            0.0
        } else {
            (jr * self.motor.resistance / (kt * tau) - kt).max(0.0)
        }
    }

    /// The drive at rotor speeds `omega` against propeller torques `torque`: each rotor's
    /// acceleration, the bus voltage and current, and the battery states' rates, in any
    /// scalar. `battery` holds (soc, v_1); `cut` the ESCs' cut-off.
    #[allow(clippy::too_many_arguments)]
    pub fn drive<T: RealField + Copy>(
        &self,
        omega: [T; 4],
        torque: [T; 4],
        command: [T; 4],
        throttle: [T; 4],
        battery: (T, T),
        cut: bool,
        rotor_inertia: f64,
        tau: f64,
    ) -> Drive<T> {
        let zero = T::zero();
        let m = &self.motor;
        let (kt, r, jr): (T, T, T) = (
            real(m.torque_constant()),
            real(m.resistance),
            real(rotor_inertia),
        );
        // Friction and iron losses as the no-load current, faded in over the first
        // rad/s so that a stopped rotor stays stopped.
        let i0: [T; 4] = std::array::from_fn(|k| {
            real::<T>(m.no_load_current) * (omega[k] / (omega[k] + T::one())).max(zero)
        });
        let (series, parallel) = (
            f64::from(self.cells.max(1)),
            f64::from(self.parallel.max(1)),
        );
        let (e, rb): (T, T) = if self.battery {
            let s: T = real(series);
            (
                s * (LIPO_CELL.cell_ocv(battery.0) - battery.1),
                s * real::<T>(self.r0 / parallel),
            )
        } else {
            (real(self.supply_voltage), zero)
        };
        let back: [T; 4] = omega.map(|w| kt * w);
        let (voltage, motor_voltage) = if cut {
            (e, [zero; 4])
        } else if self.throttle_control {
            let d: [T; 4] = throttle.map(|t| t.max(zero).min(T::one()));
            let (mut d2, mut de) = (zero, zero);
            for k in 0..4 {
                d2 += d[k] * d[k];
                de += d[k] * back[k];
            }
            let v = (e + rb * de / r) / (T::one() + rb * d2 / r);
            (v, std::array::from_fn(|k| d[k] * v))
        } else {
            let g: T = real(self.governor_gain(rotor_inertia, tau));
            let want: [T; 4] = std::array::from_fn(|k| {
                let hold = kt * command[k] + r * (i0[k] + torque[k] / kt);
                (hold + g * (command[k] - omega[k])).max(zero)
            });
            // The bus at the power P the ESCs draw, from V² − E V + R_b P = 0. Beyond the
            // battery's maximum power E²/(4 R_b) the ESCs get only that: every demand scaled
            // by the k that draws it, the bus at E/2 (continuous at the limit, k = 1).
            let (mut a, mut b) = (zero, zero);
            for k in 0..4 {
                a += want[k] * want[k] / r;
                b += want[k] * back[k] / r;
            }
            let power = a - b;
            let disc = e * e - real::<T>(4.0) * rb * power;
            let (v, scale) = if disc >= zero {
                ((e + disc.sqrt()) / real(2.0), T::one())
            } else {
                let limit = e * e / (real::<T>(4.0) * rb);
                let k = (b + (b * b + real::<T>(4.0) * a * limit).sqrt()) / (real::<T>(2.0) * a);
                (e / real(2.0), k)
            };
            // A duty cannot exceed 1: the motor voltage at most the bus's.
            let vm: [T; 4] = want.map(|w| (w * scale).min(v));
            (v, vm)
        };
        let current: [T; 4] = std::array::from_fn(|k| (motor_voltage[k] - back[k]) / r);
        let omega_dot: [T; 4] =
            std::array::from_fn(|k| (kt * (current[k] - i0[k]) - torque[k]) / jr);
        let mut power = zero;
        for k in 0..4 {
            power += motor_voltage[k] * current[k];
        }
        let bus_current = if voltage > zero {
            power / voltage
        } else {
            zero
        };
        let rates = if self.battery {
            let cell = bus_current / real(parallel);
            (
                -cell / real(3600.0 * self.capacity),
                cell / real(self.c1) - battery.1 / real(self.r1 * self.c1),
            )
        } else {
            (zero, zero)
        };
        Drive {
            omega_dot,
            voltage,
            current: bus_current,
            battery_rates: rates,
        }
    }

    /// The cut-off's margin at battery states `(soc, v_1)`: the voltage behind the series
    /// resistance, `OCV(soc) − v_1` per cell, above `battery_cutoff` (the instantaneous sag
    /// `R_0 I` of a spin-up does not trip it; the RC pair's slower sag does, as an ESC's
    /// filtered low-voltage cut-off). 1 without a battery.
    pub fn cutoff_margin(&self, battery: (f64, f64)) -> f64 {
        if !self.battery {
            return 1.0;
        }
        LIPO_CELL.cell_ocv(battery.0) - battery.1 - self.cutoff
    }
}

/// What [`Power::drive`] gives.
#[derive(Debug, Clone, Copy)]
pub struct Drive<T> {
    pub omega_dot: [T; 4],
    pub voltage: T,
    pub current: T,
    /// d soc/dt, d v_1/dt.
    pub battery_rates: (T, T),
}

use nalgebra::{Matrix3, Vector3};

use crate::Quadrotor;
use crate::dynamics::RotorLoad;

/// A body's attitude matrix, inertial velocity and body rates, in any scalar: the
/// quaternion of `rigid_body` (13 states), or the Euler angles of `seed` (12; its rates
/// are the Euler rates, as its equations take them).
pub(crate) fn kinematics<T: RealField + Copy>(x: &[T]) -> (Matrix3<T>, Vector3<T>, Vector3<T>) {
    let v = Vector3::new(x[3], x[4], x[5]);
    if x.len() == 12 {
        let r = airframe::rotation_zyx(x[6], x[7], x[8]);
        (r, v, Vector3::new(x[9], x[10], x[11]))
    } else {
        let q = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
            x[6], x[7], x[8], x[9],
        ));
        (
            q.to_rotation_matrix().into_inner(),
            v,
            Vector3::new(x[10], x[11], x[12]),
        )
    }
}

impl Quadrotor {
    /// Each rotor's thrust and torque at body state `x` (12 or 13 values), rotor speeds
    /// `omega` and wind `wind`: the propeller table at each hub's air velocity with
    /// `bemt`, else the ideal map `kb·ω²`, `kd·ω²`.
    pub(crate) fn rotor_forces<T: RealField + Copy>(
        &self,
        x: &[T],
        omega: [T; 4],
        wind: [T; 3],
    ) -> ([T; 4], [T; 4]) {
        let p = &self.params;
        let Some(table) = p.power.table() else {
            let (kb, kd): (T, T) = (real(p.frame.kb), real(p.frame.kd));
            return (omega.map(|w| kb * (w * w)), omega.map(|w| kd * (w * w)));
        };
        let (r, v, w) = kinematics(x);
        let v_a = r.transpose() * (v - Vector3::from(wind));
        let hubs = airframe::hub_positions(p.frame.l);
        let mut thrust = [T::zero(); 4];
        let mut torque = [T::zero(); 4];
        for i in 0..4 {
            let v_i = v_a + w.cross(&hubs[i].map(real::<T>));
            // The edgewise speed's magnitude, smoothed at 0 (1 µm/s) so that its
            // derivative stays finite.
            let tiny: T = real(1e-6);
            let edgewise = (v_i.x * v_i.x + v_i.y * v_i.y + tiny * tiny).sqrt();
            let (t, q) = table.loads(omega[i], v_i.z, edgewise, p.power.air_density);
            thrust[i] = t;
            torque[i] = q;
        }
        (thrust, torque)
    }

    /// The rotors' load on the body at body state `x`, rotor speeds `omega` and their
    /// rates `omega_dot`, wind `wind`, with the air when an aerodynamic effect is on.
    pub(crate) fn rotor_load<T: RealField + Copy>(
        &self,
        x: &[T],
        omega: [T; 4],
        omega_dot: [T; 4],
        wind: [T; 3],
    ) -> RotorLoad<T> {
        let p = &self.params;
        let mut load = if p.power.table().is_some() {
            let (thrust, torque) = self.rotor_forces(x, omega, wind);
            RotorLoad::with_rotors(&p.frame, p.rotor_inertia, omega, omega_dot, thrust, torque)
        } else {
            RotorLoad::new(&p.frame, p.rotor_inertia, omega, omega_dot)
        };
        load.air = self.air_at(wind);
        load
    }

    /// The motors' drive at state vector `x` (the body, rotor speeds, battery) and inputs.
    pub(crate) fn drive_at<T: RealField + Copy>(
        &self,
        x: &[T],
        cmd: [T; 4],
        throttle: [T; 4],
        wind: [T; 3],
    ) -> Drive<T> {
        let p = &self.params;
        let omega: [T; 4] = std::array::from_fn(|i| x[13 + i]);
        let (_, torque) = self.rotor_forces(&x[..13], omega, wind);
        let max: T = real(p.omega_max);
        p.power.drive(
            omega,
            torque,
            cmd.map(|c| c.max(T::zero()).min(max)),
            throttle,
            (x[17], x[18]),
            self.cut_off,
            p.rotor_inertia,
            p.motor_time_constant,
        )
    }
}
