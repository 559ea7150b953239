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

use crate::math::{self, F4, M4};
use serde::{Deserialize, Serialize};

/// The tire models: the linear tire (3-DOF, linearized 14-DOF) and the two magic-formula
/// curves (14-DOF).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tire {
    /// Linear tire of the 3-DOF and the linearized 14-DOF model.
    pub linear: LinearTire,
    /// Longitudinal magic formula (1989 form, C.4).
    pub longitudinal: LongitudinalMf,
    /// Lateral magic formula (MF 5.2 form, C.5).
    pub lateral: LateralMf,
}

/// Linear tire: forces proportional to slip and load (2.20, 2.46), saturated in the 3-DOF model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearTire {
    /// C_αf: front lateral force per unit load per radian [1/rad] (45000/N_f in C.1).
    pub front_cornering: f64,
    /// C_αr: rear lateral force per unit load per radian [1/rad] (37590/N_r in C.1).
    pub rear_cornering: f64,
    /// C_λ: longitudinal force per unit load per unit slip [-].
    pub longitudinal: f64,
    /// μ: friction coefficient that saturates the 3-DOF model's lateral force at μ N.
    pub friction: f64,
}

impl LinearTire {
    /// C_α of wheel i [1/rad].
    pub fn cornering(&self, i: usize) -> f64 {
        if i < 2 {
            self.front_cornering
        } else {
            self.rear_cornering
        }
    }
}

/// Coefficients b0..b12 of the longitudinal magic formula (C.4): F_z in kN, slip in percent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct LongitudinalMf {
    pub b0: f64,
    pub b1: f64,
    pub b2: f64,
    pub b3: f64,
    pub b4: f64,
    pub b5: f64,
    pub b6: f64,
    pub b7: f64,
    pub b8: f64,
    pub b9: f64,
    pub b10: f64,
    pub b11: f64,
    pub b12: f64,
}

/// Coefficients of the lateral magic formula (C.5, MF 5.2 form, camber 0, no shifts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LateralMf {
    /// F_z0: nominal load \[N\].
    pub nominal_load: f64,
    /// pcy1: shape factor.
    pub pcy1: f64,
    /// pdy1: peak friction at nominal load.
    pub pdy1: f64,
    /// pdy2: variation of peak friction with load.
    pub pdy2: f64,
    /// pey1: curvature at nominal load (used only with `curvature = "mf52"`).
    pub pey1: f64,
    /// pey2: variation of curvature with load (used only with `curvature = "mf52"`).
    pub pey2: f64,
    /// pey3: asymmetry of the curvature (used only with `curvature = "mf52"`).
    pub pey3: f64,
    /// pky1: maximum cornering stiffness over F_z0 (its magnitude is used).
    pub pky1: f64,
    /// pky2: load (over F_z0) at which the cornering stiffness peaks.
    pub pky2: f64,
    /// Curvature E: `"zero"` as every thesis curve (C.5 multiplies E by the zero camber), or
    /// `"mf52"`, E = (pey1 + pey2 df)(1 − pey3 sgn α).
    pub curvature: Curvature,
}

/// Which curvature factor E the lateral magic formula uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Curvature {
    /// E = 0: the odd curve the thesis plots.
    Zero,
    /// MF 5.2's asymmetric curvature.
    Mf52,
}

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

/// The magic formula of a tire: its coefficients, with the load-independent factors worked out
/// once, evaluated at a load on demand.
#[derive(Debug, Clone, Copy)]
pub struct MagicFormula {
    /// b0..b12 of C.4.
    lon: [f64; 13],
    /// F_z0, pcy1, pdy1, pdy2 of C.5.
    fz0: f64,
    pcy1: f64,
    pdy1: f64,
    pdy2: f64,
    /// |pky1| F_z0, the largest cornering stiffness \[N/rad\].
    ky_max: f64,
    /// 1/(pky2 F_z0) \[1/N\].
    inv_ky_load: f64,
    /// 1/F_z0 \[1/N\].
    inv_fz0: f64,
    /// pey1, pey2, pey3 with the MF 5.2 curvature, zeros with E = 0 (which make E exactly 0).
    pey: [f64; 3],
    /// Whether the lateral curvature E can be nonzero (it costs an arc tangent more).
    curved: bool,
    /// 1/C_y: the combined-slip formula divides by the shape factor.
    inv_cy: f64,
}

