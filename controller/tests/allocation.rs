//! The adaptive allocator on its own: with a constant v and fixed B and Λ, the produced virtual
//! control B Λ θᵀ v converges to v; after a step in Λ it converges again, never told Λ; θ never
//! leaves its projection bounds.

use controller::allocation::adaptive::AdaptiveAllocator;
use controller::config::Group;
use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;

type B = SMatrix<f64, 3, 6>;

/// A redundant, well-conditioned B: three virtual inputs, six actuators.
fn b() -> B {
    B::from_row_slice(&[
        0.0, 0.0, 1.0, 1.0, 1.0, 1.0, //
        1.0, 0.5, 0.0, 0.0, 0.0, 0.0, //
        1.0, -1.2, -0.8, 0.8, -0.8, 0.8,
    ])
}

fn group(rate: f64) -> impl Fn(usize, usize) -> Group {
    move |_, _| Group {
        init: 0.1,
        bound: 2.0,
        tolerance: 0.1,
        rate,
    }
}

/// Runs the loop for `steps` control periods of 1 ms with effectiveness `lambda`, the test
/// playing the plant: it computes B Λ u, the allocator only sees that product.
fn run(
    alloc: &mut AdaptiveAllocator<3, 6>,
    v: &SVector<f64, 3>,
    lambda: &[f64; 6],
    steps: usize,
) -> SVector<f64, 3> {
    let dt = 1e-3;
    let mut produced = SVector::zeros();
    for _ in 0..steps {
        let u = alloc.allocate(v);
        produced = b() * SVector::<f64, 6>::from_fn(|i, _| lambda[i] * u[i]);
        alloc.update(v, v, &produced, dt);
    }
    produced
}

#[test]
fn produced_virtual_control_converges_and_reconverges_after_an_effectiveness_step() {
    // A_m = −1e7 I and Q = 2e7 I (P = I) as in C.2; e is then (B Λ u − v)/1e7, so a rate of
    // 2e7 makes the adaptation's time constant of the order of 0.1 s for |v| ~ 1.
    let mut alloc = AdaptiveAllocator::new(b(), -1e7, 2e7, true, group(2e7)).unwrap();
    let v = SVector::<f64, 3>::new(1.0, -0.5, 0.7);
    let healthy = [1.0; 6];
    let start = (b() * alloc.allocate(&v) - v).norm();
    let produced = run(&mut alloc, &v, &healthy, 20_000);
    // 1e-3 of |v|: an exponential decay over 20 time constants reaches far below that; the
    // bound allows for the slow directions of the redundant problem.
    assert!(
        (produced - v).norm() < 1e-3 * v.norm(),
        "healthy: {} (start {start})",
        (produced - v).norm()
    );
    assert!(alloc.error().norm() < 1e-9);

    // One actuator loses 90 % of its effectiveness. The allocator is not told.
    let mut faulty = healthy;
    faulty[3] = 0.1;
    let u = alloc.allocate(&v);
    let right_after = (b() * SVector::<f64, 6>::from_fn(|i, _| faulty[i] * u[i]) - v).norm();
    assert!(right_after > 1e-2, "the fault must matter: {right_after}");
    let produced = run(&mut alloc, &v, &faulty, 20_000);
    assert!(
        (produced - v).norm() < 1e-3 * v.norm(),
        "after the fault: {}",
        (produced - v).norm()
    );
}

#[test]
fn frozen_theta_does_not_adapt() {
    let mut alloc = AdaptiveAllocator::new(b(), -1e7, 2e7, false, group(2e7)).unwrap();
    let theta0 = *alloc.theta();
    run(
        &mut alloc,
        &SVector::<f64, 3>::new(1.0, 1.0, 1.0),
        &[0.5; 6],
        1000,
    );
    assert_eq!(*alloc.theta(), theta0);
}

#[test]
fn the_discretisation_is_stable_for_stiff_am() {
    // Explicit Euler of ẏ = −1e7 y at 1 ms would multiply y by −9999 per step; the exact
    // discretisation settles y at its quasi-steady value (B Λ u − v)/1e7 within one step.
    let mut alloc = AdaptiveAllocator::new(b(), -1e7, 2e7, false, group(0.0)).unwrap();
    let v = SVector::<f64, 3>::new(1.0, 0.0, 0.0);
    let produced = SVector::<f64, 3>::new(2.0, 0.0, 0.0);
    for _ in 0..100 {
        alloc.update(&v, &v, &produced, 1e-3);
    }
    assert!((alloc.error()[0] - 1.0 / 1e7).abs() < 1e-15);
}

proptest! {
    /// Whatever the virtual control, the produced one and the step, θ stays within its bounds.
    #[test]
    fn theta_stays_inside_the_projection_bounds(
        v in prop::array::uniform3(-1e4f64..1e4),
        produced in prop::array::uniform3(-1e4f64..1e4),
        rate in 0.0f64..1e9,
        steps in 1usize..200,
    ) {
        let mut alloc = AdaptiveAllocator::new(b(), -1e7, 2e7, true, group(rate)).unwrap();
        let v = SVector::<f64, 3>::from(v);
        let p = SVector::<f64, 3>::from(produced);
        for _ in 0..steps {
            alloc.update(&v, &v, &p, 1e-3);
        }
        prop_assert!(alloc.theta().iter().all(|t| t.abs() <= 2.0), "{}", alloc.theta());
    }
}
