//! The result figures: the files a comparison of real runs gives, that each is a whole SVG with
//! one polyline per series, the same bytes twice, the optional figures only when their columns
//! say something, and errors that name the file (and the column) for bad traces.

use simulation::record::reader::TraceError;
use simulation::{run, scenario::Scenario};
use std::path::{Path, PathBuf};
use supervisor::tools::plot::{COLUMNS, MAX_POINTS, PlotError, Run, plot_runs};

/// A short closed-loop run (3-DOF, 1 s of a sine steer at 20 m/s) with `controller`, written
/// into `out`.
fn closed_loop_run(controller: &str, out: &Path) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/plot_test.toml");
    let text = format!(
        r#"
        name = "plot_test"
        model = "three_dof"
        vehicle = "../vehicles/thesis.toml"
        controller = "{controller}"
        controller_file = "../controllers/three_dof.toml"
        initial_speed = 20.0
        duration = 1.0
        step = 0.0005
        record_every = 4

        [steering]
        kind = "sine"
        amplitude_deg = 4.0
        start = 0.1
        period = 0.8
        "#
    );
    let scenario = Scenario::from_toml_str(&text, &file).expect("the test scenario is valid");
    let report = run::run(&scenario, out).expect("the test scenario runs");
    assert!(report.summary.completed);
}

/// Writes a trace.csv with the figures' columns (and one more) into `dir`: `rows` rows of t
/// and `value(column, row)`.
fn write_trace(dir: &Path, rows: usize, value: impl Fn(&str, usize) -> String) {
    let mut text = format!("step,{}\n", COLUMNS.join(","));
    for r in 0..rows {
        let fields: Vec<String> = COLUMNS.iter().map(|c| value(c, r)).collect();
        text.push_str(&format!("{r},{}\n", fields.join(",")));
    }
    std::fs::write(dir.join("trace.csv"), text).unwrap();
}

fn names(paths: &[PathBuf]) -> Vec<String> {
    paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

fn assert_svg(text: &str, file: &Path) {
    assert!(
        text.starts_with("<svg") || text.starts_with("<?xml"),
        "{} does not start as an SVG",
        file.display()
    );
    assert!(
        text.trim_end().ends_with("</svg>"),
        "{} does not end as an SVG",
        file.display()
    );
}

fn count(text: &str, pattern: &str) -> usize {
    text.matches(pattern).count()
}

const BLUE: &str = "stroke=\"#1F77B4\""; // the first run's colour
const ORANGE: &str = "stroke=\"#FF7F0E\""; // the second run's
const REFERENCE: &str = "stroke=\"#606060\" stroke-dasharray";

#[test]
fn closed_loop_runs_give_the_figures_with_one_polyline_per_series() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("adaptive"), tmp.path().join("baseline"));
    closed_loop_run("adaptive", &a);
    closed_loop_run("baseline", &b);
    let runs = [
        Run {
            label: "adaptive".into(),
            dir: a,
        },
        Run {
            label: "baseline".into(),
            dir: b,
        },
    ];
    let out = tmp.path().join("figures/deeper"); // created if needed
    let obstacle = Some([10.0, 12.0, -1.0, 1.0]);
    let written = plot_runs(&runs, &out, "3-DOF, 20 m/s", obstacle).unwrap();
    // 3-DOF: no roll, pitch or active suspension; the adaptive run reports θ.
    assert_eq!(
        names(&written),
        [
            "yaw_rate.svg",
            "path.svg",
            "side_slip.svg",
            "steering.svg",
            "torque.svg",
            "theta_norm.svg"
        ]
    );
    // Series per run in each figure, and the reference lines (series + legend swatch).
    let per_run = [1, 1, 1, 4, 4, 1];
    let references = [2, 2, 0, 0, 0, 0];
    for ((file, n), refs) in written.iter().zip(per_run).zip(references) {
        assert!(file.starts_with(&out));
        let text = read(file);
        assert_svg(&text, file);
        assert!(
            text.contains("3-DOF, 20 m/s"),
            "{}: no title",
            file.display()
        );
        // One polyline per series, plus one per legend entry.
        assert_eq!(count(&text, BLUE), n + 1, "{}", file.display());
        assert_eq!(count(&text, REFERENCE), refs, "{}", file.display());
        let orange = if file.ends_with("theta_norm.svg") {
            0 // the baseline has no θ: left out
        } else {
            n + 1
        };
        assert_eq!(count(&text, ORANGE), orange, "{}", file.display());
        assert!(
            text.len() < 400_000,
            "{} is {} bytes",
            file.display(),
            text.len()
        );
    }
    let path = read(&written[1]);
    assert!(path.contains("obstacle"), "the path figure has no obstacle");
    assert!(path.contains("x [m]") && path.contains("y [m]"));
    assert!(read(&written[0]).contains("[rad/s]"));
    assert!(read(&written[2]).contains("[deg]"));
    assert!(read(&written[4]).contains("[N m]"));

    // Deterministic: the same bytes again, into another directory.
    let again = plot_runs(&runs, &tmp.path().join("again"), "3-DOF, 20 m/s", obstacle).unwrap();
    for (first, second) in written.iter().zip(&again) {
        assert_eq!(
            std::fs::read(first).unwrap(),
            std::fs::read(second).unwrap(),
            "{} differs on a second call",
            first.display()
        );
    }
}

