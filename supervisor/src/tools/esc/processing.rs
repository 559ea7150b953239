//! FMVSS 126's data processing (49 CFR 571.126 S7.11): the channels of a sine-with-dwell run as
//! the criteria read them.
//!
//! - **S7.11.1-S7.11.3** filtering: the steering-wheel angle through a 12-pole phaseless
//!   Butterworth low-pass of 10 Hz, the yaw rate and the lateral acceleration through one of
//!   6 Hz. "12-pole phaseless" is a 6-pole Butterworth run forward and then backward over the
//!   record ([`filtfilt`]): the two passes cancel each other's phase, and the magnitude is the
//!   6-pole one squared, ½ at the cut-off.
//! - **S7.11.4** the steering-wheel rate: the derivative of the filtered angle, through a 0.1 s
//!   moving average.
//! - **S7.11.5** the zeroing range: find the first instant the steering-wheel rate exceeds
//!   75°/s and stays above it for at least 200 ms (if it does not stay, the next instant it
//!   exceeds 75°/s, and so on); the zeroing range is the 1.0 s before that instant, and each
//!   channel has its mean over the range taken off.
//! - **S7.11.6** BOS is then sought from the end of the zeroing range on ([`Processed::search_from`]).
//!
//! The text read for these clauses: GB/T 30677-2014 (China's ESC standard, "modified in relation
//! to GTR 8", in ACEA's English translation of April 2015), clauses 7.10.2-7.10.7, which carry
//! FMVSS 126 S7.11.1-S7.11.6 clause for clause (their wording matches the regulation's as
//! published in 2007; the eCFR page itself was not readable here past S4).
//!
//! Choices where the text is silent, stated here so a user can redo them:
//! - the moving average of S7.11.4 is centred (a trailing one would move the rate 50 ms late,
//!   and the rest of S7.11 is phaseless); the derivative is the central difference;
//! - "exceeds 75°/s" is in magnitude (a first steer to the right turns the wheel at −75°/s);
//! - the 200 ms validity check is there to skip a measured rate's spikes; a sine with dwell of
//!   amplitude δ̂ turns the wheel above 75°/s for acos(75/(2π 0.7 δ̂))/(2π 0.7) s of its first
//!   half-cycle, under 200 ms when δ̂ < 28° (1.5A of a car whose A is below 19°: the thesis'
//!   car's is 16.7°). Read literally, the check then passes over the first half-cycle and the
//!   zeroing range would hold the first steer. When the held onset comes after the steering
//!   wheel has reached 5°, the first instant above 75°/s is taken instead, and the run says so
//!   ([`Processed::onset_held`], the report's `zeroing` column);
//! - the record is padded at both ends by its odd reflection before filtering and each pass
//!   starts from the steady state of its first sample (as SciPy's `sosfiltfilt` and MATLAB's
//!   `filtfilt` do), so that a record which starts straight and steady stays exactly so;
//! - the filter is designed by the bilinear transform with the cut-off pre-warped, so the
//!   digital filter is a Butterworth of exactly the cut-off asked.
//!
//! In the simulation the channels are the plant's truth (no noise, no sensor offset, no roll
//! in an accelerometer that is not there): filtering and zeroing change the criteria little
//! (measured on the thesis' car: see docs/results-esc.md), but the run is judged the way a
//! proving ground's run is, and the 14-DOF model's fast wheel and body wiggles are filtered out
//! of the yaw-rate peak as a proving ground's noise is.

use super::signals::{BOS_THRESHOLD_DEG, CriteriaError, Signals};

/// S7.11.1: the steering-wheel angle's cut-off \[Hz\].
pub const STEERING_CUTOFF_HZ: f64 = 10.0;
/// S7.11.2, S7.11.3: the yaw rate's and the lateral acceleration's cut-off \[Hz\].
pub const RESPONSE_CUTOFF_HZ: f64 = 6.0;
/// S7.11.1: the poles of each pass (12 in the two passes).
pub const POLES_PER_PASS: usize = 6;
/// S7.11.4: the moving average's length \[s\].
pub const RATE_AVERAGE: f64 = 0.1;
/// S7.11.5: the steering-wheel rate that starts the zeroing range's search \[deg/s\].
pub const RATE_THRESHOLD_DEG: f64 = 75.0;
/// S7.11.5: how long the rate must stay above the threshold \[s\].
pub const RATE_HOLD: f64 = 0.2;
/// S7.11.5: the zeroing range's length \[s\].
pub const ZEROING_RANGE: f64 = 1.0;

