//! The elementary functions of the models (arc tangent, sine and cosine, exponential), written
//! out in plain IEEE double arithmetic without branches, for one value or four at once (the four
//! wheels of a derivative evaluation).
//!
//! Why not `f64::atan` and friends: those call the system's C library. Under callgrind glibc's
//! `atan`, `sin`, `atan2` and `sincos` took about 100, 110, 230 and 165 instructions a call, and
//! x86-64 glibc picks an FMA or an SSE2 variant of each function at run time from the CPU it
//! finds. Here each function is a fixed sequence of additions, multiplications, divisions and
//! selections, so
//! - the same inputs give the same bits on every machine and for every `target-cpu` (Rust never
//!   contracts `a * b + c` into a fused multiply-add, and no step depends on the CPU);
//! - four lanes are four independent copies of the same straight-line code, which the compiler
//!   packs into SIMD registers and the CPU overlaps: the derivative evaluates its four wheels'
//!   tire functions together.
//!
//! The methods are Cephes' (S. L. Moshier, *Methods and Programs for Mathematical Functions*,
//! 1989; the same coefficients as musl's and Agner Fog's vector class library): a reduction of
//! the argument, a rational or polynomial approximation on the reduced range, the reduction
//! undone. Their errors are within about 1 ulp (relative 2.2e-16) of the true values; the tests
//! below bound them against the `libm` crate (musl's, correctly rounded in most cases) at 4 ulp.
//! The tire curves move by far less than the 1e-9 of their peak that issue 13 allows
//! (`tests/reference.rs` measures it).

// The coefficients are written digit for digit as Cephes publishes them (each rounds to the
// double the compiler stores), so that they can be checked against the source.
#![allow(clippy::excessive_precision)]

/// 1.5 · 2⁵²: adding and subtracting it rounds a double below 2⁵¹ in magnitude to the nearest
/// integer (ties to even), and the low bits of the sum hold that integer.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// The largest magnitude for which the reduction by π/2 in three parts stays exact to an ulp;
/// beyond it (a yaw angle of 16 000 turns) a lane falls back to the `libm` crate.
const TRIG_REDUCTION_LIMIT: f64 = 1e5;

/// The range of x for which eˣ is a normal double: beyond it a lane falls back to `libm`.
const EXP_LIMIT: f64 = 700.0;

/// The sign bit of a double.
const SIGN: u64 = 1 << 63;

/// Four doubles, one per wheel, with element-wise IEEE arithmetic: each operation is four
/// independent operations, which the compiler packs into SIMD registers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct F4(pub [f64; 4]);

/// A lane mask of [`F4`]: all ones where a comparison holds, zeros where not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct M4([u64; 4]);

impl F4 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Self([v; 4])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let a = self.0;
        Self([f(a[0]), f(a[1]), f(a[2]), f(a[3])])
    }
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let (a, b) = (self.0, o.0);
        Self([f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])])
    }
    #[inline(always)]
    fn bits(self) -> [u64; 4] {
        let a = self.0;
        [
            a[0].to_bits(),
            a[1].to_bits(),
            a[2].to_bits(),
            a[3].to_bits(),
        ]
    }
    #[inline(always)]
    fn from_bits(b: [u64; 4]) -> Self {
        Self([
            f64::from_bits(b[0]),
            f64::from_bits(b[1]),
            f64::from_bits(b[2]),
            f64::from_bits(b[3]),
        ])
    }
    /// |x| per lane.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }
    /// √x per lane.
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    /// max(x, o) per lane (`f64::max`: a NaN lane takes the other value).
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        self.zip(o, f64::max)
    }
    /// min(x, o) per lane (`f64::min`).
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        self.zip(o, f64::min)
    }
    /// |x| with the sign of `sign`, per lane.
    #[inline(always)]
    pub fn copysign(self, sign: Self) -> Self {
        let (a, b) = (self.bits(), sign.bits());
        Self::from_bits(std::array::from_fn(|i| (a[i] & !SIGN) | (b[i] & SIGN)))
    }
    /// x > o per lane.
    #[inline(always)]
    pub fn gt(self, o: Self) -> M4 {
        let (a, b) = (self.0, o.0);
        M4(std::array::from_fn(|i| {
            ((a[i] > b[i]) as u64).wrapping_neg()
        }))
    }
    /// x ≥ o per lane.
    #[inline(always)]
    pub fn ge(self, o: Self) -> M4 {
        let (a, b) = (self.0, o.0);
        M4(std::array::from_fn(|i| {
            ((a[i] >= b[i]) as u64).wrapping_neg()
        }))
    }
    /// x < o per lane.
    #[inline(always)]
    pub fn lt(self, o: Self) -> M4 {
        o.gt(self)
    }
    /// x ≤ o per lane.
    #[inline(always)]
    pub fn le(self, o: Self) -> M4 {
        o.ge(self)
    }
}

