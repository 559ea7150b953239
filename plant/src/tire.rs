//! Tire force models: Pacejka's magic formula (section 2.3.1, C.4, C.5), combined slip, grip
//! factors, and the linear tire of the 3-DOF and linearized models (2.20, 2.46).
//!
//! Sign conventions (ISO 8855, SPEC section 1): a positive slip ratio κ (wheel faster than the
//! ground) gives a positive, driving F_x; a positive slip angle α = δ − atan2(v_wy, v_wx) gives a
//! positive F_y (to the left of the wheel).
//!
//! # Combined slip
//! C.4's coupling factor exceeds 1 for some slip angles, so it is not used. Instead the
//! normalised-slip method (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., section 4.3.2, the
//! "similarity" approach): with the pure-slip peaks D_x, D_y and slopes K_x, K_y,
//! s_x = K_x κ / D_x, s_y = K_y α / D_y, s = √(s_x² + s_y²), and
//! F_x = (|s_x|/s) F_x0(±s D_x/K_x), F_y = (|s_y|/s) F_y0(±s D_y/K_y).
//! Each pure curve is evaluated at the slip where its linear part would reach the same share of
//! its peak, and the resultant is split along the normalised slip direction. Pure slip is
//! reproduced exactly, and since |F_x0| ≤ D_x and |F_y0| ≤ D_y,
//! (F_x/D_x)² + (F_y/D_y)² ≤ (s_x² + s_y²)/s² = 1: a friction ellipse is never exceeded.
//!
//! # Examples
//! ```
//! use plant::{VehicleParams, tire::MagicFormula};
//! let p = VehicleParams::thesis();
//! let mf = MagicFormula::new(&p.tire);
//! let lon = mf.longitudinal_curve(3800.0);
//! assert!((lon.peak() - 4285.6).abs() < 0.1);
//! ```

use crate::params::{Curvature, LateralMf, LongitudinalMf, Tire};

/// Loads below this are treated as this for the coefficients (which divide by F_z); the force is
/// then scaled by the real (clipped at zero) load, so a lifted wheel makes no force \[N\].
pub const MIN_COEFFICIENT_LOAD: f64 = 1.0;

/// Longitudinal and lateral tire force in the wheel frame \[N\].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TireForce {
    /// F_x along the wheel's heading \[N\].
    pub longitudinal: f64,
    /// F_y perpendicular to the wheel's heading, positive to the left \[N\].
    pub lateral: f64,
}

/// The magic formula of a tire: borrowed coefficients, evaluated at a load on demand.
#[derive(Debug, Clone, Copy)]
pub struct MagicFormula<'a> {
    lon: &'a LongitudinalMf,
    lat: &'a LateralMf,
}

/// The longitudinal magic formula at one load: F_x0(κ) = D sin(C atan(B φ)) + S_v,
/// φ = (1 − E)(κ + S_h) + (E/B) atan(B(κ + S_h)), κ in percent (C.4, 1989 form).
#[derive(Debug, Clone, Copy)]
pub struct LongitudinalCurve {
    b: f64,
    c: f64,
    d: f64,
    e: f64,
    sh: f64,
    sv: f64,
    /// Real load over the coefficient load: 1 unless the wheel is (nearly) lifted.
    scale: f64,
}

/// The lateral magic formula at one load: F_y0(α) = D sin(C atan(Bα − E(Bα − atan(Bα))))
/// (C.5, MF 5.2 form with camber and shifts zero).
#[derive(Debug, Clone, Copy)]
pub struct LateralCurve {
    b: f64,
    c: f64,
    d: f64,
    /// E at positive slip and at negative slip (equal unless the MF 5.2 curvature is chosen).
    e_pos: f64,
    e_neg: f64,
    scale: f64,
}

impl<'a> MagicFormula<'a> {
    /// The magic formula of the vehicle's tires.
    pub fn new(tire: &'a Tire) -> Self {
        Self {
            lon: &tire.longitudinal,
            lat: &tire.lateral,
        }
    }

    /// The longitudinal curve at load `fz` \[N\].
    pub fn longitudinal_curve(&self, fz: f64) -> LongitudinalCurve {
        let p = self.lon;
        let load = fz.max(MIN_COEFFICIENT_LOAD);
        let scale = fz.max(0.0) / load;
        let f = load / 1000.0; // the 1989 form takes kN
        let c = p.b0;
        let d = (p.b1 * f + p.b2) * f;
        let bcd = (p.b3 * f * f + p.b4 * f) * (-p.b5 * f).exp();
        LongitudinalCurve {
            b: bcd / (c * d),
            c,
            d,
            e: p.b6 * f * f + p.b7 * f + p.b8,
            sh: p.b9 * f + p.b10,
            sv: p.b11 * f + p.b12,
            scale,
        }
    }

