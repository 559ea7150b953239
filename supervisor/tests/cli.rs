//! The `supervisor` binary as a user runs it: tire curves against SPEC section 4's numbers,
//! scenario runs and their outputs, determinism, and errors that name the file and the field.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn supervisor(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args(args)
        .output()
        .expect("the supervisor binary starts")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("stdout is UTF-8")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("stderr is UTF-8")
}

/// Asserts that the command failed cleanly: non-zero exit, a message, no panic.
fn assert_clean_failure(o: &Output) -> String {
    let err = stderr(o);
    assert!(
        !o.status.success(),
        "expected a failure, got success; stderr: {err}"
    );
    assert!(!err.contains("panicked"), "the binary panicked: {err}");
    assert!(!err.trim().is_empty(), "no error message");
    err
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn vehicle_path() -> String {
    repo().join("vehicles/thesis.toml").display().to_string()
}

/// Parses `slip,force` CSV and returns the point of the largest force.
fn peak(csv: &str) -> (f64, f64) {
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("slip,force"));
    lines
        .map(|l| {
            let (s, f) = l.split_once(',').expect("two columns");
            (s.parse::<f64>().unwrap(), f.parse::<f64>().unwrap())
        })
        .fold(
            (f64::NAN, f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { b } else { a },
        )
}

#[test]
fn tire_default_range_has_header_and_101_points() {
    let o = supervisor(&["tire", "--kind", "longitudinal", "--fz", "3800"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "slip,force");
    assert_eq!(lines.len(), 1 + 101);
    assert!(lines[1].starts_with("-0.5,-"), "{}", lines[1]);
    assert!(lines[101].starts_with("0.5,"), "{}", lines[101]);
    let lateral = supervisor(&["tire", "--kind", "lateral", "--fz", "3160"]);
    assert!(lateral.status.success());
    assert_eq!(stdout(&lateral).lines().count(), 1 + 201);
}

#[test]
fn tire_longitudinal_peak_matches_spec() {
    // SPEC section 4: at Fz = 3800 N the peak is 4285.6 N at 10 % slip.
    let o = supervisor(&[
        "tire",
        "--kind",
        "longitudinal",
        "--fz",
        "3800",
        "--from",
        "0",
        "--to",
        "0.3",
        "--step",
        "0.0005",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (slip, force) = peak(&stdout(&o));
    assert!((force - 4285.6).abs() < 1.0, "peak {force} N");
    assert!((slip - 0.10).abs() < 0.01, "at slip {slip}");
}

#[test]
fn tire_lateral_peak_matches_spec() {
    // SPEC section 4: at Fz = 3160 N the peak is 3314.5 N at 0.187 rad.
    let o = supervisor(&[
        "tire",
        "--kind",
        "lateral",
        "--fz",
        "3160",
        "--from",
        "-0.5",
        "--to",
        "0.5",
        "--step",
        "0.0005",
        "--vehicle",
        &vehicle_path(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (alpha, force) = peak(&stdout(&o));
    assert!((force - 3314.5).abs() < 1.0, "peak {force} N");
    assert!((alpha - 0.187).abs() < 0.005, "at {alpha} rad");
}

#[test]
fn tire_curve_is_odd_and_points_are_exact() {
    let o = supervisor(&[
        "tire", "--kind", "lateral", "--fz", "3000", "--step", "0.25",
    ]);
    let text = stdout(&o);
    let rows: Vec<(&str, f64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let (s, f) = l.split_once(',').unwrap();
            (s, f.parse().unwrap())
        })
        .collect();
    let slips: Vec<&str> = rows.iter().map(|r| r.0).collect();
    assert_eq!(slips, ["-0.5", "-0.25", "0.0", "0.25", "0.5"]);
    assert_eq!(rows[0].1, -rows[4].1);
}

#[test]
fn bad_tire_arguments_fail_clearly() {
    let cases: [(&[&str], &str); 6] = [
        (&["--fz", "3000", "--step", "0"], "--step"),
        (&["--fz", "3000", "--step", "-0.1"], "--step"),
        (&["--fz", "3000", "--from", "0.4", "--to", "-0.4"], "--from"),
        (&["--fz", "-5"], "--fz"),
        (&["--fz", "0"], "--fz"),
        (&["--fz", "3000", "--step", "1e-9"], "points"),
    ];
    for (args, expected) in cases {
        let mut all = vec!["tire", "--kind", "lateral"];
        all.extend_from_slice(args);
        let o = supervisor(&all);
        let err = assert_clean_failure(&o);
        assert!(err.contains(expected), "{all:?}: {err}");
        assert!(stdout(&o).is_empty(), "{all:?} printed a curve");
    }
    let err = assert_clean_failure(&supervisor(&["tire", "--kind", "vertical", "--fz", "1"]));
    assert!(err.contains("vertical"), "{err}");
    let err = assert_clean_failure(&supervisor(&[
        "tire",
        "--kind",
        "lateral",
        "--fz",
        "1",
        "--vehicle",
        "/nonexistent/v.toml",
    ]));
    assert!(err.contains("/nonexistent/v.toml"), "{err}");
}

/// The 14-DOF lane change, cut to `duration` seconds, with the vehicle path made absolute.
fn short_scenario(dir: &Path, duration: f64) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/lane_change_14dof_15ms.toml"))
        .expect("the example scenario exists");
    let text = text
        .replace("duration = 10.0", &format!("duration = {duration:?}"))
        .replace(
            "\"../vehicles/thesis.toml\"",
            &format!("{:?}", vehicle_path()),
        );
    assert!(text.contains(&format!("duration = {duration:?}")));
    let path = dir.join("short.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run_to(scenario: &Path, out: &Path) -> Output {
    supervisor(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn a_short_run_writes_trace_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path(), 2.0);
    let out = dir.path().join("out/nested");
    let o = run_to(&scenario, &out);
    assert!(o.status.success(), "{}", stderr(&o));

    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut required: Vec<String> = [
        "t",
        "x",
        "y",
        "yaw",
        "vx",
        "vy",
        "yaw_rate",
        "side_slip",
        "ax",
        "ay",
    ]
    .iter()
    .chain(&["roll", "pitch", "heave", "roll_rate", "pitch_rate"])
    .map(|s| s.to_string())
    .collect();
    for group in [
        "steer",
        "torque",
        "fz",
        "brake",
        "fx",
        "fy",
        "slip_ratio",
        "slip_angle",
        "omega",
        "suspension_force",
    ] {
        required.extend((1..=4).map(|i| format!("{group}_{i}")));
    }
    for c in &required {
        assert!(
            header.contains(&c.as_str()),
            "column {c} missing from {header:?}"
        );
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4001, "the initial state and 4000 steps");
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let last: Vec<&str> = rows[4000].split(',').collect();
    assert_eq!(last.len(), header.len());
    assert_eq!(last[col("t")].parse::<f64>().unwrap(), 2.0);
    // Steering left (the sine's first half) turns left.
    let mid: Vec<&str> = rows[3500].split(',').collect(); // t = 1.75 s, the sine's crest
    assert!(mid[col("steer_1")].parse::<f64>().unwrap() > 0.06);
    assert!(mid[col("yaw_rate")].parse::<f64>().unwrap() > 0.0);
    assert_eq!(mid[col("steer_3")], "0.0");

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], true);
    assert_eq!(summary["error"], serde_json::Value::Null);
    assert_eq!(summary["model"], "fourteen_dof");
    assert_eq!(summary["vehicle"], "thesis");
    assert_eq!(summary["steps"], 4000);
    assert_eq!(summary["final_time"], 2.0);
    for key in [
        "final_speed",
        "final_x",
        "final_y",
        "max_abs_side_slip_deg",
        "max_abs_yaw_rate",
        "max_abs_lateral_acceleration",
        "max_abs_roll_deg",
        "max_abs_pitch_deg",
        "min_tire_load",
    ] {
        assert!(
            summary[key].is_number(),
            "summary key {key}: {}",
            summary[key]
        );
    }
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("timing.json")).unwrap()).unwrap();
    assert!(timing["steps_per_second"].is_number());
}

#[test]
fn runs_are_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path(), 1.5);
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    assert!(run_to(&scenario, &a).status.success());
    assert!(run_to(&scenario, &b).status.success());
    for file in ["trace.csv", "summary.json"] {
        let (x, y) = (
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
        );
        assert!(!x.is_empty());
        assert!(
            x == y,
            "{file} differs between two runs of the same scenario"
        );
    }
}

