//! A Model Exchange FMU in a co-simulation: the master integrates its continuous states
//! over each communication step with its inputs held, as a Co-Simulation FMU would itself.
//!
//! The solver is classical RK4 with sub-steps no longer than `max_step` (1 ms; a shorter
//! communication step is one sub-step) — the integrator quadfmu's own Co-Simulation
//! plant uses, so the two agree to round-off. Event indicators are read after every
//! sub-step; a sign change (or `fmi2CompletedIntegratorStep` asking for it) is handled at
//! the end of that sub-step: Event Mode, `fmi2NewDiscreteStates` until the FMU needs no
//! more, the states read back if they changed, Continuous-Time Mode again. (An event is
//! thus placed within one sub-step of where it happens; no root finding.) Time events
//! (`nextEventTime`) are taken at the sub-step that reaches them.

use anyhow::{Result, anyhow};
use fmi::EventFlags;
use fmi::ME;
use fmi::fmi2::instance::{Instance, ModelExchange};

pub const MAX_STEP: f64 = 1e-3;

pub struct Integrated {
    pub instance: Instance<ME>,
    x: Vec<f64>,
    z: Vec<f64>,
    next_event: Option<f64>,
}

type Status = std::result::Result<fmi::fmi2::Fmi2Res, fmi::fmi2::Fmi2Error>;

fn ok(r: Status, what: &str) -> Result<()> {
    r.map(|_| ()).map_err(|e| anyhow!("{what} failed ({e})"))
}

impl Integrated {
    pub fn new(instance: Instance<ME>, states: usize, indicators: usize) -> Self {
        Integrated {
            instance,
            x: vec![0.0; states],
            z: vec![0.0; indicators],
            next_event: None,
        }
    }

    /// After fmi2ExitInitializationMode (the FMU is in Event Mode): the event iteration,
    /// then Continuous-Time Mode with the states and indicators read.
    pub fn start(&mut self) -> Result<()> {
        self.settle()?;
        ok(
            self.instance.enter_continuous_time_mode(),
            "fmi2EnterContinuousTimeMode",
        )?;
        ok(
            self.instance.get_continuous_states(&mut self.x),
            "fmi2GetContinuousStates",
        )?;
        self.indicators()?;
        Ok(())
    }

    /// fmi2NewDiscreteStates until no new discrete states are needed.
    fn settle(&mut self) -> Result<bool> {
        let mut changed = false;
        for _ in 0..100 {
            let mut flags = EventFlags::default();
            ok(
                self.instance.new_discrete_states(&mut flags),
                "fmi2NewDiscreteStates",
            )?;
            changed |= flags.values_of_continuous_states_changed;
            self.next_event = flags.next_event_time;
            if flags.terminate_simulation {
                return Err(anyhow!("the FMU asked to terminate the simulation"));
            }
            if !flags.discrete_states_need_update {
                return Ok(changed);
            }
        }
        Err(anyhow!(
            "the event iteration did not settle in 100 fmi2NewDiscreteStates"
        ))
    }

    fn indicators(&mut self) -> Result<()> {
        if !self.z.is_empty() {
            self.instance
                .get_event_indicators(&mut self.z)
                .map(|_| ())
                .map_err(|e| anyhow!("fmi2GetEventIndicators failed ({e})"))?;
        }
        Ok(())
    }

    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<()> {
        ok(self.instance.set_time(t), "fmi2SetTime")?;
        ok(
            self.instance.set_continuous_states(x),
            "fmi2SetContinuousStates",
        )?;
        ok(self.instance.get_derivatives(dx), "fmi2GetDerivatives")
    }

    /// An event at the current time: Event Mode and back.
    fn event(&mut self) -> Result<()> {
        ok(self.instance.enter_event_mode(), "fmi2EnterEventMode")?;
        if self.settle()? {
            ok(
                self.instance.get_continuous_states(&mut self.x),
                "fmi2GetContinuousStates",
            )?;
        }
        ok(
            self.instance.enter_continuous_time_mode(),
            "fmi2EnterContinuousTimeMode",
        )?;
        self.indicators()
    }

    /// Integrates from `t` over `h` with the inputs as set.
    pub fn step(&mut self, t: f64, h: f64) -> Result<()> {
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
            ok(self.instance.set_time(t1), "fmi2SetTime")?;
            ok(
                self.instance.set_continuous_states(&self.x),
                "fmi2SetContinuousStates",
            )?;
            let before = self.z.clone();
            self.indicators()?;
            let crossed = before
                .iter()
                .zip(&self.z)
                .any(|(a, b)| (*a > 0.0) != (*b > 0.0));
            let (mut enter, mut terminate) = (false, false);
            ok(
                self.instance
                    .completed_integrator_step(true, &mut enter, &mut terminate),
                "fmi2CompletedIntegratorStep",
            )?;
            if terminate {
                return Err(anyhow!("the FMU asked to terminate the simulation"));
            }
            let timed = self.next_event.is_some_and(|te| te <= t1 + 1e-12);
            if crossed || enter || timed {
                self.event()?;
            }
        }
        Ok(())
    }
}
