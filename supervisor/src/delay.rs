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
//! # Examples
//! ```
//! use supervisor::delay::DelayLine;
//! let mut line = DelayLine::new(2, 0);
//! let out: Vec<i32> = (1..=5).map(|v| line.push(v)).collect();
//! assert_eq!(out, [0, 0, 1, 2, 3]);
//! ```

use crate::closed_loop::Delay;
use controller::DriverRequest;
use plant::{PlantInput, SensorMeasurement};

/// A fixed delay of n pushes: a ring of n slots, allocated once (nothing per step).
#[derive(Debug, Clone)]
pub struct DelayLine<T: Copy> {
    slots: Vec<T>,
    next: usize,
}

impl<T: Copy> DelayLine<T> {
    /// A delay of `steps` pushes whose first outputs are `initial`.
    pub fn new(steps: usize, initial: T) -> Self {
        Self {
            slots: vec![initial; steps],
            next: 0,
        }
    }

    /// Pushes this step's value; returns the value pushed `steps` pushes ago (`value` itself
    /// for a delay of 0).
    pub fn push(&mut self, value: T) -> T {
        if self.slots.is_empty() {
            return value;
        }
        let out = std::mem::replace(&mut self.slots[self.next], value);
        self.next = (self.next + 1) % self.slots.len();
        out
    }

    /// Sets every slot to `value` (what the line has "always" carried).
    pub fn fill(&mut self, value: T) {
        self.slots.fill(value);
    }

    /// The delay in pushes.
    pub fn steps(&self) -> usize {
        self.slots.len()
    }
}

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
