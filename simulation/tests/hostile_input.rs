//! Hostile input files (issue 12): errors name the right field, every file is read with a size
//! limit, and mutated copies of the shipped scenarios, vehicles and controllers either are
//! refused or run to finite numbers, without a panic.

use files::{ErrorKind, FieldError, FileError};
use proptest::prelude::*;
use simulation::scenario::{Scenario, ScenarioError};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

const BASE: &str = r#"
name = "t"
model = "three_dof"
vehicle = "../vehicles/thesis.toml"
initial_speed = 20.0
duration = 1.0
step = 0.001
"#;

/// `BASE` with `from` replaced by `to` and `extra` appended, loaded as if from `scenarios/`.
fn load(from: &str, to: &str, extra: &str) -> Result<Scenario, ScenarioError> {
    assert!(from.is_empty() || BASE.contains(from), "{from}");
    let text = format!("{}{extra}", BASE.replace(from, to));
    Scenario::from_toml_str(&text, &repo().join("scenarios/t.toml"))
}

fn invalid_field(from: &str, to: &str, extra: &str) -> String {
    match load(from, to, extra) {
        Err(FileError {
            kind: ErrorKind::Invalid(FieldError { field, .. }),
            ..
        }) => field,
        other => panic!("{from} -> {to} with {extra:?}: expected an invalid field, got {other:?}"),
    }
}

const EVENT: &str = "[[event]]\ntime = 0.5\nkind = \"grip\"\nwheels = [1]\nlongitudinal = 0.0\n";
const DELAY: &str = "[delay]\nsensor = 0.002\n";

/// Issue 12: `duration = nan` was reported as `event[0].time` (the events were checked against
/// the duration before the duration itself).
#[test]
fn a_bad_duration_or_step_is_named_before_what_depends_on_it() {
    for bad in ["nan", "inf", "-1.0", "0.0"] {
        let to = format!("duration = {bad}");
        assert_eq!(invalid_field("duration = 1.0", &to, EVENT), "duration");
        assert_eq!(invalid_field("duration = 1.0", &to, DELAY), "duration");
    }
    for bad in ["nan", "inf", "-0.001", "0.5"] {
        let to = format!("step = {bad}");
        assert_eq!(invalid_field("step = 0.001", &to, DELAY), "step");
        assert_eq!(invalid_field("step = 0.001", &to, EVENT), "step");
    }
    // With a valid duration, the event's own time is still the event's.
    assert_eq!(
        invalid_field("", "", &EVENT.replace("time = 0.5", "time = 2.0")),
        "event[0].time"
    );
}

#[test]
fn the_scenario_s_numbers_have_ranges() {
    for (from, to, field) in [
        (
            "initial_speed = 20.0",
            "initial_speed = 1e308",
            "initial_speed",
        ),
        (
            "initial_speed = 20.0",
            "initial_speed = -101.0",
            "initial_speed",
        ),
        ("step = 0.001", "step = 1e308", "step"),
        ("step = 0.001", "step = 5e-324", "step"),
        ("duration = 1.0", "duration = 5e-324", "duration"),
    ] {
        assert_eq!(invalid_field(from, to, ""), field, "{to}");
    }
    assert_eq!(invalid_field("", "", "sub_steps = 1001\n"), "sub_steps");
    assert!(load("", "", "sub_steps = 1000\n").is_ok());
    assert_eq!(
        invalid_field(
            "three_dof",
            "linear_three_dof",
            "linearization_speed = 1e308\n"
        ),
        "linearization_speed"
    );
    assert_eq!(
        invalid_field("", "", "[[pedal]]\nstart = 0.0\ndrive_torque = 1e308\n"),
        "pedal[0].drive_torque"
    );
    assert_eq!(
        invalid_field(
            "",
            "",
            "[obstacle]\nx_min = 80.0\nx_max = 1e308\ny_min = -1.0\ny_max = 1.0\n"
        ),
        "obstacle.x_max"
    );
    let msg = load("initial_speed = 20.0", "initial_speed = 1e308", "")
        .unwrap_err()
        .to_string();
    assert!(
        msg.ends_with("field `initial_speed`: must be from -100 to 100 m/s, got 1e308"),
        "{msg}"
    );
}

/// A scenario in a temporary directory beside a copy of `vehicle_text` as `car.toml`.
fn with_vehicle(
    vehicle_text: &str,
    extra: &str,
) -> (tempfile::TempDir, Result<Scenario, ScenarioError>) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("car.toml"), vehicle_text).unwrap();
    let text = format!(
        "{}{extra}",
        BASE.replace("../vehicles/thesis.toml", "car.toml")
    );
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    let result = Scenario::from_file(&path);
    (dir, result)
}

fn thesis_vehicle() -> String {
    std::fs::read_to_string(repo().join("vehicles/thesis.toml")).unwrap()
}

