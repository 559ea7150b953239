//! The scenario's simulated sensor and actuator dead times (`[delay]`), in seconds and in plant
//! steps; [`crate::link`] runs them.

use super::field::FieldError;
use serde::{Deserialize, Serialize};

/// Simulated dead times inside the lock-step ([`crate::link`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Delay {
    /// Sensor delay \[s\].
    pub sensor: f64,
    /// Actuator delay \[s\].
    pub actuator: f64,
    /// Sensor delay in plant steps, n_s.
    pub sensor_steps: u64,
    /// Actuator delay in plant steps, n_a.
    pub actuator_steps: u64,
    /// Sensor jitter: the largest extra delay \[s\].
    pub sensor_jitter: f64,
    /// Actuator jitter: the largest extra delay \[s\].
    pub actuator_jitter: f64,
    /// Sensor jitter in plant steps.
    pub sensor_jitter_steps: u64,
    /// Actuator jitter in plant steps.
    pub actuator_jitter_steps: u64,
    /// Seed of the jitter's generator (`delay.seed`, 1 by default).
    pub seed: u64,
}

/// The `[delay]` table as written in the scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DelayTable {
    #[serde(default)]
    pub(crate) sensor: f64,
    #[serde(default)]
    pub(crate) actuator: f64,
    #[serde(default)]
    pub(crate) sensor_jitter: f64,
    #[serde(default)]
    pub(crate) actuator_jitter: f64,
    pub(crate) seed: Option<u64>,
}

/// Longest delay a scenario may ask for \[s\].
pub const MAX_DELAY: f64 = 1.0;

/// Checks the `[delay]` table against the plant step.
pub(crate) fn delay(table: Option<&DelayTable>, step: f64) -> Result<Delay, FieldError> {
    let Some(t) = table else {
        return Ok(Delay::default());
    };
    let steps = |field: &str, v: f64| -> Result<u64, FieldError> {
        let field = format!("delay.{field}");
        if !(v.is_finite() && (0.0..=MAX_DELAY).contains(&v)) {
            return Err(FieldError::new(
                field,
                format!("must be a delay in seconds from 0 to {MAX_DELAY}, got {v}"),
            ));
        }
        if !(step.is_finite() && step > 0.0) {
            // The step itself is refused with its own field.
            return Ok(0);
        }
        controller::config::whole_multiple(v, step).ok_or_else(|| {
            FieldError::new(
                field,
                format!("{v} s is not a whole number of plant steps of {step} s"),
            )
        })
    };
    let d = Delay {
        sensor: t.sensor,
        actuator: t.actuator,
        sensor_steps: steps("sensor", t.sensor)?,
        actuator_steps: steps("actuator", t.actuator)?,
        sensor_jitter: t.sensor_jitter,
        actuator_jitter: t.actuator_jitter,
        sensor_jitter_steps: steps("sensor_jitter", t.sensor_jitter)?,
        actuator_jitter_steps: steps("actuator_jitter", t.actuator_jitter)?,
        seed: t.seed.unwrap_or(1),
    };
    // The delay lines hold n + j + 1 samples: refuse one the process could not hold, by field.
    use controller::delay_line::check_length;
    let too_long = |field: &str, e: controller::delay_line::DelayLineTooLong| {
        FieldError::new(
            format!("delay.{field}"),
            format!("at a step of {step} s, {e}"),
        )
    };
    check_length::<crate::link::Sensed>(d.sensor_steps, d.sensor_jitter_steps)
        .map_err(|e| too_long("sensor", e))?;
    check_length::<plant::PlantInput>(d.actuator_steps, d.actuator_jitter_steps)
        .map_err(|e| too_long("actuator", e))?;
    Ok(d)
}

impl Delay {
    /// The sensor and actuator buses of these delays.
    pub fn link(&self) -> Result<crate::link::Link, controller::delay_line::DelayLineTooLong> {
        crate::link::Link::new(
            (self.sensor_steps, self.sensor_jitter_steps),
            (self.actuator_steps, self.actuator_jitter_steps),
            self.seed,
        )
    }
}
