//! Real timing in the loop, and its log: when each command took effect, decided by the wall
//! clock in a real-time run (`supervisor run --realtime`), and the same decisions replayed in the
//! deterministic lock-step.
//!
//! In a real-time run the plant steps on the wall clock and never waits for the controller: the
//! wall budget of step k is [w_k, w_k+1), w_k = t_k / rate after the start. At w_k it sends the
//! controller its measurement; at w_k+1, the step's deadline, it takes the newest command that has
//! arrived (zero-order hold) and steps the model over [t_k, t_k+1) with it. A command computed on
//! the measurement of step m that the plant first sees at the deadline of step a acts from step a:
//! its **command delay** is d = a − m steps (0: it came within its own step's budget, which is what
//! the lock-step assumes at every step). The controller runs free and computes on the newest
//! measurement it has, so a slow controller skips measurements, and a command that arrives in the
//! same step as a newer one never acts (superseded).
//!
//! Timing decides two things, and the [`CommandLog`] keeps both: for every control period the
//! step at which its command arrived (or that it never did), and the plant's overruns (steps that
//! started after their own deadline, with how late). That is all a rerun needs to reproduce the
//! run's numbers bit for bit: [`crate::plant_side::PlantSide`] replays a log in the lock-step
//! (the controller computes on the same measurements, each command is held from its logged
//! arrival), and the run loop writes the same log, the same `trace.csv` (with its
//! `command_delay` column) and the same `summary.json` again. A real-time run is not
//! repeatable; its replay is.
//!
//! The log's files: `commands.csv` (one row per control period) and `overruns.csv` (one row per
//! overrun) in the run's output directory ([`files`]).

pub mod files;

use serde::{Deserialize, Serialize};

/// The command acting at a step: the step of the measurement it was computed on, and its delay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Acting {
    /// The step m of the measurement the command was computed on.
    pub measurement_step: u64,
    /// d = a − m: how many steps after m it first acted.
    pub delay: u64,
}

/// Most commands that can arrive at one step: the length of the plant's command queue, which
/// refuses more (the plant takes every command that has arrived at every step).
pub const MAX_ARRIVALS: usize = 16;

/// The commands that arrived at one step: their control periods, oldest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arrivals {
    /// How many of `periods` hold one.
    pub count: u32,
    /// The control periods, oldest first, in `periods[..count]`.
    pub periods: [u64; MAX_ARRIVALS],
}

impl Default for Arrivals {
    fn default() -> Self {
        Self::NONE
    }
}

impl Arrivals {
    /// None arrived.
    pub const NONE: Self = Self {
        count: 0,
        periods: [0; MAX_ARRIVALS],
    };

    /// Adds the command of control period `period`; false when [`MAX_ARRIVALS`] have already
    /// arrived at this step, or `period` is not newer than the last (commands arrive in order).
    pub fn add(&mut self, period: u64) -> bool {
        let n = self.count as usize;
        if n >= MAX_ARRIVALS || (n > 0 && self.periods[n - 1] >= period) {
            return false;
        }
        self.periods[n] = period;
        self.count += 1;
        true
    }

    /// The control periods that arrived, oldest first.
    pub fn periods(&self) -> impl Iterator<Item = u64> + '_ {
        self.periods[..(self.count as usize).min(MAX_ARRIVALS)]
            .iter()
            .copied()
    }
}

/// What timing decided at one step, as the stepper reports it to the run loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepTiming {
    /// The command that acted at the step (none before the first arrived).
    pub acting: Option<Acting>,
    /// The commands that arrived at the step.
    pub arrived: Arrivals,
    /// How late the step started against the wall clock \[ns\], in a real-time run (`None` in a
    /// replay, which knows only the overruns).
    pub late_ns: Option<u64>,
    /// The step overran: it started after its own deadline, this late \[ns\].
    pub overrun_ns: Option<u64>,
}

/// A step that started after its own deadline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Overrun {
    /// The step k.
    pub step: u64,
    /// How late it started against its scheduled start w_k \[ns\] (more than one step budget).
    pub late_ns: u64,
}

/// What timing decided over a run ([module doc](self)): the arrival of every control period's
/// command and the overruns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandLog {
    /// Plant steps per control period.
    pub control_ratio: u64,
    /// Plant steps of the run.
    pub steps: u64,
    /// Per control period p (the measurement of step p·ratio): the step its command arrived at,
    /// `None` if it never did (the controller skipped the measurement, or answered after the run).
    pub arrivals: Vec<Option<u64>>,
    /// The steps that overran, in order.
    pub overruns: Vec<Overrun>,
}

