//! A run: the communication points from start to stop, and the loop over them that
//! feeds every sample to the observers (result files, metrics, a live view).

use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Result, bail};

use crate::simulation::Simulation;

/// The communication points of a run: `steps` steps of `step` from `start`, then, when
/// `step` does not divide the interval, one shorter `last` step that ends at `stop`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    pub steps: u64,
    pub last: Option<f64>,
}

impl Plan {
    /// The plan for `start..stop` in steps of `step`. A last step shorter than `step` is
    /// only taken if every FMU can handle a variable communication step size;
    /// `fixed_step` names one that cannot.
    pub fn new(start: f64, stop: f64, step: f64, fixed_step: Option<&str>) -> Result<Plan> {
        for (name, v) in [("start", start), ("stop", stop), ("step", step)] {
            if !v.is_finite() {
                bail!("the {name} time must be a finite number (got {v})");
            }
        }
        if step <= 0.0 {
            bail!("the step must be > 0 (got {step})");
        }
        if stop <= start {
            bail!("the stop time must be after the start time (got start {start}, stop {stop})");
        }
        let ratio = (stop - start) / step;
        if ratio > 1e12 {
            bail!("{ratio:.3e} steps of {step} s: that is too many to run; use a larger --step");
        }
        let whole = ratio.round();
        // A ratio within rounding of a whole number: exact steps.
        if (ratio - whole).abs() <= 1e-9 * ratio.max(1.0) {
            return Ok(Plan {
                start,
                stop,
                step,
                steps: whole as u64,
                last: None,
            });
        }
        let steps = ratio.floor() as u64;
        let last = stop - (start + steps as f64 * step);
        if let Some(fmu) = fixed_step {
            bail!(
                "the step {step} s does not divide {start}..{stop} s ({ratio:.6} steps), and {fmu} cannot \
                 take a shorter last step (canHandleVariableCommunicationStepSize is false); choose a step that divides the run"
            );
        }
        Ok(Plan {
            start,
            stop,
            step,
            steps,
            last: Some(last),
        })
    }

    /// Communication steps in all.
    pub fn count(&self) -> u64 {
        self.steps + u64::from(self.last.is_some())
    }

    /// The time of communication point `k` (0 = start; the last is exactly `stop`).
    pub fn time(&self, k: u64) -> f64 {
        if k >= self.count() {
            self.stop
        } else {
            self.start + k as f64 * self.step
        }
    }

    /// The length of step `k` (from point k to k + 1).
    pub fn length(&self, k: u64) -> f64 {
        if k + 1 == self.count() {
            self.stop - self.time(k)
        } else {
            self.step
        }
    }

    /// "10000 steps of 0.001 s" or "3 steps of 3 s and one of 1 s".
    pub fn describe(&self) -> String {
        let plural = |n: u64| if n == 1 { "" } else { "s" };
        match self.last {
            None => format!(
                "{} step{} of {} s",
                self.steps,
                plural(self.steps),
                self.step
            ),
            Some(last) if self.steps == 0 => format!("1 step of {} s", seconds(last)),
            Some(last) => format!(
                "{} step{} of {} s and a last one of {} s",
                self.steps,
                plural(self.steps),
                self.step,
                seconds(last)
            ),
        }
    }
}

/// A computed duration for people: nine significant digits at most, so that the
/// rounding of `10 − 6666 · 0.0015` shows as 0.001.
pub fn seconds(x: f64) -> String {
    let text = format!("{:.*e}", 8, x);
    let value: f64 = text.parse().unwrap_or(x);
    format!("{value}")
}

/// What watches a run: gets every communication point's time and recorded row.
pub trait Observer {
    fn observe(&mut self, t: f64, row: &[f64]) -> Result<()>;

    /// The run has ended (done or interrupted) at `t` with `row`, the last point
    /// observed: an observer that skips points (a live view) shows this one.
    fn finish(&mut self, _t: f64, _row: &[f64]) -> Result<()> {
        Ok(())
    }