/// Writes `text` as a scenario file in `dir`, runs it, and returns its path and the stderr.
fn failing_run(dir: &Path, text: &str) -> (String, String) {
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let o = run_to(&path, &dir.join("out"));
    (path.display().to_string(), assert_clean_failure(&o))
}

fn minimal(vehicle: &str) -> String {
    format!(
        "name = \"bad\"\nmodel = \"three_dof\"\nvehicle = {vehicle:?}\ninitial_speed = 10.0\n\
         duration = 0.1\nstep = 0.001\n"
    )
}

#[test]
fn an_unknown_key_is_an_error_naming_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{}[steering]\nkind = \"sine\"\namplitude_deg = 2.0\nstart = 0.0\nperiod = 1.0\n\
         frequency = 2.0\n",
        minimal(&vehicle_path())
    );
    let (file, err) = failing_run(dir.path(), &text);
    assert!(err.contains(&file), "{err}");
    assert!(err.contains("frequency"), "{err}");
    let (file, err) = failing_run(
        dir.path(),
        &format!("{}controller = \"adaptive\"\n", minimal(&vehicle_path())),
    );
    assert!(err.contains(&file) && err.contains("controller"), "{err}");
}

#[test]
fn a_negative_duration_is_an_error_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = minimal(&vehicle_path()).replace("duration = 0.1", "duration = -1.0");
    let (file, err) = failing_run(dir.path(), &text);
    assert!(
        err.contains(&format!(
            "{file}: field `duration`: must be positive, got -1"
        )),
        "{err}"
    );
    assert!(
        !dir.path().join("out").exists(),
        "a rejected scenario writes nothing"
    );
}

