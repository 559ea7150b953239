//! The multi-process runtime: plant and controller in their own processes, in lock-step over
//! iceoryx2. Determinism against the in-process run, dead and hung peers, Ctrl-C, and a child of
//! another wire version.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::*;

#[test]
fn three_processes_give_the_in_process_bytes_whatever_the_timing() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms_combined_fault", 5.0);
    let reference = dir.path().join("in_process");
    let o = run(&s, &reference, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));

    // The default (the plant and the controller taking turns on one core), every wait strategy
    // but spin (spinners sharing a core would take minutes) in both layouts, some twice, and all
    // three processes pinned to one core.
    for (n, args) in [
        &[][..],
        &["--wait", "block"],
        &["--wait", "spin-then-block:20"],
        &["--wait", "block"],
        &["--layout", "free", "--wait", "yield-then-block:200"],
        &["--layout", "free", "--wait", "spin-then-block:20"],
        &["--layout", "pair", "--wait", "block"],
        &["--pin", "0"],
    ]
    .iter()
    .enumerate()
    {
        let wait = args.join(" ");
        let out = dir.path().join(format!("multi_{n}"));
        let o = run(&s, &out, args);
        assert!(o.status.success(), "{wait}: {}", stderr(&o));
        same_files(&reference, &out);
    }
    // The controller sleeps 0-2 ms before a quarter of its answers, with the default waits and
    // with blocking ones.
    for (n, args) in [&[][..], &["--wait", "block"]].iter().enumerate() {
        let out = dir.path().join(format!("jitter_{n}"));
        let o = command(&s, &out, args)
            .env("VDYN_TEST_CONTROLLER_JITTER", "12345")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        same_files(&reference, &out);
    }
    // A CPU hog on every core beside the run.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let hogs: Vec<_> = (0..2)
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut x = 0u64;
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                    std::hint::black_box(x);
                }
            })
        })
        .collect();
    let out = dir.path().join("hog");
    let o = run(&s, &out, &[]);
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    for h in hogs {
        h.join().unwrap();
    }
    assert!(o.status.success(), "{}", stderr(&o));
    same_files(&reference, &out);
}