    /// Whether this observer ends the run at the point it last observed, and why (a
    /// crash with `quadfmu run --stop-on-crash`).
    fn ends_run(&self) -> Option<String> {
        None
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Communication steps completed.
    pub steps: u64,
    /// The time of the last recorded point.
    pub end: f64,
    /// Stopped early by `stop` (Ctrl-C).
    pub interrupted: bool,
    /// Ended early because an FMU asked to end the simulation: which, and when.
    pub ended: Option<(String, f64)>,
    /// Ended early because an observer said so ([`Observer::ends_run`]): why.
    pub stopped: Option<String>,
}

/// Runs `sim` (initialized) over `plan`, handing each point to the observers; checks
/// `stop` before each step. `progress` hears (steps done, time) after each step. On an
/// error the observers keep what they were given.
pub fn run(
    sim: &mut Simulation,
    plan: &Plan,
    observers: &mut [&mut dyn Observer],
    stop: &AtomicBool,
    progress: &mut dyn FnMut(u64, f64),
) -> Result<Outcome> {
    sim.start()?;
    // Every observer hears each point (`observe`), then the end (`finish`).
    type Hear = fn(&mut dyn Observer, f64, &[f64]) -> Result<()>;
    let tell = |sim: &mut Simulation, observers: &mut [&mut dyn Observer], t: f64, hear: Hear| {
        let row = sim.row();
        observers
            .iter_mut()
            .try_for_each(|o| hear(&mut **o, t, row))
    };
    let observe = |sim: &mut Simulation, observers: &mut [&mut dyn Observer], t: f64| {
        tell(sim, observers, t, |o, t, row| o.observe(t, row))
    };
    let finish = |sim: &mut Simulation, observers: &mut [&mut dyn Observer], t: f64| {
        tell(sim, observers, t, |o, t, row| o.finish(t, row))
    };
    observe(sim, observers, plan.start)?;
    let n = plan.count();
    for k in 0..n {
        if stop.load(Ordering::Relaxed) {
            finish(sim, observers, plan.time(k))?;
            return Ok(Outcome {
                steps: k,
                end: plan.time(k),
                interrupted: true,
                ended: None,
                stopped: None,
            });
        }
        let t = plan.time(k);
        sim.advance(t, plan.length(k))?;
        let next = plan.time(k + 1);
        // An FMU that asked to end the simulation inside this step did not reach `next`:
        // the run ends at `t`, already observed.
        if sim.ended_within(next) {
            finish(sim, observers, t)?;
            return Ok(Outcome {
                steps: k,
                end: t,
                interrupted: false,
                ended: sim.ended.clone(),
                stopped: None,
            });
        }
        observe(sim, observers, next)?;
        progress(k + 1, next);
        let stopped = observers.iter().find_map(|o| o.ends_run());
        if sim.ended.is_some() || stopped.is_some() {
            finish(sim, observers, next)?;
            return Ok(Outcome {
                steps: k + 1,
                end: next,
                interrupted: false,
                ended: sim.ended.clone(),
                stopped,
            });
        }
    }
    finish(sim, observers, plan.stop)?;
    Ok(Outcome {
        steps: n,
        end: plan.stop,
        interrupted: false,
        ended: None,
        stopped: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dividing_step_gives_whole_steps() {
        let p = Plan::new(0.0, 10.0, 1e-3, None).unwrap();
        assert_eq!((p.steps, p.last), (10_000, None));
        assert_eq!(p.time(10_000), 10.0);
        assert_eq!(p.describe(), "10000 steps of 0.001 s");
    }

    #[test]
    fn a_step_that_does_not_divide_ends_with_a_shorter_one_or_is_refused() {
        let p = Plan::new(0.0, 10.0, 3.0, None).unwrap();
        assert_eq!(p.steps, 3);
        assert!((p.last.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(p.count(), 4);
        assert_eq!(p.time(3), 9.0);
        assert!((p.length(3) - 1.0).abs() < 1e-12);
        assert_eq!(p.time(4), 10.0);
        assert_eq!(p.describe(), "3 steps of 3 s and a last one of 1 s");
        let p = Plan::new(0.0, 10.0, 0.0015, None).unwrap();
        assert_eq!(
            p.describe(),
            "6666 steps of 0.0015 s and a last one of 0.001 s"
        );
        let p = Plan::new(0.0, 0.4, 1.0, None).unwrap();
        assert_eq!(p.describe(), "1 step of 0.4 s");
        assert_eq!((p.steps, p.count()), (0, 1));
        assert!((p.length(0) - 0.4).abs() < 1e-15);
        let err = Plan::new(0.0, 10.0, 0.0015, Some("plant"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("does not divide") && err.contains("plant cannot"),
            "{err}"
        );
    }

    #[test]
    fn infinite_or_empty_runs_are_refused() {
        assert!(
            Plan::new(0.0, f64::INFINITY, 1e-3, None)
                .unwrap_err()
                .to_string()
                .contains("finite")
        );
        assert!(Plan::new(0.0, 1.0, 0.0, None).is_err());
        assert!(Plan::new(1.0, 1.0, 0.1, None).is_err());
        assert!(
            Plan::new(0.0, 1e20, 1e-3, None)
                .unwrap_err()
                .to_string()
                .contains("too many")
        );
    }
}
