//! `supervisor bench`: the report has a row per transport, layout and wait strategy with sane
//! percentiles, a short lock-step reports each layout and wait with the controller hand-off,
//! `--json` prints the report that `--out` writes, bad input is refused cleanly, and the echo
//! child never outlives a killed benchmark. No timing thresholds: speed belongs in the
//! benchmark's output.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{child_pid, scenario, stderr};

fn bench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .arg("bench")
        .args(args)
        .output()
        .unwrap()
}

fn report(json: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap()
}

fn entries(report: &Value) -> Vec<Value> {
    report["entries"].as_array().unwrap().clone()
}

/// Every percentile positive and p50 <= p90 <= p99 <= p99.9 <= p99.99 <= max.
fn check_latency(l: &Value, e: &Value) {
    let p: Vec<f64> = [
        "p50_us", "p90_us", "p99_us", "p999_us", "p9999_us", "max_us",
    ]
    .iter()
    .map(|k| l[k].as_f64().unwrap())
    .collect();
    assert!(p[0] > 0.0, "{e}");
    assert!(p.windows(2).all(|w| w[0] <= w[1]), "not monotonic: {e}");
}

fn check_percentiles(e: &Value) {
    check_latency(&e["latency"], e);
    assert!(e["per_second"].as_f64().unwrap() > 0.0, "{e}");
}

/// (transport, layout, wait) of every row.
fn names(rows: &[Value]) -> Vec<(String, String, String)> {
    rows.iter()
        .map(|e| {
            let s = |k: &str| e[k].as_str().unwrap().to_string();
            (s("transport"), s("layout"), s("wait"))
        })
        .collect()
}

fn owned(rows: &[(&str, &str, &str)]) -> Vec<(String, String, String)> {
    rows.iter()
        .map(|(t, l, w)| (t.to_string(), l.to_string(), w.to_string()))
        .collect()
}

#[test]
fn transports_report_a_row_per_transport_layout_and_wait() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("x.json");
    let o = bench(&[
        "--round-trips",
        "500",
        "--warmup",
        "50",
        "--skip-lockstep",
        "--out",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = report(&json);
    let rows = entries(&r);
    // The lock-step's own sample sizes, a measurement out and a command back.
    assert!(r["ping_bytes"].as_u64().unwrap() > 16, "{r}");
    assert!(r["pong_bytes"].as_u64().unwrap() > 16, "{r}");
    let waits = ["spin-then-block:20", "yield-then-block:200", "block"];
    let mut expected: Vec<(&str, &str, &str)> =
        waits.iter().map(|w| ("iceoryx2", "free", *w)).collect();
    // A pair needs a second core; with one, its rows are skipped.
    let pair = !r["pair_core"].is_null();
    if pair {
        expected.extend(waits.iter().map(|w| ("iceoryx2", "pair", *w)));
    }
    expected.push(("unix-socket", "free", "blocking read"));
    assert_eq!(names(&rows), owned(&expected), "rows");
    for e in &rows {
        assert_eq!(e["latency"]["samples"], 500, "{e}");
        assert_eq!(e["processes"], 2, "{e}");
        assert!(e["handoff"].is_null(), "{e}");
        if e["layout"] == "pair" {
            assert_eq!(e["cores"], 1, "{e}");
        }
        check_percentiles(e);
    }
    // Without the lock-step there is nothing to compare the ping-pong with.
    assert!(r["ratios"]["steps_per_second"].is_null(), "{r}");
    assert!(r["ratios"]["handoff_p50"].is_null(), "{r}");
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("| transport | layout | wait |"), "{table}");
    assert_eq!(
        table.lines().filter(|l| l.starts_with("| ")).count(),
        1 + rows.len(),
        "{table}"
    );
    assert!(!table.contains("hand-off"), "{table}");
}

