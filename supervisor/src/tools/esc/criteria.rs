//! FMVSS 126's performance criteria of one sine-with-dwell run, computed from its trace.
//!
//! The standard (49 CFR 571.126, as amended to 2011) judges a run by three numbers (S5.2: every
//! run of the S7.9 series must meet S5.2.1 and S5.2.2, and every run of 5A or more S5.2.3):
//!
//! - **S5.2.1** lateral stability: the yaw rate 1.000 s after the completion of steer (COS,
//!   "time T₀ + 1" of the standard's Figure 1) is at most 35 % of the *first peak value of yaw
//!   rate recorded after the steering-wheel angle changes sign (between first and second
//!   peaks)*, ψ̇_peak, of the same run;
//! - **S5.2.2** the yaw rate 1.750 s after COS is at most 20 % of that same peak;
//! - **S5.2.3** responsiveness: the lateral displacement of the centre of gravity with respect
//!   to its initial straight path, 1.07 s after the beginning of steer (BOS), is at least
//!   1.83 m for a vehicle of GVWR up to 3500 kg (1.52 m above); it is computed as the double
//!   integral over time of the lateral acceleration measured at the centre of gravity, from
//!   t = 0 at BOS (S5.2.3(a), (b)).
//!
//! The time origins and the processing, from S7.11 (data processing, [`super::processing`]):
//! the channels are filtered and zeroed first (S7.11.1-S7.11.5); BOS is the first instant after
//! the end of the zeroing range at which the filtered, zeroed steering-wheel angle reaches 5° in
//! the direction of the first steer, interpolated (S7.11.6); COS is the time the steering-wheel
//! angle returns to zero at the completion of the manoeuvre, interpolated (S7.11.7); ψ̇_peak is
//! the first local yaw-rate peak produced by the reversal of the steering wheel, and the yaw
//! rates 1.000 s and 1.750 s after COS are interpolated (S7.11.8); the lateral velocity is the
//! integral of the processed lateral acceleration, zeroed at BOS, and the displacement the
//! integral of that velocity, zeroed at BOS, read at BOS + 1.07 s by interpolation (S7.11.9).
//!
//! **Where this was checked.** The published text read for these clauses is GB/T 30677-2014
//! (China's ESC standard, which says it is "modified in relation to GTR 8"), in ACEA's English
//! translation of April 2015: its 5.1.1-5.1.6 carry S5.2-S5.2.3(b), its 7.6 S7.6, its
//! 7.7.3-7.7.7 S7.9-S7.9.5 and its 7.10.2-7.10.10 S7.11.1-S7.11.9, in the same order and, but
//! for the translation, the same words (yaw rate "1s after completion of the Sine with Dwell
//! steering input ... 35% of the first peak value of yaw rate recorded after the steering wheel
//! angle direction changes (between first and second peaks)"; "the first local yaw rate peak
//! produced by the reversal of the steering wheel"; lateral displacement from BOS, double
//! integration of a_y at the centre of mass). The FMVSS section numbers are the regulation's as
//! we know them; the eCFR and Cornell LII pages of 571.126 could be read here only up to S4.
//! Where GB/T differs it is not followed: it takes A at 3.0 m/s², FMVSS at 0.3 g (2.94 m/s²), and
//! it allows a GPS measurement of the displacement.
//!
//! What differs from a proving ground, and why it matters little here: the trace is the plant's
//! truth, noise-free and without sensor offsets, so S7.11's filters and zeroing have little to
//! remove (on the thesis' car they move COS 14 ms later, the kink of the steer's end smoothed,
//! and the ratios by a median 0.003; see docs/results-esc.md), and S7.11.3's roll and placement
//! corrections of the accelerometer have nothing to correct: `ay` is the centre of gravity's
//! lateral acceleration in the body frame, parallel to the road (V̇_y + V_x r), what an
//! accelerometer there, corrected for roll, measures. The displacement is S5.2.3's double
//! integral of that, not the car's offset from the line it drove on before the steer: the two
//! part as the heading turns (the report's `path_offset_m` has the offset by position; on the
//! thesis' car the integral is 1-3 % the larger at 5A, where the heading has turned 11-15° by
//! BOS + 1.07 s, 1-5 % in every run whose β stays below 20°, and up to 16 % in runs that
//! spin. No verdict of the regulation's case depends on it (3-4 m against 1.83 m); on the
//! low-grip road WLS passes at 9.5-10.5A by the integral, 1.86-1.91 m, and would fail by
//! position, 1.76-1.81 m).
//!
//! A local peak is a sample at least as large as the one before it and larger than the one
//! after it, of the processed yaw rate: the 6 Hz filter removes the 14-DOF model's fast wheel
//! and body wiggles (in the raw trace they make an earlier local peak in 42 of 447 runs of
//! four controllers); what is left is motion in the filter's band, which the regulation counts
//! (15 of those runs, all of the adaptive allocation, whose commands make the yaw rate pause on
//! its way to the peak: a lower ψ̇_peak and so larger ratios).
//!
//! The ratios are signed: r(t)/ψ̇_peak. A yaw rate that has swung past zero to the other side
//! gives a negative ratio, which passes, as the standard's "must not exceed" reads.
//!
//! # Examples
//! ```
//! use supervisor::tools::esc::criteria::{Signals, evaluate, Limits};
//! // A run whose car follows nothing: the steering wheel turns, the car does not yaw.
//! let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
//! let steer = simulation::scenario::Steering::SineWithDwell {
//!     amplitude: 100f64.to_radians(), start: 0.5, frequency: 0.7, dwell: 0.5 };
//! let signals = Signals {
//!     steering_wheel: t.iter().map(|&t| steer.angle(t)).collect(),
//!     yaw_rate: vec![0.0; t.len()],
//!     ay: vec![0.0; t.len()],
//!     t,
//! };
//! let err = evaluate(&signals, &Limits::light_vehicle(), true).unwrap_err();
//! assert!(err.to_string().contains("no yaw-rate peak"), "{err}");
//! ```

