//! The projection operator of Lavretsky & Gibson (2011), which keeps adaptive parameters
//! bounded.
//!
//! The adaptive allocation law θ̇ = Γ Proj(θ, −v eᵀ P B) (thesis 3.16, 4.18; SPEC section 5)
//! applies it element by element: each element θ of θ has its own bound θ_max > 0 and tolerance
//! ε > 0 (C.2/C.3's `v_*` and `E_*`). With the convex function
//!
//! f(θ) = ((1 + ε) θ² − θ_max²) / (ε θ_max²),
//!
//! which is 0 on |θ| = θ_max/√(1 + ε) and 1 on |θ| = θ_max,
//!
//! Proj(θ, y) = y (1 − f(θ))  if f(θ) > 0 and y θ > 0,  else y.
//!
//! Inside the inner interval |θ| ≤ θ_max/√(1 + ε) the adaptation is untouched; in the band up to
//! θ_max an outward push is scaled down linearly in f to 0 at the bound; an inward push is never
//! altered. So in continuous time θ̇ = γ Proj(θ, y) never leaves |θ| ≤ θ_max. [`project_vector`]
//! is the vector form of the paper, with f of ‖θ‖.
//!
//! ε here is dimensionless: the band is the relative width of the bound over which the
//! projection fades in. (If a parameter file gives the tolerance in the units of θ, as C.2's
//! `E_* = v_*/10` looks like, the dimensionless ε is that tolerance divided by the bound.)
//!
//! # Examples
//! ```
//! use controller::projection::ProjectionBound;
//!
//! // C.2's "each wheel's traction per F_c" group: bound 0.5, tolerance a tenth of it.
//! let p = ProjectionBound::new(0.5, 0.1).unwrap();
//! assert_eq!(p.project(0.1, 3.0), 3.0); // well inside: untouched
//! assert_eq!(p.project(0.5, 3.0), 0.0); // on the bound, pushing out: stopped
//! assert_eq!(p.project(0.5, -3.0), -3.0); // on the bound, pushing in: untouched
//!
//! // The discrete update used in the control loop never leaves the bound.
//! let mut theta = 0.25;
//! for _ in 0..10_000 {
//!     theta = p.step(theta, 1.0, 100.0, 1e-3);
//! }
//! assert!(theta <= 0.5 && theta > 0.45);
//! ```

use nalgebra::SVector;

/// Why a [`ProjectionBound`] could not be made.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ProjectionError {
    /// The bound θ_max is not a positive finite number.
    #[error("projection bound {bound} must be positive and finite: set θ_max > 0")]
    InvalidBound {
        /// The bound that was given.
        bound: f64,
    },
    /// The tolerance ε is not a positive finite number. In particular 0 (which would make the
    /// operator a hard switch at the bound) is not allowed.
    #[error(
        "projection tolerance {tolerance} must be positive and finite: set ε > 0 \
         (a tenth, say; 0 would make the projection a discontinuous switch)"
    )]
    InvalidTolerance {
        /// The tolerance that was given.
        tolerance: f64,
    },
}

/// Bound and tolerance of the scalar projection operator for one adaptive parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionBound {
    /// θ_max: the parameter stays within [−bound, bound] (units of the parameter).
    pub bound: f64,
    /// ε: dimensionless width of the band in which the projection fades in; it starts to act
    /// at |θ| = bound/√(1 + ε).
    pub tolerance: f64,
}

impl ProjectionBound {
    /// A bound θ_max and a tolerance ε, both positive and finite.
    ///
    /// # Errors
    /// [`ProjectionError::InvalidBound`] if `bound` is not positive and finite,
    /// [`ProjectionError::InvalidTolerance`] if `tolerance` is not positive and finite.
    pub fn new(bound: f64, tolerance: f64) -> Result<Self, ProjectionError> {
        if !(bound.is_finite() && bound > 0.0) {
            return Err(ProjectionError::InvalidBound { bound });
        }
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(ProjectionError::InvalidTolerance { tolerance });
        }
        Ok(Self { bound, tolerance })
    }

    /// The convex function f(θ) = ((1 + ε) θ² − θ_max²) / (ε θ_max²): negative inside
    /// |θ| < θ_max/√(1 + ε), 0 there, 1 at |θ| = θ_max.
    ///
    /// Evaluated as r² + (r − 1)(r + 1)/ε with r = θ/θ_max, which is exact on the bound and does
    /// not cancel catastrophically for a small ε.
    pub fn convex(&self, theta: f64) -> f64 {
        let r = theta / self.bound;
        r * r + (r - 1.0) * (r + 1.0) / self.tolerance
    }

    /// Proj(θ, y): `y` scaled by 1 − f(θ) when f(θ) > 0 and `y` pushes θ outward (y θ > 0),
    /// else `y` unchanged.
    pub fn project(&self, theta: f64, y: f64) -> f64 {
        let f = self.convex(theta);
        if f > 0.0 && y * theta > 0.0 {
            y * (1.0 - f)
        } else {
            y
        }
    }

    /// One explicit step of θ̇ = γ Proj(θ, y): θ + dt γ Proj(θ, y), then clamped to
    /// [−bound, bound].
    ///
    /// `rate` is γ (≥ 0, units of θ per unit of y per second), `dt` the step in seconds.
    /// The continuous-time operator keeps θ within the bound, but an explicit step can overshoot
    /// it by O(dt): the clamp is the discrete-time safeguard, and it only acts when the step
    /// would leave the bound. A NaN θ or y gives NaN, so the caller can detect it.
    pub fn step(&self, theta: f64, rate: f64, y: f64, dt: f64) -> f64 {
        (theta + dt * rate * self.project(theta, y)).clamp(-self.bound, self.bound)
    }
}

/// The vector projection operator of Lavretsky & Gibson (2011).
///
/// With f(θ) = ((1 + ε)‖θ‖² − θ_max²)/(ε θ_max²) and its gradient ∇f = 2(1 + ε)θ/(ε θ_max²):
/// Proj(θ, y) = y − (∇f ∇fᵀ / ‖∇f‖²) y f(θ) when f(θ) > 0 and yᵀ∇f > 0, else y. That removes
/// the outward radial part of `y` progressively across the band
/// θ_max/√(1 + ε) ≤ ‖θ‖ ≤ θ_max, so θ̇ = Γ Proj(θ, y) (Γ a positive scalar) keeps ‖θ‖ ≤ θ_max.
/// For N = 1 it equals [`ProjectionBound::project`].
///
/// `bound` (θ_max) and `tolerance` (ε) must be positive and finite, as
/// [`ProjectionBound::new`] checks; otherwise the result is meaningless (checked in debug
/// builds).
pub fn project_vector<const N: usize>(
    theta: &SVector<f64, N>,
    y: &SVector<f64, N>,
    bound: f64,
    tolerance: f64,
) -> SVector<f64, N> {
    debug_assert!(
        bound.is_finite() && bound > 0.0 && tolerance.is_finite() && tolerance > 0.0,
        "projection bound {bound} and tolerance {tolerance} must be positive and finite"
    );
    // In units of the bound: ∇f is parallel to θ, hence to r, with a positive factor.
    let r = theta / bound;
    let r2 = r.norm_squared();
    let f = r2 + (r2 - 1.0) / tolerance;
    let outward = r.dot(y);
    if f > 0.0 && outward > 0.0 {
        // f > 0 implies ‖r‖ > 1/√(1 + ε) > 0: no division by zero.
        y - r * (outward / r2 * f)
    } else {
        *y
    }
}