/// Starts a long run and waits until both children are up and stepping. 120 s of simulated
/// time (240 000 steps): several seconds even at the fast lock-step's pace, so the faults below
/// strike a run that is still going.
fn start_long(dir: &Path, name: &str, extra: &[&str]) -> (Child, PathBuf, u32, u32) {
    let s = scenario(dir, "14dof_20ms", 120.0);
    let out = dir.join(name);
    let mut child = command(&s, &out, extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        let plant = child_pid(child.id(), "plant-process");
        let controller = child_pid(child.id(), "controller-process");
        if let (Some(p), Some(c)) = (plant, controller) {
            // Let the run step for a while.
            std::thread::sleep(Duration::from_millis(300));
            return (child, out, p, c);
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the children did not start"
        );
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_killed_child_is_reported_by_name_and_step_and_a_rerun_works() {
    let dir = tempfile::tempdir().unwrap();
    for role in ["controller", "plant"] {
        let (child, out, plant, controller) = start_long(dir.path(), role, &["--wait", "block"]);
        let victim = if role == "plant" { plant } else { controller };
        signal(victim, "-KILL");
        // The supervisor must report within 1 s (liveness is checked every 50 ms); 10 s only
        // guards against a hang on a loaded machine.
        let (o, took) = wait_exit(child, Duration::from_secs(10));
        let err = stderr(&o);
        println!("{role} killed: supervisor exited after {took:?}: {err}");
        assert!(!o.status.success());
        assert!(
            err.contains(&format!("the {role} process died")) && err.contains("step "),
            "{err}"
        );
        let s = summary(&out);
        assert_eq!(s["completed"], false);
        assert!(
            s["error"].as_str().unwrap().contains("died"),
            "{}",
            s["error"]
        );
        // The trace is kept up to the failure: it ends with the last good state, the step the
        // summary says completed.
        let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        let last_step: u64 = trace
            .lines()
            .last()
            .unwrap()
            .split(',')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(
            Some(last_step),
            s["steps_completed"].as_u64(),
            "the trace ends at the failure"
        );
        assert!(last_step > 0, "the run had stepped before the kill");
        // No stale resources: an immediate rerun works.
        let s = scenario(dir.path(), "14dof_13ms", 0.5);
        let o = run(
            &s,
            &dir.path().join(format!("{role}_rerun")),
            &["--wait", "block"],
        );
        assert!(
            o.status.success(),
            "rerun after killing the {role}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn a_hung_child_times_out_with_its_name() {
    let dir = tempfile::tempdir().unwrap();
    let (child, out, _, controller) = start_long(
        dir.path(),
        "hung",
        &["--wait", "block", "--peer-timeout", "1"],
    );
    signal(controller, "-STOP");
    let (o, _) = wait_exit(child, Duration::from_secs(20));
    // The supervisor has killed it by now; a stopped process that survived must not linger.
    let _ = Command::new("kill")
        .arg("-CONT")
        .arg(controller.to_string())
        .status();
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("no answer from the controller"), "{err}");
    assert_eq!(summary(&out)["completed"], false);
}

#[test]
fn ctrl_c_stops_every_process_and_keeps_the_trace() {
    let dir = tempfile::tempdir().unwrap();
    let (child, out, plant, controller) = start_long(dir.path(), "ctrl_c", &["--wait", "block"]);
    signal(child.id(), "-INT");
    let (o, _) = wait_exit(child, Duration::from_secs(10));
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("interrupted"), "{err}");
    let s = summary(&out);
    assert_eq!(s["completed"], false);
    assert!(s["steps_completed"].as_u64().unwrap() > 0);
    // Both children are gone.
    for pid in [plant, controller] {
        let alive = Path::new(&format!("/proc/{pid}")).exists()
            && !std::fs::read_to_string(format!("/proc/{pid}/stat"))
                .unwrap_or_default()
                .contains(") Z");
        assert!(!alive, "child {pid} still runs");
    }
}

#[test]
fn ctrl_c_stops_an_in_process_run_too() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms", 10.0);
    let out = dir.path().join("in_process");
    // Paced at real time, the run would take 10 s; Ctrl-C must end it at once.
    let child = command(&s, &out, &["--in-process", "--pace", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !out.join("trace.csv").exists() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
    signal(child.id(), "-INT");
    let (o, _) = wait_exit(child, Duration::from_secs(8));
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("interrupted"), "{err}");
    let s = summary(&out);
    assert_eq!(s["completed"], false);
    assert!(s["steps_completed"].as_u64().unwrap() < 20_000);
}

#[test]
fn a_child_of_another_wire_version_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_13ms", 0.5);
    let o = command(&s, &dir.path().join("v"), &["--wait", "block"])
        .env("VDYN_TEST_WIRE_VERSION", "99")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("wire-contract version 99"), "{err}");
}