/// Issue 12: `[tire.linear] friction = 1e308` with a grip event of `longitudinal = 0.0` made the
/// 3-DOF model panic (a clamp with NaN bounds, inf × 0); `gravity = 1e308` was blamed on
/// `tire.longitudinal.b1`.
#[test]
fn impossible_vehicles_are_refused_by_their_own_field() {
    for (from, to, field) in [
        (
            "friction = 0.95",
            "friction = 1e308",
            "tire.linear.friction",
        ),
        ("gravity = 9.81", "gravity = 1e308", "environment.gravity"),
        (
            "wheel_radius = 0.33",
            "wheel_radius = 5e-324",
            "geometry.wheel_radius",
        ),
        (
            "drag_coefficient = 0.3",
            "drag_coefficient = 1e308",
            "aero.drag_coefficient",
        ),
        ("pitch = 1000.0", "pitch = 5e-324", "inertia.pitch"),
    ] {
        let vehicle = thesis_vehicle();
        assert!(vehicle.contains(from), "{from}");
        let (_dir, result) = with_vehicle(&vehicle.replacen(from, to, 1), EVENT);
        match result {
            Err(FileError {
                kind:
                    ErrorKind::Named {
                        field: named,
                        source,
                    },
                ..
            }) if named == "vehicle" => match source.kind {
                ErrorKind::Invalid(FieldError { field: got, .. }) => assert_eq!(got, field, "{to}"),
                other => panic!("{to}: {other:?}"),
            },
            other => panic!("{to}: {other:?}"),
        }
    }
}

/// Issue 12: `vehicle = "/dev/zero"` read until the memory ran out.
#[test]
fn every_input_file_is_read_with_a_size_limit() {
    let scenario = repo().join("scenarios/t.toml");
    let text = BASE.replace("../vehicles/thesis.toml", "/dev/zero");
    let err = Scenario::from_toml_str(&text, &scenario).unwrap_err();
    assert!(
        matches!(&err.kind, ErrorKind::Named { field, source }
            if field == "vehicle" && matches!(source.kind, ErrorKind::Io(_))),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("field `vehicle`") && msg.contains("/dev/zero") && msg.contains("1 MiB"),
        "{msg}"
    );

    let text = format!("{BASE}controller_file = \"/dev/zero\"\n");
    let msg = Scenario::from_toml_str(&text, &scenario)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("field `controller_file`")
            && msg.contains("/dev/zero")
            && msg.contains("1 MiB"),
        "{msg}"
    );

    let msg = Scenario::from_file("/dev/zero").unwrap_err().to_string();
    assert!(
        msg.starts_with("/dev/zero: cannot read the scenario file: ") && msg.contains("1 MiB"),
        "{msg}"
    );

    // A file just over the limit, of valid TOML (a comment), is refused too.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.toml");
    let limit = plant::params::MAX_INPUT_FILE_BYTES as usize;
    let mut big = BASE.to_string();
    big.push('#');
    big.push_str(&" ".repeat(limit + 1 - big.len()));
    std::fs::write(&path, &big).unwrap();
    let msg = Scenario::from_file(&path).unwrap_err().to_string();
    assert!(msg.contains("1 MiB"), "{msg}");
}

// --- The property test: mutated shipped inputs load or fail cleanly, and run finite. ---

/// Values a number is replaced with: the extremes of f64 (TOML's `nan` and `inf` included),
/// zeros, and a few ordinary but out-of-place magnitudes.
const EXTREMES: [&str; 13] = [
    "0", "-0.0", "1e308", "-1e308", "5e-324", "-5e-324", "nan", "inf", "-inf", "1e-9", "1e9", "-1",
    "1e3",
];

/// Factors a number is scaled by.
const SCALES: [f64; 7] = [0.01, 0.1, 0.5, 2.0, 10.0, 100.0, -1.0];

const SCENARIOS: [&str; 11] = [
    "14dof_13ms.toml",
    "14dof_20ms.toml",
    "14dof_20ms_combined_fault.toml",
    "14dof_20ms_right_grip_loss.toml",
    "3dof_16ms.toml",
    "3dof_20ms.toml",
    "3dof_20ms_rear_right_traction_loss.toml",
    "3dof_20ms_right_grip_loss.toml",
    "lane_change_14dof_15ms.toml",
    "lane_change_3dof_20ms.toml",
    "lane_change_linear14_22ms.toml",
];

