//! Studies at scale: `--jobs 2` writes the bytes of `--jobs 1` (in one process and as three
//! processes a case), and a study swept case by case, as separate processes in a random order,
//! collects into the tables of the one-command study.
//!
//! The studies are small (thesis cases cut to 1 s) so that the suite stays quick on a loaded
//! 2-core machine; what they check does not depend on the length: each case writes only its
//! own folder and the tables are written from the outcomes in case order.

mod common;

use common::{repo, scenario};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Seconds each case simulates.
const DURATION: f64 = 1.0;

fn supervisor(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: Output, what: &str) -> Output {
    assert!(
        o.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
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

/// A file's bytes without its wall-clock figures: `compare.csv`'s last column, the last cell
/// of the rows of a Markdown table whose header names the wall time (what
/// `scripts/output-digests.sh` strips too). Every other byte must agree.
fn deterministic_bytes(path: &Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap();
    let name = path.file_name().unwrap().to_string_lossy();
    if name == "compare.csv" {
        let t = text(&bytes);
        return t
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
            .collect::<String>()
            .into_bytes();
    }
    if name == "results.md" {
        let mut wall = false;
        let mut out = String::new();
        for l in text(&bytes).lines() {
            wall = l.starts_with('|') && (wall || l.contains("wall time"));
            if wall {
                let cut = l.trim_end_matches('|').rsplit_once('|').unwrap().0;
                out.push_str(cut);
            } else {
                out.push_str(l);
            }
            out.push('\n');
        }
        return out.into_bytes();
    }
    bytes
}

/// The files of `a` are in `b` with the same bytes (but for `timing.json` and the wall-time
/// columns); `b` holds nothing else but files named `extra`. Returns the files compared.
fn assert_same_outputs(a: &Path, b: &Path, extra: Option<&str>) -> BTreeSet<PathBuf> {
    let (fa, mut fb) = (files(a), files(b));
    if let Some(extra) = extra {
        fb.retain(|f| f.file_name().unwrap() != extra);
    }
    assert_eq!(
        fa,
        fb,
        "different files in {} and {}",
        a.display(),
        b.display()
    );
    let compared: BTreeSet<PathBuf> = fa
        .into_iter()
        .filter(|f| f.file_name().unwrap() != "timing.json")
        .collect();
    for f in &compared {
        assert!(
            deterministic_bytes(&a.join(f)) == deterministic_bytes(&b.join(f)),
            "{} differs",
            f.display()
        );
    }
    compared
}

/// `supervisor results` over one thesis case cut short, in a scenario directory of its own.
fn short_results_args(dir: &Path) -> Vec<String> {
    let scenarios = dir.join("scenarios");
    std::fs::create_dir_all(&scenarios).unwrap();
    scenario(&scenarios, "3dof_20ms", DURATION);
    [
        "--scenario-dir",
        scenarios.to_str().unwrap(),
        "--cases",
        "3dof_20ms",
        "--dead-times",
        "0.002",
    ]
    .map(String::from)
    .to_vec()
}

#[test]
fn results_with_two_jobs_writes_the_bytes_of_one_job() {
    let dir = tempfile::tempdir().unwrap();
    let study = short_results_args(dir.path());
    let study: Vec<&str> = study.iter().map(String::as_str).collect();
    let run = |out: &Path, jobs: &str| {
        let mut args = vec!["results", "--out", out.to_str().unwrap(), "--jobs", jobs];
        args.extend(&study);
        ok(supervisor(&args), &format!("results --jobs {jobs}"))
    };
    let (a, b) = (dir.path().join("one"), dir.path().join("two"));
    let one = run(&a, "1");
    let two = run(&b, "2");
    let compared = assert_same_outputs(&a, &b, None);
    // Not vacuous: the three parts' tables, the figures and every case's run (6 controllers,
    // the dead-time study's 5 adaptive and 3 baseline runs) were compared.
    for f in [
        "results.md",
        "compare/compare.csv",
        "compare/3dof_20ms/figures/yaw_rate.svg",
        "dead_time/sensitivity.csv",
        "dead_time/3dof_20ms/adaptive/actuator_2ms_aware/trace.csv",
    ] {
        assert!(compared.contains(Path::new(f)), "{f}");
    }
    let traces = compared.iter().filter(|f| f.ends_with("trace.csv")).count();
    assert_eq!(traces, 6 + 5 + 3);
    // The printed path differs by the directory only; stderr is not a terminal, so no progress
    // bar (nor anything else) is drawn on it.
    assert_eq!(
        text(&one.stdout).replace(a.to_str().unwrap(), "OUT"),
        text(&two.stdout).replace(b.to_str().unwrap(), "OUT")
    );
    assert_eq!(text(&one.stderr), "");
    assert_eq!(text(&two.stderr), "");
}

/// The sensitivity study the sweep tests run: 2 controllers × (nominal, 2 masses, `samples`
/// noise draws).
fn sensitivity_study(dir: &Path, samples: &str) -> Vec<String> {
    let s = scenario(dir, "3dof_16ms", DURATION);
    [
        s.to_str().unwrap(),
        "--mass-factors",
        "0.8,1.2",
        "--samples",
        samples,
    ]
    .map(String::from)
    .to_vec()
}

#[test]
fn cases_run_two_at_once_as_three_processes_each_write_the_bytes_of_one_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let study = sensitivity_study(dir.path(), "1");
    let (a, b) = (dir.path().join("one"), dir.path().join("two"));
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["sensitivity", "--out", out.to_str().unwrap()];
        args.extend(study.iter().map(String::as_str));
        args.extend(extra);
        ok(supervisor(&args), &format!("sensitivity {extra:?}"))
    };
    let one = run(&a, &["--jobs", "1"]);
    // Two cases at once, each its own supervisor, plant and controller over iceoryx2 under
    // its own service prefix: a shared service would mix two runs' samples (a protocol error,
    // or another case's trace).
    let two = run(&b, &["--jobs", "2", "--processes"]);
    let compared = assert_same_outputs(&a, &b, None);
    assert_eq!(
        compared.iter().filter(|f| f.ends_with("trace.csv")).count(),
        8
    );
    assert_eq!(text(&one.stdout), text(&two.stdout));
    assert_eq!(text(&one.stdout).lines().count(), 2 + 8);
    // Each case's trace is its own: the studies changed what ran.
    let nominal = std::fs::read(a.join("3dof_16ms/adaptive/nominal/trace.csv")).unwrap();
    let heavy = std::fs::read(a.join("3dof_16ms/adaptive/mass_x1.2/trace.csv")).unwrap();
    assert_ne!(nominal, heavy);
}

