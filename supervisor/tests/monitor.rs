//! The read-only monitor: it attaches to a running simulation, shows exactly the rows the run
//! writes, and never holds or changes the run, even when it stops answering.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

mod common;
use common::*;

fn monitor(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_supervisor"));
    c.arg("monitor").args(args);
    c
}

/// Starts a paced run (so that it lasts long enough to attach to) in the background.
fn start_paced(scenario: &Path, out: &Path, pace: &str, extra: &[&str]) -> Child {
    command(scenario, out, &[&["--pace", pace], extra].concat())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// A file for a monitor's standard output: a pipe nobody reads while the test waits would fill
/// up and stop the monitor.
fn output_file(dir: &Path, name: &str) -> (std::fs::File, std::path::PathBuf) {
    let path = dir.join(name);
    (std::fs::File::create(&path).unwrap(), path)
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn a_monitor_shows_the_rows_the_run_writes_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms_combined_fault", 4.0);
    let reference = dir.path().join("in_process");
    let o = run(&s, &reference, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));

    // 4 s at real time: time to attach two monitors, one of each kind, even on a loaded machine.
    let out = dir.path().join("multi");
    let sim = start_paced(&s, &out, "1", &[]);
    let out_arg = out.display().to_string();
    let (csv_file, csv_path) = output_file(dir.path(), "csv_monitor.out");
    let (text_file, text_path) = output_file(dir.path(), "text_monitor.out");
    let csv = monitor(&["--out", &out_arg, "--csv"])
        .stdout(csv_file)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let text = monitor(&["--out", &out_arg, "--period", "0.1"])
        .stdout(text_file)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (o, _) = wait_exit(sim, Duration::from_secs(60));
    assert!(o.status.success(), "{}", stderr(&o));
    let (c, _) = wait_exit(csv, Duration::from_secs(20));
    assert!(c.status.success(), "csv monitor: {}", stderr(&c));
    let (t, _) = wait_exit(text, Duration::from_secs(20));
    assert!(t.status.success(), "text monitor: {}", stderr(&t));

    // The monitors changed nothing.
    same_files(&reference, &out);

    // The CSV monitor printed the trace's header and then trace rows, byte for byte, in order,
    // ending with the run's last row. It attached while the run went, so it holds a tail of the
    // trace: at least a few dozen rows of the 801 (a row every 5 ms of simulated and of wall
    // time; the monitor polls every 10 ms and its queue holds 128 rows, so none is lost).
    let trace = lines(&out.join("trace.csv"));
    let shown = lines(&csv_path);
    assert_eq!(shown[0], trace[0], "header");
    assert!(shown.len() > 50, "only {} rows shown", shown.len());
    let first = trace
        .iter()
        .position(|l| *l == shown[1])
        .expect("the monitor's first row is a trace row");
    assert_eq!(
        &trace[first..],
        &shown[1..],
        "the monitor's rows are the trace's from its first on"
    );

    // The status monitor said what it attached to, showed the time going on, and saw the end.
    let status = std::fs::read_to_string(&text_path).unwrap();
    assert!(
        status.starts_with("attached to 14dof_20ms_combined_fault (adaptive controller"),
        "{status}"
    );
    assert!(status.trim_end().ends_with("the run completed"), "{status}");
    assert!(status.contains("(step 8000 of 8000)"), "{status}");
    assert!(status.lines().count() >= 4, "{status}");
}

