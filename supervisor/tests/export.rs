//! `supervisor export --mcap`: the file reads back with the mcap crate, with one message per
//! trace row and per step on each channel, the trace's numbers bit for bit, the events where
//! the scenario puts them, and a clear error (and no file) for a missing or damaged recording.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

mod common;
use common::*;

fn export(dir: &Path, mcap: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .arg("export")
        .arg(dir)
        .arg("--mcap")
        .arg(mcap)
        .args(extra)
        .output()
        .unwrap()
}

/// A message: its topic, log time and JSON.
type Message = (String, u64, serde_json::Value);
/// A channel by topic: its message encoding, schema encoding and schema.
type Channels = BTreeMap<String, (String, String, serde_json::Value)>;

/// Every message of the file, in file order; and the channels' encodings.
fn read(mcap: &Path) -> (Vec<Message>, Channels) {
    let bytes = std::fs::read(mcap).unwrap();
    let mut messages = Vec::new();
    let mut channels = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        channels.entry(m.channel.topic.clone()).or_insert_with(|| {
            (
                m.channel.message_encoding.clone(),
                schema.encoding.clone(),
                serde_json::from_slice(&schema.data).unwrap(),
            )
        });
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        messages.push((m.channel.topic.clone(), m.log_time, v));
    }
    (messages, channels)
}

fn count(messages: &[Message], topic: &str) -> usize {
    messages.iter().filter(|m| m.0 == topic).count()
}

/// Every key of `v` is a property of `schema` and every required property is there, down the
/// objects.
fn conforms(v: &serde_json::Value, schema: &serde_json::Value, at: &str) {
    let props = schema["properties"].as_object().unwrap();
    let obj = v
        .as_object()
        .unwrap_or_else(|| panic!("{at} is not an object"));
    for k in obj.keys() {
        assert!(props.contains_key(k), "{at}.{k} is not in the schema");
    }
    for r in schema["required"].as_array().unwrap() {
        assert!(obj.contains_key(r.as_str().unwrap()), "{at} lacks {r}");
    }
    for (k, p) in props {
        if let (Some(x), Some("object")) = (obj.get(k), p["type"].as_str()) {
            conforms(x, p, &format!("{at}.{k}"));
        }
    }
}

