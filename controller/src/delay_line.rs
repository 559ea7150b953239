//! A fixed delay of n samples: what came in n pushes ago comes out. The adaptive allocation
//! aligns its adaptation with a known loop delay with it (the supervisor's simulated dead time,
//! which may jitter, has a line of its own, `supervisor::delay::JitterLine`).
//!
//! # Examples
//! ```
//! use controller::DelayLine;
//! let mut line = DelayLine::new(2, 0);
//! let out: Vec<i32> = (1..=5).map(|v| line.push(v)).collect();
//! assert_eq!(out, [0, 0, 1, 2, 3]);
//! ```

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
}
