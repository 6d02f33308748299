//! A Model Exchange FMU in a co-simulation: the master integrates its continuous states
//! over each communication step with its inputs held, as a Co-Simulation FMU would itself.
//!
//! Two solvers ([`Solver`]):
//! - `rk4` (the default): classical RK4 with sub-steps no longer than [`MAX_STEP`] (1 ms;
//!   a shorter communication step is one sub-step) — the integrator quadfmu's own
//!   Co-Simulation plant uses, so the two agree to round-off. Event indicators are read
//!   after every sub-step; a sign change is handled at the end of that sub-step (an event
//!   is placed within one sub-step of where it happens).
//! - `dopri5`: Dormand–Prince 5(4), adaptive, with a relative tolerance (and an absolute
//!   one a hundredth of it): the error of each step is estimated from the embedded 4th-order
//!   solution and the step size follows it. A sign change of an event indicator within an
//!   accepted step is located by bisection, each trial a fresh Dormand–Prince step from the
//!   step's start, to 1e-10 s; the step then ends just past the crossing. Written here (not
//!   a crate's) because each stage is a round trip through the FMU that may fail, and the
//!   event location re-steps from a saved point, which the ODE crates' closures do not offer.
//!
//! At an event (a sign change, `fmi2CompletedIntegratorStep` asking, or a time event
//! reached — steps end on `nextEventTime`): Event Mode, `fmi2NewDiscreteStates` until the
//! FMU needs no more, the states read back if they changed, Continuous-Time Mode again.
//!
//! FMI 2.0 and FMI 3.0 Model Exchange FMUs are integrated alike (rust-fmi's
//! `FmiModelExchange` covers both); only the functions' names in messages differ
//! (`fmi3UpdateDiscreteStates`, `fmi3GetContinuousStateDerivatives`, …).

use anyhow::{Result, anyhow};
use fmi::EventFlags;
use fmi::traits::{FmiInstance, FmiModelExchange, FmiStatus};

pub const MAX_STEP: f64 = 1e-3;

/// How the master integrates a Model Exchange FMU.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Solver {
    /// Classical RK4, sub-steps of at most [`MAX_STEP`].
    #[default]
    Rk4,
    /// Dormand–Prince 5(4) with this relative tolerance; events located.
    Dopri5 { tolerance: f64 },
}

/// How closely the Dormand–Prince solver locates an event in time (s).
const EVENT_RESOLUTION: f64 = 1e-10;

/// The names of the Model Exchange functions in one FMI version, for messages.
pub struct Names {
    set_time: &'static str,
    set_states: &'static str,
    get_states: &'static str,
    derivatives: &'static str,
    indicators: &'static str,
    update: &'static str,
    event_mode: &'static str,
    continuous_mode: &'static str,
    completed: &'static str,
}

pub const FMI2: Names = Names {
    set_time: "fmi2SetTime",
    set_states: "fmi2SetContinuousStates",
    get_states: "fmi2GetContinuousStates",
    derivatives: "fmi2GetDerivatives",
    indicators: "fmi2GetEventIndicators",
    update: "fmi2NewDiscreteStates",
    event_mode: "fmi2EnterEventMode",
    continuous_mode: "fmi2EnterContinuousTimeMode",
    completed: "fmi2CompletedIntegratorStep",
};

pub const FMI3: Names = Names {
    set_time: "fmi3SetTime",
    set_states: "fmi3SetContinuousStates",
    get_states: "fmi3GetContinuousStates",
    derivatives: "fmi3GetContinuousStateDerivatives",
    indicators: "fmi3GetEventIndicators",
    update: "fmi3UpdateDiscreteStates",
    event_mode: "fmi3EnterEventMode",
    continuous_mode: "fmi3EnterContinuousTimeMode",
    completed: "fmi3CompletedIntegratorStep",
};

pub struct Integrated<I> {
    pub instance: I,
    names: &'static Names,
    x: Vec<f64>,
    z: Vec<f64>,
    next_event: Option<f64>,
    /// The time at which the FMU asked to end the simulation (terminateSimulation).
    pub ended: Option<f64>,
    solver: Solver,
    /// Dormand–Prince: the step size the last step proposed.
    proposed: f64,
}

