//! The plant's 14-DOF model against the code it replaced in issue 13 (`benches/reference.rs`,
//! the model as of commit 1ebe908 with glibc's transcendental functions): the same physics.
//!
//! - The tire curves and the combined-slip force agree within 1e-9 of the curve's peak (the
//!   bound issue 13 allows; measured: about 1e-15).
//! - The derivative agrees component by component to rounding.
//! - A manoeuvre's trajectory differs by far less than the integration error of the step: the
//!   difference between the old and the new model at the shipped 0.5 ms step is compared with
//!   the difference between the new model at 0.5 ms and at a quarter of it.

#[path = "../benches/reference.rs"]
mod reference;

use plant::model::{Actuation, VehicleModel};
use plant::signals::{PlantInput, STATE_LEN, TireState, idx};
use plant::tire::{MagicFormula, combined};
use plant::{FourteenDof, ModelKind, Plant, PlantConfig, TireModel, VehicleParams};

#[test]
fn tire_forces_agree_with_the_old_code_within_1e_9_of_the_peak() {
    let p = VehicleParams::thesis();
    let new = MagicFormula::new(&p.tire);
    let old = reference::MagicFormula::new(&p.tire);
    let mut worst: f64 = 0.0;
    for fz in [0.5, 200.0, 1500.0, 3160.0, 3800.0, 6000.0, 9000.0] {
        let (lon, lat) = (new.longitudinal_curve(fz), new.lateral_curve(fz));
        let (old_lon, old_lat) = (old.longitudinal_curve(fz), old.lateral_curve(fz));
        let peak = lon.peak().max(lat.peak());
        for i in -200..=200 {
            let kappa = i as f64 * 0.005;
            let alpha = i as f64 * 0.004;
            let pure = [
                (lon.force(kappa), old_lon.force(kappa)),
                (lat.force(alpha), old_lat.force(alpha)),
            ];
            for (a, b) in pure {
                worst = worst.max((a - b).abs() / peak);
            }
            for j in [-37, -5, 0, 3, 41] {
                let alpha = j as f64 * 0.01;
                let f = new.force(kappa, alpha, fz);
                let g = old.force(kappa, alpha, fz);
                let c = combined(&lon, &lat, kappa, alpha);
                worst = worst.max((f.longitudinal - g.longitudinal).abs() / peak);
                worst = worst.max((f.lateral - g.lateral).abs() / peak);
                // The public `combined` of the curves is the model's four-lane code.
                assert_eq!(c, f, "combined at κ={kappa} α={alpha} Fz={fz}");
            }
        }
    }
    eprintln!("largest tire force difference: {worst:e} of the peak");
    assert!(worst <= 1e-9, "{worst:e} of the peak");
}

/// A state away from equilibrium: rolling, yawing, pitched, rolled, wheels slipping.
fn busy_state(k: usize) -> [f64; STATE_LEN] {
    let t = k as f64;
    let mut x = [0.0; STATE_LEN];
    x[idx::X] = 10.0 * t;
    x[idx::YAW] = 0.3 * t - 2.0;
    x[idx::VX] = 3.0 + 2.0 * t;
    x[idx::VY] = 0.4 * (t * 0.7).sin();
    x[idx::R] = 0.25 * (t * 1.3).cos();
    x[idx::Z] = 0.01 * (t * 0.9).sin();
    x[idx::ZD] = 0.05 * (t * 0.4).cos();
    x[idx::THETA] = 0.02 * (t * 0.5).sin();
    x[idx::THETAD] = 0.1 * (t * 0.8).cos();
    x[idx::PHI] = 0.04 * (t * 0.6).cos();
    x[idx::PHID] = 0.2 * (t * 1.1).sin();
    for i in 0..4 {
        let w = i as f64;
        x[idx::OMEGA + i] = x[idx::VX] / 0.33 * (1.0 + 0.08 * (t + w).sin());
        x[idx::ZU + i] = 0.01 * (t * 0.3 + w).sin();
        x[idx::ZUD + i] = 0.1 * (t * 0.7 + w).cos();
    }
    x
}

