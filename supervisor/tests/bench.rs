//! `supervisor bench`: the JSON report has a row per transport and wait strategy with sane
//! percentiles, a short lock-step runs, bad input is refused cleanly, and the echo child never
//! outlives a killed benchmark. No timing thresholds: speed belongs in the benchmark's output.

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

fn entries(json: &Path) -> Vec<Value> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    v["entries"].as_array().unwrap().clone()
}

/// Every percentile positive and p50 <= p90 <= p99 <= p99.9 <= p99.99 <= max.
fn check_percentiles(e: &Value) {
    let l = &e["latency"];
    let p: Vec<f64> = [
        "p50_us", "p90_us", "p99_us", "p999_us", "p9999_us", "max_us",
    ]
    .iter()
    .map(|k| l[k].as_f64().unwrap())
    .collect();
    assert!(p[0] > 0.0, "{e}");
    assert!(p.windows(2).all(|w| w[0] <= w[1]), "not monotonic: {e}");
    assert!(e["per_second"].as_f64().unwrap() > 0.0, "{e}");
}

#[test]
fn transports_report_a_row_per_transport_and_wait() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("x.json");
    let o = bench(&[
        "--round-trips",
        "2000",
        "--skip-lockstep",
        "--out",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = entries(&json);
    let names: Vec<(String, String)> = rows
        .iter()
        .map(|e| {
            (
                e["transport"].as_str().unwrap().to_string(),
                e["wait"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let expected = [
        ("iceoryx2", "spin"),
        ("iceoryx2", "spin-then-block:20"),
        ("iceoryx2", "block"),
        ("unix-socket", "blocking read"),
    ];
    assert_eq!(
        names,
        expected.map(|(t, w)| (t.to_string(), w.to_string())),
        "rows"
    );
    for e in &rows {
        assert_eq!(e["latency"]["samples"], 2000, "{e}");
        assert_eq!(e["processes"], 2, "{e}");
        check_percentiles(e);
    }
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("| transport | wait |"), "{table}");
    assert_eq!(table.lines().filter(|l| l.starts_with("| ")).count(), 5);
}

#[test]
fn a_short_lockstep_reports_each_wait_and_in_process() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_20ms", 0.5);
    let json = dir.path().join("y.json");
    let o = bench(&[
        "--skip-transports",
        "--scenario",
        s.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = entries(&json);
    let waits: Vec<&str> = rows.iter().map(|e| e["wait"].as_str().unwrap()).collect();
    assert_eq!(
        waits,
        [
            "none",
            "spin-then-block:20",
            "block",
            "spin-then-block:20, monitored",
            "block, pinned"
        ]
    );
    for e in &rows {
        // 0.5 s of 0.5 ms steps.
        assert_eq!(e["latency"]["samples"], 1000, "{e}");
        assert_eq!(e["unit"], "step", "{e}");
        check_percentiles(e);
    }
    assert_eq!(rows[0]["processes"], 1);
    assert_eq!(rows[1]["processes"], 3);
    // The monitored run counts the monitor's process; the pinned one runs on one core.
    assert_eq!(rows[3]["processes"], 4);
    assert_eq!(
        (rows[4]["processes"].as_u64(), rows[4]["cores"].as_u64()),
        (Some(3), Some(1))
    );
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
    // The spin row of a benchmark far too long to finish, killed while it runs.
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