pub use super::signals::{BOS_THRESHOLD_DEG, CriteriaError, Signals};

/// S5.2.1: the largest yaw rate 1.000 s after COS, as a fraction of ψ̇_peak.
pub const YAW_RATIO_LIMIT_1_00: f64 = 0.35;
/// S5.2.2: the largest yaw rate 1.750 s after COS, as a fraction of ψ̇_peak.
pub const YAW_RATIO_LIMIT_1_75: f64 = 0.20;
/// S5.2.1: when the first ratio is taken, after COS \[s\].
pub const RATIO_TIME_1_00: f64 = 1.0;
/// S5.2.2: when the second ratio is taken, after COS \[s\].
pub const RATIO_TIME_1_75: f64 = 1.75;
/// S5.2.3: when the lateral displacement is taken, after BOS \[s\].
pub const DISPLACEMENT_TIME: f64 = 1.07;
/// S5.2.3: the least displacement of a vehicle of GVWR up to [`GVWR_LIMIT`] \[m\] (6 ft).
pub const DISPLACEMENT_LIGHT: f64 = 1.83;
/// S5.2.3: the least displacement of a heavier vehicle \[m\] (5 ft).
pub const DISPLACEMENT_HEAVY: f64 = 1.52;
/// S5.2.3: the GVWR that separates the two displacement limits \[kg\].
pub const GVWR_LIMIT: f64 = 3500.0;
/// S5.2.3: the displacement criterion applies to runs of at least this many A.
pub const DISPLACEMENT_FROM_K: f64 = 5.0;
/// The criteria's limits for one vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The least lateral displacement at 1.07 s after BOS \[m\] (S5.2.3).
    pub displacement: f64,
}

impl Limits {
    /// The limits of a vehicle of GVWR up to 3500 kg: 1.83 m.
    pub fn light_vehicle() -> Self {
        Self {
            displacement: DISPLACEMENT_LIGHT,
        }
    }

