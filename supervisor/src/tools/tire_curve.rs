//! Pure-slip tire curves of the magic formula (SPEC section 4), as CSV: what a vehicle engineer
//! plots first to check a tire file, and what the thesis shows in section 2.3.1.
//!
//! The slip points are `from + k·step` for k = 0, 1, ... (never accumulated), so every point is
//! the same float on every run and the last one lands on `to` when the range holds a whole number
//! of steps.
//!
//! # Examples
//! ```
//! use supervisor::tools::tire_curve::{CurveKind, TireCurve};
//! let p = plant::VehicleParams::thesis();
//! let curve = TireCurve::new(CurveKind::Lateral, 3160.0, 0.0, 0.3, 0.001).unwrap();
//! let (alpha, peak) = curve.points(&p).fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
//! assert!((peak - 3314.5).abs() < 1.0);
//! assert!((alpha - 0.187).abs() < 0.005);
//! let mut csv = Vec::new();
//! curve.write_csv(&p, &mut csv).unwrap();
//! assert!(csv.starts_with(b"slip,force\n0.0,0.0\n"));
//! ```

use plant::VehicleParams;
use plant::tire::MagicFormula;
use std::io::Write;

/// The most points one curve may have; more is almost certainly a mistyped step.
pub const MAX_POINTS: u64 = 1_000_000;

/// Which pure-slip curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CurveKind {
    /// F_x0(κ): longitudinal force against the slip ratio κ (a ratio, not percent).
    Longitudinal,
    /// F_y0(α): lateral force against the slip angle α in radians.
    Lateral,
}

impl CurveKind {
    /// The default slip range `(from, to, step)`: ±0.5 in steps of 0.01 for the slip ratio,
    /// ±0.5 rad in steps of 0.005 rad for the slip angle.
    pub fn default_range(self) -> (f64, f64, f64) {
        match self {
            CurveKind::Longitudinal => (-0.5, 0.5, 0.01),
            CurveKind::Lateral => (-0.5, 0.5, 0.005),
        }
    }
}

/// Why a tire curve cannot be computed from the arguments given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TireCurveError {
    /// An argument is NaN or infinite.
    #[error("`{arg}` must be a finite number, got {value}")]
    NonFinite {
        /// The argument, as on the command line.
        arg: &'static str,
        /// What was given.
        value: f64,
    },
    /// The load is zero or negative: a lifted wheel has no curve.
    #[error("`--fz` must be a positive tire load in N, got {0}")]
    NonPositiveLoad(f64),
    /// The slip step is zero or negative.
    #[error("`--step` must be positive, got {0}")]
    NonPositiveStep(f64),
    /// The range is reversed.
    #[error("`--from` ({from}) must not be greater than `--to` ({to})")]
    ReversedRange {
        /// Start of the range.
        from: f64,
        /// End of the range.
        to: f64,
    },
    /// The range holds more points than [`MAX_POINTS`].
    #[error(
        "the range from {from} to {to} in steps of {step} has {points} points, more than the \
         limit of {MAX_POINTS}: use a larger `--step` or a shorter range"
    )]
    TooManyPoints {
        /// Start of the range.
        from: f64,
        /// End of the range.
        to: f64,
        /// The slip step (`--step`).
        step: f64,
        /// How many points it would have (rounded down to a float).
        points: f64,
    },
}

/// A validated request for one pure-slip curve at one load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TireCurve {
    kind: CurveKind,
    fz: f64,
    from: f64,
    step: f64,
    points: u64,
}

impl TireCurve {
    /// Checks the arguments: a positive finite load `fz` \[N\], a finite range `from <= to` and a
    /// positive `step` with at most [`MAX_POINTS`] points. Slip ratio for the longitudinal
    /// curve, radians for the lateral one.
    pub fn new(
        kind: CurveKind,
        fz: f64,
        from: f64,
        to: f64,
        step: f64,
    ) -> Result<Self, TireCurveError> {
        for (arg, value) in [
            ("--fz", fz),
            ("--from", from),
            ("--to", to),
            ("--step", step),
        ] {
            if !value.is_finite() {
                return Err(TireCurveError::NonFinite { arg, value });
            }
        }
        if fz <= 0.0 {
            return Err(TireCurveError::NonPositiveLoad(fz));
        }
        if step <= 0.0 {
            return Err(TireCurveError::NonPositiveStep(step));
        }
        if from > to {
            return Err(TireCurveError::ReversedRange { from, to });
        }
        // A range that is a whole number of steps up to rounding ends exactly on `to`.
        let intervals = ((to - from) / step + 1e-9).floor();
        // Finite inputs: `intervals` is finite or +inf, never NaN.
        if intervals >= MAX_POINTS as f64 {
            return Err(TireCurveError::TooManyPoints {
                from,
                to,
                step,
                points: intervals + 1.0,
            });
        }
        Ok(Self {
            kind,
            fz,
            from,
            step,
            points: intervals as u64 + 1,
        })
    }

