//! `trace.bin` as hostile input: whatever bytes a recording holds, replay gives an error that is a
//! sentence naming the file (and the record), or the exact replay; never a panic, an abort, an
//! allocation the file asks for, or a recorded value at a plant. And a recording is replayed only
//! from the files that made it: an edited scenario is refused.

use simulation::record::binary::{self, BinaryWriter, Header, Record};
use simulation::replay::{self, ReplayError};
use simulation::run::{self, Controls, Outputs};
use simulation::step::{StepFailed, StepRequest, Stepper};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A thesis case cut to `duration` seconds, written into `dir` with its paths made absolute.
fn scenario_file(dir: &Path, case: &str, duration: f64) -> PathBuf {
    let text = std::fs::read_to_string(repo().join(format!("scenarios/{case}.toml"))).unwrap();
    let abs = |rel: &str| {
        format!(
            "{:?}",
            repo().join("scenarios").join(rel).display().to_string()
        )
    };
    let mut text = text.replace("duration = 10.0", &format!("duration = {duration}"));
    for rel in [
        "../vehicles/c3_fourteen_dof.toml",
        "../vehicles/c2_three_dof.toml",
        "../controllers/fourteen_dof.toml",
        "../controllers/three_dof.toml",
    ] {
        text = text.replace(&format!("\"{rel}\""), &abs(rel));
    }
    let path = dir.join(format!("{case}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Records `case` cut to 0.5 s: the scenario file and the run's output directory.
fn recorded(dir: &Path, case: &str) -> (PathBuf, PathBuf) {
    let file = scenario_file(dir, case, 0.5);
    let s = simulation::scenario::Scenario::from_file(&file).unwrap();
    let out = dir.join("recorded");
    run::run(&s, &out).unwrap();
    (file, out)
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

/// What one replay of `bin` gave: `check`, then `to_csv` into `out`; a panic is a failure.
fn replay_both(bin: &Path, out: &Path) -> (Result<u64, String>, Result<(), String>) {
    let checked = catch_unwind(AssertUnwindSafe(|| replay::check(bin)))
        .unwrap_or_else(|_| panic!("replay --check panicked on {}", bin.display()));
    let replayed = catch_unwind(AssertUnwindSafe(|| replay::to_csv(bin, out)))
        .unwrap_or_else(|_| panic!("replay --out panicked on {}", bin.display()));
    (
        checked.map(|c| c.steps).map_err(|e| e.to_string()),
        replayed.map(|_| ()).map_err(|e| e.to_string()),
    )
}

/// An error is one sentence that names the file, in words, not a Debug structure.
fn is_a_sentence_naming(err: &str, bin: &Path) -> bool {
    err.starts_with(&bin.display().to_string())
        && !err.contains('\n')
        && !err.contains(" { ")
        && !err.contains("Error {")
        && !err.contains("Some(")
}

/// `bytes` as a recording at `bin`: an error naming it from both replays (and no outputs from
/// `--out`), or exactly the original's replay.
fn error_or_exact(bin: &Path, bytes: &[u8], original: &Path, what: &str) -> Option<String> {
    error_or_exact_then(bin, bytes, original, what, false)
}

/// [`error_or_exact`]; `outputs`: a refusal by `--out` may leave outputs (a forged recording
/// whose numbers pass every check but do not end as the recorded run did).
fn error_or_exact_then(
    bin: &Path,
    bytes: &[u8],
    original: &Path,
    what: &str,
    outputs: bool,
) -> Option<String> {
    std::fs::write(bin, bytes).unwrap();
    let out = bin.with_extension("out");
    let _ = std::fs::remove_dir_all(&out);
    match replay_both(bin, &out) {
        (Err(a), Err(b)) => {
            assert!(is_a_sentence_naming(&a, bin), "{what}: --check said: {a}");
            assert!(is_a_sentence_naming(&b, bin), "{what}: --out said: {b}");
            assert!(
                outputs || !out.join("trace.csv").exists(),
                "{what}: a refused recording wrote outputs"
            );
            Some(a)
        }
        (Ok(_), Ok(())) => {
            for f in ["trace.csv", "summary.json"] {
                assert!(read(&out.join(f)) == read(&original.join(f)), "{what}: {f}");
            }
            None
        }
        (a, b) => panic!("{what}: --check gave {a:?} and --out {b:?}"),
    }
}

#[test]
fn a_recording_replays_to_the_same_bytes_and_checks_against_a_rerun() {
    let dir = tempfile::tempdir().unwrap();
    let (_, original) = recorded(dir.path(), "14dof_13ms");
    let bin = original.join("trace.bin");
    let checked = replay::check(&bin).unwrap();
    assert_eq!(
        (checked.steps, checked.planned, checked.stopped),
        (1000, 1000, None)
    );
    let out = dir.path().join("replayed");
    replay::to_csv(&bin, &out).unwrap();
    for f in ["trace.csv", "summary.json", "trace.bin"] {
        assert!(read(&out.join(f)) == read(&original.join(f)), "{f}");
    }
    // The layout: the magic, the version, then frames (one a step).
    let bytes = read(&bin);
    assert_eq!(&bytes[..8], b"VDYNTRC1");
    assert_eq!(u32::from(bytes[8]), binary::FORMAT_VERSION);
    let (header, records) = binary::read(&bin).unwrap();
    assert_eq!(header.steps, 1000);
    assert_eq!(
        records.len(),
        1002,
        "the initial state, 1000 steps, the end"
    );
}

#[test]
fn truncated_flipped_and_forged_bytes_are_errors_naming_the_file_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let (_, original) = recorded(dir.path(), "14dof_13ms");
    let good = read(&original.join("trace.bin"));
    let bin = dir.path().join("mutated.bin");
    let n = good.len();

    // Cut at every byte of the prelude and the header, then at offsets through the records.
    let mut cuts: Vec<usize> = (0..200).collect();
    cuts.extend((200..n).step_by(n / 97));
    cuts.extend([n - 12, n - 11, n - 10, n - 2, n - 1]);
    for cut in cuts {
        let err = error_or_exact(&bin, &good[..cut], &original, &format!("cut at {cut}"))
            .unwrap_or_else(|| panic!("a recording cut at byte {cut} replayed"));
        if cut >= 200 {
            assert!(
                err.contains("truncated") && err.contains("whole record"),
                "{err}"
            );
        }
    }

    // One bit flipped, at offsets through the whole file.
    let mut offsets: Vec<usize> = (0..120).collect();
    offsets.extend((120..n).step_by(n / 150));
    offsets.extend(n - 12..n);
    for (i, at) in offsets.into_iter().enumerate() {
        let mut bytes = good.clone();
        bytes[at] ^= 1 << (i % 8);
        if let Some(err) = error_or_exact(&bin, &bytes, &original, &format!("bit flip at {at}"))
            && at >= 9
        {
            assert!(
                err.contains("damaged") || err.contains("truncated"),
                "{err}"
            );
        }
    }

    let mut forged: Vec<(&str, Vec<u8>, &str)> = Vec::new();
    // The 18 bytes: the magic and a huge length prefix.
    let mut huge = b"VDYNTRC1".to_vec();
    huge.extend([0xff; 10]);
    forged.push(("magic + huge prefix", huge, "format version"));
    let mut header_len = good.clone();
    header_len[9..13].copy_from_slice(&u32::MAX.to_le_bytes());
    forged.push(("huge header length", header_len, "more than the limit"));
    let header_bytes = u32::from_le_bytes(good[9..13].try_into().unwrap()) as usize;
    let first = 9 + 8 + header_bytes;
    let mut record_len = good.clone();
    record_len[first..first + 4].copy_from_slice(&0x4000_0000u32.to_le_bytes());
    forged.push(("huge record length", record_len, "more than the limit"));
    let mut magic = good.clone();
    magic[..8].copy_from_slice(b"NOTATRC1");
    forged.push(("wrong magic", magic, "does not start with VDYNTRC1"));
    let mut v99 = good.clone();
    v99[8] = 99;
    forged.push(("version 99", v99, "format version 99"));
    let mut v1 = good.clone();
    v1[8] = 1;
    forged.push(("version 1", v1, "format version 1,"));
    let mut trailing = good.clone();
    trailing.extend(b"more");
    forged.push(("bytes after the end", trailing, "follow its end record"));
    forged.push(("empty", Vec::new(), "not a binary trace"));
    // The second record (step 0) repeated in place of the third: its checksum is of its place.
    let frame_len =
        |at: usize| 8 + u32::from_le_bytes(good[at..at + 4].try_into().unwrap()) as usize;
    let s0 = first + frame_len(first);
    let s1_len = frame_len(s0);
    let mut repeated = good[..s0 + s1_len].to_vec();
    repeated.extend_from_slice(&good[s0..s0 + s1_len]);
    repeated.extend_from_slice(&good[s0 + 2 * s1_len..]);
    forged.push(("a record repeated", repeated, "checksum"));
    let mut dropped = good[..s0].to_vec();
    dropped.extend_from_slice(&good[s0 + s1_len..]);
    forged.push(("a record dropped", dropped, "checksum"));
    for (what, bytes, says) in forged {
        let err = error_or_exact(&bin, &bytes, &original, what)
            .unwrap_or_else(|| panic!("{what} replayed"));
        assert!(err.contains(says), "{what}: {err}");
    }
}

/// Rewrites the recording at `from` into `to` record by record through `edit`, with valid
/// checksums: what a careless or hostile program could write.
fn forge(
    from: &Path,
    to: &Path,
    header: impl FnOnce(&mut Header),
    edit: impl Fn(&mut Vec<Record>),
) {
    let (mut h, mut records) = binary::read(from).unwrap();
    header(&mut h);
    edit(&mut records);
    let mut w = BinaryWriter::create(to, &h).unwrap();
    for r in &records {
        w.write(r).unwrap();
    }
    w.finish().unwrap();
}

fn step_mut(
    records: &mut [Record],
    k: usize,
) -> (
    &mut StepRequest,
    &mut plant::TruthState,
    &mut controller::Telemetry,
) {
    match &mut records[k + 1] {
        Record::Step {
            request,
            truth,
            telemetry,
        } => (request, truth, telemetry),
        _ => panic!("record {} is not a step", k + 1),
    }
}

#[test]
fn forged_values_with_valid_checksums_are_refused_before_they_reach_the_plant() {
    let dir = tempfile::tempdir().unwrap();
    let (_, original) = recorded(dir.path(), "14dof_13ms");
    let good = original.join("trace.bin");
    let bin = dir.path().join("forged.bin");
    type Edit = Box<dyn Fn(&mut Vec<Record>)>;
    let cases: Vec<(&str, Edit)> = vec![
        (
            "outside [0, 1]",
            Box::new(|r| step_mut(r, 10).0.secrets.effectiveness.steer[1] = 1.5),
        ),
        (
            "outside [0, 1]",
            Box::new(|r| step_mut(r, 10).0.secrets.effectiveness.wheel_torque[0] = f64::NAN),
        ),
        (
            "outside [0, 2]",
            Box::new(|r| step_mut(r, 10).0.secrets.grip[2][1] = 2.5),
        ),
        (
            "outside [0, 2]",
            Box::new(|r| step_mut(r, 10).0.secrets.grip[0][0] = f64::INFINITY),
        ),
        (
            "consecutive from 0",
            Box::new(|r| step_mut(r, 10).0.step = 12),
        ),
        ("not k·h", Box::new(|r| step_mut(r, 10).0.time += 1e-12)),
        (
            "not a finite number",
            Box::new(|r| step_mut(r, 10).0.driver.front_steer = f64::NAN),
        ),
        (
            "not a finite number",
            Box::new(|r| step_mut(r, 10).1.state[3] = f64::NAN),
        ),
        (
            "not a finite number",
            Box::new(|r| step_mut(r, 10).2.actuators[7] = f64::INFINITY),
        ),
        ("numbered step", Box::new(|r| step_mut(r, 10).1.step = 3)),
        ("truth's time", Box::new(|r| step_mut(r, 10).1.time = 0.0)),
        (
            "consecutive from 0",
            Box::new(|r| {
                r.remove(11);
            }),
        ),
        ("a second initial state", Box::new(|r| r[5] = r[0].clone())),
        (
            "starts with the initial state",
            Box::new(|r| {
                r.remove(0);
            }),
        ),
        (
            "completed, after 999 of 1000 steps",
            Box::new(|r| {
                r.remove(1000);
            }),
        ),
        (
            "did not complete, without why",
            Box::new(|r| {
                *r.last_mut().unwrap() = Record::End {
                    completed: false,
                    error: None,
                }
            }),
        ),
        (
            "a step beyond the scenario's 1000 steps",
            Box::new(|r| {
                let mut extra = r[1000].clone();
                if let Record::Step { request, truth, .. } = &mut extra {
                    request.step = 1000;
                    request.time = 1000.0 * 0.0005;
                    truth.step = 1001;
                    truth.time = 1001.0 * 0.0005;
                }
                r.insert(1001, extra);
            }),
        ),
        (
            "truncated: it holds 1001 whole records",
            Box::new(|r| {
                r.pop();
            }),
        ),
        (
            "follow its end record",
            Box::new(|r| {
                let end = r.last().unwrap().clone();
                r.push(end);
            }),
        ),
        // The right step number and time but another control flag: the scenario asks otherwise.
        (
            "not what the scenario asks",
            Box::new(|r| {
                let q = step_mut(r, 10).0;
                q.control = !q.control;
            }),
        ),
    ];
    for (says, edit) in cases {
        forge(&good, &bin, |_| {}, edit);
        let err = error_or_exact(&bin, &read(&bin), &original, says)
            .unwrap_or_else(|| panic!("{says}: the forged recording replayed"));
        assert!(err.contains(says), "{says}: {err}");
    }

    // Huge but finite numbers pass the range checks; replay still must not panic on them.
    forge(
        &good,
        &bin,
        |_| {},
        |r| {
            let t = step_mut(r, 500).1;
            for x in t.state.iter_mut() {
                *x = 1e300;
            }
            t.tires.fz = [1e308; 4];
        },
    );
    if let Some(err) = error_or_exact_then(&bin, &read(&bin), &original, "huge values", true) {
        assert!(
            err.contains("differs from the recording at step 500"),
            "{err}"
        );
    }

    // The header: another digest, an unknown controller, a scenario that is no file.
    type HeaderEdit = Box<dyn FnOnce(&mut Header)>;
    let headers: Vec<(&str, HeaderEdit)> = vec![
        (
            "changed since the recording",
            Box::new(|h| h.digest[0] ^= 1),
        ),
        (
            "does not know",
            Box::new(|h| h.controller = "oracle".into()),
        ),
        (
            "is not a regular file",
            Box::new(|h| h.scenario_file = "/dev/zero".into()),
        ),
        (
            "cannot be rebuilt",
            Box::new(|h| h.scenario_file = "/nonexistent.toml".into()),
        ),
        (
            "changed in memory",
            Box::new(|h| h.modified = Some("mass set".into())),
        ),
        ("it says 999 steps", Box::new(|h| h.steps = 999)),
    ];
    for (says, header) in headers {
        forge(&good, &bin, header, |_| {});
        let err = error_or_exact(&bin, &read(&bin), &original, says)
            .unwrap_or_else(|| panic!("{says}: the forged recording replayed"));
        assert!(err.contains(says), "{says}: {err}");
    }
}

#[test]
fn a_scenario_edited_since_the_recording_is_refused_by_check_and_out() {
    let dir = tempfile::tempdir().unwrap();
    // 0.5 s of the 13 m/s case with a fault and a grip loss within it.
    let file = scenario_file(dir.path(), "14dof_13ms", 0.5);
    let events = "\n[[event]]\ntime = 0.25\nkind = \"effectiveness\"\nactuator = \"torque\"\n\
                  wheels = [4]\nfactor = 0.1\n\n[[event]]\ntime = 0.3\nkind = \"grip\"\n\
                  wheels = [1, 2]\nlateral = 0.9\n";
    let text = std::fs::read_to_string(&file).unwrap() + events;
    std::fs::write(&file, &text).unwrap();
    let s = simulation::scenario::Scenario::from_file(&file).unwrap();
    let original = dir.path().join("recorded");
    run::run(&s, &original).unwrap();
    let bin = original.join("trace.bin");
    assert_eq!(replay::check(&bin).unwrap().steps, 1000);
    let edits = [
        ("amplitude_deg = 4.0", "amplitude_deg = 4.5"),
        ("factor = 0.1", "factor = 0.2"),
        ("lateral = 0.9", "lateral = 0.8"),
        ("initial_speed = 13.0", "initial_speed = 13.5"),
    ];
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        std::fs::write(&file, text.replacen(from, to, 1)).unwrap();
        let out = dir.path().join("edited");
        let (a, b) = replay_both(&bin, &out);
        for err in [a.unwrap_err(), b.unwrap_err()] {
            assert!(
                is_a_sentence_naming(&err, &bin)
                    && err.contains("changed since the recording")
                    && err.contains(&file.display().to_string()),
                "{to}: {err}"
            );
        }
    }
    // A comment is no change of the run: the recording replays.
    std::fs::write(&file, format!("# a note\n{text}")).unwrap();
    assert_eq!(replay::check(&bin).unwrap().steps, 1000);
}

/// A stepper that stops the run (as Ctrl-C does) after `after` steps.
struct StopAfter {
    inner: simulation::in_process::InProcess,
    stop: Arc<AtomicBool>,
    after: u64,
}

impl Stepper for StopAfter {
    fn initial(&mut self) -> plant::TruthState {
        self.inner.initial()
    }
    fn step(
        &mut self,
        r: &StepRequest,
    ) -> Result<(plant::TruthState, controller::Telemetry), StepFailed> {
        if r.step + 1 == self.after {
            self.stop.store(true, Ordering::Relaxed);
        }
        self.inner.step(r)
    }
}

#[test]
fn a_recording_of_a_run_that_stopped_replays_to_its_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(dir.path(), "14dof_13ms", 0.5);
    let s = simulation::scenario::Scenario::from_file(&file).unwrap();
    let controls = Controls::default();
    let mut stepper = StopAfter {
        inner: simulation::in_process::InProcess::new(&s).unwrap(),
        stop: controls.stop.clone(),
        after: 321,
    };
    let original = dir.path().join("stopped");
    run::run_stepper(
        &s,
        &original,
        &mut stepper,
        &controls,
        &mut (),
        Outputs::WithBinary,
    )
    .unwrap_err();
    let bin = original.join("trace.bin");
    let checked = replay::check(&bin).unwrap();
    assert_eq!(checked.steps, 321);
    assert!(checked.stopped.unwrap().contains("interrupted"));
    let out = dir.path().join("replayed");
    match replay::to_csv(&bin, &out) {
        Err(e @ ReplayError::Incomplete { .. }) => {
            let e = e.to_string();
            assert!(
                e.contains("after 321 steps") && e.contains("interrupted"),
                "{e}"
            );
        }
        other => panic!("expected an incomplete replay, got {other:?}"),
    }
    for f in ["trace.csv", "summary.json", "trace.bin"] {
        assert!(read(&out.join(f)) == read(&original.join(f)), "{f}");
    }
}