    /// The lateral curve at load `fz` \[N\].
    pub fn lateral_curve(&self, fz: f64) -> LateralCurve {
        let p = self.lat;
        let load = fz.max(MIN_COEFFICIENT_LOAD);
        let scale = fz.max(0.0) / load;
        let fz0 = p.nominal_load;
        let df = (load - fz0) / fz0;
        let c = p.pcy1;
        let d = (p.pdy1 + p.pdy2 * df) * load;
        // K = |pky1| F_z0 sin(2 atan(F_z/(pky2 F_z0))), with sin(2 atan q) = 2q/(1 + q²).
        let q = load / (p.pky2 * fz0);
        let k = p.pky1.abs() * fz0 * (2.0 * q / (1.0 + q * q));
        let (e_pos, e_neg) = match p.curvature {
            Curvature::Zero => (0.0, 0.0),
            Curvature::Mf52 => {
                let e0 = p.pey1 + p.pey2 * df;
                // MF 5.2 caps E at 1 so that the curve stays single-valued.
                (
                    (e0 * (1.0 - p.pey3)).min(1.0),
                    (e0 * (1.0 + p.pey3)).min(1.0),
                )
            }
        };
        LateralCurve {
            b: k / (c * d),
            c,
            d,
            e_pos,
            e_neg,
            scale,
        }
    }

    /// Combined-slip tire force at slip ratio `kappa` [-], slip angle `alpha` \[rad\] and load `fz`
    /// \[N\], before grip factors (see the module doc for the method).
    pub fn force(&self, kappa: f64, alpha: f64, fz: f64) -> TireForce {
        if fz <= 0.0 {
            return TireForce::default();
        }
        let lon = self.longitudinal_curve(fz);
        let lat = self.lateral_curve(fz);
        combined(&lon, &lat, kappa, alpha)
    }
}

/// Combined slip of two pure-slip curves at the same load (module doc).
pub fn combined(lon: &LongitudinalCurve, lat: &LateralCurve, kappa: f64, alpha: f64) -> TireForce {
    let (kx, dx) = (lon.slope(), lon.peak());
    let (ky, dy) = (lat.slope(), lat.peak());
    if dx <= 0.0 || dy <= 0.0 {
        return TireForce::default();
    }
    let sx = kx * kappa / dx;
    let sy = ky * alpha / dy;
    // No overflow is possible at these magnitudes, so the plain root (hypot is slower).
    let s = (sx * sx + sy * sy).sqrt();
    if s < 1e-12 {
        // The linear limit: the curves' slopes.
        return TireForce {
            longitudinal: kx * kappa,
            lateral: ky * alpha,
        };
    }
    let fx = (sx.abs() / s) * lon.force((s * dx / kx).copysign(kappa));
    let fy = (sy.abs() / s) * lat.force((s * dy / ky).copysign(alpha));
    TireForce {
        longitudinal: fx,
        lateral: fy,
    }
}

impl LongitudinalCurve {
    /// F_x0 at slip ratio `kappa` (a ratio, not percent) \[N\].
    #[inline]
    pub fn force(&self, kappa: f64) -> f64 {
        let k = 100.0 * kappa + self.sh;
        let phi = (1.0 - self.e) * k + (self.e / self.b) * (self.b * k).atan();
        self.scale * (self.d * (self.c * (self.b * phi).atan()).sin() + self.sv)
    }
    /// The peak force D (plus S_v) \[N\].
    pub fn peak(&self) -> f64 {
        self.scale * (self.d + self.sv)
    }
    /// The slope at zero slip, BCD, per unit slip ratio \[N\].
    pub fn slope(&self) -> f64 {
        self.scale * self.b * self.c * self.d * 100.0
    }
}

impl LateralCurve {
    /// F_y0 at slip angle `alpha` \[rad\] \[N\].
    #[inline]
    pub fn force(&self, alpha: f64) -> f64 {
        let e = if alpha >= 0.0 { self.e_pos } else { self.e_neg };
        let ba = self.b * alpha;
        // With E = 0 (the thesis' curves) the curvature term vanishes: skip its atan.
        let arg = if e == 0.0 {
            ba
        } else {
            ba - e * (ba - ba.atan())
        };
        self.scale * self.d * (self.c * arg.atan()).sin()
    }
    /// The peak force D \[N\].
    pub fn peak(&self) -> f64 {
        self.scale * self.d
    }
    /// The cornering stiffness at zero slip, BCD = K [N/rad].
    pub fn slope(&self) -> f64 {
        self.scale * self.b * self.c * self.d
    }
}

/// The linear tire: F_x = C_λ κ N, F_y = C_α α N (2.20, 2.46), unsaturated.
#[inline]
pub fn linear_force(c_lambda: f64, c_alpha: f64, kappa: f64, alpha: f64, fz: f64) -> TireForce {
    let n = fz.max(0.0);
    TireForce {
        longitudinal: c_lambda * kappa * n,
        lateral: c_alpha * alpha * n,
    }
}