#[test]
fn a_run_exports_to_mcap_that_reads_back_with_its_numbers() {
    let dir = tempfile::tempdir().unwrap();
    // 5 s: the fault at 1 s (two events in one step), the grip at 4 s.
    let file = scenario(dir.path(), "14dof_20ms_combined_fault", 5.0);
    let out = dir.path().join("run");
    let o = run(&file, &out, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mcap = dir.path().join("run.mcap");
    let o = export(&out, &mcap, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    // 5 s of 0.5 ms steps: 10 000 steps, a row every 10 and the initial one: 1001 rows.
    assert!(
        said.contains("1001 rows of trace.csv and 10000 steps of trace.bin"),
        "{said}"
    );
    let (messages, channels) = read(&mcap);

    // Foxglove's JSON conventions on all ten channels.
    assert_eq!(channels.len(), 10, "{:?}", channels.keys());
    for (topic, (encoding, schema_encoding, schema)) in &channels {
        assert_eq!(encoding, "json", "{topic}");
        assert_eq!(schema_encoding, "jsonschema", "{topic}");
        assert_eq!(schema["type"], "object", "{topic}");
    }

    // One message per row and per record on each channel.
    for kind in ["state", "actuators", "virtual_control", "theta"] {
        assert_eq!(count(&messages, &format!("/trace/{kind}")), 1001, "{kind}");
        // The initial state and every step.
        assert_eq!(count(&messages, &format!("/steps/{kind}")), 10001, "{kind}");
    }
    // Three events of the scenario in the trace's count (two at 1 s, one at 4 s); in the steps,
    // two changes of the plant's secrets and the end.
    let events: Vec<_> = messages.iter().filter(|m| m.0 == "/trace/events").collect();
    assert_eq!(events.len(), 3);
    // A row counts the events applied by the steps before it: an event at t is in the first row
    // after t, 5 ms later.
    let t = |m: &Message| m.2["t"].as_f64().unwrap();
    assert!((t(events[0]) - 1.005).abs() < 1e-9, "{:?}", events[0]);
    assert!((t(events[1]) - 1.005).abs() < 1e-9, "{:?}", events[1]);
    assert!((t(events[2]) - 4.005).abs() < 1e-9, "{:?}", events[2]);
    assert_eq!(events[2].2["events_applied"], 3);
    let changes: Vec<_> = messages.iter().filter(|m| m.0 == "/steps/events").collect();
    assert_eq!(changes.len(), 3);
    // The first change acts from the step at t = 1 s: the rear-right motor and steering at 10 %.
    assert!((changes[0].2["t"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(changes[0].2["effectiveness"]["steer"][3], 0.1);
    assert_eq!(changes[0].2["effectiveness"]["wheel_torque"][3], 0.1);
    assert_eq!(changes[0].2["effectiveness"]["steer"][0], 1.0);
    assert_eq!(changes[1].2["grip"][0][1], 0.9);
    assert_eq!(changes[2].2["kind"], "end");
    assert_eq!(changes[2].2["completed"], true);

    // Every message conforms to its channel's schema.
    for (topic, _, v) in &messages {
        conforms(v, &channels[topic].2, topic);
    }

    // The numbers are the trace's, bit for bit, and the log time is the simulated time.
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let row: Vec<f64> = trace
        .lines()
        .nth(1 + 600) // t = 3 s, in the avoidance manoeuvre
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let states: Vec<_> = messages.iter().filter(|m| m.0 == "/trace/state").collect();
    let (_, time, state) = states[600];
    assert_eq!(*time, 3_000_000_000);
    for name in ["t", "x", "y", "vx", "yaw_rate", "side_slip"] {
        assert_eq!(state[name].as_f64().unwrap(), row[col(name)], "{name}");
    }
    assert_eq!(state["fz"][3].as_f64().unwrap(), row[col("fz_4")]);
    assert_eq!(
        state["reference"]["lateral_deviation"].as_f64().unwrap(),
        row[col("lateral_deviation")]
    );
    let actuators: Vec<_> = messages
        .iter()
        .filter(|m| m.0 == "/trace/actuators")
        .collect();
    assert_eq!(
        actuators[600].2["alloc_torque"][3].as_f64().unwrap(),
        row[col("alloc_torque_4")]
    );
    let theta: Vec<_> = messages.iter().filter(|m| m.0 == "/trace/theta").collect();
    assert_eq!(
        theta[600].2["theta_norm"].as_f64().unwrap(),
        row[col("theta_norm")]
    );
    assert!(
        row[col("theta_norm")] > 0.0,
        "the adaptive θ has moved by 3 s"
    );
    // The step record at the same time holds the same truth (the row is that step's).
    let step_states: Vec<_> = messages
        .iter()
        .filter(|m| m.0 == "/steps/state" && m.1 == 3_000_000_000)
        .collect();
    assert_eq!(step_states.len(), 1);
    assert_eq!(step_states[0].2["vx"], state["vx"]);

    // --rows-only: the five trace channels alone.
    let rows_only = dir.path().join("rows.mcap");
    let o = export(&out, &rows_only, &["--rows-only"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (messages, channels) = read(&rows_only);
    assert_eq!(channels.len(), 5);
    assert_eq!(count(&messages, "/trace/state"), 1001);
}

#[test]
fn a_missing_or_damaged_recording_is_a_clear_error_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("out.mcap");
    // The partial file is written beside the destination under a hidden unique name.
    let partial_left = || {
        std::fs::read_dir(dir.path()).unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".partial")
        })
    };

    // No trace at all.
    let o = export(&dir.path().join("nothing"), &mcap, &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("has no trace.csv"), "{}", stderr(&o));

    let file = scenario(dir.path(), "3dof_16ms", 0.2);
    let out = dir.path().join("run");
    let o = run(&file, &out, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let good = std::fs::read_to_string(out.join("trace.csv")).unwrap();

    // A number that is not one: the line and the column named.
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let mut fields: Vec<&str> = lines[5].split(',').collect();
    fields[5] = "fast";
    lines[5] = fields.join(",");
    std::fs::write(out.join("trace.csv"), lines.join("\n") + "\n").unwrap();
    let o = export(&out, &mcap, &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("trace.csv: line 6, column vx: `fast` is not a number"),
        "{}",
        stderr(&o)
    );
    assert!(!mcap.exists() && !partial_left());

    // A header that is not a trace's.
    std::fs::write(
        out.join("trace.csv"),
        good.replacen("t,step,x", "t,step,z", 1),
    )
    .unwrap();
    let o = export(&out, &mcap, &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("trace.csv: line 1: missing column `x`"),
        "{}",
        stderr(&o)
    );

    // A row cut short (a run killed mid-write).
    let cut = &good[..good.len() - 40];
    std::fs::write(out.join("trace.csv"), cut).unwrap();
    let o = export(&out, &mcap, &["--rows-only"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("trace.csv: line"), "{}", stderr(&o));

    // A binary trace cut short: the reader's own message (file and records).
    std::fs::write(out.join("trace.csv"), &good).unwrap();
    let bin = std::fs::read(out.join("trace.bin")).unwrap();
    std::fs::write(out.join("trace.bin"), &bin[..bin.len() / 2]).unwrap();
    let o = export(&out, &mcap, &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("trace.bin") && stderr(&o).contains("whole record"),
        "{}",
        stderr(&o)
    );
    assert!(!mcap.exists() && !partial_left());

    // The good trace with the damaged binary left out exports.
    let o = export(&out, &mcap, &["--rows-only"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(mcap.exists());
}

/// What the destination holds: its file type and, for a regular file, its bytes.
fn holds(path: &Path) -> (String, Option<Vec<u8>>) {
    let m = std::fs::symlink_metadata(path).unwrap();
    let bytes = m
        .file_type()
        .is_file()
        .then(|| std::fs::read(path).unwrap());
    (format!("{:?}", m.file_type()), bytes)
}

#[test]
fn export_never_writes_over_a_fifo_a_directory_an_outside_symlink_or_the_run_itself() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "3dof_16ms", 0.2);
    let out = dir.path().join("run");
    let o = run(&file, &out, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));

    let fifo = dir.path().join("fifo");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let folder = dir.path().join("folder.mcap");
    std::fs::create_dir(&folder).unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    let victim = elsewhere.path().join("victim");
    std::fs::write(&victim, b"keep me").unwrap();
    let link = dir.path().join("link.mcap");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let to_trace = dir.path().join("to_trace.mcap");
    std::os::unix::fs::symlink(out.join("trace.csv"), &to_trace).unwrap();

    // Each refused with its reason, and left as it was (the FIFO a FIFO, the recording intact).
    let cases: [(&Path, &str); 6] = [
        (&fifo, "refusing to write over a FIFO"),
        (&folder, "refusing to write over a directory"),
        (&link, "refusing to write through a symlink"),
        (&out.join("trace.csv"), "which this command reads"),
        (&out.join("trace.bin"), "which this command reads"),
        (&to_trace, "refusing to write through a symlink"),
    ];
    for (path, reason) in cases {
        let before = holds(path);
        let o = export(&out, path, &[]);
        assert!(!o.status.success(), "{}: exported", path.display());
        assert!(
            stderr(&o).contains(reason),
            "{}: {}",
            path.display(),
            stderr(&o)
        );
        assert_eq!(holds(path), before, "{} changed", path.display());
    }
    assert_eq!(std::fs::read(&victim).unwrap(), b"keep me");
    // The run still exports: its recording was not touched.
    let o = export(&out, &dir.path().join("fine.mcap"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));

    // An existing regular file is replaced, as --help says.
    let old = dir.path().join("old.mcap");
    std::fs::write(&old, b"old").unwrap();
    let o = export(&out, &old, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&old).unwrap(),
        std::fs::read(dir.path().join("fine.mcap")).unwrap()
    );
}