/// The Dormand–Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order solution minus the embedded 4th-order one (the 5th-order weights are A's
/// last row: first same as last).
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// One Dormand–Prince step of `f` from `(t, x)` (with `k1 = f(t, x)`) over `h`: the
/// 5th-order solution and the error estimate's norm (≤ 1: within tolerance).
pub fn dopri_step(
    f: &mut impl FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    t: f64,
    x: &[f64],
    k1: &[f64],
    h: f64,
    tolerance: f64,
) -> Result<(Vec<f64>, f64)> {
    let n = x.len();
    let mut k = vec![k1.to_vec()];
    let mut y = vec![0.0; n];
    for i in 1..7 {
        for j in 0..n {
            y[j] = x[j] + h * (0..i).map(|s| A[i][s] * k[s][j]).sum::<f64>();
        }
        let mut ki = vec![0.0; n];
        f(t + C[i] * h, &y, &mut ki)?;
        k.push(ki);
    }
    // Stage 7 is at the 5th-order solution (y holds it after i = 6).
    let atol = tolerance * 1e-2;
    let mut sum = 0.0;
    for j in 0..n {
        let e = h * (0..7).map(|s| E[s] * k[s][j]).sum::<f64>();
        let scale = atol + tolerance * x[j].abs().max(y[j].abs());
        sum += (e / scale).powi(2);
    }
    let err = if n == 0 { 0.0 } else { (sum / n as f64).sqrt() };
    Ok((y, err))
}

fn ok<R, E: std::fmt::Display>(r: std::result::Result<R, E>, what: &str) -> Result<R> {
    r.map_err(|e| anyhow!("{what} failed ({e})"))
}