/// A permutation of `0..n` from `seed` (Fisher-Yates with xorshift64*).
fn shuffled(n: usize, seed: u64) -> Vec<usize> {
    let mut state = seed | 1;
    let mut next = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        state.wrapping_mul(0x2545_f491_4f6c_dd1d)
    };
    let mut v: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        v.swap(i, (next() % (i as u64 + 1)) as usize);
    }
    v
}

#[test]
fn a_study_swept_case_by_case_in_a_random_order_collects_the_one_command_tables() {
    let dir = tempfile::tempdir().unwrap();
    let study = sensitivity_study(dir.path(), "1");
    let study: Vec<&str> = study.iter().map(String::as_str).collect();
    let sweep = |extra: &[&str]| {
        let mut args = vec!["sweep", "sensitivity"];
        args.extend(&study);
        args.extend(extra);
        supervisor(&args)
    };

    let whole = dir.path().join("whole");
    let mut args = vec!["sensitivity", "--out", whole.to_str().unwrap()];
    args.extend(&study);
    let one_command = ok(supervisor(&args), "sensitivity");

    let listed = text(&ok(sweep(&["--list"]), "--list").stdout);
    let lines: Vec<&str> = listed.lines().collect();
    assert_eq!(lines.len(), 8, "{listed}");
    assert_eq!(lines[0], "0 3dof_16ms adaptive nominal");
    assert_eq!(lines[7], "7 3dof_16ms baseline noise_10pct_1");

    // The cases as separate processes, two at a time, in an order that changes from run to
    // run (printed, to replay a failure); the last one is held back.
    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    let order = shuffled(lines.len(), seed);
    println!("seed {seed}: cases in the order {order:?}");
    let swept = dir.path().join("swept");
    let out = swept.to_str().unwrap();
    let (held, first) = order.split_last().unwrap();
    for pair in first.chunks(2) {
        let children: Vec<_> = pair
            .iter()
            .map(|i| {
                let mut args = vec!["sweep", "sensitivity"];
                args.extend(&study);
                let i = i.to_string();
                args.extend(["--case", &i, "--out", out]);
                Command::new(env!("CARGO_BIN_EXE_supervisor"))
                    .args(&args)
                    .stdout(std::process::Stdio::piped())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for c in children {
            ok(c.wait_with_output().unwrap(), "--case");
        }
    }

    // One case missing: collect names it and fails, writing no table.
    let o = sweep(&["--collect", out]);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(
        err.contains(&format!(
            "1 of 8 cases have no outcome (sweep-case.json) in {out}: {held};"
        )),
        "{err}"
    );
    assert!(!swept.join("sensitivity.csv").exists());

    let i = held.to_string();
    let case = ok(sweep(&["--case", &i, "--out", out]), "--case");
    assert_eq!(
        text(&case.stdout).trim(),
        swept
            .join(lines[*held].split_once(' ').unwrap().1.replace(' ', "/"))
            .display()
            .to_string()
    );
    let collected = ok(sweep(&["--collect", out]), "--collect");
    assert_eq!(text(&collected.stdout), text(&one_command.stdout));
    let compared = assert_same_outputs(&whole, &swept, Some("sweep-case.json"));
    assert!(compared.contains(Path::new("sensitivity.csv")));
    assert_eq!(
        files(&swept)
            .iter()
            .filter(|f| f.ends_with("sweep-case.json"))
            .count(),
        8
    );

    // A case that is not there, and a definition that changed since the cases ran (one more
    // noise sample moves the baseline's cases along): refused, naming the file and the field.
    let err = text(&sweep(&["--case", "8", "--out", out]).stderr);
    assert!(
        err.contains("sensitivity has 8 cases (0 to 7), not a case 8"),
        "{err}"
    );
    let more = sensitivity_study(dir.path(), "2");
    let mut changed: Vec<&str> = vec!["sweep", "sensitivity"];
    changed.extend(more.iter().map(String::as_str));
    changed.extend(["--collect", out]);
    let o = supervisor(&changed);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(
        err.contains("3dof_16ms/baseline/nominal/sweep-case.json: field `index` is \"4\""),
        "{err}"
    );
    // Another seed draws other noise: the same cases by name, not by what they ran.
    let mut reseeded: Vec<&str> = vec!["sweep", "sensitivity"];
    reseeded.extend(&study);
    reseeded.extend(["--seed", "2", "--collect", out]);
    let err = text(&supervisor(&reseeded).stderr);
    assert!(
        err.contains("3dof_16ms/adaptive/noise_10pct_1/sweep-case.json: field `scenario_sha256`"),
        "{err}"
    );
}

#[test]
fn sweep_refuses_a_case_without_an_output_directory_and_two_steps_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let s = repo().join("scenarios/3dof_16ms.toml");
    let s = s.to_str().unwrap();
    let out = dir.path().to_str().unwrap();
    for args in [
        vec!["sweep", "compare", s, "--case", "0"],
        vec!["sweep", "compare", s, "--list", "--collect", out],
        vec!["sweep", "compare", s],
    ] {
        let o = supervisor(&args);
        assert!(!o.status.success(), "{args:?}");
        assert!(text(&o.stderr).contains("error"), "{args:?}");
    }
}

/// A stand-in for Slurm's `sbatch` on this machine: it runs an array job's tasks one after
/// another with `SLURM_ARRAY_TASK_ID` set (every index of `--array=<first>-<last>[%<max>]`),
/// any other job once, and prints a job id as `--parsable` does. What it checks is the deploy
/// scripts' own part: the count of cases, the index range, the arguments they pass on.
const FAKE_SBATCH: &str = r#"#!/bin/bash
set -euo pipefail
array=""
while [[ "$1" == --* ]]; do
  case "$1" in --array=*) array="${1#--array=}" ;; esac
  shift