#[test]
fn the_binary_trace_replays_to_the_same_csv_and_checks_against_a_rerun() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "3dof_20ms_rear_right_traction_loss", 4.0);
    let recorded = dir.path().join("recorded");
    let o = run(&s, &recorded, &["--wait", "block"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bin = recorded.join("trace.bin");
    let replayed = dir.path().join("replayed");
    let o = Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args([
            "replay",
            bin.to_str().unwrap(),
            "--check",
            "--out",
            replayed.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("8000 steps, every one the same bits"),
        "{said}"
    );
    same_files(&recorded, &replayed);

    // A damaged file is refused with its name, not a panic.
    let bad = dir.path().join("bad.bin");
    std::fs::write(&bad, b"not a trace at all").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args(["replay", bad.to_str().unwrap(), "--check"])
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(
        !o.status.success() && err.contains("bad.bin") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn pacing_changes_when_steps_run_not_what_they_compute() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_13ms", 1.0);
    let fast = dir.path().join("fast");
    let paced = dir.path().join("paced");
    let o = run(&s, &fast, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Ten times real time: at least 0.1 s of wall clock for 1 s simulated.
    let o = run(&s, &paced, &["--pace", "10", "--wait", "block"]);
    assert!(o.status.success(), "{}", stderr(&o));
    same_files(&fast, &paced);
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(paced.join("timing.json")).unwrap()).unwrap();
    assert!(
        timing["wall_time_s"].as_f64().unwrap() >= 0.1 * 0.999,
        "{timing}"
    );
}

#[test]
fn a_paused_run_resumes_and_computes_the_same_bytes() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_13ms", 3.0);
    let reference = dir.path().join("reference");
    let o = run(&s, &reference, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Paced so that the run is still going when it is paused; the pause (1.5 s) is longer than
    // the peer timeout (1 s): a paused supervisor must not look like a hung one.
    let out = dir.path().join("paused");
    let spawned = Instant::now();
    let mut child = command(
        &s,
        &out,
        &["--wait", "block", "--pace", "4", "--peer-timeout", "1"],
    )
    .stdin(Stdio::piped())
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    writeln!(stdin, "pause").unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    writeln!(stdin, "resume").unwrap();
    let (o, _) = wait_exit(child, Duration::from_secs(30));
    assert!(o.status.success(), "{}", stderr(&o));
    same_files(&reference, &out);
    // The pause held the run: 0.75 s of paced stepping plus 1.5 s paused (a lower bound only,
    // which a loaded machine can only raise). timing.json leaves the pause out of its wall time.
    let total = spawned.elapsed();
    assert!(
        total >= Duration::from_millis(2200),
        "the run took {total:?}: the pause did not hold"
    );
}

#[test]
fn delays_and_jitter_inside_the_handshake_give_the_same_bytes_in_three_processes() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms_combined_fault", 4.0);
    let mut text = std::fs::read_to_string(&s).unwrap();
    text.push_str(
        "\n[delay]\nsensor = 0.004\nactuator = 0.002\nsensor_jitter = 0.003\n\
         actuator_jitter = 0.001\nseed = 7\n",
    );
    std::fs::write(&s, text).unwrap();
    let reference = dir.path().join("in_process");
    let o = run(&s, &reference, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("multi");
    let o = run(&s, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    same_files(&reference, &out);
    // And the delay acted: the undelayed run computes other numbers.
    let plain = dir.path().join("plain");
    let s2 = scenario(dir.path(), "14dof_20ms_combined_fault", 4.0);
    let o = run(&s2, &plain, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read(plain.join("trace.csv")).unwrap()
            != std::fs::read(out.join("trace.csv")).unwrap()
    );
}

/// CPU time (user + system) a process has used, in clock ticks, from /proc.
fn cpu_ticks(pid: u32) -> u64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // Fields after the command name, which is in parentheses and may hold spaces.
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = rest.split(' ').collect();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name and state.
    fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap()
}

#[test]
fn a_paused_run_holds_its_plant_idle_and_reports_a_child_killed_meanwhile() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms", 120.0);
    let out = dir.path().join("paused");
    let mut child = command(&s, &out, &[])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let start = Instant::now();
    let (plant, controller) = loop {
        let plant = child_pid(child.id(), "plant-process");
        let controller = child_pid(child.id(), "controller-process");
        if let (Some(p), Some(c)) = (plant, controller) {
            break (p, c);
        }
        assert!(start.elapsed() < Duration::from_secs(20), "no children");
        std::thread::sleep(Duration::from_millis(5));
    };
    std::thread::sleep(Duration::from_millis(200));
    writeln!(stdin, "pause").unwrap();
    // The plant runs to the end of its window (at most 512 steps) and then waits blocked: over
    // a second it uses next to no CPU. A plant that kept stepping or spinning would use most of
    // the second; the bound (a quarter of it, at 100 ticks a second) leaves room for the
    // liveness checks and the window's last steps on a slow machine.
    std::thread::sleep(Duration::from_millis(300));
    let before = cpu_ticks(plant);
    std::thread::sleep(Duration::from_millis(1000));
    let used = cpu_ticks(plant) - before;
    assert!(used < 25, "the paused plant used {used} ticks in 1 s");
    // A child killed during the pause is reported while the run is still paused (no resume).
    signal(controller, "-KILL");
    let (o, took) = wait_exit(child, Duration::from_secs(20));
    let err = stderr(&o);
    println!("reported after {took:?}: {err}");
    assert!(!o.status.success());
    assert!(err.contains("the controller process died"), "{err}");
    drop(stdin);
}

#[test]
fn the_children_of_a_killed_supervisor_leave() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, _, plant, controller) = start_long(dir.path(), "orphans", &[]);
    let supervisor = child.id();
    signal(supervisor, "-KILL");
    let _ = child.wait();
    // The plant sees the supervisor's node die at its next wait (at the latest the end of its
    // window), the controller sees the plant go. 20 s only guards against a hang.
    let start = Instant::now();
    let alive = |pid: u32| {
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .map(|s| !s.contains(") Z"))
            .unwrap_or(false)
    };
    while alive(plant) || alive(controller) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "plant alive {}, controller alive {}",
            alive(plant),
            alive(controller)
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    println!("children gone {:?} after the supervisor", start.elapsed());
}

