#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! One integration step of each model, and a 10 s 14-DOF scenario at 0.5 ms (20,000 steps):
//! the target is under 0.05 s on the project's 2-core machine (2.5 µs a step).
//!
//! `fourteen_dof_reference` is the 14-DOF step as it was before issue 13 ([`reference`]), timed in
//! the same run so that the ratio holds whatever the machine's load that day; the
//! `input_changing` pair steps both with a steering angle that changes at every step.

mod reference;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use plant::{ModelKind, Plant, PlantConfig, PlantInput, TireModel, VehicleParams};
use std::hint::black_box;

fn plant(model: ModelKind, tire_model: TireModel) -> Plant {
    let cfg = PlantConfig {
        model,
        tire_model,
        initial_speed: 20.0,
        ..PlantConfig::default()
    };
    Plant::new(&VehicleParams::thesis(), &cfg).expect("plant builds")
}

fn input() -> PlantInput {
    PlantInput {
        steer: [0.05, 0.05, 0.0, 0.0],
        wheel_torque: [50.0; 4],
        ..PlantInput::default()
    }
}

fn one_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    for (name, model, tire) in [
        ("three_dof", ModelKind::ThreeDof, TireModel::MagicFormula),
        (
            "fourteen_dof",
            ModelKind::FourteenDof,
            TireModel::MagicFormula,
        ),
        (
            "fourteen_dof_linear_tires",
            ModelKind::FourteenDof,
            TireModel::Linear,
        ),
        (
            "linear_three_dof",
            ModelKind::LinearThreeDof,
            TireModel::MagicFormula,
        ),
        (
            "linear_fourteen_dof",
            ModelKind::LinearFourteenDof,
            TireModel::MagicFormula,
        ),
    ] {
        if name == "fourteen_dof_linear_tires" {
            let mut r = reference::Plant::new(
                &VehicleParams::thesis(),
                TireModel::MagicFormula,
                20.0,
                0.0005,
            );
            let u = input();
            g.bench_function("fourteen_dof_reference", |b| {
                b.iter(|| {
                    assert!(r.step(black_box(&u)));
                    black_box(r.x[3])
                })
            });
        }
        let mut p = plant(model, tire);
        let u = input();
        g.bench_function(name, |b| {
            b.iter(|| {
                p.step(black_box(&u)).expect("step");
                black_box(p.truth().state[3])
            })
        });
    }
    // The input above is held, as a controller's command is for its period, so the plant's step
    // reuses its output evaluation as the first RK4 stage. With a steering angle that changes at
    // every step it cannot: the dearer case, old and new.
    let changing = |k: &mut u64| {
        *k += 1;
        let d = 0.05 * (2.0 * 0.0005 * (*k % 10_000) as f64).cos();
        PlantInput {
            steer: [d, d, 0.0, 0.0],
            ..input()
        }
    };
    let mut r = reference::Plant::new(
        &VehicleParams::thesis(),
        TireModel::MagicFormula,
        20.0,
        0.0005,
    );
    let mut k = 0;
    g.bench_function("fourteen_dof_input_changing_reference", |b| {
        b.iter(|| {
            assert!(r.step(black_box(&changing(&mut k))));
            black_box(r.x[3])
        })
    });
    let mut p = plant(ModelKind::FourteenDof, TireModel::MagicFormula);
    let mut k = 0;
    g.bench_function("fourteen_dof_input_changing", |b| {
        b.iter(|| {
            p.step(black_box(&changing(&mut k))).expect("step");
            black_box(p.truth().state[3])
        })
    });
    g.finish();
}

fn scenario(c: &mut Criterion) {
    let mut g = c.benchmark_group("scenario");
    g.sample_size(20);
    g.bench_function("fourteen_dof_10s_0.5ms", |b| {
        b.iter_batched(
            || plant(ModelKind::FourteenDof, TireModel::MagicFormula),
            |mut p| {
                let mut u = input();
                for k in 0..20_000 {
                    let t = k as f64 * 0.0005;
                    let d = if (3.0..6.0).contains(&t) {
                        0.07 * (t - 3.0).sin()
                    } else {
                        0.0
                    };
                    u.steer = [d, d, 0.0, 0.0];
                    p.step(&u).expect("step");
                }
                black_box(p.measurement())
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("fourteen_dof_10s_0.5ms_reference", |b| {
        b.iter_batched(
            || {
                reference::Plant::new(
                    &VehicleParams::thesis(),
                    TireModel::MagicFormula,
                    20.0,
                    0.0005,
                )
            },
            |mut p| {
                let mut u = input();
                for k in 0..20_000 {
                    let t = k as f64 * 0.0005;
                    let d = if (3.0..6.0).contains(&t) {
                        0.07 * (t - 3.0).sin()
                    } else {
                        0.0
                    };
                    u.steer = [d, d, 0.0, 0.0];
                    assert!(p.step(&u));
                }
                black_box(p.x)
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default();
    targets = one_step, scenario
}
criterion_main!(benches);
