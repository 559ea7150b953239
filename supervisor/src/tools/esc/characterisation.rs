//! The slowly increasing steer (49 CFR 571.126 S7.6): A, the steering-wheel angle of 0.3 g.
//!
//! S7.6: at a constant 80 km/h the steering-wheel angle is ramped at 13.5°/s until about 0.5 g
//! of lateral acceleration, one series counterclockwise and one clockwise. S7.6.1: A is the
//! steering-wheel angle that produces a steady-state lateral acceleration of 0.3 g (corrected
//! as S7.11.3 says: here, filtered), found by linear regression for each run to the nearest
//! 0.1°, the runs' |A| averaged and rounded to 0.1°. The simulation is deterministic, so one
//! run per direction stands for the standard's three (the same three numbers would average to
//! the same A). Read against GB/T 30677-2014's 7.6.1-7.6.2 (see [`super::criteria`]), which
//! takes A at 3.0 m/s² where FMVSS takes 0.3 g; this follows FMVSS.
//!
//! Here the speed is held by the pedal (a constant drive torque that balances the drag and
//! rolling resistance at 80 km/h, [`super::Setup::hold_torque`]): the standard asks for a
//! constant speed in this test (the sine with dwell is the one that coasts). The ramp starts at
//! [`super::STEER_START`] and lasts [`RAMP_DURATION`] (to 60.75°), well past 0.5 g for any car
//! whose A is below 35°.
//!
//! The fit: a_y against δ_SW by least squares over the samples from the first at or above
//! [`FIT_FROM_G`] to the last before [`FIT_TO_G`] (in the steer's direction), and A where the
//! line gives 0.3 g. Why that range: below 0.1 g the response still carries the transient of
//! the ramp's start (the lateral modes' time constants are 0.1-0.2 s; 0.1 g comes some 0.6 s into
//! the ramp for the thesis' car), and above about 0.4 g the magic-formula tires of the 14-DOF
//! model leave their linear part (at 0.4 g the front slip angle is some 2°, where the lateral
//! curve has lost about 5 % of its initial slope); 0.3 g sits inside. It is, as far as we
//! know, the range NHTSA's laboratory procedure uses (not checked against the procedure's
//! text).
//!
//! What A includes: the regression of a ramp's response gives the steady-state angle plus the
//! angle the ramp turns in the response's lag: A = A_ss + 13.5°/s · τ. On the linear 3-DOF model
//! of the thesis' car τ = 0.205 s, so A is 18.7° against the steady-state 15.9°; a proving ground
//! measures the same way, so A is taken as the standard defines it, lag included. The test in
//! `supervisor/tests/esc.rs` derives both from the linear bicycle model.

use super::{Case, Direction, EscError, STEER_START, Setup, TraceSignals, run_case};
use crate::studies::runner::Runner;
use std::path::Path;

/// S7.6: the steering-wheel rate of the ramp \[deg/s\].
pub const STEER_RATE_DEG: f64 = 13.5;
/// How long the ramp lasts \[s\].
pub const RAMP_DURATION: f64 = 4.5;
/// The fit's lower end, in g.
pub const FIT_FROM_G: f64 = 0.1;
/// The fit's upper end, in g.
pub const FIT_TO_G: f64 = 0.375;
/// S7.6.1: A is the steering-wheel angle of this lateral acceleration, in g.
pub const A_AT_G: f64 = 0.3;

/// The fit of one direction's slowly increasing steer.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Fit {
    /// The first steer's direction.
    pub direction: Direction,
    /// |A| of this run \[deg\], unrounded.
    pub a_deg: f64,
    /// The fitted slope, a_y per steering-wheel degree [(m/s²)/deg] (positive for either
    /// direction: both are signed).
    pub slope: f64,
    /// The fitted a_y at δ_SW = 0 [m/s²].
    pub intercept: f64,
    /// The steering-wheel angles of the first and the last sample fitted \[deg\], signed.
    pub range_deg: (f64, f64),
    /// Samples fitted.
    pub samples: usize,
}

/// A from both directions.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Characterisation {
    /// A \[deg\]: the mean of the directions' |A|, rounded to 0.1° (S7.6.1).
    pub a_deg: f64,
    /// Each direction's fit.
    pub fits: Vec<Fit>,
}

/// The `[steering]` and `[[pedal]]` tables of one direction's slowly increasing steer.
fn tables(setup: &Setup, direction: Direction) -> (String, String) {
    let amplitude = direction.sign() * STEER_RATE_DEG * RAMP_DURATION;
    let steering = format!(
        "kind = \"step\"\nat = \"steering_wheel\"\namplitude_deg = {amplitude:?}\n\
         start = {STEER_START:?}\nramp = {RAMP_DURATION:?}\n"
    );
    let pedal = format!(
        "\n[[pedal]]   # hold 80 km/h (S7.6: constant speed)\nstart = 0.0\ndrive_torque = {:?}\n",
        setup.hold_torque()
    );
    (steering, pedal)
}

/// Runs the slowly increasing steer of `setup` in both directions into `out/<direction>/` and
/// fits A.
pub fn characterise(
    setup: &Setup,
    runner: &Runner,
    out: &Path,
) -> Result<Characterisation, EscError> {
    let fits = Direction::BOTH
        .into_iter()
        .map(|direction| run_direction(setup, direction, runner, out))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(combine(fits))
}