#[test]
fn non_zero_suspension_roll_and_theta_add_their_figures_and_long_series_are_decimated() {
    let tmp = tempfile::tempdir().unwrap();
    let rows = 3 * MAX_POINTS + 7;
    write_trace(tmp.path(), rows, |c, r| {
        let t = r as f64 * 0.001;
        match c {
            "t" | "x" => t.to_string(),
            "roll" | "suspension_force_3" | "theta_norm" => (t * 0.5).sin().to_string(),
            _ => "0".into(),
        }
    });
    let runs = [Run {
        label: "synthetic".into(),
        dir: tmp.path().to_path_buf(),
    }];
    let out = tmp.path().join("fig");
    let written = plot_runs(&runs, &out, "synthetic", None).unwrap();
    assert_eq!(
        names(&written),
        [
            "yaw_rate.svg",
            "path.svg",
            "side_slip.svg",
            "steering.svg",
            "torque.svg",
            "suspension.svg",
            "roll_pitch.svg",
            "theta_norm.svg"
        ]
    );
    for (file, n) in written.iter().zip([1, 1, 1, 4, 4, 4, 2, 1]) {
        let text = read(file);
        assert_svg(&text, file);
        assert_eq!(count(&text, BLUE), n + 1, "{}", file.display());
    }
    // The yaw-rate figure's run series has at most MAX_POINTS points.
    let text = read(&written[0]);
    let line = text
        .lines()
        .find(|l| l.contains("<polyline") && l.contains(BLUE) && l.contains("points"))
        .unwrap();
    let points = line.split("points=\"").nth(1).unwrap();
    let n = points.split('"').next().unwrap().split_whitespace().count();
    assert!(
        n <= MAX_POINTS && n > MAX_POINTS / 2,
        "{n} points in the series"
    );
    assert!(!text.contains("obstacle"));
}

#[test]
fn a_missing_column_is_named_with_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let header: Vec<&str> = COLUMNS
        .iter()
        .copied()
        .filter(|c| *c != "side_slip")
        .collect();
    let row = vec!["0"; header.len()].join(",");
    std::fs::write(
        tmp.path().join("trace.csv"),
        format!("{}\n{row}\n", header.join(",")),
    )
    .unwrap();
    let runs = [Run {
        label: "cut".into(),
        dir: tmp.path().to_path_buf(),
    }];
    let err = plot_runs(&runs, &tmp.path().join("fig"), "x", None).unwrap_err();
    assert!(
        matches!(err, PlotError::Trace(TraceError::MissingColumn { .. })),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(msg.contains("side_slip"), "{msg}");
    assert!(
        msg.contains(&tmp.path().join("trace.csv").display().to_string()),
        "{msg}"
    );
    assert!(
        !tmp.path().join("fig").exists(),
        "nothing written on an error"
    );
}

#[test]
fn an_empty_trace_a_bad_number_and_a_missing_file_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |dir: &Path| {
        [Run {
            label: "r".into(),
            dir: dir.to_path_buf(),
        }]
    };
    let file = tmp.path().join("trace.csv").display().to_string();

    write_trace(tmp.path(), 0, |_, _| "0".into());
    let err = plot_runs(&run(tmp.path()), tmp.path(), "x", None).unwrap_err();
    assert!(
        matches!(err, PlotError::Trace(TraceError::NoRows { .. })),
        "{err:?}"
    );
    assert!(err.to_string().contains("no rows") && err.to_string().contains(&file));

    write_trace(tmp.path(), 3, |c, r| {
        if c == "torque_2" && r == 1 {
            "1.5x"
        } else {
            "0"
        }
        .into()
    });
    let err = plot_runs(&run(tmp.path()), tmp.path(), "x", None).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(
            err,
            PlotError::Trace(TraceError::BadNumber {
                row: 2,
                line: 3,
                ..
            })
        ),
        "{err:?}"
    );
    assert!(
        msg.contains("torque_2") && msg.contains("1.5x") && msg.contains(&file),
        "{msg}"
    );

    write_trace(tmp.path(), 2, |_, _| "NaN".into());
    let err = plot_runs(&run(tmp.path()), tmp.path(), "x", None).unwrap_err();
    assert!(
        matches!(err, PlotError::Trace(TraceError::BadNumber { row: 1, .. })),
        "{err:?}"
    );

    let missing = tmp.path().join("nowhere");
    let err = plot_runs(&run(&missing), tmp.path(), "x", None).unwrap_err();
    assert!(
        matches!(err, PlotError::Trace(TraceError::Read { .. })),
        "{err:?}"
    );
    assert!(err.to_string().contains("nowhere"), "{err}");

    assert!(matches!(
        plot_runs(&[], tmp.path(), "x", None).unwrap_err(),
        PlotError::NoRuns
    ));
    write_trace(tmp.path(), 2, |_, _| "0".into());
    let err = plot_runs(
        &run(tmp.path()),
        tmp.path(),
        "x",
        Some([1.0, 0.0, 0.0, 1.0]),
    );
    assert!(matches!(err, Err(PlotError::BadObstacle(_))), "{err:?}");
}
