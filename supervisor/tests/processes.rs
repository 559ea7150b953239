//! `supervisor sensitivity --processes`: each study case run as three processes (the plant and
//! the controller receive the changed-in-memory scenario over iceoryx2) writes the same bytes as
//! the in-process run, in every file but `timing.json`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

/// The thesis case these tests cut short.
const CASE: &str = "3dof_20ms_rear_right_traction_loss";

/// Seconds simulated: the fault, the sine and the driver's torque request are moved from 3 s
/// to 0.5 s, so a 1.5 s run covers a whole period of the steering sine after the fault.
const DURATION: f64 = 1.5;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `text` with `from` replaced by `to`, which must occur exactly `count` times (so a change of
/// the thesis case cannot leave the test running something else than it says).
fn replace(text: &str, from: &str, to: &str, count: usize) -> String {
    assert_eq!(text.matches(from).count(), count, "{from:?} in {CASE}.toml");
    text.replace(from, to)
}

/// The thesis case, shortened to [`DURATION`] with its events moved to 0.5 s, written into
/// `dir` with absolute vehicle and controller paths (they are relative to the scenario file).
fn short_scenario(dir: &Path) -> PathBuf {
    let scenarios = repo().join("scenarios");
    let text = std::fs::read_to_string(scenarios.join(format!("{CASE}.toml"))).unwrap();
    let abs = |rel: &str| format!("{:?}", scenarios.join(rel).display().to_string());
    let text = replace(
        &text,
        "duration = 10.0",
        &format!("duration = {DURATION:?}"),
        1,
    );
    // The steering sine and the second pedal phase start at 3 s, the first phase ends there.
    let text = replace(&text, "start = 3.0", "start = 0.5", 2);
    let text = replace(&text, "end = 3.0", "end = 0.5", 1);
    let text = replace(&text, "end = 10.0", &format!("end = {DURATION:?}"), 1);
    let text = replace(&text, "period = 3.0", "period = 1.0", 1);
    // The traction loss.
    let text = replace(&text, "time = 3.0", "time = 0.5", 1);
    let text = replace(
        &text,
        "\"../vehicles/c2_three_dof.toml\"",
        &abs("../vehicles/c2_three_dof.toml"),
        1,
    );
    let text = replace(
        &text,
        "\"../controllers/three_dof.toml\"",
        &abs("../controllers/three_dof.toml"),
        1,
    );
    let path = dir.join(format!("{CASE}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `supervisor sensitivity <scenario> --out <out> <args>`; panics unless it succeeds.
fn sensitivity(scenario: &Path, out: &Path, args: &[&str]) -> Output {
    let start = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .arg("sensitivity")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .unwrap();
    println!("sensitivity {}: {:?}", args.join(" "), start.elapsed());
    assert!(
        o.status.success(),
        "sensitivity {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Every file under `root`, as paths relative to it.
fn files(root: &Path) -> BTreeSet<PathBuf> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeSet<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                out.insert(path.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(root, root, &mut out);
    out
}

/// Both trees hold the same files, and every one but `timing.json` has the same bytes.
/// Returns the files compared.
fn assert_same_trees(a: &Path, b: &Path) -> BTreeSet<PathBuf> {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(fa, fb, "the two runs wrote different files");
    let compared: BTreeSet<PathBuf> = fa
        .into_iter()
        .filter(|f| f.file_name().unwrap() != "timing.json")
        .collect();
    for f in &compared {
        let x = std::fs::read(a.join(f)).unwrap();
        let y = std::fs::read(b.join(f)).unwrap();
        assert!(
            x == y,
            "{} differs between the in-process run and --processes",
            f.display()
        );
    }
    compared
}

/// Runs the study in process into `A` and with `--processes` into `B` and checks, beyond
/// the byte-for-byte comparison, that the comparison is not vacuous: exactly the `studies`
/// were run, each with a full trace.csv, a summary.json and a timing.json and no trace.bin,
/// each study's trace differs from every other's (each change of the scenario reached the
/// child processes), and both printed the same table with a row per study.
fn same_bytes_in_three_processes(args: &[&str], studies: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let a = dir.path().join("A");
    let b = dir.path().join("B");
    let in_process = sensitivity(&scenario, &a, args);
    let processes = sensitivity(&scenario, &b, &[args, &["--processes"]].concat());

    let compared = assert_same_trees(&a, &b);
    assert!(compared.contains(Path::new("sensitivity.csv")));
    assert_eq!(
        String::from_utf8_lossy(&in_process.stdout),
        String::from_utf8_lossy(&processes.stdout),
        "the tables differ"
    );

    let table = String::from_utf8(in_process.stdout).unwrap();
    assert_eq!(table.lines().count(), 2 + studies.len(), "{table}");
    let csv = std::fs::read_to_string(a.join("sensitivity.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + studies.len(), "{csv}");

    let controller = Path::new(CASE).join("adaptive");
    let found: BTreeSet<String> = std::fs::read_dir(a.join(&controller))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let expected: BTreeSet<String> = studies.iter().map(|s| s.to_string()).collect();
    assert_eq!(found, expected, "the study directories");
    // A header and a row per 5 ms (`record_every = 10` plant steps of 0.5 ms) from 0 s.
    let rows = (DURATION / 0.005).round() as usize;
    let mut traces = Vec::new();
    for study in studies {
        let run = controller.join(study);
        for f in ["trace.csv", "summary.json", "timing.json"] {
            assert!(
                files(&a).contains(&run.join(f)),
                "{} is missing",
                run.join(f).display()
            );
        }
        // The run went to the end, past the traction loss.
        let summary = std::fs::read_to_string(a.join(&run).join("summary.json")).unwrap();
        for key in ["\"completed\": true", "\"events_applied\": 1,"] {
            assert!(summary.contains(key), "{}: no {key}", run.display());
        }
        let trace = std::fs::read_to_string(a.join(&run).join("trace.csv")).unwrap();
        let n = trace.lines().count();
        assert_eq!(n, rows + 2, "{}: lines of trace.csv", run.display());
        traces.push((study, trace));
    }
    for (i, (s, x)) in traces.iter().enumerate() {
        for (t, y) in &traces[..i] {
            assert!(x != y, "{s} and {t} have the same trace");
        }
    }
    assert!(
        compared
            .iter()
            .all(|f| f.file_name().unwrap() != "trace.bin"),
        "a batch run wrote a trace.bin"
    );
}

/// A mass-off study (the plant's sprung mass × 0.8) and a noise sample (noise drawn on the
/// controller's own model): run as three processes, every output but `timing.json` is the
/// in-process run's, byte for byte, and so is the table printed.
#[test]
fn mass_and_noise_studies_in_three_processes_give_the_in_process_bytes() {
    same_bytes_in_three_processes(
        &[
            "--controllers",
            "adaptive",
            "--mass-factors",
            "0.8",
            "--samples",
            "1",
            "--noise",
            "0.1",
            "--seed",
            "7",
        ],
        &["nominal", "mass_x0.8", "noise_10pct_1"],
    );
}

/// A 20 ms dead time (40 plant steps of 0.5 ms, 20 control periods of 1 ms) in the sensors,
/// then in the actuators, each also made known to the adaptive law (`_aware`): run as three
/// processes, every output but `timing.json` is the in-process run's, byte for byte. The mass
/// factors keep their default (0.8, 1.2): clap cannot parse an empty `--mass-factors`.
#[test]
fn delay_studies_in_three_processes_give_the_in_process_bytes() {
    same_bytes_in_three_processes(
        &[
            "--controllers",
            "adaptive",
            "--samples",
            "0",
            "--delays",
            "0.02",
        ],
        &[
            "nominal",
            "mass_x0.8",
            "mass_x1.2",
            "sensor_20ms",
            "sensor_20ms_aware",
            "actuator_20ms",
            "actuator_20ms_aware",
        ],
    );
}
