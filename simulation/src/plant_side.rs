//! The plant's side of one step, written once: the in-process run and the plant process both
//! call [`PlantSide::step`], so the order of every operation that determinism rests on is the
//! same code in both, and only the way the controller is reached differs (a function call, or a
//! measurement sample out and a command sample back).
//!
//! At step k: set the plant's secrets (effectiveness, grip), put the measurement and the
//! driver's request on the sensor bus (the [`Link`]'s delay), and on a control step hand what
//! the bus delivers to the controller; hold its command until the next control step, pass it
//! through the actuator delay, and step the model over [t_k, t_k+1).

use crate::build::{self, BuildError};
use crate::link::{Link, Sensed};
use crate::realtime::{Acting, Arrivals, CommandLog, StepTiming};
use crate::scenario::Scenario;
use crate::step::StepRequest;
use controller::{DriverRequest, Telemetry};
use plant::{Plant, PlantInput, SensorMeasurement, StepError, TruthState};
use std::collections::VecDeque;

/// Why the plant side of a step failed.
#[derive(Debug)]
pub enum PlantStepError<E> {
    /// The controller could not be reached or did not answer (another process's fault).
    Controller(E),
    /// The model's step failed (a state turned non-finite or left its range).
    Plant(StepError),
    /// The controller's command holds a value that is not finite (the message names it); the
    /// model is not stepped with it.
    Command(String),
    /// The recording this run replays stopped at this step, for this reason (a Ctrl-C, a
    /// process that died): the rerun stops there too.
    Replayed(String),
}

impl<E: std::fmt::Display> std::fmt::Display for PlantStepError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Controller(e) => e.fmt(f),
            Self::Plant(e) => e.fmt(f),
            Self::Command(m) | Self::Replayed(m) => f.write_str(m),
        }
    }
}

/// The first value of a command that is not finite, named as the trace names the actuators.
fn non_finite_command(u: &PlantInput) -> Option<(String, f64)> {
    let groups = [
        ("steer", &u.steer),
        ("torque", &u.wheel_torque),
        ("brake", &u.brake_torque),
        ("suspension_force", &u.suspension_force),
        ("road_height", &u.road_height),
    ];
    if !u.central_torque.is_finite() {
        return Some(("central_torque".into(), u.central_torque));
    }
    groups.iter().find_map(|(name, values)| {
        let i = values.iter().position(|x| !x.is_finite())?;
        Some((format!("{name}_{}", i + 1), values[i]))
    })
}

/// The plant, its delay lines and the command it holds between control steps.
pub struct PlantSide {
    plant: Plant,
    link: Link,
    command: PlantInput,
    telemetry: Telemetry,
    acting: Option<Acting>,
    /// The timing of a real-time run, replayed (the scenario's `replayed_timing`).
    replay: Option<Replay>,
    /// What timing decided at the last step (in a replay).
    timing: StepTiming,
    /// Where the recording this run replays stopped, and why.
    stop: Option<(u64, String)>,
}

/// A command computed in the replay of a real-time run, waiting for its logged arrival.
#[derive(Debug, Clone, Copy)]
struct Pending {
    arrival: u64,
    period: u64,
    measurement_step: u64,
    command: PlantInput,
    telemetry: Telemetry,
}

/// The replay of a real-time run's timing: which measurements the controller computed on, when
/// each command arrived, and which steps overran.
#[derive(Debug, Clone)]
struct Replay {
    log: CommandLog,
    pending: VecDeque<Pending>,
    next_overrun: usize,
}

impl PlantSide {
    /// The scenario's plant with its delays, holding a zero command.
    pub fn new(scenario: &Scenario) -> Result<Self, BuildError> {
        let link = scenario
            .closed_loop
            .delay
            .link()
            .map_err(|source| BuildError::Delay {
                file: scenario.file.display().to_string(),
                source,
            })?;
        let replay = scenario.replayed_timing.as_ref().map(|log| {
            // Commands wait from their measurement to their arrival: as many as the longest
            // wait spans control periods, allocated here, never while stepping.
            let longest = log
                .arrivals
                .iter()
                .enumerate()
                .filter_map(|(p, a)| Some(a.as_ref()? - log.measurement_step(p as u64)))
                .max()
                .unwrap_or(0);
            Replay {
                pending: VecDeque::with_capacity((longest / log.control_ratio.max(1)) as usize + 2),
                log: log.as_ref().clone(),
                next_overrun: 0,
            }
        });
        Ok(Self {
            plant: build::plant(scenario)?,
            link,
            command: PlantInput::default(),
            telemetry: Telemetry::default(),
            acting: None,
            replay,
            timing: StepTiming::default(),
            stop: scenario.replayed_stop.clone(),
        })
    }

