//! The step interface: what the run loop asks of whatever runs the plant and the controller (in
//! this process, in two other processes, or a recording), and what it gets back.
//!
//! A leaf: it knows the models' types and nothing of the loop, the recording or the transport,
//! so everything that implements or records a step depends on it, and it on none of them.

use controller::{DriverRequest, Telemetry};
use plant::{Effectiveness, TruthState};

/// The plant's secrets at a step: what the scenario's events have set so far. The controller
/// never sees them (no oracle); the allocator has to learn their effect.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Secrets {
    /// Actuator effectiveness per wheel (steering, torque, suspension), in [0, 1].
    pub effectiveness: Effectiveness,
    /// Road grip (longitudinal, lateral) per wheel, 1 nominal.
    pub grip: [[f64; 2]; 4],
}

impl Default for Secrets {
    /// Healthy actuators on a nominal road.
    fn default() -> Self {
        Self {
            effectiveness: Effectiveness::default(),
            grip: [[1.0; 2]; 4],
        }
    }
}

/// What the run loop asks of a stepper at step k.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepRequest {
    /// The step index k.
    pub step: u64,
    /// t_k = k·h \[s\].
    pub time: f64,
    /// The driver's request at t_k.
    pub driver: DriverRequest,
    /// Whether the controller computes at this step (every control period).
    pub control: bool,
    /// The plant's secrets over the step.
    pub secrets: Secrets,
}

/// Why a stepper could not complete a step.
#[derive(Debug)]
pub enum StepFailed {
    /// The plant's step failed (a state turned non-finite or left its range): the plant's
    /// message, which names the step, the time and the state variable. It is text because it
    /// may come from another process.
    Plant(String),
    /// The process runtime failed: a process died, exited or hung, the transport failed, or the
    /// run was interrupted while waiting for a process.
    Runtime(Box<dyn std::error::Error + Send + Sync>),
}

/// Plant and controller, wherever they run: the run loop's view of them.
pub trait Stepper {
    /// The truth before step 0.
    fn initial(&mut self) -> TruthState;
    /// Runs step k; returns the truth after it and the telemetry of the command that acted.
    fn step(&mut self, request: &StepRequest) -> Result<(TruthState, Telemetry), StepFailed>;
    /// Ends the run: stops the processes (nothing to do in-process).
    fn finish(&mut self) {}
    /// Checks, between steps (while the run is paused), that whatever runs the steps can still
    /// run them: a process that died during a pause is reported then, not at the resume.
    fn check(&mut self) -> Result<(), StepFailed> {
        Ok(())
    }
    /// The wall time of the hand-offs to the controller, where they cross processes.
    fn handoff(&self) -> Option<crate::record::latency::Latency> {
        None
    }
    /// Whether timing decides when commands act: a real-time run, or the replay of one
    /// ([`crate::realtime`]); then [`Self::timing`] says what it decided at each step.
    fn timed(&self) -> bool {
        false
    }
    /// What timing decided at the last step ([`Self::timed`] runs only).
    fn timing(&self) -> Option<crate::realtime::StepTiming> {
        None
    }
    /// The rate of a real-time run (simulated seconds per wall second).
    fn realtime_rate(&self) -> Option<f64> {
        None
    }
}
