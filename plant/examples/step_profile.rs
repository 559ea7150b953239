//! Steps one model a given number of times with the inputs of `benches/step.rs`, for counting
//! instructions and calls under callgrind (a count does not depend on the machine's load, a
//! wall-clock bench does):
//!
//! ```sh
//! cargo build --release -p plant --example step_profile
//! valgrind --tool=callgrind --callgrind-out-file=cg.out \
//!     target/release/examples/step_profile fourteen_dof 10000
//! callgrind_annotate --inclusive=yes cg.out | grep -E 'Plant::step|sin|cos|atan|exp'
//! ```
//!
//! Models: `three_dof`, `fourteen_dof`, `fourteen_dof_linear_tires`, `linear_three_dof`,
//! `linear_fourteen_dof`. A third argument chooses the input: `held` (the default, the bench's
//! one-step input: 0.05 rad on the front wheels, 50 N m each), `varying` (the bench's 10 s
//! scenario: a 0.07 rad sine on the front wheels from 3 s to 6 s, straight otherwise) or
//! `changing` (a 0.05 rad cosine from the start: the input changes at every step, so no step
//! can reuse the previous step's output evaluation).
//! It prints the wall time a step took (for `benches/commonroad_compare.py`), the final speed
//! and yaw rate, and a digest of the final state's bits (equal digests: equal states).

use plant::{ModelKind, Plant, PlantConfig, PlantInput, TireModel, VehicleParams};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("fourteen_dof", String::as_str);
    let steps: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let mode = args.get(3).map_or("held", String::as_str);
    let (model, tire_model) = match name {
        "three_dof" => (ModelKind::ThreeDof, TireModel::MagicFormula),
        "fourteen_dof" => (ModelKind::FourteenDof, TireModel::MagicFormula),
        "fourteen_dof_linear_tires" => (ModelKind::FourteenDof, TireModel::Linear),
        "linear_three_dof" => (ModelKind::LinearThreeDof, TireModel::MagicFormula),
        "linear_fourteen_dof" => (ModelKind::LinearFourteenDof, TireModel::MagicFormula),
        other => {
            eprintln!("unknown model `{other}`");
            std::process::exit(2);
        }
    };
    let cfg = PlantConfig {
        model,
        tire_model,
        initial_speed: 20.0,
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(&VehicleParams::thesis(), &cfg).expect("plant builds");
    let mut u = PlantInput {
        steer: [0.05, 0.05, 0.0, 0.0],
        wheel_torque: [50.0; 4],
        ..PlantInput::default()
    };
    let start = std::time::Instant::now();
    for k in 0..steps {
        let t = k as f64 * 0.0005;
        match mode {
            "varying" => {
                let d = if (3.0..6.0).contains(&t) {
                    0.07 * (t - 3.0).sin()
                } else {
                    0.0
                };
                u.steer = [d, d, 0.0, 0.0];
            }
            "changing" => {
                let d = 0.05 * (2.0 * t).cos();
                u.steer = [d, d, 0.0, 0.0];
            }
            _ => {}
        }
        if let Err(e) = plant.step(std::hint::black_box(&u)) {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
    let per_step = start.elapsed().as_secs_f64() * 1e6 / steps.max(1) as f64;
    let s = plant.truth().state;
    // FNV-1a of the state's bits: equal digests, equal states to the bit.
    let digest = s.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, v| {
        (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3)
    });
    println!(
        "{name}: {steps} steps, {per_step:.3} µs a step, vx {:.9}, yaw rate {:.9}, state digest \
         {digest:016x}",
        s[3], s[5]
    );
}