    /// The limits of a vehicle of this mass \[kg\]. The vehicle files hold no GVWR (the loaded
    /// limit); the simulated mass stands in for it, which picks the right limit unless the car is
    /// within a payload of 3500 kg (the thesis' car: 1420 kg).
    pub fn for_mass(mass: f64) -> Self {
        Self {
            displacement: if mass <= GVWR_LIMIT {
                DISPLACEMENT_LIGHT
            } else {
                DISPLACEMENT_HEAVY
            },
        }
    }
}

/// The criteria's numbers of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// +1 when the first steer is to the left (counterclockwise), −1 to the right.
    pub direction: f64,
    /// BOS \[s\] (S7.11.6).
    pub beginning_of_steer: f64,
    /// COS \[s\] (S7.11.7).
    pub completion_of_steer: f64,
    /// ψ̇_peak, signed \[rad/s\] (S5.2.1, S7.11.8).
    pub first_peak_yaw_rate: f64,
    /// When ψ̇_peak occurred \[s\].
    pub first_peak_time: f64,
    /// r(COS + 1.000 s)/ψ̇_peak (S5.2.1).
    pub ratio_1_00: f64,
    /// r(COS + 1.750 s)/ψ̇_peak (S5.2.2).
    pub ratio_1_75: f64,
    /// The lateral displacement 1.07 s after BOS, positive in the direction of the first steer
    /// \[m\] (S5.2.3).
    pub displacement: f64,
}

/// A run's verdict per criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// S5.2.1 holds.
    pub yaw_1_00: bool,
    /// S5.2.2 holds.
    pub yaw_1_75: bool,
    /// S5.2.3 holds; `None` where it does not apply (below 5A).
    pub displacement: Option<bool>,
}

impl Verdict {
    /// Every criterion that applies holds.
    pub fn passed(&self) -> bool {
        self.yaw_1_00 && self.yaw_1_75 && self.displacement.unwrap_or(true)
    }
}

/// The verdict of `m` under `limits`; `displacement_applies` when the run's amplitude is at
/// least 5A.
pub fn verdict(m: &Metrics, limits: &Limits, displacement_applies: bool) -> Verdict {
    Verdict {
        yaw_1_00: m.ratio_1_00 <= YAW_RATIO_LIMIT_1_00,
        yaw_1_75: m.ratio_1_75 <= YAW_RATIO_LIMIT_1_75,
        displacement: displacement_applies.then_some(m.displacement >= limits.displacement),
    }
}

/// The criteria's numbers and verdict of one run whose signals are taken as they are (already
/// processed, or synthetic).
pub fn evaluate(
    s: &Signals,
    limits: &Limits,
    displacement_applies: bool,
) -> Result<(Metrics, Verdict), CriteriaError> {
    let m = metrics(s)?;
    Ok((m, verdict(&m, limits, displacement_applies)))
}

/// The criteria's numbers and verdict of one run from its raw channels: processed as S7.11 says
/// ([`super::processing::process`]), BOS sought after the zeroing range.
pub fn judge(
    raw: &Signals,
    limits: &Limits,
    displacement_applies: bool,
) -> Result<(Metrics, Verdict, super::processing::Processed), CriteriaError> {
    let p = super::processing::process(raw)?;
    let m = metrics_from(&p.signals, p.search_from)?;
    Ok((m, verdict(&m, limits, displacement_applies), p))
}

/// The criteria's numbers of one run (see the module doc for the definitions), BOS sought from
/// the first sample.
pub fn metrics(s: &Signals) -> Result<Metrics, CriteriaError> {
    metrics_from(s, f64::NEG_INFINITY)
}