/// The longitudinal magic formula at one load: F_x0(κ) = D sin(C atan(B φ)) + S_v,
/// φ = (1 − E)(κ + S_h) + (E/B) atan(B(κ + S_h)), κ in percent (C.4, 1989 form).
///
/// `T` is `f64` for one wheel or [`F4`] for four (what the 14-DOF model evaluates); a curve of
/// one wheel is evaluated as lane 0 of four, so both give the same bits.
#[derive(Debug, Clone, Copy)]
pub struct LongitudinalCurve<T = f64> {
    b: T,
    c: T,
    d: T,
    e: T,
    sh: T,
    sv: T,
    /// Real load over the coefficient load: 1 unless the wheel is (nearly) lifted.
    scale: T,
    /// K_x/D_x = 100 BCD/(D + S_v): the normalised slip s_x per unit slip ratio (the scale
    /// cancels).
    slope_over_peak: T,
    /// (D + S_v)/(C D): B times the percent slip at which the linear part reaches s times the
    /// peak, per unit s.
    bk_per_s: T,
    /// B S_h.
    b_sh: T,
}

/// The lateral magic formula at one load: F_y0(α) = D sin(C atan(Bα − E(Bα − atan(Bα))))
/// (C.5, MF 5.2 form with camber and shifts zero). `T` as for [`LongitudinalCurve`].
#[derive(Debug, Clone, Copy)]
pub struct LateralCurve<T = f64> {
    b: T,
    c: T,
    d: T,
    /// E at positive slip and at negative slip (equal unless the MF 5.2 curvature is chosen).
    e_pos: T,
    e_neg: T,
    scale: T,
    /// K_y/D_y = B C: the normalised slip s_y per radian (the scale cancels).
    slope_over_peak: T,
    /// 1/C: B times the slip angle at which the linear part reaches s times the peak, per
    /// unit s.
    ba_per_s: T,
    /// Whether E can be nonzero (an arc tangent more).
    curved: bool,
}

impl MagicFormula {
    /// The magic formula of the vehicle's tires.
    pub fn new(tire: &Tire) -> Self {
        let l = &tire.longitudinal;
        let p = &tire.lateral;
        let (pey, curved) = match p.curvature {
            Curvature::Zero => ([0.0; 3], false),
            Curvature::Mf52 => ([p.pey1, p.pey2, p.pey3], true),
        };
        Self {
            lon: [
                l.b0, l.b1, l.b2, l.b3, l.b4, l.b5, l.b6, l.b7, l.b8, l.b9, l.b10, l.b11, l.b12,
            ],
            fz0: p.nominal_load,
            pcy1: p.pcy1,
            pdy1: p.pdy1,
            pdy2: p.pdy2,
            ky_max: p.pky1.abs() * p.nominal_load,
            inv_ky_load: 1.0 / (p.pky2 * p.nominal_load),
            inv_fz0: 1.0 / p.nominal_load,
            pey,
            curved,
            inv_cy: 1.0 / p.pcy1,
        }
    }

    /// The load the coefficients are computed at, and the scale of the force to the real load.
    #[inline(always)]
    fn coefficient_load(fz: F4) -> (F4, F4) {
        let min = F4::splat(MIN_COEFFICIENT_LOAD);
        let load = fz.max(min);
        let scale = fz.ge(min).select(
            F4::splat(1.0),
            fz.max(F4::splat(0.0)) / MIN_COEFFICIENT_LOAD,
        );
        (load, scale)
    }

    /// The longitudinal curve at load `fz` \[N\].
    #[inline]
    pub fn longitudinal_curve(&self, fz: f64) -> LongitudinalCurve {
        self.longitudinal_curve4(F4::splat(fz)).lane(0)
    }

    /// The lateral curve at load `fz` \[N\].
    #[inline]
    pub fn lateral_curve(&self, fz: f64) -> LateralCurve {
        self.lateral_curve4(F4::splat(fz)).lane(0)
    }

    /// The longitudinal curves of four wheels at loads `fz` \[N\].
    #[inline(always)]
    pub fn longitudinal_curve4(&self, fz: F4) -> LongitudinalCurve<F4> {
        let [b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11, b12] = self.lon;
        let (load, scale) = Self::coefficient_load(fz);
        let f = load / 1000.0; // the 1989 form takes kN
        let d = (f * b1 + b2) * f;
        let bcd = (f * f * b3 + f * b4) * math::exp4(f * -b5);
        let inv_cd = 1.0 / (d * b0);
        let b = bcd * inv_cd;
        let sh = f * b9 + b10;
        let sv = f * b11 + b12;
        LongitudinalCurve {
            b,
            c: F4::splat(b0),
            d,
            e: f * f * b6 + f * b7 + b8,
            sh,
            sv,
            scale,
            slope_over_peak: bcd * 100.0 / (d + sv),
            bk_per_s: (d + sv) * inv_cd,
            b_sh: b * sh,
        }
    }

