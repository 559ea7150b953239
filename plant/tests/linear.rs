//! The linear models against the nonlinear ones: Jacobians at the operating point, and the
//! trajectories of section 2.4.3 (the linear 14-DOF model follows a gentle lane change at 15 m/s
//! and departs from the nonlinear model in a hard one at 22 m/s, having no tire saturation).

mod common;

use common::*;
use nalgebra::{DMatrix, DVector};
use plant::model::{Actuation, VehicleModel};
use plant::signals::{STATE_LEN, STATE_NAMES, TireState, idx};
use plant::{FourteenDof, LinearFourteenDof, LinearThreeDof, ModelKind, ThreeDof, TireModel};

/// The actuation for the linear models' input vector u = [δ(4), T(4), f(4), z_r(4)].
fn actuation(u: &[f64]) -> Actuation {
    let mut a = Actuation::default();
    a.set_steer([u[0], u[1], u[2], u[3]]);
    for i in 0..4 {
        a.wheel_torque[i] = u[4 + i];
        if u.len() > 8 {
            a.suspension_force[i] = u[8 + i];
            a.road_height[i] = u[12 + i];
        }
    }
    a
}

/// Central-difference Jacobians (∂f/∂x, ∂f/∂u) of a model at (x0, u0).
fn jacobian<M: VehicleModel<N>, const N: usize>(
    m: &M,
    x0: &[f64; N],
    u0: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let f = |x: &[f64; N], u: &[f64]| {
        let mut dx = [0.0; N];
        m.derivative(x, &actuation(u), &mut dx, &mut TireState::default());
        DVector::from_column_slice(&dx)
    };
    let mut a = DMatrix::zeros(N, N);
    for j in 0..N {
        // A step of 1e-6 relative: central differences are then accurate to ~1e-10 of the
        // curvature scale, far below the tolerance, and well above rounding.
        let h = 1e-6 * x0[j].abs().max(1.0);
        let (mut xp, mut xm) = (*x0, *x0);
        xp[j] += h;
        xm[j] -= h;
        a.set_column(j, &((f(&xp, u0) - f(&xm, u0)) / (2.0 * h)));
    }
    let mut b = DMatrix::zeros(N, u0.len());
    for j in 0..u0.len() {
        let h = 1e-6;
        let (mut up, mut um) = (u0.to_vec(), u0.to_vec());
        up[j] += h;
        um[j] -= h;
        b.set_column(j, &((f(x0, &up) - f(x0, &um)) / (2.0 * h)));
    }
    (a, b)
}

/// Asserts that two matrices agree entry by entry within 1e-6 of the largest entry of their row
/// (rows mix units: a row's own scale is the meaningful one), and names the first mismatch.
fn assert_close(what: &str, analytic: &DMatrix<f64>, numeric: &DMatrix<f64>, names: &[&str]) {
    for i in 0..analytic.nrows() {
        let scale = analytic.row(i).amax().max(numeric.row(i).amax()).max(1e-9);
        for j in 0..analytic.ncols() {
            let (x, y) = (analytic[(i, j)], numeric[(i, j)]);
            assert!(
                (x - y).abs() <= 1e-6 * scale,
                "{what}[{}, {j}]: linear {x} vs Jacobian {y}",
                names[i]
            );
        }
    }
}

#[test]
fn linear_three_dof_is_the_jacobian_of_the_nonlinear_model() {
    let p = thesis();
    for v0 in [10.0, 20.0, 30.0] {
        let lin = LinearThreeDof::three_dof(&p, v0);
        let non = ThreeDof::new(&p);
        let x0 = [0.0, 0.0, 0.0, v0, 0.0, 0.0];
        let (a, b) = jacobian(&non, &x0, &[0.0; 8]);
        let names = plant::three_dof::STATE_NAMES;
        assert_close(
            "A",
            &DMatrix::from_column_slice(6, 6, lin.a.as_slice()),
            &a,
            &names,
        );
        assert_close(
            "B",
            &DMatrix::from_column_slice(6, 8, lin.b.as_slice()),
            &b,
            &names,
        );
        // f0 is the nonlinear derivative at the operating point.
        let mut dx = [0.0; 6];
        non.derivative(
            &x0,
            &actuation(&[0.0; 8]),
            &mut dx,
            &mut TireState::default(),
        );
        for i in 0..6 {
            assert!((lin.f0[i] - dx[i]).abs() < 1e-12 * (1.0 + dx[i].abs()));
        }
        // An understeering car's linear lateral dynamics are stable (erratum of 2.25).
        let lat = lin.a.fixed_view::<2, 2>(4, 4).into_owned();
        let eig = lat.complex_eigenvalues();
        assert!(
            eig.iter().all(|e| e.re < 0.0),
            "unstable lateral modes at {v0} m/s: {eig}"
        );
    }
}

