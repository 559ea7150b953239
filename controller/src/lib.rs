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
mod build;
pub mod config;
pub mod delay_line;
mod interface;
pub mod lyapunov;
pub mod model;
pub mod pi;
pub mod projection;
mod signals;
pub mod virtual_control;

pub use build::{ControllerBuildError, build};
pub use config::{ControllerConfig, ControllerConfigError, LoadedController};
pub use delay_line::DelayLine;
pub use interface::{Controller, ControllerKind, DriverOnly};
pub use model::{Chapter, ControllerModel};
pub use signals::{DriverRequest, Telemetry, VirtualControl};
