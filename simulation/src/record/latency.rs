//! Latency histograms: how long each lock-step step (or each round trip of a transport
//! benchmark) took on the wall clock, as percentiles.
//!
//! A mean hides what matters to a closed loop: one step that stalls for a scheduler tick.
//! [`LatencyHistogram`] keeps every sample in an HDR histogram (three significant digits, 1 ns
//! to 100 s, allocated once up front, so recording on the hot path allocates nothing) and
//! [`Latency`] reports the percentiles up to p99.99 and the maximum. Wall-clock figures are
//! never deterministic: they go to `timing.json` and benchmark reports, never to the trace.
//!
//! # Examples
//! ```
//! use std::time::Duration;
//! use simulation::record::latency::LatencyHistogram;
//! let mut h = LatencyHistogram::new();
//! for us in 1..=100 {
//!     h.record(Duration::from_micros(us));
//! }
//! let l = h.summary();
//! assert_eq!(l.samples, 100);
//! assert!((l.p50_us - 50.0).abs() < 0.1);
//! assert!((l.max_us - 100.0).abs() < 0.1);
//! ```

use hdrhistogram::Histogram;
use serde::Serialize;
use std::time::Duration;

/// Longest latency the histogram resolves \[ns\]; longer samples are clamped to it.
const MAX_NS: u64 = 100_000_000_000;

/// An HDR histogram of durations, 1 ns to 100 s at three significant digits (module doc).
#[derive(Debug, Clone)]
pub struct LatencyHistogram {
    histogram: Histogram<u64>,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyHistogram {
    /// An empty histogram, 1 ns to 100 s at three significant digits.
    pub fn new() -> Self {
        Self {
            // The bounds are constants that hdrhistogram accepts: this cannot fail.
            histogram: Histogram::new_with_bounds(1, MAX_NS, 3)
                .unwrap_or_else(|_| unreachable!("constant histogram bounds")),
        }
    }

    /// Records one sample (clamped to 1 ns .. 100 s). Allocates nothing.
    pub fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos())
            .unwrap_or(MAX_NS)
            .clamp(1, MAX_NS);
        self.histogram.saturating_record(ns);
    }

    /// The percentiles of what was recorded (zeros when nothing was).
    pub fn summary(&self) -> Latency {
        let h = &self.histogram;
        let us = |ns: u64| ns as f64 / 1000.0;
        if h.is_empty() {
            return Latency::default();
        }
        Latency {
            samples: h.len(),
            mean_us: h.mean() / 1000.0,
            p50_us: us(h.value_at_quantile(0.5)),
            p90_us: us(h.value_at_quantile(0.9)),
            p99_us: us(h.value_at_quantile(0.99)),
            p999_us: us(h.value_at_quantile(0.999)),
            p9999_us: us(h.value_at_quantile(0.9999)),
            max_us: us(h.max()),
        }
    }
}

/// Percentiles of a latency histogram \[µs\].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Latency {
    /// Samples recorded.
    pub samples: u64,
    /// Mean \[µs\].
    pub mean_us: f64,
    /// Median \[µs\].
    pub p50_us: f64,
    /// 90th percentile \[µs\].
    pub p90_us: f64,
    /// 99th percentile \[µs\].
    pub p99_us: f64,
    /// 99.9th percentile \[µs\].
    pub p999_us: f64,
    /// 99.99th percentile \[µs\].
    pub p9999_us: f64,
    /// Longest \[µs\].
    pub max_us: f64,
}