    /// The lateral curves of four wheels at loads `fz` \[N\].
    #[inline(always)]
    pub fn lateral_curve4(&self, fz: F4) -> LateralCurve<F4> {
        let (load, scale) = Self::coefficient_load(fz);
        let df = (load - self.fz0) * self.inv_fz0;
        let c = self.pcy1;
        let d = (df * self.pdy2 + self.pdy1) * load;
        // K = |pky1| F_z0 sin(2 atan(F_z/(pky2 F_z0))), with sin(2 atan q) = 2q/(1 + q²).
        let q = load * self.inv_ky_load;
        let k = (q * 2.0 / (q * q + 1.0)) * self.ky_max;
        // MF 5.2 caps E at 1 so that the curve stays single-valued; zero coefficients give 0.
        let [pey1, pey2, pey3] = self.pey;
        let e0 = df * pey2 + pey1;
        LateralCurve {
            b: k / (d * c),
            c: F4::splat(c),
            d,
            e_pos: (e0 * (1.0 - pey3)).min(F4::splat(1.0)),
            e_neg: (e0 * (1.0 + pey3)).min(F4::splat(1.0)),
            scale,
            slope_over_peak: k / d,
            ba_per_s: F4::splat(self.inv_cy),
            curved: self.curved,
        }
    }

    /// Combined-slip tire force at slip ratio `kappa` [-], slip angle `alpha` \[rad\] and load `fz`
    /// \[N\], before grip factors (see the module doc for the method).
    #[inline]
    pub fn force(&self, kappa: f64, alpha: f64, fz: f64) -> TireForce {
        let (fx, fy) = self.force4(F4::splat(kappa), F4::splat(alpha), F4::splat(fz));
        TireForce {
            longitudinal: fx.0[0],
            lateral: fy.0[0],
        }
    }

    /// [`MagicFormula::force`] of four wheels at once: (F_x, F_y) per wheel, the same bits as
    /// four calls. Each operation works on the four wheels together (SIMD pairs here).
    #[inline]
    pub fn force4(&self, kappa: F4, alpha: F4, fz: F4) -> (F4, F4) {
        let lon = self.longitudinal_curve4(fz);
        let lat = self.lateral_curve4(fz);
        combined4(&lon, &lat, kappa, alpha, fz.le(F4::splat(0.0)))
    }
}

/// Combined slip of two pure-slip curves at the same load (module doc).
#[inline]
pub fn combined(lon: &LongitudinalCurve, lat: &LateralCurve, kappa: f64, alpha: f64) -> TireForce {
    let lifted = F4::splat(0.0).gt(F4::splat(0.0)); // never
    let (fx, fy) = combined4(
        &lon.splat(),
        &lat.splat(),
        F4::splat(kappa),
        F4::splat(alpha),
        lifted,
    );
    TireForce {
        longitudinal: fx.0[0],
        lateral: fy.0[0],
    }
}

/// The combined-slip forces (F_x, F_y) of four wheels, without branches: zero where the wheel
/// is `lifted` (load ≤ 0) or a peak is not positive, NaN where an input is.
///
/// Written so that the load scale and B cancel: s_x = (K_x/D_x) κ, s_y = (K_y/D_y) α, and each
/// curve is entered at B times its slip, B x = ±s (D + S_v)/(C D) + B S_h longitudinally and
/// B α = ±s/C laterally, which is where the linear part reaches s times the peak: three
/// divisions fewer per wheel than dividing by the slopes and multiplying by B again, the same
/// force to a few ulps.
#[inline(always)]
fn combined4(
    lon: &LongitudinalCurve<F4>,
    lat: &LateralCurve<F4>,
    kappa: F4,
    alpha: F4,
    lifted: M4,
) -> (F4, F4) {
    let zero = F4::splat(0.0);
    let no_force = lifted | lon.peak().le(zero) | lat.peak().le(zero);
    let sx = lon.slope_over_peak * kappa;
    let sy = lat.slope_over_peak * alpha;
    // No overflow is possible at these magnitudes, so the plain root (hypot is slower).
    let s = (sx * sx + sy * sy).sqrt();
    let inv_s = 1.0 / s;
    let fx = sx.abs() * inv_s * lon.force_at((s * lon.bk_per_s).copysign(kappa) + lon.b_sh);
    let fy = sy.abs() * inv_s * lat.force_at((s * lat.ba_per_s).copysign(alpha));
    // Below s = 1e-12 the linear limit: the curves' slopes.
    let linear = s.lt(F4::splat(1e-12));
    let fx = linear.select(lon.slope() * kappa, fx);
    let fy = linear.select(lat.slope() * alpha, fy);
    (no_force.select(zero, fx), no_force.select(zero, fy))
}

