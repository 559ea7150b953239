//! `supervisor replay` and `supervisor run --no-trace-bin` from the command line: a damaged,
//! truncated or forged `trace.bin` and an edited scenario are refused with one sentence naming
//! the file and exit code 1 (never a panic, an abort or a signal); a good one replays exactly.

mod common;

use common::{run, same_files, scenario, stderr};
use std::path::Path;
use std::process::{Command, Output};

fn replay(bin: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .arg("replay")
        .arg(bin)
        .args(extra)
        .output()
        .unwrap()
}

/// Refused as a user error: exit code 1 (not a signal, not a panic's 101), one line on stderr
/// that names the file, no Debug structure.
fn refused(o: &Output, bin: &Path, what: &str) -> String {
    let err = stderr(o);
    let line = err.trim_end();
    assert_eq!(o.status.code(), Some(1), "{what}: {err}");
    assert!(
        line.starts_with(&format!("error: {}: ", bin.display()))
            && !line.contains('\n')
            && !line.contains("panicked")
            && !line.contains(" { ")
            && !line.contains("Some("),
        "{what}: {err}"
    );
    line.to_string()
}

#[test]
fn damaged_recordings_and_edited_scenarios_are_refused_in_one_sentence() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_13ms", 0.5);
    let recorded = dir.path().join("recorded");
    let o = run(&s, &recorded, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bin = recorded.join("trace.bin");
    let replayed = dir.path().join("replayed");
    let o = replay(&bin, &["--check", "--out", replayed.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("1000 steps, every one the same bits"),
        "{said}"
    );
    same_files(&recorded, &replayed);

    let good = std::fs::read(&bin).unwrap();
    let n = good.len();
    let bad = dir.path().join("bad.bin");
    let mut cases: Vec<(String, Vec<u8>, &str)> = Vec::new();
    // The 18 bytes: the magic and a huge length prefix.
    let mut huge = b"VDYNTRC1".to_vec();
    huge.extend([0xff; 10]);
    cases.push(("huge prefix".into(), huge, "format version"));
    let mut v99 = good.clone();
    v99[8] = 99;
    cases.push(("version 99".into(), v99, "format version 99"));
    let mut magic = good.clone();
    magic[0] = b'X';
    cases.push(("wrong magic".into(), magic, "not a binary trace"));
    // The 1,000-byte cut, and cuts through the steps and the end record.
    for cut in [1000, n / 3, n / 2 + 7, n - 5] {
        cases.push((format!("cut at {cut}"), good[..cut].to_vec(), "truncated"));
    }
    for (i, at) in (200..n).step_by(n / 12).enumerate() {
        let mut flipped = good.clone();
        flipped[at] ^= 1 << (i % 8);
        cases.push((format!("bit flip at {at}"), flipped, "damaged"));
    }
    for (what, bytes, says) in &cases {
        std::fs::write(&bad, bytes).unwrap();
        for extra in [
            &["--check"][..],
            &["--out", dir.path().join("o").to_str().unwrap()],
        ] {
            let line = refused(&replay(&bad, extra), &bad, what);
            assert!(line.contains(says), "{what}: {line}");
        }
    }

    // An edit of the steering amplitude: the recording is not of this scenario any more.
    let text = std::fs::read_to_string(&s).unwrap();
    std::fs::write(
        &s,
        text.replace("amplitude_deg = 4.0", "amplitude_deg = 4.5"),
    )
    .unwrap();
    let line = refused(&replay(&bin, &["--check"]), &bin, "edited scenario");
    assert!(line.contains("changed since the recording"), "{line}");
    std::fs::write(&s, text).unwrap();
    assert!(replay(&bin, &["--check"]).status.success());
}

#[test]
fn no_trace_bin_keeps_the_other_outputs_and_removes_an_older_trace_bin() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "14dof_13ms", 0.5);
    let with = dir.path().join("with");
    let o = run(&s, &with, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // One process and three: the same trace.csv and summary.json, and no trace.bin, not even the
    // one an earlier run left in the directory.
    for extra in [&["--in-process"][..], &["--wait", "block"]] {
        let without = dir.path().join("without");
        std::fs::create_dir_all(&without).unwrap();
        std::fs::copy(with.join("trace.bin"), without.join("trace.bin")).unwrap();
        let o = run(&s, &without, &[extra, &["--no-trace-bin"]].concat());
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        assert!(!without.join("trace.bin").exists(), "{extra:?}");
        same_files(&without, &with);
    }
}