#[test]
fn linear_fourteen_dof_is_the_jacobian_of_the_nonlinear_model_with_linear_tires() {
    let p = thesis();
    for v0 in [10.0, 22.0] {
        let lin = LinearFourteenDof::fourteen_dof(&p, v0);
        let non = FourteenDof::new(&p, TireModel::Linear);
        let x0 = non.rolling_state(v0);
        let (a, b) = jacobian(&non, &x0, &[0.0; 16]);
        assert_close(
            "A",
            &DMatrix::from_column_slice(STATE_LEN, STATE_LEN, lin.a.as_slice()),
            &a,
            &STATE_NAMES,
        );
        assert_close(
            "B",
            &DMatrix::from_column_slice(STATE_LEN, 16, lin.b.as_slice()),
            &b,
            &STATE_NAMES,
        );
        let mut dx = [0.0; STATE_LEN];
        non.derivative(
            &x0,
            &actuation(&[0.0; 16]),
            &mut dx,
            &mut TireState::default(),
        );
        for i in 0..STATE_LEN {
            assert!(
                (lin.f0[i] - dx[i]).abs() < 1e-9 * (1.0 + dx[i].abs()),
                "f0[{}]",
                STATE_NAMES[i]
            );
        }
    }
}

/// Lateral position and yaw rate of the nonlinear and the linear 14-DOF model in a sine-steer
/// lane change: (max |Y| nonlinear, max |ΔY|, max |r| nonlinear, max |Δr|).
fn lane_change(speed: f64, amplitude_deg: f64, period: f64) -> (f64, f64, f64, f64) {
    let mut non = plant(ModelKind::FourteenDof, speed);
    let mut lin = plant(ModelKind::LinearFourteenDof, speed);
    let input = |t: f64, _: &plant::Plant| {
        front_steer(sine_steer(t, 0.5, period, amplitude_deg.to_radians()))
    };
    let (mut y_max, mut dy, mut r_max, mut dr) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for _ in 0..10_000 {
        let t = non.time();
        non.step(&input(t, &non)).unwrap();
        lin.step(&input(t, &lin)).unwrap();
        let (a, b) = (non.state(), lin.state());
        y_max = y_max.max(a[idx::Y].abs());
        dy = dy.max((a[idx::Y] - b[idx::Y]).abs());
        r_max = r_max.max(a[idx::R].abs());
        dr = dr.max((a[idx::R] - b[idx::R]).abs());
    }
    (y_max, dy, r_max, dr)
}

#[test]
fn linear_fourteen_dof_follows_a_gentle_lane_change_and_departs_in_a_hard_one() {
    let gentle = lane_change(15.0, 1.0, 3.0);
    let hard = lane_change(22.0, 8.0, 2.0);
    assert!(
        gentle.0 > 0.5,
        "the gentle manoeuvre moves the car sideways: {gentle:?}"
    );
    // Gentle: the linear model's yaw rate stays within 15 % of the nonlinear model's peak. The
    // difference is mostly the cornering stiffness: the linear fit C_α N (45 kN/rad front) is a
    // secant up to 4.5°, the magic formula's slope at zero is 62 kN/rad; both cars understeer
    // little at 15 m/s, so the yaw gain differs by a few percent only.
    assert!(gentle.3 < 0.15 * gentle.2, "gentle: {gentle:?}");
    assert!(gentle.1 < 0.10 * gentle.0, "gentle path: {gentle:?}");
    // Hard: past the tires' peak the nonlinear car saturates, the linear one does not: the yaw
    // rates differ by more than half of the nonlinear peak.
    assert!(hard.3 > 0.5 * hard.2, "hard: {hard:?}");
    assert!(hard.1 > 0.5 * hard.0, "hard path: {hard:?}");
}
