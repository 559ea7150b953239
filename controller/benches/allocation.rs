#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! One control step (virtual control, allocation, adaptation) of each controller and chapter,
//! on a measurement from the middle of a lane change.

use controller::{Chapter, ControllerConfig, ControllerKind, DriverRequest, build};
use criterion::{Criterion, criterion_group, criterion_main};
use plant::SensorMeasurement;
use std::hint::black_box;

fn measurement() -> SensorMeasurement {
    SensorMeasurement {
        vx: 20.0,
        vy: -0.3,
        ax: 0.4,
        ay: 6.0,
        yaw_rate: 0.3,
        yaw_acceleration: 0.5,
        side_slip: -0.015,
        roll: 0.02,
        pitch: -0.003,
        wheel_speed: [60.0; 4],
        tire_load: [3300.0, 4300.0, 2700.0, 3600.0],
        ..SensorMeasurement::default()
    }
}

fn control_step(c: &mut Criterion) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../controllers");
    let mut g = c.benchmark_group("control_step");
    for (chapter, file) in [
        (Chapter::ThreeDof, "three_dof.toml"),
        (Chapter::FourteenDof, "fourteen_dof.toml"),
    ] {
        let loaded = ControllerConfig::from_file(dir.join(file)).expect("controller file");
        for kind in [
            ControllerKind::Adaptive,
            ControllerKind::AdaptiveFrozen,
            ControllerKind::Wls,
            ControllerKind::Baseline,
        ] {
            let mut ctl = build(kind, chapter, &loaded).expect("controller");
            let m = measurement();
            let driver = DriverRequest {
                front_steer: 0.05,
                drive_torque: 300.0,
                brake_torque: 0.0,
            };
            let name = format!("{}/{}", file.trim_end_matches(".toml"), kind.name());
            g.bench_function(name, |b| {
                b.iter(|| black_box(ctl.control(black_box(&m), &driver)))
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default();
    targets = control_step
}
criterion_main!(benches);