/// The criteria's numbers of one run, BOS sought from `search_from` \[s\] on (S7.11.6: after
/// the end of the zeroing range, [`super::processing::Processed::search_from`]).
pub fn metrics_from(s: &Signals, search_from: f64) -> Result<Metrics, CriteriaError> {
    check(s)?;
    let t = &s.t;
    let sw = &s.steering_wheel;
    let threshold = BOS_THRESHOLD_DEG.to_radians();
    // S7.11.6: BOS, the first sample at or beyond 5°, interpolated; its sign is the direction.
    let from = t.partition_point(|&x| x < search_from);
    let i_bos = (from..sw.len())
        .find(|&i| sw[i].abs() >= threshold)
        .ok_or(CriteriaError::NoBeginningOfSteer)?;
    let direction = sw[i_bos].signum();
    let bos = if i_bos == 0 {
        t[0]
    } else {
        crossing(t, sw, i_bos, direction * threshold)
    };
    // The sign change between the first and the second peak: the first sample on the other side.
    let i_reverse = (i_bos..sw.len())
        .find(|&i| direction * sw[i] < 0.0)
        .ok_or(CriteriaError::NoCompletionOfSteer("never changes sign"))?;
    // S7.11.7: COS, where the angle returns to zero from the second (dwelled) peak.
    let i_back = (i_reverse..sw.len())
        .find(|&i| direction * sw[i] >= 0.0)
        .ok_or(CriteriaError::NoCompletionOfSteer("never returns to zero"))?;
    let cos = zero_crossing(t, sw, i_back);
    // S5.2.1, S7.11.8: the first local peak of yaw rate of the second steer's sign after the
    // sign change: a sample of that sign at least as large as the one before it and larger than
    // the one after it.
    let reversal = -direction;
    let y = |i: usize| reversal * s.yaw_rate[i];
    let i_peak = (i_reverse.max(1)..t.len() - 1)
        .find(|&i| y(i) > 0.0 && y(i) >= y(i - 1) && y(i) > y(i + 1))
        .ok_or(CriteriaError::NoPeak)?;
    let peak = s.yaw_rate[i_peak];
    let ratio_at = |after: f64, what| -> Result<f64, CriteriaError> {
        Ok(at(t, &s.yaw_rate, cos + after, what)? / peak)
    };
    let ratio_1_00 = ratio_at(RATIO_TIME_1_00, "COS + 1.00 s (S5.2.1)")?;
    let ratio_1_75 = ratio_at(RATIO_TIME_1_75, "COS + 1.75 s (S5.2.2)")?;
    let displacement = direction * displacement(t, &s.ay, bos, bos + DISPLACEMENT_TIME)?;
    Ok(Metrics {
        direction,
        beginning_of_steer: bos,
        completion_of_steer: cos,
        first_peak_yaw_rate: peak,
        first_peak_time: t[i_peak],
        ratio_1_00,
        ratio_1_75,
        displacement,
    })
}

fn check(s: &Signals) -> Result<(), CriteriaError> {
    let n = s.t.len();
    if s.steering_wheel.len() != n || s.yaw_rate.len() != n || s.ay.len() != n {
        return Err(CriteriaError::Signals(format!(
            "lengths differ: t {n}, steering wheel {}, yaw rate {}, ay {}",
            s.steering_wheel.len(),
            s.yaw_rate.len(),
            s.ay.len()
        )));
    }
    if n < 3 {
        return Err(CriteriaError::Signals(format!(
            "{n} samples, at least 3 needed"
        )));
    }
    if let Some(i) = (1..n).find(|&i| s.t[i].is_nan() || s.t[i] <= s.t[i - 1]) {
        return Err(CriteriaError::Signals(format!(
            "t does not increase at sample {i} ({} after {})",
            s.t[i],
            s.t[i - 1]
        )));
    }
    Ok(())
}

/// Where `y` crosses `level` between samples i − 1 and i, by linear interpolation.
fn crossing(t: &[f64], y: &[f64], i: usize, level: f64) -> f64 {
    let (y0, y1) = (y[i - 1], y[i]);
    if y1 == y0 {
        return t[i];
    }
    t[i - 1] + (t[i] - t[i - 1]) * (level - y0) / (y1 - y0)
}

/// Where `y` reaches zero between samples i − 1 (on the other side) and i (at zero or past it).
///
/// A profile that has ended is exactly 0 from its first sample after the true crossing, so the
/// line through those two samples would put the crossing on that sample, up to a row late; the
/// line through the two samples before it finds it within the interval instead (the sine is
/// straight near its zero: its curvature vanishes there).
fn zero_crossing(t: &[f64], y: &[f64], i: usize) -> f64 {
    if y[i] == 0.0 && i >= 2 && y[i - 2] != y[i - 1] {
        let (t0, t1) = (t[i - 2], t[i - 1]);
        let z = t1 - y[i - 1] * (t1 - t0) / (y[i - 1] - y[i - 2]);
        return z.clamp(t[i - 1], t[i]);
    }
    crossing(t, y, i, 0.0)
}