/// The channels after S7.11, and where the zeroing range was.
#[derive(Debug, Clone, PartialEq)]
pub struct Processed {
    /// Filtered and zeroed steering-wheel angle, yaw rate and lateral acceleration.
    pub signals: Signals,
    /// The zeroing range \[s\]: the 1.0 s before the steering-wheel rate's onset, cut at the
    /// record's start.
    pub zeroing: (f64, f64),
    /// Where BOS is sought from: the end of the zeroing range \[s\] (S7.11.6).
    pub search_from: f64,
    /// Whether the rate's onset held above 75°/s for 200 ms (S7.11.5's validity check); `false`
    /// where the first half-cycle was too slow to hold it and the first instant above 75°/s was
    /// taken instead (see the module doc).
    pub onset_held: bool,
}

/// The channels of `raw` processed as S7.11 says (see the module doc). `raw` must be sampled at
/// a constant interval (a trace's rows are).
pub fn process(raw: &Signals) -> Result<Processed, CriteriaError> {
    let dt = sample_interval(&raw.t)?;
    let rate_hz = 1.0 / dt;
    let steering = filtfilt(&raw.steering_wheel, STEERING_CUTOFF_HZ, rate_hz)?;
    let yaw_rate = filtfilt(&raw.yaw_rate, RESPONSE_CUTOFF_HZ, rate_hz)?;
    let ay = filtfilt(&raw.ay, RESPONSE_CUTOFF_HZ, rate_hz)?;
    let rate = steering_rate(&steering, dt);
    let (onset, onset_held) =
        rate_onset(&raw.t, &rate, &steering).ok_or(CriteriaError::NoZeroingRange)?;
    let end = raw.t[onset];
    let start = (end - ZEROING_RANGE).max(raw.t[0]);
    let range = raw.t.partition_point(|&x| x < start)..onset.max(1);
    let zeroed = |x: Vec<f64>| -> Vec<f64> {
        let mean = x[range.clone()].iter().sum::<f64>() / range.len() as f64;
        x.into_iter().map(|v| v - mean).collect()
    };
    Ok(Processed {
        signals: Signals {
            t: raw.t.clone(),
            steering_wheel: zeroed(steering),
            yaw_rate: zeroed(yaw_rate),
            ay: zeroed(ay),
        },
        zeroing: (start, end),
        search_from: end,
        onset_held,
    })
}

/// The constant interval between samples of `t` \[s\]: refused if the intervals differ by more
/// than 1e-6 of it (a trace's times are multiples of its row interval printed to 17 digits).
pub fn sample_interval(t: &[f64]) -> Result<f64, CriteriaError> {
    if t.len() < 3 {
        return Err(CriteriaError::Signals(format!(
            "{} samples, at least 3 needed",
            t.len()
        )));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(CriteriaError::Signals(format!(
            "t does not increase ({} to {})",
            t[0],
            t[t.len() - 1]
        )));
    }
    if let Some(i) = (1..t.len()).find(|&i| ((t[i] - t[i - 1]) / dt - 1.0).abs() > 1e-6) {
        return Err(CriteriaError::Signals(format!(
            "the samples are not evenly spaced (S7.11's filters need a constant rate): {} s \
             between samples {} and {i}, against {dt} s on average",
            t[i] - t[i - 1],
            i - 1
        )));
    }
    Ok(dt)
}

/// One second-order section, transposed direct form II: y = b₀x + z₁, z₁ ← b₁x − a₁y + z₂,
/// z₂ ← b₂x − a₂y.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Section {
    b: [f64; 3],
    a: [f64; 2],
}

impl Section {
    /// The state that holds the output at `x` for a constant input `x` (unit DC gain:
    /// b₀ + b₁ + b₂ = 1 + a₁ + a₂).
    fn steady(&self, x: f64) -> [f64; 2] {
        [(1.0 - self.b[0]) * x, (self.b[2] - self.a[1]) * x]
    }

    fn run(&self, x: &mut [f64]) {
        let Some(&first) = x.first() else { return };
        let [mut z1, mut z2] = self.steady(first);
        for v in x.iter_mut() {
            let input = *v;
            let y = self.b[0] * input + z1;
            z1 = self.b[1] * input - self.a[0] * y + z2;
            z2 = self.b[2] * input - self.a[1] * y;
            *v = y;
        }
    }
}

