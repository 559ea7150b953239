//! Simulated sensor and actuator delays inside the lock-step: the controller sees the
//! measurement of n_s plant steps ago, and its command acts n_a plant steps after it was
//! computed.
//!
//! A real chassis controller reads its sensors over a bus and drives its actuators through
//! their own electronics; both add dead time, and dead time is what an adaptive law with a fast
//! reference model is most sensitive to. The delays are counted in plant steps and live inside
//! the lock-step (in [`crate::plant_side::PlantSide`], the one plant-side step that the plant
//! process and the in-process run share), so a delayed run is as deterministic as any other:
//! the same scenario gives the same bits whatever the timing.
//!
//! - Sensor: what the controller reads at step k (the measurement and the driver's request, the
//!   sensor bus) is what the bus carried at step k − n_s; before step n_s it is the step-0
//!   measurement (the bus has carried nothing older).
//! - Actuator: the command held at step k is the one computed at step k − n_a; before step n_a
//!   the actuators have received nothing, and act with a zero command.
//!
//! - Jitter (optional): each sample's delay is n + J, J uniform in 0..=j steps from a seeded
//!   generator (the scenario's `delay.seed`), and the reader takes the newest sample that has
//!   arrived: a bus whose latency varies, reproducible to the bit.

use crate::rng::XorShift;
use controller::DriverRequest;
use controller::delay_line::{DelayLine, DelayLineTooLong};
use plant::{PlantInput, SensorMeasurement};

/// What the sensor bus carries: the measurement and the driver's request.
pub type Sensed = (SensorMeasurement, DriverRequest);

/// One bus: a delay line and the generator of its jitter.
#[derive(Debug, Clone)]
struct Bus<T: Copy> {
    line: DelayLine<T>,
    jitter: XorShift,
}

impl<T: Copy> Bus<T> {
    fn new(
        steps: u64,
        jitter: u64,
        seed: u64,
        initial: Option<T>,
    ) -> Result<Self, DelayLineTooLong> {
        Ok(Self {
            line: DelayLine::new(steps, jitter, initial)?,
            jitter: XorShift::new(seed),
        })
    }

    fn push(&mut self, value: T) -> T {
        let j = self.line.jitter();
        // No draw without jitter: a jitter-free run takes nothing from the generator.
        let extra = if j == 0 { 0 } else { self.jitter.below(j + 1) };
        self.line.push_late(value, extra)
    }
}

/// The sensor and actuator delays of one run, stepped once per plant step.
#[derive(Debug, Clone)]
pub struct Link {
    sensor: Bus<Sensed>,
    actuator: Bus<PlantInput>,
}

impl Link {
    /// A sensor delay of n_s plus up to j_s steps and an actuator delay of n_a plus up to j_a
    /// steps, `(n, j)` each, the jitter drawn from `seed` (refused when a line would not fit in
    /// memory; a scenario's own check names the field first).
    pub fn new(
        sensor: (u64, u64),
        actuator: (u64, u64),
        seed: u64,
    ) -> Result<Self, DelayLineTooLong> {
        // Two streams of the one seed: the sensor's and the actuators' jitter are independent.
        Ok(Self {
            sensor: Bus::new(sensor.0, sensor.1, seed, None)?,
            actuator: Bus::new(
                actuator.0,
                actuator.1,
                seed ^ 0xa5a5_a5a5_a5a5_a5a5,
                Some(PlantInput::default()),
            )?,
        })
    }

    /// This plant step's sensor reading, `now()`, into the bus; returns what the controller
    /// reads at this step if it computes (`control`). Without a sensor delay `now` is called
    /// only on control steps.
    pub fn sense(&mut self, control: bool, now: impl FnOnce() -> Sensed) -> Option<Sensed> {
        if self.sensor.line.is_passthrough() {
            return control.then(now);
        }
        let delayed = self.sensor.push(now());
        control.then_some(delayed)
    }

    /// The controller's held command into the actuators; returns what acts at this step.
    pub fn actuate(&mut self, command: PlantInput) -> PlantInput {
        self.actuator.push(command)
    }
}
