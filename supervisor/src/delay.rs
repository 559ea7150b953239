//! Simulated sensor and actuator delays inside the lock-step: the controller sees the
//! measurement of n_s plant steps ago, and its command acts n_a plant steps after it was
//! computed.
//!
//! A real chassis controller reads its sensors over a bus and drives its actuators through
//! their own electronics; both add dead time, and dead time is what an adaptive law with a fast
//! reference model is most sensitive to. The delays are counted in plant steps and live inside
//! the handshake (in the plant's process, or in [`crate::run::InProcess`]), so a delayed run is
//! as deterministic as any other: the same scenario gives the same bits whatever the timing.
//!
//! - Sensor: what the controller reads at step k (the measurement and the driver's request, the
//!   sensor bus) is what the bus carried at step k − n_s; before step n_s it is the step-0
//!   measurement (the bus has carried nothing older).
//! - Actuator: the command held at step k is the one computed at step k − n_a; before step n_a
//!   the actuators have received nothing, and act with a zero command.
//!
//! The delay lines are [`controller::DelayLine`]s.

use crate::closed_loop::Delay;
pub use controller::DelayLine;
use controller::DriverRequest;
use plant::{PlantInput, SensorMeasurement};

/// What the sensor bus carries: the measurement and the driver's request.
pub type Sensed = (SensorMeasurement, DriverRequest);

/// The sensor and actuator delays of one run, stepped once per plant step.
#[derive(Debug, Clone)]
pub struct Link {
    sensor: DelayLine<Sensed>,
    actuator: DelayLine<PlantInput>,
    primed: bool,
}

impl Link {
    /// The scenario's delays.
    pub fn new(delay: &Delay) -> Self {
        Self {
            sensor: DelayLine::new(delay.sensor_steps as usize, Sensed::default()),
            actuator: DelayLine::new(delay.actuator_steps as usize, PlantInput::default()),
            primed: false,
        }
    }

    /// This plant step's sensor reading, `now()`, into the bus; returns what the controller
    /// reads at this step if it computes (`control`). Without a sensor delay `now` is called
    /// only on control steps.
    pub fn sense(&mut self, control: bool, now: impl FnOnce() -> Sensed) -> Option<Sensed> {
        if self.sensor.steps() == 0 {
            return control.then(now);
        }
        let value = now();
        if !self.primed {
            self.sensor.fill(value);
            self.primed = true;
        }
        let delayed = self.sensor.push(value);
        control.then_some(delayed)
    }

    /// The controller's held command into the actuators; returns what acts at this step.
    pub fn actuate(&mut self, command: PlantInput) -> PlantInput {
        self.actuator.push(command)
    }
}