#[test]
fn a_stopped_monitor_never_holds_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms", 3.0);
    let reference = dir.path().join("in_process");
    let o = run(&s, &reference, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));

    let out = dir.path().join("multi");
    let sim = start_paced(&s, &out, "3", &[]);
    let out_arg = out.display().to_string();
    let (file, path) = output_file(dir.path(), "monitor.out");
    let m = monitor(&["--out", &out_arg, "--csv"])
        .stdout(file)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Once it has attached (its header is out), the monitor stops answering altogether.
    let start = std::time::Instant::now();
    while !std::fs::read_to_string(&path)
        .unwrap()
        .starts_with("t,step,")
    {
        assert!(start.elapsed() < Duration::from_secs(20), "no header");
        std::thread::sleep(Duration::from_millis(2));
    }
    signal(m.id(), "-STOP");
    // The run still ends (it takes about 1 s paced; 60 s only guards against a hang) with the
    // same bytes as without any monitor.
    let (o, _) = wait_exit(sim, Duration::from_secs(60));
    assert!(o.status.success(), "{}", stderr(&o));
    same_files(&reference, &out);
    // Woken again, the monitor finds the run's end in its queue and leaves.
    signal(m.id(), "-CONT");
    let (o, _) = wait_exit(m, Duration::from_secs(20));
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn monitor_lists_runs_and_says_when_none_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nothing_here");
    let o = monitor(&["--out", &out.display().to_string(), "--wait-for", "0.2"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("no running simulation writing to") && err.contains("nothing_here"),
        "{err}"
    );

    let s = scenario(dir.path(), "3dof_20ms", 4.0);
    let running = dir.path().join("listed");
    let sim = start_paced(&s, &running, "1", &["--in-process"]);
    // The list shows the run once it has recorded its first row.
    let wanted = format!("writing to {}", running.display());
    let mut listed = String::new();
    for _ in 0..100 {
        let o = monitor(&["--list"]).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        listed = String::from_utf8(o.stdout).unwrap();
        if listed.contains(&wanted) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let line = listed
        .lines()
        .find(|l| l.contains(&wanted))
        .unwrap_or_else(|| panic!("not listed: {listed}"));
    assert!(
        line.starts_with("3dof_20ms: adaptive controller, step "),
        "{line}"
    );
    assert!(line.contains(" of 8000, pid "), "{line}");
    // A monitor attached to it reports, by name, a supervisor killed outright (no final row).
    let (file, path) = output_file(dir.path(), "monitor.out");
    let m = monitor(&["--out", &running.display().to_string()])
        .stdout(file)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while !std::fs::read_to_string(&path)
        .unwrap()
        .contains("attached to")
    {
        assert!(start.elapsed() < Duration::from_secs(20), "not attached");
        std::thread::sleep(Duration::from_millis(5));
    }
    signal(sim.id(), "-KILL");
    let (o, _) = wait_exit(sim, Duration::from_secs(20));
    assert!(!o.status.success());
    let (o, _) = wait_exit(m, Duration::from_secs(10));
    assert!(
        !o.status.success(),
        "the monitor says nothing of a killed run"
    );
    let err = stderr(&o);
    assert!(
        err.contains("the supervisor of 3dof_20ms") && err.contains("went away"),
        "{err}"
    );
}

#[test]
fn monitors_that_attach_and_detach_mid_run_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms_combined_fault", 4.0);
    let reference = dir.path().join("in_process");
    let o = run(&s, &reference, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));

    // At twice real time the run lasts 2 s: one monitor detaches with Ctrl-C (SIGINT), another
    // is killed, each once it has shown rows, while the run goes on with the default layout.
    let out = dir.path().join("multi");
    let sim = start_paced(&s, &out, "2", &[]);
    let out_arg = out.display().to_string();
    for (n, how) in ["-INT", "-KILL"].iter().enumerate() {
        let (file, path) = output_file(dir.path(), &format!("monitor_{n}.out"));
        let mut m = monitor(&["--out", &out_arg, "--csv", "--wait-for", "20"])
            .stdout(file)
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Rows shown: the header and at least one row (the time bound only guards a hang).
        let start = std::time::Instant::now();
        while lines(&path).len() < 2 {
            assert!(start.elapsed() < Duration::from_secs(20), "no rows shown");
            std::thread::sleep(Duration::from_millis(10));
        }
        signal(m.id(), how);
        let _ = m.wait();
    }
    let (o, _) = wait_exit(sim, Duration::from_secs(60));
    assert!(o.status.success(), "{}", stderr(&o));
    same_files(&reference, &out);
}