impl LongitudinalCurve<F4> {
    /// F_x0 at B (κ + S_h), κ in percent: B φ = (1 − E) B k + E atan(B k).
    #[inline(always)]
    fn force_at(&self, bk: F4) -> F4 {
        let b_phi = (1.0 - self.e) * bk + self.e * math::atan4(bk);
        self.scale * (self.d * math::sin_bounded4(self.c * math::atan4(b_phi)) + self.sv)
    }
    #[inline(always)]
    fn peak(&self) -> F4 {
        self.scale * (self.d + self.sv)
    }
    #[inline(always)]
    fn slope(&self) -> F4 {
        self.scale * self.b * self.c * self.d * 100.0
    }
    /// Wheel `i`'s curve.
    #[inline(always)]
    fn lane(&self, i: usize) -> LongitudinalCurve {
        LongitudinalCurve {
            b: self.b.0[i],
            c: self.c.0[i],
            d: self.d.0[i],
            e: self.e.0[i],
            sh: self.sh.0[i],
            sv: self.sv.0[i],
            scale: self.scale.0[i],
            slope_over_peak: self.slope_over_peak.0[i],
            bk_per_s: self.bk_per_s.0[i],
            b_sh: self.b_sh.0[i],
        }
    }
}

impl LongitudinalCurve {
    /// The curve in four equal lanes.
    #[inline(always)]
    fn splat(&self) -> LongitudinalCurve<F4> {
        LongitudinalCurve {
            b: F4::splat(self.b),
            c: F4::splat(self.c),
            d: F4::splat(self.d),
            e: F4::splat(self.e),
            sh: F4::splat(self.sh),
            sv: F4::splat(self.sv),
            scale: F4::splat(self.scale),
            slope_over_peak: F4::splat(self.slope_over_peak),
            bk_per_s: F4::splat(self.bk_per_s),
            b_sh: F4::splat(self.b_sh),
        }
    }
    /// F_x0 at slip ratio `kappa` (a ratio, not percent) \[N\].
    #[inline]
    pub fn force(&self, kappa: f64) -> f64 {
        let c = self.splat();
        c.force_at(c.b * (F4::splat(kappa) * 100.0 + c.sh)).0[0]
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

impl LateralCurve<F4> {
    /// F_y0 at B α; without the MF 5.2 curvature E is 0 and its arc tangent is skipped.
    #[inline(always)]
    fn force_at(&self, ba: F4) -> F4 {
        let arg = if self.curved {
            let e = ba.ge(F4::splat(0.0)).select(self.e_pos, self.e_neg);
            ba - e * (ba - math::atan4(ba))
        } else {
            ba
        };
        self.scale * self.d * math::sin_bounded4(self.c * math::atan4(arg))
    }
    #[inline(always)]
    fn peak(&self) -> F4 {
        self.scale * self.d
    }
    #[inline(always)]
    fn slope(&self) -> F4 {
        self.scale * self.b * self.c * self.d
    }
    /// Wheel `i`'s curve.
    #[inline(always)]
    fn lane(&self, i: usize) -> LateralCurve {
        LateralCurve {
            b: self.b.0[i],
            c: self.c.0[i],
            d: self.d.0[i],
            e_pos: self.e_pos.0[i],
            e_neg: self.e_neg.0[i],
            scale: self.scale.0[i],
            slope_over_peak: self.slope_over_peak.0[i],
            ba_per_s: self.ba_per_s.0[i],
            curved: self.curved,
        }
    }
}

impl LateralCurve {
    /// The curve in four equal lanes.
    #[inline(always)]
    fn splat(&self) -> LateralCurve<F4> {
        LateralCurve {
            b: F4::splat(self.b),
            c: F4::splat(self.c),
            d: F4::splat(self.d),
            e_pos: F4::splat(self.e_pos),
            e_neg: F4::splat(self.e_neg),
            scale: F4::splat(self.scale),
            slope_over_peak: F4::splat(self.slope_over_peak),
            ba_per_s: F4::splat(self.ba_per_s),
            curved: self.curved,
        }
    }
    /// F_y0 at slip angle `alpha` \[rad\] \[N\].
    #[inline]
    pub fn force(&self, alpha: f64) -> f64 {
        let c = self.splat();
        c.force_at(c.b * alpha).0[0]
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
