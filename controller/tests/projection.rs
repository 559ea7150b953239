//! Tests of the Lavretsky-Gibson projection operator: invariance of the bound, the inner
//! interval left alone, the outward push stopped at the bound, the vector form.

use controller::projection::{ProjectionBound, ProjectionError, project_vector};
use nalgebra::{Vector1, Vector3};
use proptest::prelude::*;

/// Bound θ_max in (1e-12, 10), log-uniform so that tiny bounds (C.2's steering groups sit at
/// 1e-6..1e-5, its "other" group at 1e-15) are drawn as often as unit ones.
fn bound() -> impl Strategy<Value = f64> {
    (-12.0f64..1.0).prop_map(|e| 10f64.powf(e).min(9.999_999))
}

/// Tolerance ε in (1e-3, 1), log-uniform.
fn tolerance() -> impl Strategy<Value = f64> {
    (-3.0f64..0.0).prop_map(|e| 10f64.powf(e).max(1.000_001e-3))
}

/// A number in (0, max]: `max · (1 − u)` with u in [0, 1).
fn positive_up_to(max: f64) -> impl Strategy<Value = f64> {
    (0.0f64..1.0).prop_map(move |u| max * (1.0 - u))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// One step from anywhere in the bound, with any push, gain and step, stays in the bound.
    #[test]
    fn step_stays_in_bound(
        b in bound(), eps in tolerance(), u in -1.0f64..=1.0,
        y in -1e6f64..1e6, gamma in positive_up_to(10.0), dt in positive_up_to(0.01),
    ) {
        let p = ProjectionBound::new(b, eps).unwrap();
        let theta = u * b;
        let next = p.step(theta, gamma, y, dt);
        prop_assert!(next.abs() <= b, "θ = {theta:e} → {next:e}, bound {b:e}");
        // The clamp is a safeguard only: when the explicit step lands inside, it is untouched.
        let unclamped = theta + dt * gamma * p.project(theta, y);
        if unclamped.abs() <= b {
            prop_assert_eq!(next, unclamped);
        }
    }

    /// 1000 steps with a constant (adversarial) push never leave the bound, at any step.
    #[test]
    fn repeated_steps_stay_in_bound(
        b in bound(), eps in tolerance(), u in -1.0f64..=1.0,
        y in -1e6f64..1e6, gamma in positive_up_to(10.0), dt in positive_up_to(0.01),
    ) {
        let p = ProjectionBound::new(b, eps).unwrap();
        let mut theta = u * b;
        for k in 0..1000 {
            theta = p.step(theta, gamma, y, dt);
            prop_assert!(theta.abs() <= b, "step {k}: θ = {theta:e}, bound {b:e}");
        }
    }

    /// Inside the inner interval |θ| <= θ_max/√(1 + ε) the push is left exactly as it is.
    /// On its edge f is 0 up to roundoff: r² rounds by ~2e-16, (r² − 1)/ε turns that into at
    /// most ~4e-16/ε <= 4e-13 for ε >= 1e-3, hence 1e-12 relative there.
    #[test]
    fn inner_interval_is_untouched(
        b in bound(), eps in tolerance(), u in -1.0f64..=1.0, y in -1e6f64..1e6,
    ) {
        let p = ProjectionBound::new(b, eps).unwrap();
        let inner = b / (1.0 + eps).sqrt();
        let strictly_inside = u * (1.0 - 1e-9) * inner;
        prop_assert_eq!(p.project(strictly_inside, y), y);
        let edge = u * inner;
        prop_assert!((p.project(edge, y) - y).abs() <= 1e-12 * y.abs());
    }

    /// On the bound an outward push is stopped: Proj = 0 to 1e-12 relative (the evaluation
    /// r² + (r − 1)(r + 1)/ε gives f = 1 exactly at r = ±1, so it is in fact exactly 0).
    #[test]
    fn outward_push_on_the_bound_is_stopped(
        b in bound(), eps in tolerance(), y in 1e-6f64..1e6, side in prop::bool::ANY,
    ) {
        let p = ProjectionBound::new(b, eps).unwrap();
        let (theta, y) = if side { (b, y) } else { (-b, -y) };
        prop_assert!(p.project(theta, y).abs() <= 1e-12 * y.abs());
        prop_assert!((p.convex(theta) - 1.0).abs() <= 1e-12);
    }

    /// An inward push (y θ < 0) is never altered, wherever θ is, even outside the bound.
    #[test]
    fn inward_push_is_never_altered(
        b in bound(), eps in tolerance(), u in -3.0f64..3.0, y in 1e-6f64..1e6,
    ) {
        let p = ProjectionBound::new(b, eps).unwrap();
        let theta = u * b;
        let inward = -theta.signum() * y;
        prop_assert_eq!(p.project(theta, inward), inward);
    }

    /// In the band the outward push is scaled by 1 − f ∈ [0, 1]: same sign, never larger.
    #[test]
    fn band_scales_push_down(
        b in bound(), eps in tolerance(), u in -1.0f64..=1.0, y in -1e6f64..1e6,
    ) {
        let p = ProjectionBound::new(b, eps).unwrap();
        let proj = p.project(u * b, y);
        prop_assert!(proj * y >= 0.0 && proj.abs() <= y.abs());
    }

    /// The vector form for N = 1 is the scalar operator (up to one rounding of the two
    /// evaluation orders).
    #[test]
    fn vector_form_of_dimension_one_is_the_scalar_one(
        b in bound(), eps in tolerance(), u in -1.5f64..1.5, y in -1e6f64..1e6,
    ) {
        let p = ProjectionBound::new(b, eps).unwrap();
        let scalar = p.project(u * b, y);
        let vector = project_vector(&Vector1::new(u * b), &Vector1::new(y), b, eps)[0];
        prop_assert!((scalar - vector).abs() <= 1e-12 * y.abs(), "{scalar:e} vs {vector:e}");
    }

    /// Vector form: untouched inside the inner ball and for inward pushes; on the sphere
    /// ‖θ‖ = θ_max the outward radial part is removed (θᵀ Proj = 0 up to roundoff, which is
    /// ~1e-16 · ‖θ‖‖y‖ per term), the tangential part kept.
    #[test]
    fn vector_form_properties(
        b in bound(), eps in tolerance(),
        dir in prop::array::uniform3(-1.0f64..1.0), y in prop::array::uniform3(-1e6f64..1e6),
        radius in 0.0f64..=1.0,
    ) {
        let dir = Vector3::from(dir);
        prop_assume!(dir.norm() > 1e-3);
        let y = Vector3::from(y);
        let unit = dir.normalize();
        let inner = b / (1.0 + eps).sqrt();

        let inside = unit * (radius * (1.0 - 1e-9) * inner);
        prop_assert_eq!(project_vector(&inside, &y, b, eps), y);

        let on_sphere = unit * b;
        let proj = project_vector(&on_sphere, &y, b, eps);
        if on_sphere.dot(&y) <= 0.0 {
            prop_assert_eq!(proj, y);
        } else {
            let scale = 1e-12 * b * y.norm();
            prop_assert!(on_sphere.dot(&proj).abs() <= scale, "radial part {:e}", on_sphere.dot(&proj));
            let tangential = y - unit * unit.dot(&y);
            prop_assert!((proj - tangential).norm() <= 1e-12 * y.norm());
        }
    }
}