/// The sections of a 6-pole Butterworth low-pass of `cutoff_hz` at `rate_hz`, by the bilinear
/// transform with the cut-off pre-warped: K = tan(π f_c/f_s); the analog pole pair k
/// (k = 1, 2, 3) has quality factor Q_k = 1/(2 cos((2k − 1)π/12)), and its section is
/// b = K²(1, 2, 1)/d, a = (2(K² − 1), 1 − K/Q + K²)/d, d = 1 + K/Q + K².
fn butterworth(cutoff_hz: f64, rate_hz: f64) -> Result<[Section; 3], CriteriaError> {
    if !(cutoff_hz > 0.0 && cutoff_hz < rate_hz / 2.0) {
        return Err(CriteriaError::Signals(format!(
            "a {cutoff_hz} Hz filter needs more than {} samples a second; the trace has {rate_hz}",
            2.0 * cutoff_hz
        )));
    }
    let k = (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
    let section = |pair: usize| {
        let angle = (2 * pair - 1) as f64 * std::f64::consts::PI / (2 * POLES_PER_PASS) as f64;
        let q = 1.0 / (2.0 * angle.cos());
        let d = 1.0 + k / q + k * k;
        let b0 = k * k / d;
        Section {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) / d, (1.0 - k / q + k * k) / d],
        }
    };
    Ok([section(1), section(2), section(3)])
}

/// `x` through the 6-pole Butterworth low-pass of `cutoff_hz` forward and then backward (the
/// "12-pole phaseless" filter of S7.11.1): zero phase, gain |H(f)|² = 1/(1 + (tan(πf/f_s) /
/// tan(πf_c/f_s))¹²), ½ at the cut-off. The record is padded at each end by its odd reflection
/// (2x₀ − x_i) over up to a second's samples, and each pass starts at the steady
/// state of its first sample.
///
/// # Examples
/// ```
/// use supervisor::tools::esc::processing::filtfilt;
/// // A constant passes unchanged (unit DC gain, each pass started at its steady state); a
/// // sine at the cut-off comes out at half its amplitude, in phase.
/// let y = filtfilt(&[0.5; 2000], 6.0, 500.0).unwrap();
/// assert!(y.iter().all(|v| (v - 0.5).abs() < 1e-12));
/// let sine: Vec<f64> = (0..5000).map(|i| (std::f64::consts::TAU * 6.0 * i as f64 / 500.0).sin()).collect();
/// let y = filtfilt(&sine, 6.0, 500.0).unwrap();
/// assert!((2000..3000).all(|i| (y[i] - 0.5 * sine[i]).abs() < 1e-6));
/// ```
pub fn filtfilt(x: &[f64], cutoff_hz: f64, rate_hz: f64) -> Result<Vec<f64>, CriteriaError> {
    let sections = butterworth(cutoff_hz, rate_hz)?;
    let n = x.len();
    if n < 2 {
        return Ok(x.to_vec());
    }
    // A second covers the transient of a pass's start to 1e-4: its slowest poles' envelope
    // decays as e^(−2π f_c sin 15° t), 1e-4 after 9.2/(2π 6 Hz 0.259) = 0.94 s at 6 Hz.
    let pad = (rate_hz.ceil() as usize).min(n - 1);
    let mut y = Vec::with_capacity(n + 2 * pad);
    y.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    y.extend_from_slice(x);
    y.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    for _ in 0..2 {
        for s in &sections {
            s.run(&mut y);
        }
        y.reverse();
    }
    Ok(y[pad..pad + n].to_vec())
}

/// S7.11.4: the steering-wheel rate \[rad/s\]: the central difference of `angle` (one-sided at
/// the ends), through a centred moving average of 0.1 s (shorter at the ends).
pub fn steering_rate(angle: &[f64], dt: f64) -> Vec<f64> {
    let n = angle.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let derivative: Vec<f64> = (0..n)
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(1), (i + 1).min(n - 1));
            (angle[hi] - angle[lo]) / ((hi - lo) as f64 * dt)
        })
        .collect();
    let half = ((RATE_AVERAGE / dt / 2.0).round() as usize).max(1);
    // Running sums make the average O(n).
    let mut sums = Vec::with_capacity(n + 1);
    sums.push(0.0);
    for d in &derivative {
        sums.push(sums[sums.len() - 1] + d);
    }
    (0..n)
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(half), (i + half).min(n - 1));
            (sums[hi + 1] - sums[lo]) / (hi + 1 - lo) as f64
        })
        .collect()
}