impl CommandLog {
    /// The empty log of a run of `steps` plant steps, `control_ratio` a control period
    /// ([`crate::scenario::Scenario::control_ratio`]): no command has arrived; room for every
    /// control period allocated up front (observing a step allocates nothing but an overrun).
    pub fn new(steps: u64, control_ratio: u64) -> Self {
        let ratio = control_ratio.max(1);
        Self {
            control_ratio: ratio,
            steps,
            arrivals: vec![None; periods(steps, ratio) as usize],
            overruns: Vec::new(),
        }
    }

    /// Folds step `step`'s timing into the log.
    pub fn observe(&mut self, step: u64, timing: &StepTiming) {
        for p in timing.arrived.periods() {
            if let Some(slot) = self.arrivals.get_mut(p as usize) {
                *slot = Some(step);
            }
        }
        if let Some(late_ns) = timing.overrun_ns {
            self.overruns.push(Overrun { step, late_ns });
        }
    }

    /// Keeps what the log says of the first `steps` steps (a run that stopped there): the
    /// control periods whose measurement came before, and their arrivals.
    pub fn truncate(&mut self, steps: u64) {
        self.steps = self.steps.min(steps);
        self.arrivals
            .truncate(periods(self.steps, self.control_ratio) as usize);
        self.overruns.retain(|o| o.step < steps);
    }

    /// The measurement step of control period `p`.
    pub fn measurement_step(&self, p: u64) -> u64 {
        p * self.control_ratio
    }

    /// Per control period, the step its command first acted at: its arrival, unless a newer
    /// command arrived at the same step (superseded) or it never arrived.
    pub fn acting_steps(&self) -> impl Iterator<Item = Option<u64>> + '_ {
        self.arrivals.iter().enumerate().map(|(p, a)| {
            let a = (*a)?;
            let superseded = self.arrivals[p + 1..]
                .iter()
                .flatten()
                .next()
                .is_some_and(|next| *next == a);
            (!superseded).then_some(a)
        })
    }

    /// What the log says about the run, for `summary.json`.
    pub fn summary(&self) -> CommandTimingSummary {
        let mut histogram: Vec<u64> = Vec::new();
        let (mut acted, mut superseded, mut missing, mut sum) = (0u64, 0u64, 0u64, 0u64);
        for (p, (arrival, acting)) in self.arrivals.iter().zip(self.acting_steps()).enumerate() {
            match (arrival, acting) {
                (None, _) => missing += 1,
                (Some(_), None) => superseded += 1,
                (Some(_), Some(a)) => {
                    acted += 1;
                    let d = a - self.measurement_step(p as u64);
                    sum += d;
                    let d = d as usize;
                    if histogram.len() <= d {
                        histogram.resize(d + 1, 0);
                    }
                    histogram[d] += 1;
                }
            }
        }
        let quantile = |q: f64| -> Option<u64> {
            if acted == 0 {
                return None;
            }
            // The smallest delay that at least q of the acting commands had.
            let rank = ((q * acted as f64).ceil() as u64).max(1);
            let mut seen = 0;
            histogram.iter().enumerate().find_map(|(d, n)| {
                seen += n;
                (seen >= rank).then_some(d as u64)
            })
        };
        CommandTimingSummary {
            control_periods: self.arrivals.len() as u64,
            commands_acted: acted,
            commands_superseded: superseded,
            commands_never_arrived: missing,
            delay_steps_mean: if acted == 0 {
                0.0
            } else {
                sum as f64 / acted as f64
            },
            delay_steps_p50: quantile(0.5),
            delay_steps_p99: quantile(0.99),
            delay_steps_max: quantile(1.0),
            delay_steps_histogram: histogram,
            overruns: self.overruns.len() as u64,
            max_overrun_late_s: self
                .overruns
                .iter()
                .map(|o| o.late_ns)
                .max()
                .map_or(0.0, |ns| ns as f64 * 1e-9),
        }
    }
}

/// The log read step by step: what it says timing decided at each step, for a stepper that
/// replays a recording (whose records hold the truth, not the timing).
#[derive(Debug, Clone)]
pub struct LogCursor<'a> {
    log: &'a CommandLog,
    next_period: usize,
    next_overrun: usize,
    acting: Option<Acting>,
}

impl<'a> LogCursor<'a> {
    /// The cursor before step 0.
    pub fn new(log: &'a CommandLog) -> Self {
        Self {
            log,
            next_period: 0,
            next_overrun: 0,
            acting: None,
        }
    }