done
script="$1"
shift
if [ -n "$array" ]; then
  range="${array%%\%*}"
  for i in $(seq "${range%-*}" "${range#*-}"); do
    SLURM_ARRAY_TASK_ID="$i" bash "$script" "$@" >/dev/null
  done
  echo 101
else
  bash "$script" "$@" > "$FAKE_SBATCH_OUT"
  echo 102
fi
"#;

#[test]
fn the_slurm_scripts_run_a_study_as_a_job_array_and_collect_its_tables() {
    let dir = tempfile::tempdir().unwrap();
    let study = sensitivity_study(dir.path(), "1");
    let study: Vec<&str> = study.iter().map(String::as_str).collect();
    let bin = dir.path().join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(&sbatch, FAKE_SBATCH).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );

    let whole = dir.path().join("whole");
    let mut args = vec!["sensitivity", "--out", whole.to_str().unwrap()];
    args.extend(&study);
    let one_command = ok(supervisor(&args), "sensitivity");

    let swept = dir.path().join("swept");
    let printed = dir.path().join("collect.out");
    let o = Command::new("bash")
        .arg(repo().join("deploy/slurm/submit.sh"))
        .arg(&swept)
        .arg("sensitivity")
        .args(&study)
        .env("PATH", path)
        .env("SUPERVISOR", env!("CARGO_BIN_EXE_supervisor"))
        .env("FAKE_SBATCH_OUT", &printed)
        .output()
        .unwrap();
    let o = ok(o, "submit.sh");
    assert_eq!(
        text(&o.stdout).trim(),
        format!(
            "8 cases: array job 101, collect job 102; tables in {}",
            swept.display()
        )
    );
    assert_eq!(
        std::fs::read_to_string(&printed).unwrap(),
        text(&one_command.stdout)
    );
    assert_same_outputs(&whole, &swept, Some("sweep-case.json"));
}