#[test]
fn sigterm_and_sighup_stop_a_run_as_ctrl_c_does_and_keep_whole_outputs() {
    let dir = tempfile::tempdir().unwrap();
    for sig in ["-TERM", "-HUP"] {
        let (child, out, _, _) = start_long(dir.path(), &format!("signal{sig}"), &[]);
        signal(child.id(), sig);
        let (o, _) = wait_exit(child, Duration::from_secs(20));
        let err = stderr(&o);
        assert!(!o.status.success());
        assert!(err.contains("interrupted"), "{sig}: {err}");
        let s = summary(&out);
        assert_eq!(s["completed"], false, "{sig}");
        // The trace ends with a whole row, the one the summary says completed.
        let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        assert!(trace.ends_with('\n'), "{sig}: the trace is cut mid-line");
        let last: u64 = trace
            .lines()
            .last()
            .unwrap()
            .split(',')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(Some(last), s["steps_completed"].as_u64(), "{sig}");
        assert!(!out.join(".vdyn.lock").exists(), "{sig}: the lock is left");
    }
}

#[test]
fn an_output_directory_in_use_is_refused_and_an_earlier_summary_never_stays() {
    let dir = tempfile::tempdir().unwrap();
    let (child, out, _, _) = start_long(dir.path(), "shared", &[]);
    // A second run into the same directory while the first goes: refused, naming the holder.
    let s = scenario(dir.path(), "14dof_13ms", 0.5);
    let o = run(&s, &out, &["--in-process"]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("another running simulation writes to this output directory")
            && err.contains(&format!("pid {}", child.id())),
        "{err}"
    );
    signal(child.id(), "-INT");
    let (o, _) = wait_exit(child, Duration::from_secs(20));
    assert!(!o.status.success());
    // A new run there that fails before its end leaves its own summary, not the earlier one.
    assert_eq!(summary(&out)["completed"], false);
    let o = run(&s, &out, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(summary(&out)["completed"], true);
    assert!(!out.join("summary.json.tmp").exists());
}

#[test]
fn a_child_that_dies_during_start_up_is_named_at_once_and_the_outputs_say_so() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_13ms", 1.0);
    let out = dir.path().join("dies_at_start");
    let started = Instant::now();
    let o = command(&s, &out, &[])
        .env("VDYN_TEST_CONTROLLER_ABORT_AT_START", "1")
        .output()
        .unwrap();
    let took = started.elapsed();
    let err = stderr(&o);
    println!("reported after {took:?}: {err}");
    assert!(!o.status.success());
    assert!(
        err.contains("the controller process died during start-up"),
        "{err}"
    );
    // Not the connect timeout (20 s): the exit is seen as it happens. 15 s only guards a hang.
    assert!(took < Duration::from_secs(15), "{took:?}");
    let s = summary(&out);
    assert_eq!(s["completed"], false);
    assert_eq!(s["steps_completed"], 0);
    assert!(s["error"].as_str().unwrap().contains("controller"));
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), 2, "the header and the initial state");
}

#[test]
fn a_supervisor_stopped_for_longer_than_its_timeouts_does_not_call_its_peers_hung() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms", 60.0);
    let reference = dir.path().join("reference");
    let o = run(&s, &reference, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // With a 1 s peer timeout the supervisor waits 3 s for the plant's records; stopped (as by
    // Ctrl-Z) for 4 s in the middle of the run, mostly inside that wait (it drains faster than
    // the plant steps), it resumes to the records waiting in its queue and goes on.
    let out = dir.path().join("stopped");
    let child = command(&s, &out, &["--peer-timeout", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child_pid(child.id(), "plant-process").is_none() {
        assert!(start.elapsed() < Duration::from_secs(20), "no plant");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(200));
    signal(child.id(), "-STOP");
    std::thread::sleep(Duration::from_secs(4));
    signal(child.id(), "-CONT");
    let (o, _) = wait_exit(child, Duration::from_secs(120));
    assert!(o.status.success(), "{}", stderr(&o));
    same_files(&reference, &out);
}