/// The byte ranges of the numbers in the values of a TOML text (outside strings and comments).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let here = offset;
        offset += line.len();
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') || trimmed.starts_with('#') {
            continue;
        }
        let Some(eq) = line.find('=') else {
            continue;
        };
        let bytes = line.as_bytes();
        let mut i = eq + 1;
        let mut in_string = false;
        while i < bytes.len() {
            let c = bytes[i];
            if c == b'"' {
                in_string = !in_string;
            } else if !in_string && c == b'#' {
                break;
            } else if !in_string
                && (c.is_ascii_digit()
                    || ((c == b'-' || c == b'+')
                        && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)))
            {
                let start = i;
                while i < bytes.len()
                    && (bytes[i].is_ascii_alphanumeric() || b"._+-".contains(&bytes[i]))
                {
                    i += 1;
                }
                spans.push((here + start, here + i));
                continue;
            }
            i += 1;
        }
    }
    spans
}

/// The keys of a TOML text's `key = value` lines: (line index, key).
fn key_lines(text: &str) -> Vec<(usize, String)> {
    text.lines()
        .enumerate()
        .filter_map(|(n, line)| {
            let t = line.trim_start();
            if t.starts_with('[') || t.starts_with('#') {
                return None;
            }
            let (key, _) = t.split_once('=')?;
            Some((n, key.trim().to_string()))
        })
        .collect()
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the n-th number with an extreme.
    Number(usize, usize),
    /// Scale the n-th number by a factor: plausible but unusual inputs, which load more often
    /// and so stress the models and controllers rather than the checks.
    Scale(usize, usize),
    /// Delete the n-th line.
    DeleteLine(usize),
    /// Rename the n-th key: to another key of the file, or to a misspelling.
    Key(usize, usize),
}

fn mutate(text: &str, m: &Mutation) -> String {
    match *m {
        Mutation::Number(n, v) => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[n % spans.len()];
            format!(
                "{}{}{}",
                &text[..a],
                EXTREMES[v % EXTREMES.len()],
                &text[b..]
            )
        }
        Mutation::Scale(n, f) => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[n % spans.len()];
            let Ok(v) = text[a..b].replace('_', "").parse::<f64>() else {
                return text.to_string();
            };
            let scaled = v * SCALES[f % SCALES.len()];
            // An integer stays an integer (TOML's integers are counts here: wheels, sub-steps).
            let written = if text[a..b].contains(['.', 'e', 'E']) {
                format!("{scaled:e}")
            } else {
                format!("{}", scaled.round() as i64)
            };
            format!("{}{written}{}", &text[..a], &text[b..])
        }
        Mutation::DeleteLine(n) => {
            let lines: Vec<&str> = text.lines().collect();
            let gone = n % lines.len().max(1);
            lines
                .iter()
                .enumerate()
                .filter(|&(i, _)| i != gone)
                .map(|(_, l)| format!("{l}\n"))
                .collect()
        }
        Mutation::Key(n, k) => {
            let keys = key_lines(text);
            if keys.is_empty() {
                return text.to_string();
            }
            let (line, key) = &keys[n % keys.len()];
            let new = if k % 4 == 0 {
                format!("{key}x")
            } else {
                keys[k % keys.len()].1.clone()
            };
            text.lines()
                .enumerate()
                .map(|(i, l)| {
                    if i == *line {
                        format!("{}\n", l.replacen(key.as_str(), &new, 1))
                    } else {
                        format!("{l}\n")
                    }
                })
                .collect()
        }
    }
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), any::<usize>()).prop_map(|(n, v)| Mutation::Number(n, v)),
        3 => (any::<usize>(), any::<usize>()).prop_map(|(n, f)| Mutation::Scale(n, f)),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(n, k)| Mutation::Key(n, k)),
    ]
}

/// The files a scenario reads, relative to the repository: itself, its vehicle, its controller
/// file and that file's vehicle.
fn closure(scenario: &str) -> Vec<String> {
    let rel = |dir: &str, p: &str| {
        Path::new(dir)
            .join(p)
            .components()
            .fold(PathBuf::new(), |mut acc, c| {
                match c {
                    std::path::Component::ParentDir => {
                        acc.pop();
                    }
                    c => acc.push(c),
                }
                acc
            })
            .display()
            .to_string()
    };
    let mut files = vec![format!("scenarios/{scenario}")];
    let text = std::fs::read_to_string(repo().join(&files[0])).unwrap();
    let value: toml::Table = text.parse().unwrap();
    files.push(rel("scenarios", value["vehicle"].as_str().unwrap()));
    if let Some(c) = value.get("controller_file").and_then(|v| v.as_str()) {
        let controller = rel("scenarios", c);
        let text = std::fs::read_to_string(repo().join(&controller)).unwrap();
        let value: toml::Table = text.parse().unwrap();
        let vehicle = rel("controllers", value["vehicle"].as_str().unwrap());
        files.push(controller);
        if !files.contains(&vehicle) {
            files.push(vehicle);
        }
    }
    files
}

