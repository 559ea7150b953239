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
//! - Jitter (optional): each sample's delay is n + J, J uniform in 0..=j steps from a seeded
//!   generator (the scenario's `delay.seed`), and the reader takes the newest sample that has
//!   arrived: a bus whose latency varies, reproducible to the bit.

use crate::closed_loop::Delay;
use crate::rng::XorShift;
use controller::DriverRequest;
use plant::{PlantInput, SensorMeasurement};

/// What the sensor bus carries: the measurement and the driver's request.
pub type Sensed = (SensorMeasurement, DriverRequest);

/// A delay line whose delay varies: the sample pushed at push k arrives n + J_k pushes later,
/// J_k uniform in 0..=j from a seeded generator, and what comes out at each push is the newest
/// sample that has arrived (a late sample never overtakes a newer one that came first; one
/// overtaken is never used). With j = 0 it is a plain delay of n pushes. A ring of n + j + 1
/// slots, allocated once.
#[derive(Debug, Clone)]
pub struct JitterLine<T: Copy> {
    /// (arrival push, value), by push index modulo `ring`.
    slots: Vec<(u64, T)>,
    ring: u64,
    steps: u64,
    jitter: u64,
    pushed: u64,
    /// The newest sample delivered: (push index, value).
    newest: Option<(u64, T)>,
    /// What comes out before anything arrived; `None`: the first sample pushed.
    initial: Option<T>,
    rng: XorShift,
}

impl<T: Copy> JitterLine<T> {
    /// A delay of `steps` to `steps + jitter` pushes; before any sample arrives it gives
    /// `initial`, or the first sample pushed when `initial` is `None`.
    pub fn new(steps: u64, jitter: u64, seed: u64, initial: Option<T>) -> Self {
        let ring = steps + jitter + 1;
        Self {
            slots: Vec::with_capacity(ring as usize),
            ring,
            steps,
            jitter,
            pushed: 0,
            newest: None,
            initial,
            rng: XorShift::new(seed),
        }
    }

    /// No delay and no jitter: what goes in comes out at once.
    pub fn is_passthrough(&self) -> bool {
        self.steps == 0 && self.jitter == 0
    }

    /// Pushes this step's value; returns the newest value that has arrived by this step.
    pub fn push(&mut self, value: T) -> T {
        let k = self.pushed;
        let len = self.ring;
        let extra = if self.jitter == 0 {
            0
        } else {
            self.rng.below(self.jitter + 1)
        };
        let slot = (k + self.steps + extra, value);
        if (self.slots.len() as u64) < len {
            self.slots.push(slot);
        } else {
            self.slots[(k % len) as usize] = slot;
        }
        if self.initial.is_none() {
            self.initial = Some(value);
        }
        // Samples older than the window have all arrived and were looked at before; the first
        // arrived one from the newest down is the newest arrived.
        let hi = k.checked_sub(self.steps);
        let lo = k.saturating_sub(self.steps + self.jitter);
        if let Some(hi) = hi {
            for p in (lo..=hi).rev() {
                let (arrival, v) = self.slots[(p % len) as usize];
                if arrival <= k {
                    if self.newest.is_none_or(|(q, _)| p > q) {
                        self.newest = Some((p, v));
                    }
                    break;
                }
            }
        }
        self.pushed += 1;
        self.newest
            .map_or(self.initial.unwrap_or(value), |(_, v)| v)
    }
}

/// The sensor and actuator delays of one run, stepped once per plant step.
#[derive(Debug, Clone)]
pub struct Link {
    sensor: JitterLine<Sensed>,
    actuator: JitterLine<PlantInput>,
}

impl Link {
    /// The scenario's delays.
    pub fn new(delay: &Delay) -> Self {
        // Two streams of the one seed: the sensor's and the actuators' jitter are independent.
        Self {
            sensor: JitterLine::new(
                delay.sensor_steps,
                delay.sensor_jitter_steps,
                delay.seed,
                None,
            ),
            actuator: JitterLine::new(
                delay.actuator_steps,
                delay.actuator_jitter_steps,
                delay.seed ^ 0xa5a5_a5a5_a5a5_a5a5,
                Some(PlantInput::default()),
            ),
        }
    }

    /// This plant step's sensor reading, `now()`, into the bus; returns what the controller
    /// reads at this step if it computes (`control`). Without a sensor delay `now` is called
    /// only on control steps.
    pub fn sense(&mut self, control: bool, now: impl FnOnce() -> Sensed) -> Option<Sensed> {
        if self.sensor.is_passthrough() {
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

#[cfg(test)]
mod tests {
    use super::JitterLine;

    /// The push index that comes out at each of `n` pushes (the values are the indices).
    fn delivered(steps: u64, jitter: u64, seed: u64, n: u64) -> Vec<u64> {
        let mut line = JitterLine::new(steps, jitter, seed, Some(u64::MAX));
        (0..n).map(|k| line.push(k)).collect()
    }

    #[test]
    fn without_jitter_it_is_a_plain_delay() {
        let out = delivered(3, 0, 1, 10);
        assert_eq!(out[..3], [u64::MAX; 3]);
        assert_eq!(out[3..], [0, 1, 2, 3, 4, 5, 6]);
        assert_eq!(delivered(0, 0, 1, 4), [0, 1, 2, 3]);
    }

    #[test]
    fn with_jitter_the_age_stays_in_its_window_never_goes_back_and_covers_it() {
        let (n, j) = (2, 3);
        let out = delivered(n, j, 9, 5000);
        let mut ages = std::collections::BTreeSet::new();
        let mut last = None;
        for (k, &p) in out.iter().enumerate() {
            if p == u64::MAX {
                // Nothing has arrived yet: only possible before n + j pushes.
                assert!(k < (n + j) as usize, "nothing at push {k}");
                continue;
            }
            let age = k as u64 - p;
            // Newest arrived: at least n old (nothing arrives sooner), at most n + j (everything
            // older has arrived by then).
            assert!((n..=n + j).contains(&age), "age {age} at push {k}");
            assert!(last.is_none_or(|q| p >= q), "went back at push {k}");
            last = Some(p);
            ages.insert(age);
        }
        assert_eq!(ages.into_iter().collect::<Vec<_>>(), [2, 3, 4, 5]);
        // The same seed gives the same sequence; another seed another one.
        assert_eq!(out, delivered(n, j, 9, 5000));
        assert_ne!(out, delivered(n, j, 10, 5000));
    }
}
