//! Controllers that close the loop around the plant: they see the sensor measurement and the
//! driver's request, never the plant's secrets (fault factors, road grip, true parameters), and
//! command the actuators.
//!
//! This crate holds the interface and the driver-only controller today; the virtual control
//! generation, the adaptive control allocation of Tohidi, Yildiz & Kolmanovsky and the thesis'
//! baseline (chapters 3-4, SPEC section 5) come next.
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

use plant::{PlantInput, SensorMeasurement};

/// What the driver asks for at one step.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriverRequest {
    /// δ_in: road-wheel angle of the front wheels the driver steers [rad].
    pub front_steer: f64,
    /// Total drive torque at the wheels the pedal asks for [N m].
    pub drive_torque: f64,
    /// Total brake torque the pedal asks for, shared evenly by the four wheels [N m].
    pub brake_torque: f64,
}

/// A controller: from what the sensors measure and what the driver asks, the actuator commands.
pub trait Controller {
    /// The actuator commands for this step.
    fn control(&mut self, measurement: &SensorMeasurement, driver: &DriverRequest) -> PlantInput;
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
