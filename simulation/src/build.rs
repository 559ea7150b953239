//! Building a scenario's plant and controller: the one place that turns a [`Scenario`] into
//! the models, used by the in-process run, the plant process and the controller process alike.

use crate::scenario::{Scenario, chapter};
use controller::{Controller, ControllerBuildError, DriverOnly};
use plant::{Plant, PlantBuildError};

/// Why a scenario's plant or controller could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The plant refused the scenario's settings.
    #[error("{file}: the plant cannot be built with these settings (fields {fields}): {source}")]
    Plant {
        /// The scenario file, as named by the user.
        file: String,
        /// The scenario's fields that the plant's complaint is about.
        fields: &'static str,
        /// The plant's reason.
        source: PlantBuildError,
    },
    /// The controller could not be built.
    #[error("{file}: field `controller_file`: {source}")]
    Controller {
        /// The scenario file, as named by the user.
        file: String,
        /// The controller's reason.
        source: ControllerBuildError,
    },
    /// A simulated delay needs more memory than a delay line may take.
    #[error("{file}: field `delay`: {source}")]
    Delay {
        /// The scenario file, as named by the user.
        file: String,
        /// The line's length and sample size, which exceed the memory a line may take.
        source: controller::delay_line::DelayLineTooLong,
    },
}

/// Which scenario fields a plant build error is about.
fn build_fields(e: &PlantBuildError) -> &'static str {
    match e {
        PlantBuildError::InvalidStep(_) => "`step`, `sub_steps`",
        // The plant's message names the vehicle parameter that sets the unstable mode.
        PlantBuildError::Unstable { .. } => "`step`, `sub_steps`, or the vehicle's",
        PlantBuildError::InvalidSpeed(_) => "`initial_speed`, `linearization_speed`",
    }
}

/// Builds the scenario's plant; an error names the scenario fields it is about.
pub fn plant(scenario: &Scenario) -> Result<Plant, BuildError> {
    Plant::new(&scenario.vehicle, &scenario.plant_config()).map_err(|source| BuildError::Plant {
        file: scenario.file.display().to_string(),
        fields: build_fields(&source),
        source,
    })
}

/// The scenario's controller (the driver alone without a controller file).
pub fn controller(scenario: &Scenario) -> Result<Box<dyn Controller + Send>, BuildError> {
    let spec = &scenario.closed_loop;
    let Some(loaded) = &spec.loaded else {
        return Ok(Box::new(DriverOnly));
    };
    controller::build(spec.controller, chapter(scenario.model), loaded).map_err(|source| {
        BuildError::Controller {
            file: scenario.file.display().to_string(),
            source,
        }
    })
}