impl<I> Integrated<I>
where
    I: FmiModelExchange,
    <<I as FmiInstance>::Status as FmiStatus>::Err: std::fmt::Display,
{
    pub fn new(
        instance: I,
        names: &'static Names,
        states: usize,
        indicators: usize,
        solver: Solver,
    ) -> Self {
        Integrated {
            instance,
            names,
            x: vec![0.0; states],
            z: vec![0.0; indicators],
            next_event: None,
            ended: None,
            solver,
            proposed: MAX_STEP,
        }
    }

    /// After fmi2ExitInitializationMode (the FMU is in Event Mode): the event iteration,
    /// then Continuous-Time Mode with the states and indicators read.
    pub fn start(&mut self, t: f64) -> Result<()> {
        self.settle(t)?;
        if self.ended.is_some() {
            return Ok(());
        }
        ok(
            self.instance.enter_continuous_time_mode(),
            self.names.continuous_mode,
        )?;
        self.read_states()?;
        self.indicators()?;
        Ok(())
    }

    /// The states from the FMU. Not called without states: an FMU may refuse the call
    /// then (the FMI 3.0 Reference FMUs do).
    fn read_states(&mut self) -> Result<()> {
        if !self.x.is_empty() {
            ok(
                self.instance.get_continuous_states(&mut self.x),
                self.names.get_states,
            )?;
        }
        Ok(())
    }

    /// The time and states `x` to the FMU (no states: the time alone).
    fn at(&mut self, t: f64, x: &[f64]) -> Result<()> {
        ok(self.instance.set_time(t), self.names.set_time)?;
        if !x.is_empty() {
            ok(
                self.instance.set_continuous_states(x),
                self.names.set_states,
            )?;
        }
        Ok(())
    }

    /// fmi2NewDiscreteStates (fmi3UpdateDiscreteStates) until no new discrete states are
    /// needed, at `t`; a request to end the simulation ends it there.
    fn settle(&mut self, t: f64) -> Result<bool> {
        let mut changed = false;
        for _ in 0..100 {
            let mut flags = EventFlags::default();
            ok(
                self.instance.update_discrete_states(&mut flags),
                self.names.update,
            )?;
            changed |= flags.values_of_continuous_states_changed;
            self.next_event = flags.next_event_time;
            if flags.terminate_simulation {
                self.ended = Some(t);
                return Ok(changed);
            }
            if !flags.discrete_states_need_update {
                return Ok(changed);
            }
        }
        Err(anyhow!(
            "the event iteration did not settle in 100 {}",
            self.names.update
        ))
    }

    fn indicators(&mut self) -> Result<()> {
        if !self.z.is_empty() {
            let computed = ok(
                self.instance.get_event_indicators(&mut self.z),
                self.names.indicators,
            )?;
            if !computed {
                return Err(anyhow!(
                    "{} failed (Discard: the FMU could not compute them)",
                    self.names.indicators
                ));
            }
        }
        Ok(())
    }

    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<()> {
        self.at(t, x)?;
        if dx.is_empty() {
            return Ok(());
        }
        ok(
            self.instance.get_continuous_state_derivatives(dx),
            self.names.derivatives,
        )
        .map(|_| ())
    }

    /// An event at the current time: Event Mode and back.
    fn event(&mut self, t: f64) -> Result<()> {
        ok(self.instance.enter_event_mode(), self.names.event_mode)?;
        let changed = self.settle(t)?;
        if self.ended.is_some() {
            // It stays in Event Mode, from which it is terminated.
            return Ok(());
        }
        if changed {
            self.read_states()?;
        }
        ok(
            self.instance.enter_continuous_time_mode(),
            self.names.continuous_mode,
        )?;
        self.indicators()
    }

    /// Integrates from `t` over `h` with the inputs as set.
    pub fn step(&mut self, t: f64, h: f64) -> Result<()> {
        if self.ended.is_some() {
            return Ok(());
        }
        match self.solver {
            Solver::Rk4 => self.step_rk4(t, h),
            Solver::Dopri5 { tolerance } => self.step_dopri(t, h, tolerance),
        }
    }

    /// The states `x` at `t` given to the FMU, its indicators read; whether one changed sign
    /// from `before`.
    fn crossed_at(&mut self, t: f64, x: &[f64], before: &[f64]) -> Result<bool> {
        self.at(t, x)?;
        self.indicators()?;
        Ok(before
            .iter()
            .zip(&self.z)
            .any(|(a, b)| (*a > 0.0) != (*b > 0.0)))
    }

    /// The step accepted at `t1` (states `self.x` set): completed-step, events.
    fn accepted(&mut self, t1: f64, crossed: bool) -> Result<()> {
        let (mut enter, mut terminate) = (false, false);
        ok(
            self.instance
                .completed_integrator_step(true, &mut enter, &mut terminate),
            self.names.completed,
        )?;
        if terminate {
            self.ended = Some(t1);
            return Ok(());
        }
        let timed = self.next_event.is_some_and(|te| te <= t1 + 1e-12);
        if crossed || enter || timed {
            self.event(t1)?;
        }
        Ok(())
    }

    /// One Dormand–Prince step of the FMU's equations from `(t, x)` over `h`.
    fn dopri_trial(
        &mut self,
        t: f64,
        x: &[f64],
        k1: &[f64],
        h: f64,
        tolerance: f64,
    ) -> Result<(Vec<f64>, f64)> {
        let mut f = |t: f64, x: &[f64], dx: &mut [f64]| self.derivatives(t, x, dx);
        dopri_step(&mut f, t, x, k1, h, tolerance)
    }

    fn step_dopri(&mut self, t: f64, h: f64, tolerance: f64) -> Result<()> {
        let n = self.x.len();
        let end = t + h;
        let mut now = t;
        let mut k1 = vec![0.0; n];
        let mut tries = 0usize;
        while now < end - 1e-12 * end.abs().max(1.0) {
            let x0 = self.x.clone();
            self.derivatives(now, &x0, &mut k1)?;
            let mut dt = self.proposed.min(end - now);
            if let Some(te) = self.next_event.filter(|te| *te > now) {
                dt = dt.min(te - now);
            }
            let (y, err) = self.dopri_trial(now, &x0, &k1, dt, tolerance)?;
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            if err > 1.0 {
                self.proposed = dt * factor;
                tries += 1;
                if self.proposed < 1e-14 * now.abs().max(1.0) || tries > 10_000 {
                    return Err(anyhow!(
                        "Dormand–Prince: no step meets the tolerance {tolerance} at t = {now}"
                    ));
                }
                continue;
            }
            if let Some(bad) = y.iter().position(|v| !v.is_finite()) {
                return Err(anyhow!("state {bad} became non-finite at t = {}", now + dt));
            }
            let before = self.z.clone();
            let t1 = if dt == end - now { end } else { now + dt };
            let mut crossed = self.crossed_at(t1, &y, &before)?;
            let (mut stop, mut x1) = (t1, y);
            if crossed {
                // Bisect for the first crossing: `lo` has none, `hi` has one.
                let (mut lo, mut hi) = (0.0, dt);
                while hi - lo > EVENT_RESOLUTION {
                    let mid = 0.5 * (lo + hi);
                    let (ym, _) = self.dopri_trial(now, &x0, &k1, mid, tolerance)?;
                    if self.crossed_at(now + mid, &ym, &before)? {
                        (hi, x1) = (mid, ym);
                    } else {
                        lo = mid;
                    }
                }
                stop = now + hi;
                crossed = self.crossed_at(stop, &x1, &before)?;
            }
            self.x = x1;
            self.accepted(stop, crossed)?;
            if self.ended.is_some() {
                return Ok(());
            }
            now = stop;
            self.proposed = if stop < t1 {
                self.proposed
            } else {
                dt * factor
            };
        }
        Ok(())
    }

    fn step_rk4(&mut self, t: f64, h: f64) -> Result<()> {
        let n = self.x.len();
        let subs = (h / MAX_STEP).ceil().max(1.0) as usize;
        let s = h / subs as f64;
        let (mut k1, mut k2, mut k3, mut k4) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut y = vec![0.0; n];
        for i in 0..subs {
            let t0 = t + i as f64 * s;
            let x = self.x.clone();
            self.derivatives(t0, &x, &mut k1)?;
            (0..n).for_each(|j| y[j] = x[j] + s / 2.0 * k1[j]);
            self.derivatives(t0 + s / 2.0, &y, &mut k2)?;
            (0..n).for_each(|j| y[j] = x[j] + s / 2.0 * k2[j]);
            self.derivatives(t0 + s / 2.0, &y, &mut k3)?;
            (0..n).for_each(|j| y[j] = x[j] + s * k3[j]);
            self.derivatives(t0 + s, &y, &mut k4)?;
            for j in 0..n {
                self.x[j] = x[j] + s / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            if let Some(bad) = self.x.iter().position(|v| !v.is_finite()) {
                return Err(anyhow!("state {bad} became non-finite at t = {}", t0 + s));
            }
            let t1 = if i + 1 == subs { t + h } else { t0 + s };
            let (before, x1) = (self.z.clone(), self.x.clone());
            let crossed = self.crossed_at(t1, &x1, &before)?;
            self.accepted(t1, crossed)?;
            if self.ended.is_some() {
                return Ok(());
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decay(_t: f64, x: &[f64], dx: &mut [f64]) -> Result<()> {
        dx[0] = -x[0];
        Ok(())
    }

    /// One step of x' = −x is e^(−h) to the method's 5th order, and the error estimate
    /// scales as h⁵ (halving h divides it by about 32).
    #[test]
    fn a_dormand_prince_step_is_fifth_order() {
        let mut f = decay;
        let step = |h: f64| {
            let mut f = decay;
            dopri_step(&mut f, 0.0, &[1.0], &[-1.0], h, 1e-12).unwrap()
        };
        let (y, err) = step(0.1);
        assert!((y[0] - (-0.1f64).exp()).abs() < 1e-9, "{}", y[0]);
        let (_, half) = step(0.05);
        let ratio = err / half;
        assert!((20.0..45.0).contains(&ratio), "{ratio}");
        let (y, _) = dopri_step(&mut f, 0.0, &[1.0], &[-1.0], 0.0, 1e-8).unwrap();
        assert_eq!(y[0], 1.0);
    }

    /// The harmonic oscillator over a period in steps the error estimate accepts at
    /// tolerance 1e-10: back at the start to about that tolerance.
    #[test]
    fn adaptive_steps_keep_the_oscillator_on_its_circle() {
        let mut f = |_t: f64, x: &[f64], dx: &mut [f64]| {
            dx[0] = x[1];
            dx[1] = -x[0];
            Ok(())
        };
        let (mut t, mut x, mut h): (f64, Vec<f64>, f64) = (0.0, vec![1.0, 0.0], 0.1);
        let period = 2.0 * std::f64::consts::PI;
        while t < period {
            let dt = h.min(period - t);
            let k1 = vec![x[1], -x[0]];
            let (y, err) = dopri_step(&mut f, t, &x, &k1, dt, 1e-10).unwrap();
            h = dt * (0.9 * err.max(1e-12).powf(-0.2)).clamp(0.2, 5.0);
            if err <= 1.0 {
                (t, x) = (t + dt, y);
            }
        }
        assert!((x[0] - 1.0).abs() < 1e-8 && x[1].abs() < 1e-8, "{x:?}");
    }
}