/// `y` at time `when` (within the samples' times), interpolated linearly; `None` outside.
pub fn interpolate(t: &[f64], y: &[f64], when: f64) -> Option<f64> {
    if t.len() < 2 || y.len() != t.len() || !(when >= t[0] && when <= t[t.len() - 1]) {
        return None;
    }
    at(t, y, when, "").ok()
}

/// `y` at time `when`, interpolated linearly.
fn at(t: &[f64], y: &[f64], when: f64, what: &'static str) -> Result<f64, CriteriaError> {
    let end = t[t.len() - 1];
    if when > end {
        return Err(CriteriaError::TooShort {
            what,
            at: when,
            end,
        });
    }
    let i = t.partition_point(|&x| x < when).max(1);
    let w = (when - t[i - 1]) / (t[i] - t[i - 1]);
    Ok(y[i - 1] + w * (y[i] - y[i - 1]))
}

/// ∫∫ a dt dt from `from` (velocity and displacement zero there) to `to`, for `a` linear between
/// samples: exact for a piecewise-linear signal (S5.2.3(a), S7.11.9).
fn displacement(t: &[f64], a: &[f64], from: f64, to: f64) -> Result<f64, CriteriaError> {
    let a_from = at(t, a, from, "BOS")?;
    let a_to = at(t, a, to, "BOS + 1.07 s (S5.2.3)")?;
    let mut knots: Vec<(f64, f64)> = vec![(from, a_from)];
    knots.extend(
        t.iter()
            .zip(a)
            .filter(|(x, _)| **x > from && **x < to)
            .map(|(x, y)| (*x, *y)),
    );
    knots.push((to, a_to));
    let (mut v, mut y) = (0.0, 0.0);
    for w in knots.windows(2) {
        let ((t0, a0), (t1, a1)) = (w[0], w[1]);
        let h = t1 - t0;
        y += v * h + h * h * (2.0 * a0 + a1) / 6.0;
        v += h * (a0 + a1) / 2.0;
    }
    Ok(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use simulation::scenario::Steering;

    const DT: f64 = 0.01;
    const START: f64 = 0.5;

    fn steering(amplitude_deg: f64) -> Steering {
        Steering::SineWithDwell {
            amplitude: amplitude_deg.to_radians(),
            start: START,
            frequency: 0.7,
            dwell: 0.5,
        }
    }

    /// COS of the profile above: start + 1/f + dwell.
    fn cos() -> f64 {
        START + 1.0 / 0.7 + 0.5
    }

    /// A trace of 5 s at `DT` with the sine with dwell of `amplitude_deg` and the yaw rate and
    /// lateral acceleration given as functions of t.
    fn trace(
        amplitude_deg: f64,
        yaw_rate: impl Fn(f64) -> f64,
        ay: impl Fn(f64) -> f64,
    ) -> Signals {
        let t: Vec<f64> = (0..=500).map(|i| i as f64 * DT).collect();
        let s = steering(amplitude_deg);
        Signals {
            steering_wheel: t.iter().map(|&x| s.angle(x)).collect(),
            yaw_rate: t.iter().map(|&x| yaw_rate(x)).collect(),
            ay: t.iter().map(|&x| ay(x)).collect(),
            t,
        }
    }

    /// A yaw rate that follows the first steer (positive), then from the sign change at
    /// START + 1/(2f) falls linearly to −peak at `t_peak` (a sample time), then goes linearly to
    /// −peak·`hold` at `t_hold` (a sample time) and stays there.
    fn yaw_rate(peak: f64, t_peak: f64, hold: f64, t_hold: f64) -> impl Fn(f64) -> f64 {
        let sign_change = START + 0.5 / 0.7;
        let first = steering(100.0);
        move |t: f64| {
            if t < sign_change {
                0.3 * first.angle(t) / 100f64.to_radians()
            } else if t < t_peak {
                -peak * (t - sign_change) / (t_peak - sign_change)
            } else if t < t_hold {
                -peak + (peak - peak * hold) * (t - t_peak) / (t_hold - t_peak)
            } else {
                -peak * hold
            }
        }
    }

    #[test]
    fn the_time_origins_are_the_regulation_s() {
        let s = trace(100.0, yaw_rate(0.5, 1.6, 0.1, 3.0), |_| 0.0);
        let m = metrics(&s).unwrap();
        assert_eq!(m.direction, 1.0);
        // BOS: 100 sin(2π 0.7 τ) = 5°, τ = asin(0.05)/(2π 0.7) = 11.37 ms; the chord of the
        // sine over the 10 ms row that holds it misses the sine by at most h²/8 |δ''| and so
        // the crossing by h²/8 |δ''|/|δ'| = h² ω tan(ωτ)/8 ≤ 1e-4 · 4.4 · 0.088/8 = 4.8e-6 s.
        let bos = START + (0.05f64).asin() / (std::f64::consts::TAU * 0.7);
        assert!(
            (m.beginning_of_steer - bos).abs() < 4.8e-6,
            "{}",
            m.beginning_of_steer
        );
        // COS: start + 1/f + dwell = 2.4286 s, between two samples; the extrapolation from the
        // last two samples of the straight end of the sine errs by (τ ω)³/6 ≈ 1e-5 s.
        assert!(
            (m.completion_of_steer - cos()).abs() < 2e-5,
            "{}",
            m.completion_of_steer
        );
        assert_eq!(m.first_peak_yaw_rate, -0.5);
        assert_eq!(m.first_peak_time, 1.6);
    }

    #[test]
    fn a_yaw_rate_at_exactly_35_percent_at_one_second_passes_s5_2_1_and_fails_s5_2_2() {
        // −0.5 rad/s at 1.6 s, down to 35 % of it by COS + 0.5 s and held there: the ratio is
        // 0.35 exactly at 1.00 s (S5.2.1 allows "at most 35 %") and still at 1.75 s (S5.2.2
        // allows 20 %). 0.5 and 0.35·0.5 are exact in binary, so the ratio is 0.35 to the bit.
        let t_hold = ((cos() + 0.5) / DT).ceil() * DT;
        let s = trace(100.0, yaw_rate(0.5, 1.6, 0.35, t_hold), |_| 0.0);
        let (m, v) = evaluate(&s, &Limits::light_vehicle(), false).unwrap();
        assert_eq!(m.ratio_1_00, 0.35);
        assert_eq!(m.ratio_1_75, 0.35);
        assert!(v.yaw_1_00);
        assert!(!v.yaw_1_75);
        assert_eq!(v.displacement, None);
        assert!(!v.passed());
    }

    #[test]
    fn a_decaying_yaw_rate_gives_its_known_ratios() {
        // r = −0.6 e^(−(t − 1.6)/0.4) after the peak: the ratios are e^(−(COS + 1 − 1.6)/0.4)
        // = 0.0456 and e^(−(COS + 1.75 − 1.6)/0.4) = 0.0070; linear interpolation between samples
        // 10 ms apart errs by at most h²/8 · r'' = 3e-4 relative.
        let sign_change = START + 0.5 / 0.7;
        let r = |t: f64| {
            if t < sign_change {
                0.2
            } else if t < 1.6 {
                -0.6 * (t - sign_change) / (1.6 - sign_change)
            } else {
                -0.6 * (-(t - 1.6) / 0.4).exp()
            }
        };
        let s = trace(-100.0, move |t| -r(t), |_| 0.0);
        let (m, v) = evaluate(&s, &Limits::light_vehicle(), false).unwrap();
        assert_eq!(m.direction, -1.0);
        assert_eq!(m.first_peak_yaw_rate, 0.6);
        let expect = |after: f64| (-(cos() + after - 1.6) / 0.4).exp();
        assert!(
            (m.ratio_1_00 / expect(1.0) - 1.0).abs() < 3e-4,
            "{}",
            m.ratio_1_00
        );
        assert!(
            (m.ratio_1_75 / expect(1.75) - 1.0).abs() < 3e-4,
            "{}",
            m.ratio_1_75
        );
        assert!(v.passed());
    }

    #[test]
    fn the_displacement_is_the_double_integral_of_ay_from_bos() {
        // A constant acceleration from (about) BOS on, in the direction of the first steer:
        // 3.3 m/s² moves the car 3.3 · 1.07²/2 = 1.89 m in 1.07 s (passes), 3.0 m/s² 1.72 m
        // (fails). The trace is straight (ay = 0) before the first sample after BOS, so ay
        // ramps over the interval that holds BOS, as the integration of the linear
        // interpolation sees it; the exact answer for that signal is worked out below, and the
        // integration, exact for a piecewise-linear signal, must give it to rounding.
        let bos = START + (0.05f64).asin() / (std::f64::consts::TAU * 0.7);
        let first = (bos / DT).ceil() * DT;
        for (direction, accel) in [(1.0, 3.3), (-1.0, 3.0)] {
            let s = trace(
                100.0 * direction,
                yaw_rate(0.5 * direction, 1.6, 0.1, 3.0),
                move |t| if t >= first { direction * accel } else { 0.0 },
            );
            let m = metrics(&s).unwrap();
            // BOS as found (within 4.8e-6 s of the formula's, see above): the integration
            // starts there.
            let bos = m.beginning_of_steer;
            // ay rises linearly from 0 at first − DT to accel at `first`; at BOS it is
            // accel (bos − first + DT)/DT. Over [bos, first]: Δv = h (a_bos + accel)/2,
            // Δy = h² (2 a_bos + accel)/6; then constant accel for T − h.
            let h = first - bos;
            let a_bos = accel * (bos - first + DT) / DT;
            let (v1, y1) = (
                h * (a_bos + accel) / 2.0,
                h * h * (2.0 * a_bos + accel) / 6.0,
            );
            let rest = DISPLACEMENT_TIME - h;
            let expect = y1 + v1 * rest + accel * rest * rest / 2.0;
            assert!(
                (m.displacement - expect).abs() < 1e-12,
                "{} {expect}",
                m.displacement
            );
            // Within a sample's worth of the plain formula.
            assert!((m.displacement - accel * 1.07 * 1.07 / 2.0).abs() < accel * 1.07 * DT);
            let v = verdict(&m, &Limits::light_vehicle(), true);
            assert_eq!(v.displacement, Some(accel > 3.1), "{direction} {accel}");
            assert_eq!(v.displacement, Some(m.displacement >= 1.83));
        }
    }

    #[test]
    fn the_limits_follow_the_vehicle_s_weight() {
        assert_eq!(Limits::for_mass(1420.0).displacement, 1.83);
        assert_eq!(Limits::for_mass(3500.0).displacement, 1.83);
        assert_eq!(Limits::for_mass(3600.0).displacement, 1.52);
    }

    #[test]
    fn unusable_traces_are_errors_not_verdicts() {
        let short = trace(100.0, yaw_rate(0.5, 1.6, 0.1, 3.0), |_| 0.0);
        let mut cut = short.clone();
        for v in [
            &mut cut.t,
            &mut cut.steering_wheel,
            &mut cut.yaw_rate,
            &mut cut.ay,
        ] {
            v.truncate(300); // ends at 2.99 s, before COS + 1 s
        }
        assert!(matches!(metrics(&cut), Err(CriteriaError::TooShort { .. })));
        let small = trace(4.0, |_| 0.0, |_| 0.0);
        assert_eq!(metrics(&small), Err(CriteriaError::NoBeginningOfSteer));
        let mut uneven = short.clone();
        uneven.ay.pop();
        assert!(matches!(metrics(&uneven), Err(CriteriaError::Signals(_))));
        // A yaw rate that never takes the second steer's sign: no peak.
        let one_sided = trace(100.0, |_| 0.1, |_| 0.0);
        assert_eq!(metrics(&one_sided), Err(CriteriaError::NoPeak));
    }
}