    /// Which curve.
    pub fn kind(&self) -> CurveKind {
        self.kind
    }

    /// The tire load \[N\].
    pub fn load(&self) -> f64 {
        self.fz
    }

    /// Number of points.
    pub fn len(&self) -> u64 {
        self.points
    }

    /// Whether the curve has no points (never: a valid range has at least one).
    pub fn is_empty(&self) -> bool {
        self.points == 0
    }

    /// The k-th slip point, `from + k·step`.
    pub fn slip(&self, k: u64) -> f64 {
        self.from + k as f64 * self.step
    }

    /// The points (slip, force \[N\]) of the curve for the tires of `params`.
    pub fn points<'a>(&self, params: &'a VehicleParams) -> impl Iterator<Item = (f64, f64)> + 'a {
        let mf = MagicFormula::new(&params.tire);
        let lon = mf.longitudinal_curve(self.fz);
        let lat = mf.lateral_curve(self.fz);
        let (kind, curve) = (self.kind, *self);
        (0..self.points).map(move |k| {
            let slip = curve.slip(k);
            let force = match kind {
                CurveKind::Longitudinal => lon.force(slip),
                CurveKind::Lateral => lat.force(slip),
            };
            (slip, force)
        })
    }

    /// Writes the curve as CSV with the header `slip,force`, floats in shortest round-trip form.
    pub fn write_csv<W: Write>(&self, params: &VehicleParams, out: W) -> std::io::Result<()> {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(["slip", "force"])?;
        let mut buf = ryu::Buffer::new();
        for (slip, force) in self.points(params) {
            w.write_field(buf.format(slip))?;
            w.write_field(buf.format(force))?;
            w.write_record(None::<&[u8]>)?;
        }
        w.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_are_exact_multiples_and_end_on_to() {
        let c = TireCurve::new(CurveKind::Longitudinal, 3000.0, -0.5, 0.5, 0.01).unwrap();
        assert_eq!(c.len(), 101);
        assert_eq!(c.slip(0), -0.5);
        assert_eq!(c.slip(100), 0.5);
        assert_eq!(c.slip(37), -0.5 + 37.0 * 0.01);
        let c = TireCurve::new(CurveKind::Lateral, 3000.0, -0.5, 0.5, 0.005).unwrap();
        assert_eq!(c.len(), 201);
        assert_eq!(c.slip(200), 0.5);
    }

    #[test]
    fn a_single_point_range_is_allowed() {
        let c = TireCurve::new(CurveKind::Lateral, 3000.0, 0.1, 0.1, 0.01).unwrap();
        assert_eq!(c.len(), 1);
    }

    #[test]
    fn bad_arguments_are_rejected() {
        use CurveKind::Lateral as L;
        assert_eq!(
            TireCurve::new(L, 0.0, 0.0, 1.0, 0.1),
            Err(TireCurveError::NonPositiveLoad(0.0))
        );
        assert_eq!(
            TireCurve::new(L, 1.0, 0.0, 1.0, -0.1),
            Err(TireCurveError::NonPositiveStep(-0.1))
        );
        assert!(matches!(
            TireCurve::new(L, 1.0, 1.0, 0.0, 0.1),
            Err(TireCurveError::ReversedRange { .. })
        ));
        assert!(matches!(
            TireCurve::new(L, 1.0, 0.0, 1.0, 1e-7),
            Err(TireCurveError::TooManyPoints { .. })
        ));
        assert!(matches!(
            TireCurve::new(L, f64::NAN, 0.0, 1.0, 0.1),
            Err(TireCurveError::NonFinite { arg: "--fz", .. })
        ));
        assert!(matches!(
            TireCurve::new(L, 1.0, 0.0, f64::INFINITY, 0.1),
            Err(TireCurveError::NonFinite { arg: "--to", .. })
        ));
        // 1e6 points is the limit, included.
        assert_eq!(
            TireCurve::new(L, 1.0, 0.0, 999_999.0, 1.0).unwrap().len(),
            MAX_POINTS
        );
        assert!(TireCurve::new(L, 1.0, 0.0, 1_000_000.0, 1.0).is_err());
    }
}
