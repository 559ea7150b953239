//! A tiny seeded pseudo-random generator (xorshift64*, Vigna 2016) for what must be random-looking
//! yet the same bits on every machine and in every process: sensitivity draws, simulated delay
//! jitter, and the test-only controller jitter knob.
//!
//! # Examples
//! ```
//! use simulation::rng::XorShift;
//! let (mut a, mut b) = (XorShift::new(42), XorShift::new(42));
//! assert_eq!(a.next_u64(), b.next_u64());
//! assert!((0.0..1.0).contains(&a.unit()));
//! assert!(a.below(5) < 5);
//! ```

/// xorshift64*: 64 bits of state, period 2⁶⁴ − 1, good enough for simulation draws (not for
/// cryptography).
#[derive(Debug, Clone)]
pub struct XorShift(u64);

impl XorShift {
    /// A generator from `seed` (any value: small seeds are spread, and 0 is avoided).
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }

    /// The next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in [0, 1), 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [−1, 1).
    pub fn symmetric(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }

    /// Uniform in 0..n (n > 0; 0 for n = 0).
    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            return 0;
        }
        // The high bits of a multiply: no modulo bias worth speaking of for small n.
        ((u128::from(self.next_u64()) * u128::from(n)) >> 64) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::XorShift;

    #[test]
    fn draws_are_uniform_and_repeat_with_their_seed() {
        let mut a = XorShift::new(7);
        let xs: Vec<f64> = (0..10_000).map(|_| a.symmetric()).collect();
        assert!(xs.iter().all(|x| (-1.0..1.0).contains(x)));
        // The mean of 10 000 uniform draws on [−1, 1) has σ = 0.577/100: 0.03 is five σ.
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!(xs.iter().any(|x| *x > 0.99) && xs.iter().any(|x| *x < -0.99));
        let mut b = XorShift::new(7);
        assert!(xs.iter().all(|x| *x == b.symmetric()));
        // below(n) hits every value of 0..n and nothing else.
        let mut c = XorShift::new(1);
        let mut seen = [0u32; 6];
        for _ in 0..6000 {
            seen[c.below(6) as usize] += 1;
        }
        assert!(seen.iter().all(|&n| n > 800), "{seen:?}");
    }
}
