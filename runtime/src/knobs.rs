//! Test knobs: ways for the tests to make a child misbehave (announce another wire version,
//! answer late), compiled only with the `test-knobs` feature, which the supervisor's tests turn
//! on and a release build does not have.

/// With `test-knobs`: a child announces this wire version instead of its own.
pub const WIRE_VERSION_ENV: &str = "VDYN_TEST_WIRE_VERSION";

/// With `test-knobs`: the controller sleeps a pseudo-random 0-2 ms before some of its answers
/// (timing must not change any result); the value seeds the choice.
pub const CONTROLLER_JITTER_ENV: &str = "VDYN_TEST_CONTROLLER_JITTER";

/// With `test-knobs`: the controller aborts (SIGABRT) as it starts, before it connects: a
/// process that dies during the start-up.
pub const CONTROLLER_ABORT_AT_START_ENV: &str = "VDYN_TEST_CONTROLLER_ABORT_AT_START";

/// Aborts the process if a test asked it to die at its start.
pub fn abort_at_start_if_asked() {
    #[cfg(feature = "test-knobs")]
    if std::env::var_os(CONTROLLER_ABORT_AT_START_ENV).is_some() {
        std::process::abort();
    }
}

/// The wire version a test asks a child to announce.
#[cfg(feature = "test-knobs")]
pub fn wire_version() -> Option<u32> {
    std::env::var(WIRE_VERSION_ENV).ok()?.parse().ok()
}

/// Without `test-knobs`: none.
#[cfg(not(feature = "test-knobs"))]
pub fn wire_version() -> Option<u32> {
    None
}

/// Sleeps now and then before a controller's answer, as a test asked.
pub struct ControllerJitter {
    #[cfg(feature = "test-knobs")]
    rng: Option<simulation::rng::XorShift>,
}

impl ControllerJitter {
    /// The jitter a test asked for (none without `test-knobs`).
    pub fn from_env() -> Self {
        Self {
            #[cfg(feature = "test-knobs")]
            rng: std::env::var(CONTROLLER_JITTER_ENV)
                .ok()
                .and_then(|v| v.parse::<u64>().ok())
                .map(simulation::rng::XorShift::new),
        }
    }

    /// Maybe sleeps 0-2 ms (one answer in four).
    pub fn before_answer(&mut self) {
        #[cfg(feature = "test-knobs")]
        if let Some(j) = self.rng.as_mut() {
            let r = j.next_u64();
            if r % 4 == 0 {
                std::thread::sleep(std::time::Duration::from_micros((r >> 8) % 2000));
            }
        }
    }
}