#[test]
fn the_derivative_agrees_with_the_old_code_to_rounding() {
    let p = VehicleParams::thesis();
    for tire_model in [TireModel::MagicFormula, TireModel::Linear] {
        let new = FourteenDof::new(&p, tire_model);
        let old = reference::FourteenDof::new(&p, tire_model);
        for k in 0..10 {
            let x = busy_state(k);
            let mut u = Actuation::default();
            let d = 0.03 * (k as f64 - 4.0);
            u.set_steer([d, d, -0.2 * d, -0.2 * d]);
            u.wheel_torque = [100.0, 120.0, -50.0, 300.0];
            u.brake_torque = [0.0, 0.0, 400.0, 0.0];
            u.suspension_force = [100.0, -50.0, 0.0, 20.0];
            u.road_height = [0.0, 0.01, 0.0, -0.005];
            let (mut a, mut b) = ([0.0; STATE_LEN], [0.0; STATE_LEN]);
            let (mut ta, mut tb) = (TireState::default(), TireState::default());
            new.derivative(&x, &u, &mut a, &mut ta);
            old.derivative(&x, &u, &mut b, &mut tb);
            for j in 0..STATE_LEN {
                // Rounding of a sum of terms up to |b| (tire forces of kN over masses): 1e-11
                // relative, or 1e-9 absolute for a component that cancels to near zero.
                let tol = 1e-11 * b[j].abs() + 1e-9;
                assert!(
                    (a[j] - b[j]).abs() <= tol,
                    "{tire_model:?}, state {k}, ẋ[{}]: {} vs {}",
                    plant::signals::STATE_NAMES[j],
                    a[j],
                    b[j]
                );
            }
            for i in 0..4 {
                assert!((ta.fx[i] - tb.fx[i]).abs() <= 1e-9 * (1.0 + tb.fx[i].abs()));
                assert!((ta.fy[i] - tb.fy[i]).abs() <= 1e-9 * (1.0 + tb.fy[i].abs()));
                assert!((ta.slip_angle[i] - tb.slip_angle[i]).abs() <= 1e-15);
            }
        }
    }
}

/// The bench's manoeuvre: a 0.07 rad sine on the front wheels from 0.5 s, driving torque.
fn input_at(k: u64, dt: f64) -> PlantInput {
    let t = k as f64 * dt;
    let d = if t >= 0.5 {
        0.07 * (t - 0.5).sin()
    } else {
        0.0
    };
    PlantInput {
        steer: [d, d, 0.0, 0.0],
        wheel_torque: [50.0; 4],
        ..PlantInput::default()
    }
}

#[test]
fn a_manoeuvre_moves_by_less_than_the_integration_error() {
    let p = VehicleParams::thesis();
    let (dt, steps) = (0.0005, 6000); // 3 s
    let run_new = |sub_steps: u32| {
        let cfg = PlantConfig {
            model: ModelKind::FourteenDof,
            initial_speed: 20.0,
            step: dt,
            sub_steps,
            ..PlantConfig::default()
        };
        let mut plant = Plant::new(&p, &cfg).expect("plant builds");
        for k in 0..steps {
            plant.step(&input_at(k, dt)).expect("step");
        }
        plant.truth().state
    };
    let new = run_new(1);
    let quarter = run_new(4);
    let mut old = reference::Plant::new(&p, TireModel::MagicFormula, 20.0, dt);
    for k in 0..steps {
        assert!(old.step(&input_at(k, dt)));
    }
    for j in 0..STATE_LEN {
        let change = (new[j] - old.x[j]).abs();
        let integration = (new[j] - quarter[j]).abs();
        eprintln!(
            "{:>6}: old − new {change:.3e}, 0.5 ms − 0.125 ms {integration:.3e}",
            plant::signals::STATE_NAMES[j]
        );
        // The code's change is rounding (relative 1e-15 a step, grown by the dynamics); the
        // integration error of RK4 at 0.5 ms is of order h⁴ times the dynamics' rates. Either
        // the change is below the integration error, or both are at rounding level.
        assert!(
            change <= integration.max(1e-12 * (1.0 + new[j].abs())),
            "{}: the change {change:e} exceeds the integration error {integration:e}",
            plant::signals::STATE_NAMES[j]
        );
    }
}
