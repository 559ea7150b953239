//! What the data processing ([`super::processing`]) and the criteria ([`super::criteria`]) share:
//! a run's signals, the steering-wheel angle that marks the beginning of steer, and why a run
//! cannot be judged. Both read this; neither reads the other for it.

/// S7.11.6: BOS is where the steering-wheel angle first reaches this \[deg\].
pub const BOS_THRESHOLD_DEG: f64 = 5.0;

/// The signals the criteria need, sampled at the same times (a trace's rows).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Signals {
    /// t \[s\], increasing.
    pub t: Vec<f64>,
    /// δ_SW: the steering-wheel angle \[rad\], positive left (counterclockwise).
    pub steering_wheel: Vec<f64>,
    /// r: the yaw rate \[rad/s\], positive left.
    pub yaw_rate: Vec<f64>,
    /// a_y: the lateral acceleration of the centre of gravity \[m/s²\], positive left.
    pub ay: Vec<f64>,
}

/// Why a run's criteria could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CriteriaError {
    /// The signals are not of one length, have fewer than three samples, or t does not
    /// increase.
    #[error("the signals are not usable: {0}")]
    Signals(String),
    /// The steering-wheel rate never exceeds 75°/s: no zeroing range (S7.11.5), so no BOS.
    #[error(
        "the steering-wheel rate never exceeds 75°/s (S7.11.5): no zeroing range, so no \
         beginning of steer (an amplitude below about 17° at 0.7 Hz)"
    )]
    NoZeroingRange,
    /// The steering wheel never reached 5°: no BOS (S7.11.6).
    #[error("the steering-wheel angle never reaches {BOS_THRESHOLD_DEG}°: no beginning of steer")]
    NoBeginningOfSteer,
    /// The steering wheel never changed sign after BOS, or never came back to zero.
    #[error("the steering wheel {0}: no completion of steer")]
    NoCompletionOfSteer(&'static str),
    /// No yaw rate of the reversal's sign after the steering wheel changed sign.
    #[error(
        "no yaw-rate peak after the steering wheel changes sign: the yaw rate never takes the \
         second steer's sign (the car spun out in the first steer's direction)"
    )]
    NoPeak,
    /// The trace ends before a time the criteria need.
    #[error("the trace ends at {end:.3} s, before {what} at {at:.3} s")]
    TooShort {
        /// What was needed.
        what: &'static str,
        /// When it was needed \[s\].
        at: f64,
        /// The last sample's time \[s\].
        end: f64,
    },
}
