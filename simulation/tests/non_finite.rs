//! A run that says it completed holds only finite numbers: a value that turns infinite or NaN
//! (a command, a virtual control, a reference) stops the run at that step, names the quantity,
//! keeps every row before it, and says `completed: false`. The inputs here are changed in
//! memory, past the files' own range checks, as a careless study or a bug could.

use simulation::run::{self, RunError};
use simulation::scenario::{Pedal, PedalSegment, Scenario};
use std::path::Path;

fn case(name: &str, seconds: f64) -> Scenario {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml"));
    let mut s = Scenario::from_file(&file).unwrap();
    s.steps = (seconds / s.step).round() as u64;
    s.duration = s.steps as f64 * s.step;
    s
}

/// Runs `s`, expects it to stop, and checks what it left: the message names `quantity`, the
/// summary says it did not complete, and every number in the trace is finite.
fn stops_naming(s: &Scenario, quantity: &str) {
    let out = tempfile::tempdir().unwrap();
    let err = run::run(s, out.path()).unwrap_err();
    let RunError::Step { message, rows, .. } = &err else {
        panic!("expected a stopped run, got {err}");
    };
    assert!(message.contains(&format!("`{quantity}`")), "{message}");
    assert!(message.contains("not a finite number"), "{message}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["completed"], false);
    assert!(summary["steps_completed"].as_u64().unwrap() < s.steps);
    let trace = std::fs::read_to_string(out.path().join("trace.csv")).unwrap();
    let lines: Vec<&str> = trace.lines().collect();
    assert_eq!(lines.len() as u64, rows + 1, "header and the rows said");
    for line in &lines[1..] {
        for field in line.split(',') {
            let v: f64 = field.parse().unwrap();
            assert!(v.is_finite(), "{field} in the trace");
        }
    }
}

#[test]
fn a_controller_gain_of_1e308_stops_the_run_at_the_infinite_virtual_control() {
    let mut s = case("14dof_20ms_combined_fault", 1.0);
    s.closed_loop.loaded.as_mut().unwrap().config.traction.kp = 1e308;
    // F_c = kp (F_in - F) overflows at the first control step with a traction error.
    let out = tempfile::tempdir().unwrap();
    match run::run(&s, out.path()) {
        Err(RunError::Step { message, .. }) => {
            assert!(message.contains("not a finite number"), "{message}")
        }
        other => panic!("expected a stopped run, got {other:?}"),
    }
}

#[test]
fn a_drive_torque_of_1e308_with_the_baseline_stops_naming_the_traction_force() {
    let mut s = case("3dof_20ms", 1.0)
        .with_controller(controller::ControllerKind::Baseline)
        .unwrap();
    s.profiles.pedal = Pedal::new(vec![PedalSegment {
        start: 0.0,
        end: f64::INFINITY,
        brake_torque: 0.0,
        drive_torque: 1e308,
    }]);
    stops_naming(&s, "v_traction_force");
}

#[test]
fn a_run_whose_outputs_would_not_fit_on_the_disk_is_refused_before_it_starts() {
    let out = tempfile::tempdir().unwrap();
    let free = simulation::record::free_bytes(out.path()).expect("statvfs answers");
    // Enough steps for twice the free space, whatever the disk: refused up front (a run of
    // this length would otherwise take hours; the refusal takes no step).
    let mut s = case("lane_change_3dof_20ms", 1.0);
    s.record_every = 1;
    s.steps = (2 * free) / 3000 + 1000;
    let err = run::run(&s, out.path()).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("the run's outputs need up to") && text.contains("MB free"),
        "{text}"
    );
    assert!(!out.path().join("summary.json").exists());
}