/// A push y(t, θ) for the Euler test.
type Push = dyn Fn(f64, &Vector3<f64>) -> Vector3<f64>;

/// Explicit Euler on θ̇ = Proj(θ, y(t)) with a fine step keeps ‖θ‖ within the bound up to the
/// step's own error.
///
/// Tolerance, with h the step and Y >= ‖y‖: from ‖θ_k‖ <= θ_max one step adds at most h‖Proj‖
/// <= hY (the projection only shrinks y there, f ∈ [0, 1]); outside, θᵀProj <= 0, so ‖θ‖² grows
/// by at most h²‖Proj_tangential‖² <= h²Y² a step (the radial term 2hθᵀProj is negative and
/// dominates its own square while h(f − 1)Y < 2‖θ‖). So ‖θ_k‖² <= (θ_max + hY)² + k h²Y²: the
/// continuous-time invariance, plus O(h) for a run of fixed length k h. With h = 1e-4, Y = 1,
/// k = 1e5 (10 s) that is ‖θ‖ <= 1.0006 θ_max; the measured overshoot is printed.
#[test]
fn vector_form_keeps_the_ball_under_fine_euler() {
    let bound = 1.0;
    let h = 1e-4;
    let steps = 100_000;
    let y_max: f64 = 1.0;
    // Pushes: constant outward; rotating with an outward bias; mostly tangential (the case
    // where Euler itself spirals out, the projection acting only on the small radial part).
    let pushes: [&Push; 3] = [
        &|_, _| Vector3::new(0.6, -0.5, 0.6),
        &|t, _| Vector3::new((3.0 * t).cos(), (3.0 * t).sin(), 0.4) * (1.0 / 1.2),
        &|_, th| {
            let tangent = Vector3::new(-th[1], th[0], 0.0);
            let n = tangent.norm().max(1e-12);
            tangent * (0.95 / n) + th * (0.3 / th.norm().max(1e-12))
        },
    ];
    for (which, push) in pushes.iter().enumerate() {
        for eps in [1e-3, 0.1, 1.0] {
            let mut theta = Vector3::new(0.3, 0.2, -0.1);
            let mut worst: f64 = 0.0;
            for k in 0..steps {
                let y = push(k as f64 * h, &theta);
                assert!(y.norm() <= y_max * (1.0 + 1e-12), "push {which} too large");
                theta += project_vector(&theta, &y, bound, eps) * h;
                let allowed =
                    ((bound + h * y_max).powi(2) + (k + 1) as f64 * (h * y_max).powi(2)).sqrt();
                assert!(
                    theta.norm() <= allowed,
                    "push {which}, ε {eps}: step {k}: ‖θ‖ = {} > {allowed}",
                    theta.norm()
                );
                worst = worst.max(theta.norm() - bound);
            }
            println!("push {which}, ε = {eps}: worst overshoot of ‖θ‖ over the bound {worst:e}");
        }
    }
}

