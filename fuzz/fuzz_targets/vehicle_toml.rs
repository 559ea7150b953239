//! The vehicle parameter parser and its plausibility checks on any text, and a plant built
//! and stepped from what it accepts: an error or finite numbers, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(params) = plant::VehicleParams::from_toml_str(&text, "fuzzed.toml") else {
        return;
    };
    for model in [plant::ModelKind::ThreeDof, plant::ModelKind::FourteenDof] {
        let config = plant::PlantConfig {
            model,
            tire_model: plant::TireModel::MagicFormula,
            step: 0.0005,
            sub_steps: 1,
            initial_speed: 20.0,
            linearization_speed: None,
        };
        if let Ok(mut p) = plant::Plant::new(&params, &config) {
            for _ in 0..20 {
                if p.step(&plant::PlantInput::default()).is_err() {
                    break;
                }
            }
        }
    }
});
