//! Helpers shared by the plant's physical tests.
#![allow(dead_code)]

use plant::{ModelKind, Plant, PlantConfig, PlantInput, VehicleParams};

/// The thesis vehicle.
pub fn thesis() -> VehicleParams {
    VehicleParams::thesis()
}

/// A plant of `model` at `speed` with the default 0.5 ms step.
pub fn plant(model: ModelKind, speed: f64) -> Plant {
    let cfg = PlantConfig {
        model,
        initial_speed: speed,
        ..PlantConfig::default()
    };
    Plant::new(&thesis(), &cfg).expect("plant builds")
}

/// Runs `steps` steps with the input given by `input(t)`, calling `each` after every step.
pub fn run(
    plant: &mut Plant,
    steps: usize,
    mut input: impl FnMut(f64, &Plant) -> PlantInput,
    mut each: impl FnMut(&Plant),
) {
    for _ in 0..steps {
        let u = input(plant.time(), plant);
        plant.step(&u).expect("step succeeds");
        each(plant);
    }
}

/// Front steering only.
pub fn front_steer(delta: f64) -> PlantInput {
    PlantInput {
        steer: [delta, delta, 0.0, 0.0],
        ..PlantInput::default()
    }
}

/// One period of a sine on the front steering, starting at `start`, lasting `period`.
pub fn sine_steer(t: f64, start: f64, period: f64, amplitude: f64) -> f64 {
    if t >= start && t < start + period {
        amplitude * (2.0 * std::f64::consts::PI * (t - start) / period).sin()
    } else {
        0.0
    }
}
