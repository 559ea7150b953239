//! A delay line whose delay may vary: the sample pushed at push k arrives n + J_k pushes later,
//! and what comes out at each push is the newest sample that has arrived (a late sample never
//! overtakes a newer one that came first; one overtaken is never used). With J_k = 0 it is a
//! plain delay of n pushes.
//!
//! One line serves both users: the adaptive allocation aligns its adaptation with a known loop
//! delay (`adaptive.loop_delay`, fixed), and the simulation's sensor and actuator buses delay
//! samples by n plus a seeded jitter J_k in 0..=j that the caller draws (the line itself holds
//! no generator, so one seed gives the same bits everywhere).
//!
//! A ring of n + j + 1 slots, reserved once when the line is made (nothing is allocated per
//! push); a ring the process could not hold is refused with [`DelayLineTooLong`] instead of
//! aborting the process.
//!
//! # Examples
//! ```
//! use controller::DelayLine;
//! let mut line = DelayLine::new(2, 0, Some(0)).unwrap();
//! let out: Vec<i32> = (1..=5).map(|v| line.push(v)).collect();
//! assert_eq!(out, [0, 0, 1, 2, 3]);
//! ```

/// The most memory one delay line may take \[bytes\]: far beyond any delay a study needs (a 1 s
/// delay of a 500-byte sample at a 0.5 ms step is 1 MB), far below what would exhaust a machine.
pub const MAX_DELAY_LINE_BYTES: u64 = 1 << 28;

/// A delay line too long for the memory it would take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "a delay of {samples} samples of {sample_bytes} bytes needs {} MB, more than the limit of {} \
     MB: use a larger step or a shorter delay",
    samples.saturating_mul(*sample_bytes) >> 20,
    MAX_DELAY_LINE_BYTES >> 20
)]
pub struct DelayLineTooLong {
    /// The ring's length: the delay plus the jitter plus one.
    pub samples: u64,
    /// The size of one sample \[bytes\].
    pub sample_bytes: u64,
}

/// The memory check of a line of `steps` + `jitter` for samples of `T`.
pub fn check_length<T>(steps: u64, jitter: u64) -> Result<u64, DelayLineTooLong> {
    let sample_bytes = std::mem::size_of::<(u64, T)>() as u64;
    let samples = steps.saturating_add(jitter).saturating_add(1);
    if samples.saturating_mul(sample_bytes) > MAX_DELAY_LINE_BYTES {
        return Err(DelayLineTooLong {
            samples,
            sample_bytes,
        });
    }
    Ok(samples)
}

/// A delay of n to n + j pushes.
#[derive(Debug, Clone)]
pub struct DelayLine<T: Copy> {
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
}

impl<T: Copy> DelayLine<T> {
    /// A delay of `steps` to `steps + jitter` pushes; before any sample arrives it gives
    /// `initial`, or the first sample pushed when `initial` is `None`.
    pub fn new(steps: u64, jitter: u64, initial: Option<T>) -> Result<Self, DelayLineTooLong> {
        let ring = check_length::<T>(steps, jitter)?;
        let mut slots = Vec::new();
        slots
            .try_reserve_exact(ring as usize)
            .map_err(|_| DelayLineTooLong {
                samples: ring,
                sample_bytes: std::mem::size_of::<(u64, T)>() as u64,
            })?;
        Ok(Self {
            slots,
            ring,
            steps,
            jitter,
            pushed: 0,
            newest: None,
            initial,
        })
    }

    /// No delay and no jitter: what goes in comes out at once.
    pub fn is_passthrough(&self) -> bool {
        self.steps == 0 && self.jitter == 0
    }

    /// The largest extra delay J a push may be given.
    pub fn jitter(&self) -> u64 {
        self.jitter
    }

    /// Pushes this step's value with no extra delay; returns the newest value that has arrived.
    pub fn push(&mut self, value: T) -> T {
        self.push_late(value, 0)
    }

    /// Pushes this step's value, which arrives n + `extra` pushes from now (`extra` is clamped
    /// to the line's jitter); returns the newest value that has arrived by this push.
    pub fn push_late(&mut self, value: T, extra: u64) -> T {
        let k = self.pushed;
        let len = self.ring;
        let slot = (k + self.steps + extra.min(self.jitter), value);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64* draws of 0..=j (the simulation's generator, inlined for the test).
    fn draws(seed: u64, j: u64) -> impl FnMut() -> u64 {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        move || {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            s.wrapping_mul(0x2545_F491_4F6C_DD1D) % (j + 1)
        }
    }

    /// The push index that comes out at each of `n` pushes (the values are the indices).
    fn delivered(steps: u64, jitter: u64, seed: u64, n: u64) -> Vec<u64> {
        let mut line = DelayLine::new(steps, jitter, Some(u64::MAX)).unwrap();
        let mut extra = draws(seed, jitter);
        (0..n).map(|k| line.push_late(k, extra())).collect()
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
    }

    #[test]
    fn a_line_longer_than_memory_allows_is_refused_not_aborted() {
        // A 1 s delay at a 1e-8 s step: 1e8 samples of 500 bytes would be 50 GB.
        let err = DelayLine::<[u8; 500]>::new(100_000_000, 0, None).unwrap_err();
        assert_eq!(err.samples, 100_000_001);
        assert!(err.to_string().contains("use a larger step"), "{err}");
        assert!(DelayLine::<[u8; 500]>::new(1000, 10, None).is_ok());
    }
}