    /// The truth now (before step 0: the initial state).
    pub fn truth(&self) -> TruthState {
        self.plant.truth()
    }

    /// The telemetry that came with the command the plant holds.
    pub fn telemetry(&self) -> Telemetry {
        self.telemetry
    }

    /// The command the plant holds: the step of its measurement and its delay.
    pub fn acting(&self) -> Option<Acting> {
        self.acting
    }

    /// Whether the steps replay a real-time run's timing.
    pub fn replays_timing(&self) -> bool {
        self.replay.is_some()
    }

    /// What timing decided at the last step, when the steps replay a real-time run's timing.
    pub fn timing(&self) -> Option<StepTiming> {
        self.replay.is_some().then_some(self.timing)
    }

    /// The first half of step `request.step`: sets the plant's secrets, puts the measurement and
    /// the driver's request on the sensor bus, and returns what the bus delivers to the
    /// controller if it computes at this step.
    pub fn sense(&mut self, request: &StepRequest) -> Option<Sensed> {
        self.plant.set_effectiveness(request.secrets.effectiveness);
        self.plant.set_grip(request.secrets.grip);
        let plant = &self.plant;
        self.link
            .sense(request.control, || (plant.measurement(), request.driver))
    }

    /// Holds `command` (computed on the measurement of step `measurement_step`) from step
    /// `request.step` on, unless one of its values is not finite.
    pub fn hold<E>(
        &mut self,
        request: &StepRequest,
        measurement_step: u64,
        command: PlantInput,
        telemetry: Telemetry,
    ) -> Result<(), PlantStepError<E>> {
        if let Some((name, value)) = non_finite_command(&command) {
            return Err(PlantStepError::Command(format!(
                "step {} (t = {:.6} s): the controller's command `{name}` = {value} is not a \
                 finite number, so the plant does not step with it",
                request.step, request.time
            )));
        }
        self.command = command;
        self.telemetry = telemetry;
        self.acting = Some(Acting {
            measurement_step,
            delay: request.step - measurement_step,
        });
        Ok(())
    }

    /// The second half of the step: the held command through the actuator delay, and the
    /// model's step over [t_k, t_k+1).
    pub fn actuate<E>(&mut self) -> Result<(), PlantStepError<E>> {
        let input = self.link.actuate(self.command);
        self.plant.step(&input).map_err(PlantStepError::Plant)
    }

    /// Runs step `request.step` in the lock-step; on a control step `control` is asked for the
    /// command for what the sensor bus delivers (the measurement and the driver's request) and
    /// answers with the command and the controller's telemetry. Replaying a real-time run's
    /// timing, the controller is asked only for the measurements it computed on in that run, and
    /// each command is held from the step it arrived at then.
    pub fn step<E>(
        &mut self,
        request: &StepRequest,
        control: impl FnOnce(&SensorMeasurement, &DriverRequest) -> Result<(PlantInput, Telemetry), E>,
    ) -> Result<(), PlantStepError<E>> {
        if let Some((step, reason)) = &self.stop
            && *step == request.step
        {
            return Err(PlantStepError::Replayed(reason.clone()));
        }
        let sensed = self.sense(request);
        let Some(replay) = &mut self.replay else {
            if let Some((measurement, driver)) = sensed {
                let (command, telemetry) =
                    control(&measurement, &driver).map_err(PlantStepError::Controller)?;
                self.hold(request, request.step, command, telemetry)?;
            }
            return self.actuate();
        };
        let k = request.step;
        let ratio = replay.log.control_ratio;
        if let Some((measurement, driver)) = sensed {
            let period = k / ratio;
            if let Some(Some(arrival)) = replay.log.arrivals.get(period as usize) {
                let (command, telemetry) =
                    control(&measurement, &driver).map_err(PlantStepError::Controller)?;
                replay.pending.push_back(Pending {
                    arrival: *arrival,
                    period,
                    measurement_step: k,
                    command,
                    telemetry,
                });
            }
        }
        let mut arrived = Arrivals::NONE;
        let mut newest = None;
        while let Some(p) = replay.pending.front().copied().filter(|p| p.arrival <= k) {
            replay.pending.pop_front();
            arrived.add(p.period);
            newest = Some(p);
        }
        let overrun = replay.log.overruns.get(replay.next_overrun).copied();
        let overrun_ns = overrun.filter(|o| o.step == k).map(|o| {
            replay.next_overrun += 1;
            o.late_ns
        });
        if let Some(p) = newest {
            self.hold(request, p.measurement_step, p.command, p.telemetry)?;
        }
        self.timing = StepTiming {
            acting: self.acting,
            arrived,
            late_ns: None,
            overrun_ns,
        };
        self.actuate()
    }
}