/// S7.11.5: the index of the first sample whose |rate| exceeds 75°/s and stays above it for
/// 200 ms, and `true`; or, when that comes only after the steering-wheel angle has reached the
/// BOS threshold (the first half-cycle turned the wheel above 75°/s for less than 200 ms, and
/// the zeroing range would hold the first steer), the first sample above 75°/s and `false`.
/// `None` if the rate never exceeds 75°/s.
fn rate_onset(t: &[f64], rate: &[f64], angle: &[f64]) -> Option<(usize, bool)> {
    let threshold = RATE_THRESHOLD_DEG.to_radians();
    let above = |i: usize| rate[i].abs() > threshold;
    let first = (0..t.len()).find(|&i| above(i))?;
    let steer = BOS_THRESHOLD_DEG.to_radians();
    let steered = angle.iter().position(|a| a.abs() >= steer);
    let mut i = first;
    let held = loop {
        let Some(start) = (i..t.len()).find(|&j| above(j)) else {
            break None;
        };
        let held_until = t[start] + RATE_HOLD;
        match (start..t.len()).find(|&j| !above(j)) {
            // It dropped before 200 ms were up: look again from there.
            Some(drop) if t[drop] < held_until => i = drop,
            // It stayed above (or the record ends above it after 200 ms).
            Some(_) => break Some(start),
            None if t[t.len() - 1] >= held_until => break Some(start),
            None => break None,
        }
    };
    match (held, steered) {
        (Some(h), Some(s)) if h > s => Some((first, false)),
        (Some(h), _) => Some((h, true)),
        (None, _) => Some((first, false)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use simulation::scenario::Steering;
    use std::f64::consts::{PI, TAU};

    const RATE: f64 = 500.0;

    /// The amplitude of `f` Hz in the middle of a long record after filtfilt, against the
    /// design's |H(f)|².
    fn gain(f: f64, cutoff: f64) -> (f64, f64) {
        let n = 5000;
        let x: Vec<f64> = (0..n).map(|i| (TAU * f * i as f64 / RATE).sin()).collect();
        let y = filtfilt(&x, cutoff, RATE).unwrap();
        // The middle second, away from the ends; the gain is the least-squares fit of a sine
        // of the same phase (zero phase: no cosine part).
        let (lo, hi) = (2000, 3000);
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for i in lo..hi {
            sxy += x[i] * y[i];
            sxx += x[i] * x[i];
        }
        let w = |f: f64| (PI * f / RATE).tan();
        let design = 1.0 / (1.0 + (w(f) / w(cutoff)).powi(12));
        (sxy / sxx, design)
    }

    #[test]
    fn the_filter_is_the_12_pole_butterworth_of_s7_11() {
        // Half the amplitude at the cut-off (−6 dB: two passes of −3 dB), flat below, 1/4097
        // an octave above. Tolerance 1e-6: a sine of a whole number of cycles over the fitted
        // second has no leakage, and the ends' transients are 4 s away.
        for (f, cutoff) in [
            (6.0, 6.0),
            (10.0, 10.0),
            (1.0, 6.0),
            (12.0, 6.0),
            (3.0, 6.0),
        ] {
            let (measured, design) = gain(f, cutoff);
            assert!(
                (measured - design).abs() < 1e-6,
                "{f} Hz through {cutoff} Hz: {measured} against {design}"
            );
        }
        let (half, _) = gain(6.0, 6.0);
        assert!((half - 0.5).abs() < 1e-6, "{half}");
    }

    #[test]
    fn the_filter_moves_no_peak() {
        // A symmetric pulse keeps its peak's time (zero phase): a Gaussian of 0.1 s width
        // centred on a sample; a causal 6-pole Butterworth at 6 Hz would delay it ~60 ms.
        let x: Vec<f64> = (0..1000)
            .map(|i| (-((i as f64 / RATE - 1.0) / 0.1).powi(2)).exp())
            .collect();
        let y = filtfilt(&x, 6.0, RATE).unwrap();
        let peak = (0..y.len()).max_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
        assert_eq!(peak, 500);
        // The two sides stay mirror images, to 1e-6 (measured: 1e-9, the recursions' rounding
        // over 2000 samples): a causal pass's 60 ms delay would part them by some 0.3 at 50 ms.
        for k in 1..200 {
            assert!((y[500 - k] - y[500 + k]).abs() < 1e-6, "{k}");
        }
    }

    /// A sine with dwell of `amplitude_deg` from `start`, sampled at 2 ms for 5 s, with
    /// constant offsets on every channel (a sensor's).
    fn swd(amplitude_deg: f64, start: f64, offsets: [f64; 3]) -> Signals {
        let s = Steering::SineWithDwell {
            amplitude: amplitude_deg.to_radians(),
            start,
            frequency: 0.7,
            dwell: 0.5,
        };
        let t: Vec<f64> = (0..=2500).map(|i| i as f64 / RATE).collect();
        Signals {
            steering_wheel: t.iter().map(|&x| s.angle(x) + offsets[0]).collect(),
            yaw_rate: t.iter().map(|&x| 0.2 * s.angle(x) + offsets[1]).collect(),
            ay: t.iter().map(|&x| 3.0 * s.angle(x) + offsets[2]).collect(),
            t,
        }
    }

    #[test]
    fn the_zeroing_range_ends_where_the_steering_wheel_turns_at_75_deg_s() {
        // A 100° sine at 0.7 Hz turns at 440°/s from its start: the centred 0.1 s average of
        // its rate crosses 75°/s about 50 ms·(1 − 75/440) = 41 ms before the start (the
        // average reaches back half its length; the filter spreads the kink by ~10 ms more),
        // so the onset lies within 60 ms before the steer's start.
        let start = 1.2;
        let p = process(&swd(100.0, start, [0.02, -0.01, 0.3])).unwrap();
        assert!(
            p.search_from <= start && p.search_from > start - 0.06,
            "{}",
            p.search_from
        );
        assert!((p.zeroing.1 - p.zeroing.0 - 1.0).abs() < 1e-12);
        // The offsets are gone, exactly: the filters pass a constant unchanged, so the zeroed
        // channels with the offsets are those without them (to rounding).
        let clean = process(&swd(100.0, start, [0.0; 3])).unwrap();
        assert_eq!(clean.search_from, p.search_from);
        for (a, b) in [
            (&p.signals.steering_wheel, &clean.signals.steering_wheel),
            (&p.signals.yaw_rate, &clean.signals.yaw_rate),
            (&p.signals.ay, &clean.signals.ay),
        ] {
            assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9));
        }
        // And the channels start within 5e-4 of their amplitude of zero (measured: 3.6e-4).
        // Not exactly zero: the 6-pole pair of Q = 1.93 rings, and run backwards it rings
        // before the steer's kink (1 % of the amplitude 50 ms before it, decaying as
        // e^(−2π 6 Hz sin 15° τ)), so the range's mean holds some of that ringing.
        let amplitude = 3.0 * 100f64.to_radians();
        assert!(
            p.signals.ay[0].abs() < 5e-4 * amplitude,
            "{}",
            p.signals.ay[0]
        );
    }

    #[test]
    fn a_first_half_cycle_too_slow_for_200_ms_starts_the_range_at_its_first_75_deg_s() {
        // 25° at 0.7 Hz turns at 110°/s at most: above 75°/s for ωt < acos(75/110) = 0.82 rad,
        // 0.19 s from the start, under 200 ms. Read literally, the onset would be at the
        // reversal, after the wheel reached 5°: the first instant above 75°/s is taken instead,
        // and flagged. The centred 0.1 s average of a rate that jumps to 110°/s at the start
        // reaches 75°/s when 110 (0.05 + τ)/0.1 = 75, τ = 18 ms after it.
        let start = 1.2;
        let p = process(&swd(25.0, start, [0.0; 3])).unwrap();
        assert!(!p.onset_held);
        assert!(
            p.search_from > start + 0.01 && p.search_from < start + 0.03,
            "{}",
            p.search_from
        );
        // 100°: held, as the first test shows.
        assert!(process(&swd(100.0, start, [0.0; 3])).unwrap().onset_held);
        // No rate above 75°/s at all (10°: 44°/s at most): no range.
        let slow = swd(10.0, start, [0.0; 3]);
        assert_eq!(process(&slow), Err(CriteriaError::NoZeroingRange));
    }

    #[test]
    fn uneven_or_too_slow_samples_are_refused() {
        let mut s = swd(100.0, 1.2, [0.0; 3]);
        s.t[10] += 1e-4;
        assert!(matches!(process(&s), Err(CriteriaError::Signals(m)) if m.contains("evenly")));
        let coarse: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
        assert!(matches!(
            filtfilt(&coarse, 6.0, 10.0),
            Err(CriteriaError::Signals(m)) if m.contains("samples a second")
        ));
    }
}