/// Runs the slowly increasing steer of `setup` to `direction` into `out/<direction>/` and fits
/// its A: one of [`characterise`]'s two runs (a tool that runs many at once runs these).
pub fn run_direction(
    setup: &Setup,
    direction: Direction,
    runner: &Runner,
    out: &Path,
) -> Result<Fit, EscError> {
    let dir = out.join(direction.name());
    let (steering, pedal) = tables(setup, direction);
    let scenario = setup.scenario(
        &dir,
        &format!("esc_sis_{}_{}", setup.label(), direction.name()),
        STEER_START + RAMP_DURATION,
        &steering,
        &pedal,
        Case::Regulation,
    )?;
    // A run that fails beyond 0.375 g still gives its fit: its rows up to the failure are
    // kept.
    let failure = run_case(runner, &scenario, &dir).err();
    let trace = TraceSignals::read(&dir)?;
    let gravity = setup.vehicle.environment.gravity;
    filtered(&trace.signals)
        .and_then(|s| fit(&s, direction, gravity))
        .map_err(|reason| {
            EscError::Characterisation(format!(
                "{}: the slowly increasing steer to the {} of {}: {reason}{}",
                dir.display(),
                direction.name(),
                setup.label(),
                failure
                    .map(|f| format!(" (the run failed: {f})"))
                    .unwrap_or_default()
            ))
        })
}

/// A from the runs' fits (S7.6.1: each run's A to the nearest 0.1°, their |A| averaged and
/// rounded to 0.1°).
pub fn combine(fits: Vec<Fit>) -> Characterisation {
    let mean = fits.iter().map(|f| round_tenth(f.a_deg)).sum::<f64>() / fits.len() as f64;
    Characterisation {
        a_deg: round_tenth(mean),
        fits,
    }
}

fn round_tenth(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

/// The steering-wheel angle and the lateral acceleration of a slowly increasing steer through
/// S7.11's filters (10 Hz and 6 Hz, [`super::processing::filtfilt`]): S7.6.1 takes A from the
/// lateral acceleration "corrected using the methods specified in S7.11.3". No zeroing: S7.11.5's
/// zeroing range needs a steering-wheel rate of 75°/s, which a 13.5°/s ramp never reaches, and
/// the simulated channels carry no offset.
fn filtered(s: &super::criteria::Signals) -> Result<super::criteria::Signals, String> {
    use super::processing::{RESPONSE_CUTOFF_HZ, STEERING_CUTOFF_HZ, filtfilt, sample_interval};
    let rate = 1.0 / sample_interval(&s.t).map_err(|e| e.to_string())?;
    let filter = |x: &[f64], cutoff| filtfilt(x, cutoff, rate).map_err(|e| e.to_string());
    Ok(super::criteria::Signals {
        t: s.t.clone(),
        steering_wheel: filter(&s.steering_wheel, STEERING_CUTOFF_HZ)?,
        yaw_rate: filter(&s.yaw_rate, RESPONSE_CUTOFF_HZ)?,
        ay: filter(&s.ay, RESPONSE_CUTOFF_HZ)?,
    })
}

/// The least-squares line of a_y against δ_SW \[deg\] over the fit's range and its A.
pub fn fit(
    s: &super::criteria::Signals,
    direction: Direction,
    gravity: f64,
) -> Result<Fit, String> {
    let sign = direction.sign();
    let (from, to) = (FIT_FROM_G * gravity, FIT_TO_G * gravity);
    let first =
        s.ay.iter()
            .position(|&a| sign * a >= from)
            .ok_or_else(|| format!("the lateral acceleration never reaches {FIT_FROM_G} g"))?;
    let end = (first..s.ay.len())
        .find(|&i| sign * s.ay[i] >= to)
        .ok_or_else(|| {
            format!(
                "the lateral acceleration never reaches {FIT_TO_G} g (at most {:.3} g) up to {:.1}° \
                 at the steering wheel",
                s.ay.iter().map(|a| sign * a).fold(f64::MIN, f64::max) / gravity,
                s.steering_wheel
                    .iter()
                    .map(|d| d.abs())
                    .fold(0.0, f64::max)
                    .to_degrees()
            )
        })?;
    let xs: Vec<f64> = s.steering_wheel[first..end]
        .iter()
        .map(|d| d.to_degrees())
        .collect();
    let ys = &s.ay[first..end];
    let n = xs.len();
    if n < 3 {
        return Err(format!(
            "only {n} samples between {FIT_FROM_G} g and {FIT_TO_G} g"
        ));
    }
    let mx = xs.iter().sum::<f64>() / n as f64;
    let my = ys.iter().sum::<f64>() / n as f64;
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return Err("the steering-wheel angle does not change over the fit".into());
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    if slope.is_nan() || slope <= 0.0 {
        return Err(format!(
            "the lateral acceleration falls as the steering grows (slope {slope:.4} (m/s²)/deg)"
        ));
    }
    let a = (sign * A_AT_G * gravity - intercept) / slope;
    Ok(Fit {
        direction,
        a_deg: a.abs(),
        slope,
        intercept,
        range_deg: (xs[0], xs[n - 1]),
        samples: n,
    })
}