#[test]
fn a_short_lockstep_reports_each_layout_and_wait_with_its_handoff() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms", 0.5);
    let json = dir.path().join("y.json");
    let o = bench(&[
        "--skip-transports",
        "--scenario",
        s.to_str().unwrap(),
        "--json",
        "--out",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // `--json` prints what `--out` writes, and nothing else.
    let printed: Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stdout)));
    let r = report(&json);
    assert_eq!(printed, r);
    let rows = entries(&r);
    let pair = !r["pair_core"].is_null();
    let mut expected = vec![("in-process", "free", "none")];
    for (layout, wait) in [
        ("pair", "yield-then-block:200"),
        ("pair", "block"),
        ("pair", "spin-then-block:20"),
        ("free", "yield-then-block:200"),
        ("free", "spin-then-block:20"),
        ("free", "block"),
    ] {
        if pair || layout == "free" {
            expected.push(("lock-step", layout, wait));
        }
    }
    expected.push(("lock-step", "pinned", "block"));
    let default_layout = if pair { "pair" } else { "free" };
    // With the CSV monitor, then with the live terminal monitor.
    expected.push(("lock-step", default_layout, "yield-then-block:200"));
    expected.push(("lock-step", default_layout, "yield-then-block:200"));
    assert_eq!(names(&rows), owned(&expected), "rows");
    let monitors: Vec<(bool, Value)> = rows
        .iter()
        .map(|e| (e["monitored"].as_bool().unwrap(), e["monitor"].clone()))
        .collect();
    let n = rows.len();
    assert!(
        monitors[..n - 2].iter().all(|m| !m.0 && m.1.is_null()),
        "{monitors:?}"
    );
    assert_eq!(monitors[n - 2], (true, Value::from("csv")));
    assert_eq!(monitors[n - 1], (true, Value::from("tui")));
    let mut handoffs = Vec::new();
    for e in &rows {
        // 0.5 s of 0.5 ms steps.
        assert_eq!(e["latency"]["samples"], 1000, "{e}");
        assert_eq!(e["unit"], "step", "{e}");
        check_percentiles(e);
        if e["transport"] == "lock-step" {
            let h = &e["handoff"];
            assert!(h.is_object(), "no hand-off: {e}");
            check_latency(h, e);
            handoffs.push(h["samples"].as_u64().unwrap());
        } else {
            assert!(e["handoff"].is_null(), "{e}");
        }
    }
    // One hand-off per control step, the same steps in every run.
    assert!(handoffs[0] > 0 && handoffs[0] <= 1000, "{handoffs:?}");
    assert!(handoffs.iter().all(|&n| n == handoffs[0]), "{handoffs:?}");
    assert_eq!(rows[0]["processes"], 1);
    assert_eq!(rows[1]["processes"], 3);
    // The pinned run runs on one core; the monitored one counts the monitor's process.
    let pinned = &rows[rows.len() - 3];
    assert_eq!(
        (pinned["processes"].as_u64(), pinned["cores"].as_u64()),
        (Some(3), Some(1))
    );
    assert_eq!(rows[rows.len() - 2]["processes"], 4);
    assert_eq!(rows[rows.len() - 1]["processes"], 4);
    // The steps ratio needs only the lock-step; the hand-off ratio needs the ping-pong too.
    let ratios = &r["ratios"];
    assert_eq!(ratios["layout"], default_layout, "{ratios}");
    assert_eq!(ratios["wait"], "yield-then-block:200", "{ratios}");
    assert!(
        ratios["steps_per_second"].as_f64().unwrap() > 0.0,
        "{ratios}"
    );
    assert!(ratios["handoff_p50"].is_null(), "{ratios}");
}

#[test]
fn bad_input_is_refused_with_a_message() {
    let o = bench(&["--round-trips", "0", "--skip-lockstep"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--round-trips"), "{}", stderr(&o));
    let o = bench(&["--skip-transports", "--scenario", "no/such/scenario.toml"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("no/such/scenario.toml"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    let o = bench(&["--peer-timeout", "0", "--skip-lockstep"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--peer-timeout"), "{}", stderr(&o));
    let o = bench(&["--skip-lockstep", "--skip-transports"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--skip-transports"), "{}", stderr(&o));
    // Nothing measured, nothing printed: not even half a JSON document.
    let o = bench(&["--round-trips", "0", "--skip-lockstep", "--json"]);
    assert!(!o.status.success());
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

/// Running, not gone and not a zombie.
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| {
            !matches!(
                s.rsplit(')').next().unwrap_or("").split_whitespace().next(),
                Some("Z")
            )
        })
        .unwrap_or(false)
}

#[test]
fn the_echo_leaves_when_the_benchmark_is_killed() {
    // The first row of a benchmark far too long to finish, killed while it runs.
    let mut b = Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args(["bench", "--round-trips", "1000000000", "--skip-lockstep"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let echo = loop {
        if let Some(pid) = child_pid(b.id(), "bench-echo") {
            break pid;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "no echo started");
        std::thread::sleep(Duration::from_millis(5));
    };
    std::thread::sleep(Duration::from_millis(300));
    b.kill().unwrap();
    b.wait().unwrap();
    let killed = Instant::now();
    while alive(echo) {
        assert!(
            killed.elapsed() < Duration::from_secs(10),
            "the echo outlives the benchmark"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}
