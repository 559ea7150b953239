//! The real-time mode (`run --realtime`): the wall clock decides when each command acts, the
//! run logs what it decided, and `replay --rerun` reproduces the run bit for bit in the
//! deterministic lock-step, in one process and in three. What these tests assert is caused by
//! what they set up (a controller made slower than the step's wall budget, a rate no machine
//! keeps, a signal), never a race's likely winner.

mod common;

use common::{child_pid, command, run, scenario, signal, stderr, wait_exit};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SUPERVISOR: &str = env!("CARGO_BIN_EXE_supervisor");

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The rows of `commands.csv`: (period, measurement step, arrival, acting, delay).
fn commands(out: &Path) -> Vec<Vec<Option<u64>>> {
    std::fs::read_to_string(out.join("commands.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|f| f.parse().ok()).collect())
        .collect()
}

fn rerun(recorded: &Path, out: &Path, extra: &[&str]) {
    let o = Command::new(SUPERVISOR)
        .arg("replay")
        .arg(recorded.join("trace.bin"))
        .arg("--rerun")
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

fn same(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        let x = std::fs::read(a.join(f)).unwrap();
        let y = std::fs::read(b.join(f)).unwrap();
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

const REPLAYED: [&str; 4] = ["trace.csv", "summary.json", "commands.csv", "overruns.csv"];

#[test]
fn a_slowed_controller_delays_commands_and_the_replay_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    // 1 s of the 14-DOF case at 20 m/s in real time: a step's budget is its 0.5 ms, and the
    // knob makes the controller sleep 0-2 ms before one answer in four. A sleep longer than
    // what is left of its step's budget makes that command arrive after the deadline, at a
    // later step: some commands must have acted with a delay of one step or more.
    let s = scenario(dir.path(), "14dof_20ms", 1.0);
    let out = dir.path().join("realtime");
    let o = command(&s, &out, &["--realtime", "1"])
        .env("VDYN_TEST_CONTROLLER_JITTER", "7")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = commands(&out);
    let sum = summary(&out);
    let timing = &sum["command_timing"];
    assert_eq!(sum["completed"], true);
    assert_eq!(
        rows.len() as u64,
        timing["control_periods"].as_u64().unwrap()
    );
    let delayed = rows.iter().filter(|r| r[4].is_some_and(|d| d >= 1)).count();
    assert!(delayed > 0, "no command was delayed: {timing}");
    assert!(timing["delay_steps_max"].as_u64().unwrap() >= 1, "{timing}");
    // The trace's last column is the acting command's delay.
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(trace.lines().next().unwrap().ends_with(",command_delay"));
    // The replay, in one process and in three, writes the same bytes.
    let one = dir.path().join("replay_one");
    rerun(&out, &one, &["--in-process"]);
    same(&out, &one, &REPLAYED);
    let three = dir.path().join("replay_three");
    rerun(&out, &three, &[]);
    same(&out, &three, &REPLAYED);
    // And the recording itself reads back to the same trace, and checks against a rerun.
    let csv = dir.path().join("to_csv");
    let o = Command::new(SUPERVISOR)
        .arg("replay")
        .arg(out.join("trace.bin"))
        .arg("--out")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    same(&out, &csv, &["trace.csv"]);
}

#[test]
fn a_rate_the_machine_cannot_keep_counts_its_overruns_and_keeps_every_row() {
    let dir = tempfile::tempdir().unwrap();
    // At a million times real time a 0.5 ms step has 0.5 ns of wall budget: no machine starts
    // a step within half a nanosecond of its predecessor's deadline, so every step after the
    // first (which starts on the clock's origin) begins after its own deadline.
    let s = scenario(dir.path(), "14dof_20ms", 0.5);
    let out = dir.path().join("fast");
    let o = run(&s, &out, &["--realtime", "1000000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let sum = summary(&out);
    assert_eq!(sum["completed"], true);
    assert_eq!(sum["steps_completed"], 1000);
    let overruns = sum["command_timing"]["overruns"].as_u64().unwrap();
    assert!(overruns >= 999, "{overruns} overruns of 1000 steps");
    let logged = std::fs::read_to_string(out.join("overruns.csv")).unwrap();
    assert_eq!(logged.lines().count() as u64, overruns + 1);
    // Every row is there: the initial state and every 10th of 1000 steps.
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), 1 + 101);
    let replay = dir.path().join("replay");
    rerun(&out, &replay, &["--in-process"]);
    same(&out, &replay, &REPLAYED);
}

/// Starts a 60 s real-time run and waits until both children are up and it has stepped.
fn start(dir: &Path, extra: &[&str]) -> (std::process::Child, std::path::PathBuf, u32, u32) {
    let s = scenario(dir, "14dof_20ms", 60.0);
    let out = dir.join("long");
    let args: Vec<&str> = ["--realtime", "1"].iter().chain(extra).copied().collect();
    let mut child = command(&s, &out, &args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        if let (Some(p), Some(c)) = (
            child_pid(child.id(), "plant-process"),
            child_pid(child.id(), "controller-process"),
        ) {
            std::thread::sleep(Duration::from_millis(500));
            return (child, out, p, c);
        }
        assert!(started.elapsed() < Duration::from_secs(20), "no children");
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn ctrl_c_stops_a_real_time_run_with_its_trace_and_log() {
    let dir = tempfile::tempdir().unwrap();
    let (child, out, _, _) = start(dir.path(), &[]);
    signal(child.id(), "-INT");
    // 60 s of real time would run on; the stop must come at once (10 s guards a hang).
    let (o, _) = wait_exit(child, Duration::from_secs(10));
    assert!(!o.status.success());
    let sum = summary(&out);
    assert_eq!(sum["completed"], false);
    let done = sum["steps_completed"].as_u64().unwrap();
    assert!(done > 0 && done < 120_000, "{done}");
    // The log covers the control periods the run reached (one every 2 steps: a 1 ms period
    // of 0.5 ms steps), and the trace ends at the last step.
    assert_eq!(commands(&out).len() as u64, done.div_ceil(2));
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let last: u64 = trace
        .lines()
        .last()
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(last, done);
    // Its rerun stops where it stopped, for its reason, with the same bytes, and says so.
    let replay = dir.path().join("replay");
    let o = Command::new(SUPERVISOR)
        .arg("replay")
        .arg(out.join("trace.bin"))
        .args(["--rerun", "--in-process", "--out"])
        .arg(&replay)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    same(&out, &replay, &REPLAYED);
    // A recording without its log (or beside another run's) is refused, not rerun without it.
    let alone = dir.path().join("alone");
    std::fs::create_dir_all(&alone).unwrap();
    std::fs::copy(out.join("trace.bin"), alone.join("trace.bin")).unwrap();
    let o = Command::new(SUPERVISOR)
        .arg("replay")
        .arg(alone.join("trace.bin"))
        .args(["--rerun", "--in-process", "--out"])
        .arg(dir.path().join("alone_out"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("its command log"), "{}", stderr(&o));
    std::fs::write(alone.join("commands.csv"), b"x").unwrap();
    std::fs::copy(out.join("overruns.csv"), alone.join("overruns.csv")).unwrap();
    let o = Command::new(SUPERVISOR)
        .arg("replay")
        .arg(alone.join("trace.bin"))
        .arg("--check")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("not the one the real-time run wrote"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_killed_controller_is_named_in_real_time_and_a_rerun_works() {
    let dir = tempfile::tempdir().unwrap();
    let (child, out, _, controller) = start(dir.path(), &[]);
    signal(controller, "-KILL");
    // The plant checks its controller every 50 ms; 10 s only guards against a hang.
    let (o, _) = wait_exit(child, Duration::from_secs(10));
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("the controller process died"), "{err}");
    let sum = summary(&out);
    assert_eq!(sum["completed"], false);
    assert!(out.join("commands.csv").is_file());
    // Nothing stale is left: an immediate run works.
    let s = scenario(dir.path(), "14dof_13ms", 0.2);
    let o = run(&s, &dir.path().join("rerun"), &["--realtime", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn realtime_refuses_what_it_cannot_honour() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_13ms", 0.1);
    for (extra, words) in [
        (&["--realtime", "0"][..], "--realtime must be a rate"),
        (&["--realtime", "NaN"][..], "--realtime must be a rate"),
        (&["--realtime", "1", "--in-process"][..], "neither"),
        (&["--realtime", "1", "--pace", "1"][..], "neither"),
    ] {
        let o = run(&s, &dir.path().join("x"), extra);
        assert!(!o.status.success());
        assert!(stderr(&o).contains(words), "{extra:?}: {}", stderr(&o));
    }
}

#[test]
fn a_stopped_controller_is_called_hung_in_real_time() {
    let dir = tempfile::tempdir().unwrap();
    let (child, out, _, controller) = start(dir.path(), &["--peer-timeout", "1"]);
    signal(controller, "-STOP");
    // The plant never waits for the controller, but a live one silent for the peer timeout
    // (1 s) is hung; 15 s only guards against a hang of the test.
    let (o, _) = wait_exit(child, Duration::from_secs(15));
    // The supervisor has stopped it (a stopped process takes SIGKILL); if it has not been
    // reaped yet, let it go on to its end.
    let _ = Command::new("kill")
        .arg("-CONT")
        .arg(controller.to_string())
        .stderr(Stdio::null())
        .status();
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("no answer from the controller within 1 s"),
        "{err}"
    );
    assert_eq!(summary(&out)["completed"], false);
}
