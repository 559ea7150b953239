//! Controllers that close the loop around the plant: they see the sensor measurement and the
//! driver's request, never the plant's secrets (fault factors, road grip, true parameters), and
//! command the actuators (chapters 3-4 of the thesis, SPEC section 5).
//!
//! - [`virtual_control`]: the virtual control laws (traction, yaw, side-slip guard, roll, pitch).
//! - [`allocation`]: the adaptive control allocation of Tohidi, Yildiz & Kolmanovsky, generic in
//!   its sizes ([`allocation::adaptive`]), and its 3-DOF and 14-DOF structures.
//! - [`baseline`]: the thesis' baseline controller; [`DriverOnly`]: no controller.
//! - [`lyapunov`], [`projection`]: the numerics the adaptive law needs.
//! - [`model`]: the controller's own model of the car and the estimate of the produced virtual
//!   control from measurements; [`config`]: the controller file.
//!
//! # Examples
//! ```
//! use controller::{Controller, DriverOnly, DriverRequest};
//! use plant::SensorMeasurement;
//! let mut c = DriverOnly;
//! let driver = DriverRequest { front_steer: 0.05, drive_torque: 100.0, brake_torque: 0.0 };
//! let u = c.control(&SensorMeasurement::default(), &driver);
//! assert_eq!(u.steer, [0.05, 0.05, 0.0, 0.0]);
//! ```

pub mod allocation;
pub mod baseline;
pub mod config;
pub mod delay_line;
pub mod lyapunov;
pub mod model;
pub mod pi;
pub mod projection;
pub mod virtual_control;

#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use plant::{PlantInput, SensorMeasurement};
use serde::{Deserialize, Serialize};

pub use config::{ControllerConfig, ControllerConfigError, LoadedController};
pub use delay_line::DelayLine;
pub use model::{Chapter, ControllerModel};

/// What the driver asks for at one step.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("vdyn::controller::DriverRequest@1")
)]
pub struct DriverRequest {
    /// δ_in: road-wheel angle of the front wheels the driver steers [rad].
    pub front_steer: f64,
    /// Total drive torque at the wheels the pedal asks for [N m]; F_in = this / R.
    pub drive_torque: f64,
    /// Total brake torque the pedal asks for, shared evenly by the four wheels [N m]. The
    /// friction brakes act directly; the allocator does not command them.
    pub brake_torque: f64,
}

/// What a controller reports about its last step, for recording (fixed-size).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("vdyn::controller::Telemetry@1")
)]
pub struct Telemetry {
    /// r_ref [rad/s].
    pub yaw_rate_ref: f64,
    /// The virtual control demanded, [F_c, M_z, F_yc, M_y, M_x] [N, N m, N, N m, N m].
    pub virtual_demand: [f64; 5],
    /// The virtual control estimated as produced by the actuators, same order.
    pub virtual_produced: [f64; 5],
    /// ‖θ‖_F (0 for controllers without θ).
    pub theta_norm: f64,
    /// The allocated actuators: steering corrections Δδ_1, Δδ_2 and rear angles δ_3, δ_4 [rad],
    /// wheel torques T_1..T_4 [N m], suspension forces f_1..f_4 [N].
    pub actuators: [f64; 12],
}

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

    /// Parses a name.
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

/// A controller could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerBuildError {
    /// The Lyapunov equation of the adaptive law has no usable solution.
    #[error("adaptive allocation: {0}")]
    Lyapunov(#[from] lyapunov::LyapunovError),
    /// The loop delay of `adaptive.loop_delay` needs a history longer than memory allows.
    #[error("adaptive.loop_delay: {0}")]
    LoopDelay(#[from] delay_line::DelayLineTooLong),
}

/// Builds the controller of `kind` for a chapter from a loaded controller file.
pub fn build(
    kind: ControllerKind,
    chapter: Chapter,
    loaded: &LoadedController,
) -> Result<Box<dyn Controller + Send>, ControllerBuildError> {
    let v = &loaded.model;
    let mut c = loaded.config.clone();
    match kind {
        ControllerKind::AdaptiveFrozen => c.adaptive.adapt = false,
        ControllerKind::BaselineFixed => c.baseline.rear_steer = config::RearSteerLaw::Fixed,
        _ => {}
    }
    let c = &c;
    Ok(match (kind, chapter) {
        (ControllerKind::None, _) => Box::new(DriverOnly),
        (ControllerKind::Baseline | ControllerKind::BaselineFixed, ch) => {
            Box::new(baseline::Baseline::new(c, v, ch))
        }
        (ControllerKind::Wls, ch) => Box::new(allocation::wls::WlsController::new(c, v, ch)),
        (ControllerKind::Adaptive | ControllerKind::AdaptiveFrozen, Chapter::ThreeDof) => {
            Box::new(allocation::three_dof::AdaptiveThreeDof::new(c, v)?)
        }
        (ControllerKind::Adaptive | ControllerKind::AdaptiveFrozen, Chapter::FourteenDof) => {
            Box::new(allocation::fourteen_dof::AdaptiveFourteenDof::new(c, v)?)
        }
    })
}
