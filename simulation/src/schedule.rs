//! What step k asks of the plant, as a function of the scenario and k alone: the time
//! t_k = k·h (computed, never accumulated), the driver's request at t_k, the secrets the events
//! have set by then, and whether the controller computes at this step (every control period).
//!
//! The run loop and the plant process both take their requests from a [`Schedule`], so the plant
//! process can drive its own steps (it holds the resolved run) while the supervisor records beside
//! it, and the two agree to the bit on every request without sending one.

use crate::scenario::Scenario;
use crate::step::{Secrets, StepRequest};

/// The requests of a run, step after step.
#[derive(Debug, Clone)]
pub struct Schedule<'a> {
    scenario: &'a Scenario,
    ratio: u64,
    next_event: usize,
    secrets: Secrets,
    controller_steps: u64,
    next_step: u64,
}

impl<'a> Schedule<'a> {
    /// The schedule of `scenario` from step 0.
    pub fn new(scenario: &'a Scenario) -> Self {
        Self {
            scenario,
            ratio: scenario.control_ratio(),
            next_event: 0,
            secrets: Secrets::default(),
            controller_steps: 0,
            next_step: 0,
        }
    }

    /// The request of the next step (0, 1, 2, ... in order).
    pub fn next_request(&mut self) -> StepRequest {
        let k = self.next_step;
        self.next_step += 1;
        let t = k as f64 * self.scenario.step;
        self.next_event =
            self.scenario
                .closed_loop
                .apply_events(&mut self.secrets, t, self.next_event);
        let control = k.is_multiple_of(self.ratio);
        self.controller_steps += u64::from(control);
        StepRequest {
            step: k,
            time: t,
            driver: self.scenario.driver_at(t),
            control,
            secrets: self.secrets,
        }
    }

    /// Events applied up to the last request.
    pub fn events_applied(&self) -> usize {
        self.next_event
    }

    /// Control periods up to the last request.
    pub fn controller_steps(&self) -> u64 {
        self.controller_steps
    }

    /// The index of the next request.
    pub fn next_step(&self) -> u64 {
        self.next_step
    }
}