impl M4 {
    /// `if mask { a } else { b }` per lane, without a branch.
    #[inline(always)]
    pub fn select(self, a: F4, b: F4) -> F4 {
        let (m, a, b) = (self.0, a.bits(), b.bits());
        F4::from_bits(std::array::from_fn(|i| (a[i] & m[i]) | (b[i] & !m[i])))
    }
}

impl std::ops::BitOr for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitor(self, o: M4) -> M4 {
        M4(std::array::from_fn(|i| self.0[i] | o.0[i]))
    }
}

impl std::ops::BitAnd for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitand(self, o: M4) -> M4 {
        M4(std::array::from_fn(|i| self.0[i] & o.0[i]))
    }
}

impl std::ops::Not for M4 {
    type Output = M4;
    #[inline(always)]
    fn not(self) -> M4 {
        M4(std::array::from_fn(|i| !self.0[i]))
    }
}

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl std::ops::$trait for F4 {
            type Output = F4;
            #[inline(always)]
            fn $method(self, o: F4) -> F4 {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl std::ops::$trait<f64> for F4 {
            type Output = F4;
            #[inline(always)]
            fn $method(self, o: f64) -> F4 {
                self.map(|a| a $op o)
            }
        }
        impl std::ops::$trait<F4> for f64 {
            type Output = F4;
            #[inline(always)]
            fn $method(self, o: F4) -> F4 {
                o.map(|b| self $op b)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl std::ops::Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        self.map(|a| -a)
    }
}

/// Whether `v` is within ±`limit` (a NaN is not).
#[inline(always)]
fn within(v: f64, limit: f64) -> bool {
    v.abs() <= limit
}

/// Whether every lane is within ±`limit` (a NaN is not).
#[inline(always)]
fn in_range(x: F4, limit: f64) -> bool {
    let a = x.0;
    within(a[0], limit) & within(a[1], limit) & within(a[2], limit) & within(a[3], limit)
}

/// atan x of one value (lane 0 of [`atan4`]: the same bits as the model's four-lane calls).
#[inline]
pub fn atan(x: f64) -> f64 {
    atan4(F4::splat(x)).0[0]
}

/// sin x of one value.
#[inline]
pub fn sin(x: f64) -> f64 {
    sin_cos4(F4::splat(x)).0.0[0]
}

/// (sin x, cos x) of one value.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos4(F4::splat(x));
    (s.0[0], c.0[0])
}

/// eˣ of one value.
#[inline]
pub fn exp(x: f64) -> f64 {
    exp4(F4::splat(x)).0[0]
}

/// Cephes `atan`, four lanes: |x| is reduced to |z| ≤ tan(π/8) by atan x = π/4 +
/// atan((x − 1)/(x + 1)) above 0.66 and atan x = π/2 − atan(1/x) above tan(3π/8), then
/// atan z = z + z³ P(z²)/Q(z²). A NaN stays NaN, atan ±∞ = ±π/2.
#[inline(always)]
pub fn atan4(x: F4) -> F4 {
    const T3P8: f64 = 2.414_213_562_373_095_048_80; // tan(3π/8)
    const MOREBITS: f64 = 6.123_233_995_736_765_886_130e-17; // π/2 − fl(π/2)
    const P: [f64; 5] = [
        -8.750_608_600_031_904_122_785e-1,
        -1.615_753_718_733_365_076_637e1,
        -7.500_855_792_314_704_667_340e1,
        -1.228_866_684_490_136_173_410e2,
        -6.485_021_904_942_025_371_773e1,
    ];
    const Q: [f64; 5] = [
        2.485_846_490_142_306_297_962e1,
        1.650_270_098_316_988_542_046e2,
        4.328_810_604_912_902_668_951e2,
        4.853_903_996_359_136_964_868e2,
        1.945_506_571_482_613_964_425e2,
    ];
    let t = x.abs();
    let big = t.gt(F4::splat(T3P8));
    let medium = !big & t.gt(F4::splat(0.66));
    let one = F4::splat(1.0);
    let num = big.select(F4::splat(-1.0), medium.select(t - 1.0, t));
    let den = big.select(t, medium.select(t + 1.0, one));
    let base = big.select(
        F4::splat(std::f64::consts::FRAC_PI_2),
        medium.select(F4::splat(std::f64::consts::FRAC_PI_4), F4::splat(0.0)),
    );
    let more = big.select(
        F4::splat(MOREBITS),
        medium.select(F4::splat(0.5 * MOREBITS), F4::splat(0.0)),
    );
    let z = num / den;
    let zz = z * z;
    let p = (((zz * P[0] + P[1]) * zz + P[2]) * zz + P[3]) * zz + P[4];
    let q = ((((zz + Q[0]) * zz + Q[1]) * zz + Q[2]) * zz + Q[3]) * zz + Q[4];
    let r = base + ((z * zz * (p / q) + z) + more);
    r.copysign(x)
}

/// sin x of four values.
#[inline(always)]
pub fn sin4(x: F4) -> F4 {
    sin_cos4(x).0
}

/// (sin x, cos x) of four values: the Cephes/VCL method, q = round(|x| 2/π), r = |x| − q π/2
/// in three parts (Cody and Waite), sin and cos of r ∈ [−π/4, π/4] by their polynomials, then
/// swapped and signed by q. Lanes beyond ±10⁵ rad (never on a road) and NaN fall back to
/// `libm`.
#[inline(always)]
pub fn sin_cos4(x: F4) -> (F4, F4) {
    let (mut s, mut c) = sin_cos_kernel(x);
    if !in_range(x, TRIG_REDUCTION_LIMIT) {
        for i in 0..4 {
            if !within(x.0[i], TRIG_REDUCTION_LIMIT) {
                (s.0[i], c.0[i]) = libm::sincos(x.0[i]);
            }
        }
    }
    (s, c)
}

/// sin x for |x| ≤ 16 (the magic formula's C atan(·), C ≤ 10) without the range test: what
/// the tire curves use.
#[inline(always)]
pub(crate) fn sin_bounded4(x: F4) -> F4 {
    sin_cos_kernel(x).0
}

#[inline(always)]
fn sin_cos_kernel(x: F4) -> (F4, F4) {
    const DP1: f64 = 7.853_981_554_508_209_228_515_625e-1 * 2.0;
    const DP2: f64 = 7.946_627_356_147_928_367_14e-9 * 2.0;
    const DP3: f64 = 3.061_616_997_868_382_943_07e-17 * 2.0;
    const S: [f64; 6] = [
        1.589_623_015_765_465_680_60e-10,
        -2.505_074_776_285_780_728_66e-8,
        2.755_731_362_138_572_452_13e-6,
        -1.984_126_982_958_953_859_96e-4,
        8.333_333_333_322_118_588_78e-3,
        -1.666_666_666_666_663_072_95e-1,
    ];
    const C: [f64; 6] = [
        -1.135_853_652_138_768_173_00e-11,
        2.087_570_084_197_473_167_78e-9,
        -2.755_731_417_929_673_881_12e-7,
        2.480_158_728_885_170_453_48e-5,
        -1.388_888_888_887_305_641_16e-3,
        4.166_666_666_666_659_292_18e-2,
    ];
    let xa = x.abs();
    let biased = xa * std::f64::consts::FRAC_2_PI + ROUND_MAGIC;
    let q = biased - ROUND_MAGIC;
    let (bb, xb) = (biased.bits(), x.bits());
    let quadrant: [u64; 4] = std::array::from_fn(|i| bb[i].wrapping_sub(ROUND_MAGIC.to_bits()));
    let r = ((xa - q * DP1) - q * DP2) - q * DP3;
    let r2 = r * r;
    let ps = ((((r2 * S[0] + S[1]) * r2 + S[2]) * r2 + S[3]) * r2 + S[4]) * r2 + S[5];
    let pc = ((((r2 * C[0] + C[1]) * r2 + C[2]) * r2 + C[3]) * r2 + C[4]) * r2 + C[5];
    let s = r + r * r2 * ps;
    let c = (1.0 - r2 * 0.5) + r2 * r2 * pc;
    let swap = M4(std::array::from_fn(|i| (quadrant[i] & 1).wrapping_neg()));
    let (sin_r, cos_r) = (swap.select(c, s).bits(), swap.select(s, c).bits());
    // sin: negative in quadrants 2 and 3, and odd in x; cos: negative in quadrants 1 and 2.
    let sin = F4::from_bits(std::array::from_fn(|i| {
        sin_r[i] ^ ((quadrant[i] & 2) << 62) ^ (xb[i] & SIGN)
    }));
    let cos = F4::from_bits(std::array::from_fn(|i| {
        cos_r[i] ^ ((quadrant[i].wrapping_add(1) & 2) << 62)
    }));
    (sin, cos)
}

/// eˣ of four values: Cephes `exp`, x = n ln 2 + r with n = round(x/ln 2) and ln 2 in two
/// parts, eʳ by the Padé form 1 + 2 r P(r²)/(Q(r²) − r P(r²)), then times 2ⁿ built from its
/// exponent bits. Lanes beyond ±700 (overflow, subnormals) and NaN fall back to `libm`.
#[inline(always)]
pub fn exp4(x: F4) -> F4 {
    const C1: f64 = 6.931_457_519_531_25e-1;
    const C2: f64 = 1.428_606_820_309_417_232_12e-6;
    const P: [f64; 3] = [
        1.261_771_930_748_105_908_78e-4,
        3.029_944_077_074_419_613_00e-2,
        9.999_999_999_999_999_999_10e-1,
    ];
    const Q: [f64; 4] = [
        3.001_985_051_386_644_550_42e-6,
        2.524_483_403_496_841_041_92e-3,
        2.272_655_482_081_550_287_66e-1,
        2.000_000_000_000_000_000_09,
    ];
    let biased = x * std::f64::consts::LOG2_E + ROUND_MAGIC;
    let n = biased - ROUND_MAGIC;
    let bb = biased.bits();
    let r = (x - n * C1) - n * C2;
    let rr = r * r;
    let px = r * ((rr * P[0] + P[1]) * rr + P[2]);
    let qx = ((rr * Q[0] + Q[1]) * rr + Q[2]) * rr + Q[3];
    let e = 1.0 + 2.0 * (px / (qx - px));
    // 2ⁿ: the exponent field n + 1023 (n within ±1010 here).
    let scale = F4::from_bits(std::array::from_fn(|i| {
        bb[i].wrapping_sub(ROUND_MAGIC.to_bits()).wrapping_add(1023) << 52
    }));
    let mut y = e * scale;
    if !in_range(x, EXP_LIMIT) {
        for i in 0..4 {
            if !within(x.0[i], EXP_LIMIT) {
                y.0[i] = libm::exp(x.0[i]);
            }
        }
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance of `a` from `b` in units of b's last place.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = f64::from_bits(b.abs().to_bits() + 1) - b.abs();
        ((a - b) / ulp).abs()
    }

    /// A deterministic spread of values over [lo, hi]: a grid and its midpoints, dense near zero.
    fn samples(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..=n).map(move |k| {
            let t = k as f64 / n as f64;
            lo + (hi - lo) * t * t.sqrt()
        })
    }

    // The references are correctly rounded in most cases (within 1 ulp always), the methods here
    // within about 1 ulp: 4 ulp bounds both with margin and would catch a wrong coefficient
    // (which costs thousands of ulps) or a wrong quadrant or range (which costs everything).

    #[test]
    fn atan_is_within_4_ulp_of_libm_and_exactly_odd() {
        let mut worst: f64 = 0.0;
        for x in samples(0.0, 50.0, 200_000).chain([1e-300, 0.66, 2.4142135623730951, 1e10, 1e300])
        {
            for v in [x, -x] {
                let (a, b) = (atan(v), libm::atan(v));
                worst = worst.max(ulps(a, b));
                assert!(ulps(a, b) <= 4.0, "atan({v}) = {a}, libm {b}");
            }
            assert_eq!(atan(-x).to_bits(), (-atan(x)).to_bits());
        }
        assert_eq!(atan(f64::INFINITY), std::f64::consts::FRAC_PI_2);
        assert_eq!(atan(f64::NEG_INFINITY), -std::f64::consts::FRAC_PI_2);
        assert!(atan(f64::NAN).is_nan());
        assert!(worst <= 2.0, "worst atan error {worst} ulp");
    }

    #[test]
    fn sin_and_cos_are_within_4_ulp_of_libm_and_sine_is_exactly_odd() {
        for x in samples(0.0, 60.0, 200_000).chain([1e-300, 1e4, 99_999.0, 1e6, 1e20]) {
            for v in [x, -x] {
                let (s, c) = sin_cos(v);
                let (rs, rc) = libm::sincos(v);
                // Near a zero of the function an ulp of the result is far below an ulp of the
                // argument: there the error is bounded absolutely by an ulp of 1.
                let near_zero = 4.0 * f64::EPSILON;
                assert!(
                    ulps(s, rs) <= 4.0 || (s - rs).abs() <= near_zero,
                    "sin({v}) = {s}, libm {rs}"
                );
                assert!(
                    ulps(c, rc) <= 4.0 || (c - rc).abs() <= near_zero,
                    "cos({v}) = {c}, libm {rc}"
                );
            }
            assert_eq!(sin(-x).to_bits(), (-sin(x)).to_bits());
            assert_eq!(sin_cos(-x).1.to_bits(), sin_cos(x).1.to_bits());
        }
        assert!(sin(f64::NAN).is_nan() && sin(f64::INFINITY).is_nan());
    }

    #[test]
    fn exp_is_within_4_ulp_of_libm() {
        for x in samples(-700.0, 700.0, 400_000).chain([-745.0, 710.0, 0.0, -0.0, 1e-300]) {
            let (a, b) = (exp(x), libm::exp(x));
            assert!(ulps(a, b) <= 4.0, "exp({x}) = {a}, libm {b}");
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert!(exp(f64::NAN).is_nan());
    }

    #[test]
    fn four_lanes_give_the_bits_of_one() {
        let x = F4([-3.7, 0.01, 2.5, 1234.5]);
        let (s4, c4) = sin_cos4(x);
        for i in 0..4 {
            assert_eq!(atan4(x).0[i].to_bits(), atan(x.0[i]).to_bits());
            assert_eq!(s4.0[i].to_bits(), sin(x.0[i]).to_bits());
            assert_eq!(c4.0[i].to_bits(), sin_cos(x.0[i]).1.to_bits());
            assert_eq!(exp4(x).0[i].to_bits(), exp(x.0[i]).to_bits());
        }
        // A lane out of range takes the fallback alone; the others keep their bits.
        let y = F4([-3.7, 1e7, 2.5, f64::NAN]);
        let (s, c) = sin_cos4(y);
        assert_eq!(s.0[0].to_bits(), sin(-3.7).to_bits());
        assert_eq!(c.0[2].to_bits(), sin_cos(2.5).1.to_bits());
        assert_eq!(s.0[1], libm::sin(1e7));
        assert!(s.0[3].is_nan());
    }
}
