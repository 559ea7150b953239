//! What every controller is: the [`Controller`] trait, the kinds a scenario names, and the
//! driver alone.

use crate::signals::{DriverRequest, Telemetry};
use plant::{PlantInput, SensorMeasurement};
use serde::{Deserialize, Serialize};

/// A controller: from what the sensors measure and what the driver asks, the actuator commands.
pub trait Controller {
    /// The actuator commands for this control period.
    fn control(&mut self, measurement: &SensorMeasurement, driver: &DriverRequest) -> PlantInput;

    /// What the controller computed at its last step.
    fn telemetry(&self) -> Telemetry {
        Telemetry::default()
    }
}

/// No controller: the driver's steering goes to the front wheels, the pedal to the powertrain
/// and the brakes (the "none" controller of the scenarios).
#[derive(Debug, Clone, Copy, Default)]
pub struct DriverOnly;

impl Controller for DriverOnly {
    fn control(&mut self, _measurement: &SensorMeasurement, driver: &DriverRequest) -> PlantInput {
        PlantInput {
            steer: [driver.front_steer, driver.front_steer, 0.0, 0.0],
            central_torque: driver.drive_torque,
            brake_torque: [0.25 * driver.brake_torque.max(0.0); 4],
            ..PlantInput::default()
        }
    }
}

/// Which controller closes the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The adaptive control allocation.
    Adaptive,
    /// The thesis' baseline.
    Baseline,
    /// The driver only.
    None,
    /// Comparator: the adaptive allocation with θ frozen at its initial value.
    AdaptiveFrozen,
    /// Comparator: the baseline with the controller file's fixed rear-steer ratio.
    BaselineFixed,
    /// Comparator: weighted least-squares allocation of the same virtual control and limits.
    Wls,
}

impl ControllerKind {
    /// The name used in files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            ControllerKind::Adaptive => "adaptive",
            ControllerKind::Baseline => "baseline",
            ControllerKind::None => "none",
            ControllerKind::AdaptiveFrozen => "adaptive_frozen",
            ControllerKind::BaselineFixed => "baseline_fixed",
            ControllerKind::Wls => "wls",
        }
    }

    /// Every controller, in report order.
    pub const ALL: [ControllerKind; 6] = [
        ControllerKind::Adaptive,
        ControllerKind::AdaptiveFrozen,
        ControllerKind::Wls,
        ControllerKind::Baseline,
        ControllerKind::BaselineFixed,
        ControllerKind::None,
    ];

    /// The kind whose [`Self::name`] is `name`; `None` for an unknown name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "adaptive" => Some(Self::Adaptive),
            "baseline" => Some(Self::Baseline),
            "none" => Some(Self::None),
            "adaptive_frozen" => Some(Self::AdaptiveFrozen),
            "baseline_fixed" => Some(Self::BaselineFixed),
            "wls" => Some(Self::Wls),
            _ => None,
        }
    }
}
