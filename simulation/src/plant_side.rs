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
use crate::link::Link;
use crate::scenario::Scenario;
use crate::step::StepRequest;
use controller::{DriverRequest, Telemetry};
use plant::{Plant, PlantInput, SensorMeasurement, StepError, TruthState};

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
}

impl<E: std::fmt::Display> std::fmt::Display for PlantStepError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Controller(e) => e.fmt(f),
            Self::Plant(e) => e.fmt(f),
            Self::Command(m) => f.write_str(m),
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
        Ok(Self {
            plant: build::plant(scenario)?,
            link,
            command: PlantInput::default(),
            telemetry: Telemetry::default(),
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

    /// Runs step `request.step`; on a control step `control` is asked for the command for what
    /// the sensor bus delivers (the measurement and the driver's request) and answers with the
    /// command and the controller's telemetry.
    pub fn step<E>(
        &mut self,
        request: &StepRequest,
        control: impl FnOnce(&SensorMeasurement, &DriverRequest) -> Result<(PlantInput, Telemetry), E>,
    ) -> Result<(), PlantStepError<E>> {
        self.plant.set_effectiveness(request.secrets.effectiveness);
        self.plant.set_grip(request.secrets.grip);
        let plant = &self.plant;
        let sensed = self
            .link
            .sense(request.control, || (plant.measurement(), request.driver));
        if let Some((measurement, driver)) = sensed {
            let (command, telemetry) =
                control(&measurement, &driver).map_err(PlantStepError::Controller)?;
            if let Some((name, value)) = non_finite_command(&command) {
                return Err(PlantStepError::Command(format!(
                    "step {} (t = {:.6} s): the controller's command `{name}` = {value} is not a \
                     finite number, so the plant does not step with it",
                    request.step, request.time
                )));
            }
            self.command = command;
            self.telemetry = telemetry;
        }
        let input = self.link.actuate(self.command);
        self.plant.step(&input).map_err(PlantStepError::Plant)
    }
}