#[test]
fn invalid_bounds_are_rejected() {
    for bad in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(
            matches!(
                ProjectionBound::new(bad, 0.1),
                Err(ProjectionError::InvalidBound { .. })
            ),
            "bound {bad} accepted"
        );
        assert!(
            matches!(
                ProjectionBound::new(1.0, bad),
                Err(ProjectionError::InvalidTolerance { .. })
            ),
            "tolerance {bad} accepted"
        );
    }
    assert_eq!(
        ProjectionBound::new(0.5, 0.1),
        Ok(ProjectionBound {
            bound: 0.5,
            tolerance: 0.1
        })
    );
}

#[test]
fn convex_function_marks_the_band() {
    let p = ProjectionBound::new(2e-6, 0.1).unwrap();
    assert_eq!(p.convex(2e-6), 1.0);
    assert_eq!(p.convex(-2e-6), 1.0);
    assert!(p.convex(2e-6 / 1.1f64.sqrt()).abs() < 1e-14);
    assert_eq!(p.convex(0.0), -10.0); // −1/ε
}

#[test]
fn tiny_tolerance_stays_accurate() {
    // With ε far below 1 the textbook form ((1 + ε)θ² − θ_max²)/(εθ_max²) cancels; the
    // evaluation used keeps f(θ_max) = 1 and the midpoint of the band at 1/2 even for ε = 1e-10.
    let eps: f64 = 1e-10;
    let p = ProjectionBound::new(1.0, eps).unwrap();
    assert_eq!(p.convex(1.0), 1.0);
    let inner = 1.0 / (1.0 + eps).sqrt();
    let mid = ((inner * inner + 1.0) / 2.0).sqrt();
    assert!((p.convex(mid) - 0.5).abs() < 1e-5, "{}", p.convex(mid));
}

#[test]
fn nan_propagates_through_step() {
    let p = ProjectionBound::new(1.0, 0.1).unwrap();
    assert!(p.step(f64::NAN, 1.0, 1.0, 1e-3).is_nan());
    assert!(p.step(0.5, 1.0, f64::NAN, 1e-3).is_nan());
}

#[test]
fn zero_rate_freezes_the_parameter() {
    // C.2's "every other element" group has γ = 0.
    let p = ProjectionBound::new(1e-15, 1e-16 / 1e-15).unwrap();
    assert_eq!(p.step(0.0, 0.0, 1e6, 1e-3), 0.0);
}
