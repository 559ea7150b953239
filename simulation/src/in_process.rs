//! Plant and controller in this one process: the plant side of the step ([`PlantSide`]) calls
//! the controller directly.

use crate::build::{self, BuildError};
use crate::plant_side::{PlantSide, PlantStepError};
use crate::scenario::Scenario;
use crate::step::{StepFailed, StepRequest, Stepper};
use controller::{Controller, Telemetry};
use plant::TruthState;
use std::convert::Infallible;

/// Plant and controller in this process.
pub struct InProcess {
    plant: PlantSide,
    control: Box<dyn Controller + Send>,
}

impl InProcess {
    /// Builds the scenario's plant and controller.
    pub fn new(scenario: &Scenario) -> Result<Self, BuildError> {
        Ok(Self {
            plant: PlantSide::new(scenario)?,
            control: build::controller(scenario)?,
        })
    }
}

impl Stepper for InProcess {
    fn initial(&mut self) -> TruthState {
        self.plant.truth()
    }

    fn step(&mut self, r: &StepRequest) -> Result<(TruthState, Telemetry), StepFailed> {
        let control = &mut self.control;
        let stepped = self.plant.step(r, |m, driver| {
            let command = control.control(m, driver);
            Ok::<_, Infallible>((command, control.telemetry()))
        });
        match stepped {
            Ok(()) => Ok((self.plant.truth(), self.plant.telemetry())),
            Err(PlantStepError::Plant(e)) => Err(StepFailed::Plant(e.to_string())),
            Err(PlantStepError::Command(m) | PlantStepError::Replayed(m)) => {
                Err(StepFailed::Plant(m))
            }
            Err(PlantStepError::Controller(never)) => match never {},
        }
    }

    fn timed(&self) -> bool {
        self.plant.replays_timing()
    }

    fn timing(&self) -> Option<crate::realtime::StepTiming> {
        self.plant.timing()
    }
}