    /// What the log says of step `k` (steps in order from 0).
    pub fn step(&mut self, k: u64) -> StepTiming {
        let mut arrived = Arrivals::NONE;
        while let Some(slot) = self.log.arrivals.get(self.next_period) {
            match slot {
                None if self.log.measurement_step(self.next_period as u64) <= k => {}
                Some(a) if *a <= k => {
                    arrived.add(self.next_period as u64);
                    let m = self.log.measurement_step(self.next_period as u64);
                    self.acting = Some(Acting {
                        measurement_step: m,
                        delay: k - m,
                    });
                }
                _ => break,
            }
            self.next_period += 1;
        }
        let overrun_ns = match self.log.overruns.get(self.next_overrun) {
            Some(o) if o.step == k => {
                self.next_overrun += 1;
                Some(o.late_ns)
            }
            _ => None,
        };
        StepTiming {
            acting: self.acting,
            arrived,
            late_ns: None,
            overrun_ns,
        }
    }
}

/// Control periods of a run of `steps` plant steps, `ratio` steps each (the controller computes
/// at steps 0, ratio, 2·ratio, …).
pub fn periods(steps: u64, ratio: u64) -> u64 {
    steps.div_ceil(ratio.max(1))
}

/// What timing decided over a run, in `summary.json` (`command_timing`) and `timing.json`:
/// the same in a real-time run and in its replay.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandTimingSummary {
    /// Control periods of the run.
    pub control_periods: u64,
    /// Commands that acted.
    pub commands_acted: u64,
    /// Commands that arrived in the same step as a newer one, and never acted.
    pub commands_superseded: u64,
    /// Control periods whose command never arrived (the controller skipped the measurement, or
    /// answered after the run).
    pub commands_never_arrived: u64,
    /// Mean command delay of the commands that acted \[steps\].
    pub delay_steps_mean: f64,
    /// Median command delay \[steps\] (`null` if no command acted).
    pub delay_steps_p50: Option<u64>,
    /// 99th percentile of the command delay \[steps\].
    pub delay_steps_p99: Option<u64>,
    /// Longest command delay \[steps\].
    pub delay_steps_max: Option<u64>,
    /// Commands that acted with a delay of 0, 1, 2, … steps.
    pub delay_steps_histogram: Vec<u64>,
    /// Steps that started after their own deadline.
    pub overruns: u64,
    /// The latest start of an overrun step against its schedule \[s\] (0 without overruns).
    pub max_overrun_late_s: f64,
}

/// `timing.json`'s `realtime`: how a real-time run met the wall clock.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RealtimeTiming {
    /// Simulated seconds per wall second (`null` in a replay, which keeps no wall clock).
    pub rate: Option<f64>,
    /// The wall budget of one step, h / rate \[s\].
    pub step_budget_s: Option<f64>,
    /// What timing decided, as in `summary.json`.
    pub command_timing: CommandTimingSummary,
    /// How late each step started against its schedule w_k (a real-time run only).
    pub step_start_lateness: Option<crate::record::latency::Latency>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(ratio: u64, steps: u64, arrivals: Vec<Option<u64>>) -> CommandLog {
        CommandLog {
            control_ratio: ratio,
            steps,
            arrivals,
            overruns: vec![],
        }
    }

    #[test]
    fn arrivals_list_periods_oldest_first_up_to_the_queue() {
        let mut a = Arrivals::NONE;
        assert!(a.add(5));
        assert!(a.add(700));
        assert!(!a.add(700), "a period arrives once");
        assert_eq!(a.periods().collect::<Vec<_>>(), vec![5, 700]);
        let mut b = Arrivals::NONE;
        for p in 0..MAX_ARRIVALS as u64 {
            assert!(b.add(p));
        }
        assert!(!b.add(99), "more than the queue holds");
    }

    #[test]
    fn a_command_arriving_with_a_newer_one_never_acts() {
        // Ratio 2: periods measure at steps 0, 2, 4, 6. Period 1's command arrives at step 5
        // together with period 2's: only period 2's acts (delay 1); period 0 acts at once
        // (delay 0); period 3 never arrives.
        let l = log(2, 8, vec![Some(0), Some(5), Some(5), None]);
        assert_eq!(
            l.acting_steps().collect::<Vec<_>>(),
            vec![Some(0), None, Some(5), None]
        );
        let s = l.summary();
        assert_eq!(
            (
                s.commands_acted,
                s.commands_superseded,
                s.commands_never_arrived
            ),
            (2, 1, 1)
        );
        assert_eq!(s.delay_steps_histogram, vec![1, 1]);
        assert_eq!(s.delay_steps_mean, 0.5);
        assert_eq!((s.delay_steps_p50, s.delay_steps_max), (Some(0), Some(1)));
    }
}