#[test]
fn a_missing_vehicle_file_is_an_error_naming_both_files() {
    let dir = tempfile::tempdir().unwrap();
    let (file, err) = failing_run(dir.path(), &minimal("../vehicles/no_such_car.toml"));
    assert!(err.contains(&file), "{err}");
    assert!(err.contains("field `vehicle`"), "{err}");
    assert!(err.contains("no_such_car.toml"), "{err}");
}

#[test]
fn a_bad_vehicle_file_is_reported_with_its_own_field() {
    let dir = tempfile::tempdir().unwrap();
    let vehicle = std::fs::read_to_string(vehicle_path()).unwrap();
    let car = dir.path().join("car.toml");
    std::fs::write(&car, vehicle.replace("sprung = 1300.0", "sprung = -1300.0")).unwrap();
    let (file, err) = failing_run(dir.path(), &minimal("car.toml"));
    assert!(err.contains("car.toml: field `mass.sprung`"), "{err}");
    assert!(err.contains(&file), "{err}");
}

#[test]
fn a_plant_build_error_names_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let text = minimal(&vehicle_path())
        .replace("step = 0.001", "step = 0.5")
        .replace("duration = 0.1", "duration = 1.0");
    let (file, err) = failing_run(dir.path(), &text);
    assert!(err.contains(&file) && err.contains("`step`"), "{err}");
}