/// The longest simulated time and the most steps a mutated case runs.
const SHORT_RUN_S: f64 = 0.2;
const MOST_STEPS: u64 = 1000;

/// Shortens a scenario to a short run: the first `SHORT_RUN_S` seconds, or, with `compress`,
/// its whole timeline (steering, pedals, events) squeezed into them, so that the faults and the
/// manoeuvre happen too.
fn shorten(s: &mut Scenario, compress: bool) {
    use simulation::scenario::{Pedal, PedalSegment, Steering};
    let steps = ((SHORT_RUN_S / s.step).round() as u64).clamp(1, MOST_STEPS);
    let steps = steps.min(s.steps);
    let f = (steps as f64 * s.step) / s.duration;
    if compress && f < 1.0 {
        s.profiles.steering = match s.profiles.steering {
            Steering::None => Steering::None,
            Steering::Sine {
                amplitude,
                start,
                period,
            } => Steering::Sine {
                amplitude,
                start: start * f,
                period: period * f,
            },
            Steering::Step {
                amplitude,
                start,
                ramp,
            } => Steering::Step {
                amplitude,
                start: start * f,
                ramp: ramp * f,
            },
            Steering::SineWithDwell {
                amplitude,
                start,
                frequency,
                dwell,
            } => Steering::SineWithDwell {
                amplitude,
                start: start * f,
                frequency: frequency / f,
                dwell: dwell * f,
            },
        };
        let segments: Vec<PedalSegment> = s
            .profiles
            .pedal
            .segments()
            .iter()
            .map(|p| PedalSegment {
                start: p.start * f,
                end: p.end * f,
                ..*p
            })
            .collect();
        s.profiles.pedal = Pedal::new(segments);
        for e in &mut s.closed_loop.events {
            e.time *= f;
        }
    }
    s.steps = steps;
    s.duration = steps as f64 * s.step;
    s.modified = Some("shortened by the hostile-input test".into());
}

/// The summary's numbers are finite: serialized, a non-finite number is `null`, which only the
/// optional fields may be.
fn assert_finite_summary(summary: &simulation::record::summary::Summary) {
    let value = serde_json::to_value(summary).unwrap();
    for (key, v) in value.as_object().unwrap() {
        let optional = matches!(
            key.as_str(),
            "error" | "controller_file" | "obstacle_cleared"
        );
        assert!(!v.is_null() || optional, "summary `{key}` is not finite");
    }
}

fn check_case(scenario: &str, target: usize, mutations: &[Mutation], compress: bool) {
    let files = closure(scenario);
    let target = &files[target % files.len()];
    let dir = tempfile::tempdir().unwrap();
    for sub in ["scenarios", "vehicles", "controllers"] {
        std::fs::create_dir(dir.path().join(sub)).unwrap();
    }
    for f in &files {
        let mut text = std::fs::read_to_string(repo().join(f)).unwrap();
        if f == target {
            for m in mutations {
                text = mutate(&text, m);
            }
        }
        std::fs::write(dir.path().join(f), text).unwrap();
    }
    let path = dir.path().join(&files[0]);
    let mut s = match Scenario::from_file(&path) {
        Ok(s) => s,
        Err(e) => {
            // Refused: the message names a file.
            let msg = e.to_string();
            assert!(msg.contains(".toml"), "{msg}");
            return;
        }
    };
    shorten(&mut s, compress);
    let out = dir.path().join("out");
    match simulation::run::run(&s, &out) {
        Ok(report) => assert_finite_summary(&report.summary),
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.is_empty());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        ..ProptestConfig::default()
    })]

    /// Mutated copies of the shipped inputs (a number replaced by an extreme or scaled, a line
    /// deleted, a key renamed; one to three times in one of the files a scenario reads) either
    /// are refused with an error or run a short simulation whose summary is finite; never a
    /// panic.
    #[test]
    fn mutated_shipped_inputs_are_refused_or_run_finite(
        scenario in 0..SCENARIOS.len(),
        target in 0..4usize,
        mutations in prop::collection::vec(mutation(), 1..=3),
        compress in any::<bool>(),
    ) {
        check_case(SCENARIOS[scenario], target, &mutations, compress);
    }
}

/// The shipped inputs themselves, unmutated, shortened both ways: the baseline of the property
/// test (and a check that `shorten` gives runnable scenarios).
#[test]
fn the_shipped_scenarios_run_shortened() {
    for scenario in SCENARIOS {
        for compress in [false, true] {
            let mut s = Scenario::from_file(repo().join("scenarios").join(scenario)).unwrap();
            shorten(&mut s, compress);
            let dir = tempfile::tempdir().unwrap();
            let report = simulation::run::run(&s, dir.path()).unwrap();
            assert!(report.summary.completed, "{scenario}");
            assert_finite_summary(&report.summary);
        }
    }
}
