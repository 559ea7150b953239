//! What the process-level tests share: thesis scenarios cut short, the supervisor binary, and
//! signals.
#![allow(dead_code)] // each test binary uses its own part of it

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A thesis case cut to `duration` seconds, written into `dir` (paths made absolute).
pub fn scenario(dir: &Path, case: &str, duration: f64) -> PathBuf {
    let text = std::fs::read_to_string(repo().join(format!("scenarios/{case}.toml"))).unwrap();
    let abs = |rel: &str| repo().join("scenarios").join(rel).display().to_string();
    let text = text
        .replace("duration = 10.0", &format!("duration = {duration:.1}"))
        .replace(
            "\"../vehicles/c3_fourteen_dof.toml\"",
            &format!("{:?}", abs("../vehicles/c3_fourteen_dof.toml")),
        )
        .replace(
            "\"../vehicles/c2_three_dof.toml\"",
            &format!("{:?}", abs("../vehicles/c2_three_dof.toml")),
        )
        .replace(
            "\"../controllers/fourteen_dof.toml\"",
            &format!("{:?}", abs("../controllers/fourteen_dof.toml")),
        )
        .replace(
            "\"../controllers/three_dof.toml\"",
            &format!("{:?}", abs("../controllers/three_dof.toml")),
        );
    let path = dir.join(format!("{case}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

pub fn command(scenario: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_supervisor"));
    c.arg("run").arg(scenario).arg("--out").arg(out).args(extra);
    c
}

pub fn run(scenario: &Path, out: &Path, extra: &[&str]) -> Output {
    command(scenario, out, extra).output().unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn same_files(a: &Path, b: &Path) {
    // trace.bin too, when the reference wrote one (a run does; a batch or a replay does not).
    let binary = a.join("trace.bin").is_file();
    let files: &[&str] = if binary {
        &["trace.csv", "summary.json", "trace.bin"]
    } else {
        &["trace.csv", "summary.json"]
    };
    for &f in files {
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

pub fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .arg(sig)
        .arg(pid.to_string())
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig} {pid}");
}

pub fn wait_exit(mut child: Child, limit: Duration) -> (Output, Duration) {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(start.elapsed() < limit, "the supervisor hangs");
        std::thread::sleep(Duration::from_millis(2));
    }
    (child.wait_with_output().unwrap(), start.elapsed())
}

/// The pid of a child of `parent` whose command line contains `role`.
pub fn child_pid(parent: u32, role: &str) -> Option<u32> {
    for entry in std::fs::read_dir("/proc").ok()? {
        let entry = entry.ok()?;
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // Field 4 of /proc/<pid>/stat, after the parenthesised command name, is the parent pid.
        let after = stat.rsplit(')').next().unwrap_or("");
        let ppid: u32 = after
            .split_whitespace()
            .nth(1)
            .and_then(|p| p.parse().ok())
            .unwrap_or(0);
        let cmdline = std::fs::read_to_string(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        if ppid == parent && cmdline.contains(role) {
            return Some(pid);
        }
    }
    None
}