#[test]
fn a_failed_step_keeps_what_was_recorded() {
    // An oversteering car (rear cornering coefficient cut to a third) in the linear 3-DOF
    // model at 30 m/s, far above its critical speed of about 12 m/s: the lateral mode is
    // unstable, V_y grows exponentially and leaves the model's range, where the plant stops.
    let dir = tempfile::tempdir().unwrap();
    let vehicle = std::fs::read_to_string(vehicle_path())
        .unwrap()
        .replace("rear_cornering = 12.603", "rear_cornering = 4.0");
    let vehicle_file = dir.path().join("oversteer.toml");
    std::fs::write(&vehicle_file, vehicle).unwrap();
    let text = format!(
        "name = \"diverges\"\nmodel = \"linear_three_dof\"\nvehicle = {:?}\n\
         initial_speed = 30.0\nduration = 60.0\nstep = 0.001\nrecord_every = 7\n\
         [steering]\nkind = \"step\"\namplitude_deg = 0.5\nstart = 0.0\n",
        vehicle_file
    );
    let path = dir.path().join("diverges.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("out");
    let o = run_to(&path, &out);
    let err = assert_clean_failure(&o);
    assert!(
        err.contains("left the model's range") && err.contains("step "),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], false);
    assert!(
        summary["error"].as_str().unwrap().contains("step "),
        "{}",
        summary["error"]
    );
    let done = summary["steps_completed"].as_u64().unwrap();
    assert!(done > 0 && done < 60_000, "{done}");
    // Every 7th step, the initial state, and the last good state.
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let rows = trace.lines().count() as u64 - 1;
    let expected = 1 + done / 7 + u64::from(!done.is_multiple_of(7));
    assert_eq!(rows, expected);
    assert_eq!(summary["trace_rows"].as_u64(), Some(rows));
    let last = trace.lines().last().unwrap();
    let t: f64 = last.split(',').next().unwrap().parse().unwrap();
    assert_eq!(t, summary["final_time"].as_f64().unwrap());
}

/// A closed-loop scenario in the temp dir, using the bundled controller and vehicle files.
fn closed_loop_text(extra: &str) -> String {
    let repo = repo();
    format!(
        "name = \"cl\"\nmodel = \"three_dof\"\nvehicle = {:?}\ncontroller = \"adaptive\"\n\
         controller_file = {:?}\ninitial_speed = 15.0\nduration = 0.1\nstep = 0.0005\n{extra}",
        repo.join("vehicles/c2_three_dof.toml")
            .display()
            .to_string(),
        repo.join("controllers/three_dof.toml")
            .display()
            .to_string(),
    )
}

#[test]
fn closed_loop_scenario_errors_name_the_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            closed_loop_text("").replace("\"adaptive\"", "\"adaptiv\""),
            "`controller`",
        ),
        (
            closed_loop_text("").replace("controller_file", "#controller_file"),
            "`controller_file`",
        ),
        (
            closed_loop_text(
                "[[event]]\ntime = 0.05\nkind = \"grip\"\nwheels = [5]\nlateral = 0.5\n",
            ),
            "`event[0].wheels`",
        ),
        (
            closed_loop_text(
                "[[event]]\ntime = 0.05\nkind = \"grpi\"\nwheels = [1]\nlateral = 0.5\n",
            ),
            "`event[0].kind`",
        ),
        (
            closed_loop_text(
                "[[event]]\ntime = 0.05\nkind = \"effectiveness\"\nactuator = \"torque\"\nwheels = [4]\nfactor = 1.5\n",
            ),
            "`event[0].factor`",
        ),
        (
            closed_loop_text("[obstacle]\nx_min = 10.0\nx_max = 5.0\ny_min = -1.0\ny_max = 1.0\n"),
            "`obstacle.x_max`",
        ),
        (
            closed_loop_text("").replace("step = 0.0005", "step = 0.0004"),
            "`controller_file`",
        ),
    ];
    for (text, field) in cases {
        let (file, err) = failing_run(dir.path(), &text);
        assert!(err.contains(&file) && err.contains(field), "{field}: {err}");
    }
}

