//! Simulated sensor and actuator delays: exactly n plant steps of dead time, the same bits in
//! one process or three, and clear errors for a delay the plant step cannot express.

use simulation::run;
use simulation::scenario::Scenario;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The open-loop lane change at 20 m/s on the linear 3-DOF model, driver alone, with `delay`.
fn lane_change(delay: &str) -> Scenario {
    let text = std::fs::read_to_string(repo().join("scenarios/lane_change_3dof_20ms.toml"))
        .unwrap()
        .replace("model = \"three_dof\"", "model = \"linear_three_dof\"")
        + delay;
    Scenario::from_toml_str(&text, &repo().join("scenarios/delayed.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn trace(s: &Scenario) -> Vec<csv::StringRecord> {
    let out = tempfile::tempdir().unwrap();
    run::run(s, out.path()).unwrap();
    csv::Reader::from_path(out.path().join("trace.csv"))
        .unwrap()
        .records()
        .map(Result::unwrap)
        .collect()
}

fn column(header: &csv::StringRecord, name: &str) -> usize {
    header.iter().position(|c| c == name).unwrap()
}

#[test]
fn an_actuator_delay_of_n_steps_shifts_the_lateral_response_by_n_steps_bit_for_bit() {
    let plain = trace(&lane_change(""));
    let delayed = trace(&lane_change("\n[delay]\nactuator = 0.01\n"));
    let names = {
        let out = tempfile::tempdir().unwrap();
        run::run(&lane_change(""), out.path()).unwrap();
        csv::Reader::from_path(out.path().join("trace.csv"))
            .unwrap()
            .headers()
            .unwrap()
            .clone()
    };
    // The linear model's lateral states (V_y, r, ψ) do not depend on the speed it coasts down
    // at (V_0 is fixed), so a dead time of 10 steps of 1 ms moves them by exactly 10 rows, to
    // the bit, and nothing else changes them. A delay off by one step, or applied twice, fails.
    let n = 10;
    for name in [
        "vy", "yaw_rate", "yaw", "steer_1", "steer_2", "fy_1", "fy_4",
    ] {
        let c = column(&names, name);
        for k in 0..plain.len() - n {
            assert_eq!(
                plain[k][c],
                delayed[k + n][c],
                "{name} at row {k}: undelayed vs {n} rows later"
            );
        }
    }
    // The steering really moves in this manoeuvre (the comparison above is not of zeros).
    let c = column(&names, "steer_1");
    assert!(plain.iter().any(|r| r[c].parse::<f64>().unwrap() > 0.06));
    // The driver's request is recorded as asked, undelayed.
    let c = column(&names, "driver_steer");
    assert!(plain.iter().zip(&delayed).all(|(a, b)| a[c] == b[c]));
}

#[test]
fn for_the_driver_alone_a_sensor_delay_is_an_actuator_delay() {
    // The driver-only controller forwards what it reads: the request that reaches the plant is
    // n steps old either way, so the traces are the same bytes.
    let out_s = tempfile::tempdir().unwrap();
    let out_a = tempfile::tempdir().unwrap();
    run::run(&lane_change("\n[delay]\nsensor = 0.004\n"), out_s.path()).unwrap();
    run::run(&lane_change("\n[delay]\nactuator = 0.004\n"), out_a.path()).unwrap();
    let s = std::fs::read(out_s.path().join("trace.csv")).unwrap();
    let a = std::fs::read(out_a.path().join("trace.csv")).unwrap();
    assert!(
        s == a,
        "sensor and actuator delays of the driver alone differ"
    );
    let summary = std::fs::read_to_string(out_s.path().join("summary.json")).unwrap();
    assert!(summary.contains("\"sensor_delay_s\": 0.004"), "{summary}");
}

#[test]
fn a_delay_the_step_cannot_express_is_an_error_naming_the_field() {
    let file = repo().join("scenarios/delayed.toml");
    let base =
        std::fs::read_to_string(repo().join("scenarios/lane_change_3dof_20ms.toml")).unwrap();
    for (table, field, reason) in [
        (
            "sensor = 0.0015",
            "delay.sensor",
            "not a whole number of plant steps",
        ),
        ("actuator = -0.001", "delay.actuator", "from 0 to 1"),
        ("actuator = 2.0", "delay.actuator", "from 0 to 1"),
        ("sensors = 0.001", "sensors", "unknown field"),
        (
            "sensor_jitter = 0.0025",
            "delay.sensor_jitter",
            "not a whole number of plant steps",
        ),
    ] {
        let text = format!("{base}\n[delay]\n{table}\n");
        let err = Scenario::from_toml_str(&text, &file)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("delayed.toml") && err.contains(field) && err.contains(reason),
            "{table}: {err}"
        );
    }
}

#[test]
fn a_recording_of_a_scenario_changed_in_memory_is_not_replayed() {
    // with_delay changes the scenario after it was read: replaying from the file would rebuild
    // another run, so replay refuses, saying why; the file's own run replays.
    let out = tempfile::tempdir().unwrap();
    let changed = lane_change("").with_delay(0.002, 0.0).unwrap();
    run::run(&changed, out.path()).unwrap();
    let err = simulation::replay::check(&out.path().join("trace.bin"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("changed in memory") && err.contains("delay set"),
        "{err}"
    );
}
