//! Tire tests against values worked out independently (in Python, from SPEC section 4's
//! formulas, not from this crate): peak force, slip at the peak and initial slope at three loads.

use plant::VehicleParams;
use plant::tire::{MagicFormula, combined};
use proptest::prelude::*;

/// The slip in [0, max] at which `f` peaks, by dense search with resolution `res`.
fn argmax(f: impl Fn(f64) -> f64, max: f64, res: f64) -> (f64, f64) {
    let n = (max / res) as usize;
    (0..=n)
        .map(|k| k as f64 * res)
        .map(|s| (s, f(s)))
        .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a })
}

#[test]
fn longitudinal_peak_slip_and_slope_at_three_loads() {
    let p = VehicleParams::thesis();
    let mf = MagicFormula::new(&p.tire);
    // (load N, peak N, slip at peak, slope N per unit slip), from the 1989 formula with Fz in kN
    // and slip in percent. At 3800 N: 4285.6 N at 10 % and 159 kN, as SPEC section 4 states.
    let cases = [
        (2000.0, 2347.68, 0.10415, 81_809.27),
        (3800.0, 4285.6248, 0.09987, 159_372.02),
        (6000.0, 6429.12, 0.09907, 259_254.52),
    ];
    for (fz, peak, slip, slope) in cases {
        let c = mf.longitudinal_curve(fz);
        let (s, f) = argmax(|k| c.force(k), 0.5, 1e-5);
        // The formula is evaluated exactly; 1e-6 relative allows only rounding.
        assert!(
            (f - peak).abs() < 1e-6 * peak,
            "peak at {fz} N: {f} vs {peak}"
        );
        assert!((c.peak() - peak).abs() < 1e-6 * peak);
        // Search resolution 1e-5 either side.
        assert!(
            (s - slip).abs() <= 2e-5,
            "slip at the peak at {fz} N: {s} vs {slip}"
        );
        // Central difference over ±1e-6 of slip: truncation error ~ (1e-6)² relative.
        let h = 1e-6;
        let fd = (c.force(h) - c.force(-h)) / (2.0 * h);
        assert!(
            (fd - slope).abs() < 1e-5 * slope,
            "slope at {fz} N: {fd} vs {slope}"
        );
        assert!((c.slope() - slope).abs() < 1e-5 * slope);
    }
}

#[test]
fn lateral_peak_slip_and_slope_at_three_loads() {
    let p = VehicleParams::thesis();
    let mf = MagicFormula::new(&p.tire);
    // (load N, peak N, slip angle at peak rad, cornering stiffness N/rad), MF 5.2 with E = 0.
    // At 3160 N: 3314.5 N at 0.187 rad and 55.4 kN/rad (SPEC section 4).
    let cases = [
        (2000.0, 2230.1942, 0.17504, 39_829.77),
        (3160.0, 3314.524, 0.18705, 55_393.81),
        (6000.0, 5320.9876, 0.24047, 69_171.63),
    ];
    for (fz, peak, slip, slope) in cases {
        let c = mf.lateral_curve(fz);
        let (s, f) = argmax(|a| c.force(a), 1.0, 1e-5);
        assert!(
            (f - peak).abs() < 1e-6 * peak,
            "peak at {fz} N: {f} vs {peak}"
        );
        assert!(
            (s - slip).abs() <= 2e-5,
            "slip at the peak at {fz} N: {s} vs {slip}"
        );
        let h = 1e-6;
        let fd = (c.force(h) - c.force(-h)) / (2.0 * h);
        assert!(
            (fd - slope).abs() < 1e-5 * slope,
            "slope at {fz} N: {fd} vs {slope}"
        );
    }
}

#[test]
fn positive_slip_gives_positive_force_and_curves_are_odd() {
    let p = VehicleParams::thesis();
    let mf = MagicFormula::new(&p.tire);
    for fz in [500.0, 3000.0, 7000.0] {
        let (lon, lat) = (mf.longitudinal_curve(fz), mf.lateral_curve(fz));
        for k in 1..100 {
            let s = k as f64 * 0.01;
            assert!(lon.force(s) > 0.0 && lat.force(s) > 0.0);
            // Odd symmetry is exact: sin and atan are odd in IEEE arithmetic.
            assert_eq!(lon.force(-s), -lon.force(s));
            assert_eq!(lat.force(-s), -lat.force(s));
            let f = mf.force(s, 0.3 * s, fz);
            let g = mf.force(-s, -0.3 * s, fz);
            assert_eq!((f.longitudinal, f.lateral), (-g.longitudinal, -g.lateral));
        }
    }
}

#[test]
fn combined_slip_reproduces_pure_slip_and_lifted_wheel_makes_no_force() {
    let p = VehicleParams::thesis();
    let mf = MagicFormula::new(&p.tire);
    let fz = 3500.0;
    for k in -50..=50 {
        let s = k as f64 * 0.01;
        let pure_x = mf.longitudinal_curve(fz).force(s);
        let pure_y = mf.lateral_curve(fz).force(s);
        // Normalising and un-normalising the slip costs a few ulps.
        assert!((mf.force(s, 0.0, fz).longitudinal - pure_x).abs() <= 1e-9 * (1.0 + pure_x.abs()));
        assert!((mf.force(0.0, s, fz).lateral - pure_y).abs() <= 1e-9 * (1.0 + pure_y.abs()));
    }
    let f = mf.force(0.1, 0.1, 0.0);
    assert_eq!((f.longitudinal, f.lateral), (0.0, 0.0));
    let f = mf.force(0.1, 0.1, -50.0);
    assert_eq!((f.longitudinal, f.lateral), (0.0, 0.0));
    // Near lift-off the force scales with the load and stays finite.
    let f = mf.force(0.1, 0.1, 0.5);
    assert!(f.longitudinal.is_finite() && f.longitudinal.abs() < 2.0);
}

proptest! {
    /// The friction ellipse (F_x/D_x)² + (F_y/D_y)² ≤ 1 holds for any slips and loads, so
    /// combined slip never exceeds either pure-slip peak.
    #[test]
    fn combined_slip_stays_inside_the_friction_ellipse(
        kappa in -1.0f64..1.0, alpha in -1.5f64..1.5, fz in 1.0f64..12_000.0,
    ) {
        let p = VehicleParams::thesis();
        let mf = MagicFormula::new(&p.tire);
        let lon = mf.longitudinal_curve(fz);
        let lat = mf.lateral_curve(fz);
        let f = combined(&lon, &lat, kappa, alpha);
        let e = (f.longitudinal / lon.peak()).powi(2) + (f.lateral / lat.peak()).powi(2);
        prop_assert!(e <= 1.0 + 1e-12, "ellipse {e} at κ={kappa} α={alpha} Fz={fz}");
        prop_assert!(f.longitudinal.abs() <= lon.peak() * (1.0 + 1e-12));
        prop_assert!(f.lateral.abs() <= lat.peak() * (1.0 + 1e-12));
        // Adding lateral slip never raises the longitudinal force, and vice versa: the secant
        // F(s)/s of a magic-formula curve does not grow with s. 1e-9 of the peak is rounding.
        // This needs E <= 1; C.4's E = b6 Fz² + b7 Fz + b8 exceeds 1 above about 11 kN (three
        // times a static load), where the curve turns back at large slip: check up to 8 kN.
        if fz <= 8000.0 {
            prop_assert!(f.longitudinal.abs() <= lon.force(kappa).abs() + 1e-9 * lon.peak());
            prop_assert!(f.lateral.abs() <= lat.force(alpha).abs() + 1e-9 * lat.peak());
        }
    }
}