#[test]
fn the_controller_option_overrides_the_scenario_and_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cl.toml");
    std::fs::write(&path, closed_loop_text("")).unwrap();
    let out = dir.path().join("out");
    let o = supervisor(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--controller",
        "baseline",
        "--in-process",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["controller"], "baseline");
    let o = supervisor(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--controller",
        "pid",
    ]);
    let err = assert_clean_failure(&o);
    assert!(
        err.contains("invalid value 'pid' for '--controller <CONTROLLER>'"),
        "{err}"
    );
}

#[test]
fn plot_draws_the_figures_of_runs_and_refuses_a_missing_trace() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path(), 1.0);
    let out = dir.path().join("run");
    let o = run_to(&scenario, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let figures = dir.path().join("figures");
    let o = supervisor(&[
        "plot",
        out.to_str().unwrap(),
        "--out",
        figures.to_str().unwrap(),
        "--scenario",
        scenario.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // An open-loop 14-DOF lane change rolls and pitches but has no θ and no active suspension.
    let listed: Vec<String> = stdout(&o).lines().map(str::to_string).collect();
    let names: Vec<&str> = listed
        .iter()
        .map(|l| l.rsplit('/').next().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "yaw_rate.svg",
            "path.svg",
            "side_slip.svg",
            "steering.svg",
            "torque.svg",
            "roll_pitch.svg"
        ]
    );
    let svg = std::fs::read_to_string(figures.join("yaw_rate.svg")).unwrap();
    // The title is the scenario's name from summary.json, the legend the controller's.
    assert!(svg.contains("lane_change_14dof_15ms"), "title");
    assert!(svg.contains(">\nnone\n</text>"), "legend");

    let o = supervisor(&[
        "plot",
        dir.path().join("nowhere").to_str().unwrap(),
        "--out",
        figures.to_str().unwrap(),
    ]);
    let err = assert_clean_failure(&o);
    assert!(
        err.contains("nowhere") && err.contains("trace.csv"),
        "{err}"
    );
}

#[test]
fn sensitivity_runs_each_study_and_refuses_bad_settings() {
    let dir = tempfile::tempdir().unwrap();
    let case = repo().join("scenarios/3dof_16ms.toml");
    let out = dir.path().join("sens");
    let o = supervisor(&[
        "sensitivity",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--mass-factors",
        "1.1",
        "--samples",
        "1",
        "--delays",
        "0.002",
        "--controllers",
        "adaptive",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = stdout(&o);
    let studies: Vec<&str> = table
        .lines()
        .skip(2)
        .map(|l| l.split(" | ").nth(2).unwrap())
        .collect();
    assert_eq!(
        studies,
        [
            "nominal",
            "mass_x1.1",
            "noise_10pct_1",
            "sensor_2ms",
            "sensor_2ms_aware",
            "actuator_2ms",
            "actuator_2ms_aware"
        ]
    );
    assert!(
        out.join("3dof_16ms/adaptive/sensor_2ms/summary.json")
            .exists()
    );
    // The same table as CSV, a row per run, for MATLAB or pandas.
    let csv_text = std::fs::read_to_string(out.join("sensitivity.csv")).unwrap();
    let mut lines = csv_text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "scenario,controller,study,spun,max_side_slip_deg,yaw_rate_rms_error,\
         max_lateral_deviation_m,final_speed"
    );
    assert_eq!(lines.count(), studies.len());
    // A batch keeps no binary traces (18 MB a 10 s case; a study's could not be replayed from
    // its file anyway).
    assert!(!out.join("3dof_16ms/adaptive/sensor_2ms/trace.bin").exists());

    for (args, says) in [
        (vec!["--noise", "1.5"], "noise must be from 0 to 0.9"),
        (
            vec!["--mass-factors", "0"],
            "mass factor must be a positive",
        ),
        (vec!["--delays", "0.0003"], "delay.sensor"),
        (
            vec!["--controllers", "pid"],
            "invalid value 'pid' for '--controllers <CONTROLLERS>'",
        ),
    ] {
        let mut all = vec![
            "sensitivity",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--samples",
            "0",
        ];
        all.extend(args);
        let err = assert_clean_failure(&supervisor(&all));
        assert!(err.contains(says), "{err}");
    }
}

#[test]
fn compare_runs_every_controller_and_writes_table_csv_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let case = repo().join("scenarios/3dof_16ms.toml");
    let out = dir.path().join("cmp");
    let o = supervisor(&[
        "compare",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = stdout(&o);
    let controllers: Vec<&str> = table
        .lines()
        .skip(2)
        .map(|l| l.split(" | ").nth(1).unwrap())
        .collect();
    assert_eq!(
        controllers,
        [
            "adaptive",
            "adaptive_frozen",
            "wls",
            "baseline",
            "baseline_fixed",
            "none"
        ]
    );
    let csv_text = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    assert!(
        csv_text.starts_with("scenario,controller,spun,"),
        "{csv_text}"
    );
    assert_eq!(csv_text.lines().count(), 1 + 6);
    // The table's numbers are the runs' own summaries.
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("3dof_16ms/adaptive/summary.json")).unwrap(),
    )
    .unwrap();
    let rms = summary["yaw_rate_rms_error"].as_f64().unwrap();
    assert!(table.contains(&format!("| {rms:.4} |")), "{table}");
    for f in [
        "yaw_rate.svg",
        "path.svg",
        "side_slip.svg",
        "theta_norm.svg",
    ] {
        assert!(out.join("3dof_16ms/figures").join(f).exists(), "{f}");
    }
}

#[test]
fn run_refuses_a_core_it_may_not_use_and_out_of_range_durations() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path(), 0.1);
    let out = dir.path().join("out");
    let s = scenario.to_str().unwrap();
    let o = out.to_str().unwrap();
    for (extra, says) in [
        (
            &["--pin", "4096"][..],
            "--pin 4096: not a core this process may run on",
        ),
        (
            &["--peer-timeout", "1e20"],
            "--peer-timeout must be a number of seconds",
        ),
        (&["--pace", "1e-9"], "--pace must be a rate from 0.001"),
    ] {
        let mut args = vec!["run", s, "--out", o];
        args.extend(extra);
        let err = assert_clean_failure(&supervisor(&args));
        assert!(err.contains(says), "{extra:?}: {err}");
    }
    let err = assert_clean_failure(&supervisor(&["monitor", "--wait-for", "1e20"]));
    assert!(
        err.contains("--wait-for must be a number of seconds"),
        "{err}"
    );
    let err = assert_clean_failure(&supervisor(&["monitor", "--period", "0"]));
    assert!(
        err.contains("--period must be a number of seconds from 0.01"),
        "{err}"
    );
}

#[test]
fn results_regenerates_the_tables_and_figures_into_one_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    let o = supervisor(&[
        "results",
        "--out",
        out.to_str().unwrap(),
        "--scenario-dir",
        repo().join("scenarios").to_str().unwrap(),
        "--cases",
        "3dof_20ms",
        "--dead-times",
        "0.002",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stdout(&o).trim(),
        out.join("results.md").display().to_string()
    );
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    for heading in [
        "## Every controller over the cases",
        "## Appendix B: a wrong model",
        "## Dead time",
    ] {
        assert!(md.contains(heading), "{heading}");
    }
    // Six controllers compared; the dead-time study's adaptive runs with and without the delay
    // told to the law, and the baseline's.
    assert_eq!(md.matches("| 3dof_20ms | ").count(), 6 + (1 + 4) + (1 + 2));
    assert!(md.contains("| 3dof_20ms | adaptive | sensor_2ms_aware | "));
    assert!(md.contains("![3dof_20ms: yaw rate](compare/3dof_20ms/figures/yaw_rate.svg)"));
    assert!(out.join("compare/3dof_20ms/figures/yaw_rate.svg").exists());
    assert!(out.join("dead_time/sensitivity.csv").exists());
}
