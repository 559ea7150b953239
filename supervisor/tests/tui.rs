//! The live terminal monitor (`supervisor monitor --tui`), headless: ratatui's `TestBackend`
//! draws exactly the frames a terminal would show. The samples come from a real run, through
//! the same update the live monitor uses ([`MonitorView::ingest`]); one test attaches to a
//! running run as the live monitor does.

use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use runtime::wire::{MonitorSample, run_state};
use simulation::record::trace::LoopRow;
use simulation::run::Observer;
use simulation::scenario::Scenario;
use std::path::Path;
use std::process::Stdio;
use std::time::Duration;
use supervisor::tools::tui::draw::draw;
use supervisor::tools::tui::keys::{Action, apply};
use supervisor::tools::tui::live::{WatchOptions, watch};
use supervisor::tools::tui::view::{MAX_POINTS, MonitorView, Panel, RunEnd};

mod common;
use common::*;

/// Every sample a run's monitor publisher would send, in order (the run's rows, then its end).
struct Recorder {
    template: MonitorSample,
    samples: Vec<MonitorSample>,
}

impl Observer for Recorder {
    fn row(&mut self, truth: &plant::TruthState, row: &LoopRow) {
        self.push(run_state::RUNNING, truth, row);
    }
    fn end(&mut self, completed: bool, truth: &plant::TruthState, row: &LoopRow) {
        let state = if completed {
            run_state::COMPLETED
        } else {
            run_state::STOPPED
        };
        self.push(state, truth, row);
    }
}

impl Recorder {
    fn push(&mut self, state: u32, truth: &plant::TruthState, row: &LoopRow) {
        let mut s = self.template;
        s.state = state;
        s.truth = *truth;
        s.row = row.values();
        // A made-up pace (the wall clock is not deterministic): 2 µs a step.
        s.step_wall_time = 2e-6;
        self.samples.push(s);
    }
}

/// The monitor samples of the 14-DOF 20 m/s case cut to `duration` s, run in this process.
fn samples(dir: &Path, duration: f64) -> (Scenario, Vec<MonitorSample>) {
    let file = scenario(dir, "14dof_20ms", duration);
    let s = Scenario::from_file(&file).unwrap();
    let out = dir.join("run");
    let mut rec = Recorder {
        template: runtime::monitor::sample_template(&s, &out),
        samples: Vec::new(),
    };
    let mut stepper = simulation::in_process::InProcess::new(&s).unwrap();
    simulation::run::run_stepper(
        &s,
        &out,
        &mut stepper,
        &simulation::run::Controls::default(),
        &mut rec,
        simulation::run::Outputs::WithoutBinary,
    )
    .unwrap();
    (s, rec.samples)
}

/// The buffer's rows as text.
fn rows(b: &Buffer) -> Vec<String> {
    (0..b.area.height)
        .map(|y| {
            (0..b.area.width)
                .map(|x| b[(x, y)].symbol())
                .collect::<String>()
        })
        .collect()
}

fn frame(view: &MonitorView) -> Vec<String> {
    let mut t = Terminal::new(TestBackend::new(140, 40)).unwrap();
    t.draw(|f| draw(f, view)).unwrap();
    rows(t.backend().buffer())
}

fn contains(screen: &[String], text: &str) -> bool {
    screen.iter().any(|l| l.contains(text))
}

/// Braille cells (U+2800..U+28FF, a Chart's line marker) in rows `from..to`, columns `x0..x1`.
fn braille(screen: &[String], rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) -> usize {
    screen[rows]
        .iter()
        .flat_map(|l| l.chars().skip(cols.start).take(cols.len()))
        .filter(|c| ('\u{2801}'..='\u{28ff}').contains(c))
        .count()
}

#[test]
fn the_first_frames_show_the_run_as_its_samples_describe_it() {
    let dir = tempfile::tempdir().unwrap();
    let (s, samples) = samples(dir.path(), 2.0);
    // 2 s of 0.5 ms steps, a row every 10 steps and the initial row: 401 rows, then the end.
    assert_eq!(samples.len(), 402);
    let mut view = MonitorView::new(MonitorView::header_of(&samples[0]));

    // Before any row: the names and the wait.
    let screen = frame(&view);
    assert!(
        contains(&screen, "14dof_20ms · adaptive controller"),
        "{screen:#?}"
    );
    assert!(contains(&screen, "step 0 of 4000 (0 %)"), "{screen:#?}");
    assert!(contains(&screen, "waiting for the first row"));
    assert!(contains(&screen, "no row yet"));

    // The first 101 rows: 0.5 s of the run.
    for x in &samples[..101] {
        view.ingest(x);
    }
    let last = &samples[100];
    assert_eq!(last.truth.step, 1000);
    let screen = frame(&view);
    assert!(
        contains(&screen, "step 1000 of 4000 (25 %) · t 0.500 s · running"),
        "{screen:#?}"
    );
    // The status line's numbers are the newest row's.
    let vx = last.truth.state[plant::signals::idx::VX];
    let r = last.truth.state[plant::signals::idx::R];
    let status = format!("vx {vx:.2} m/s · r {r:+.4} rad/s");
    assert!(contains(&screen, &status), "{status} in {screen:#?}");
    assert!(contains(&screen, "rows 101 (lost 0)"), "{screen:#?}");
    // The vehicle panel's four plots, the obstacle among the path's lines, each plot drawn.
    for title in [
        "yaw rate r and its reference r_ref",
        "side slip β",
        "path (X, Y) with the obstacle",
        "speed V_x",
        "obstacle",
    ] {
        assert!(contains(&screen, title), "{title} missing: {screen:#?}");
    }
    // Rows 2..20 hold the upper plots (yaw rate on the left, side slip on the right).
    assert!(braille(&screen, 3..20, 0..70) > 10, "{screen:#?}");
    assert!(braille(&screen, 3..20, 70..140) > 10, "{screen:#?}");
    // The x axis runs to the run's length, 2 s (time per step times steps).
    assert!((view.duration() - 2.0).abs() < 1e-9);

    // Tab: the actuators; 3: the controller panel; Shift-Tab back to the actuators.
    assert!(!apply(&mut view, Action::NextPanel));
    let screen = frame(&view);
    assert!(contains(&screen, "steering angles δ_1..δ_4 that acted"));
    assert!(contains(&screen, "drive torques T_1..T_4 that acted"));
    assert!(contains(&screen, "4 RR"));
    apply(&mut view, Action::Show(Panel::Controller));
    let screen = frame(&view);
    assert!(contains(&screen, "‖θ‖_F of the adaptive allocation"));
    assert!(contains(&screen, "wall-clock time per step between rows"));
    assert!(contains(&screen, "step 2.00 µs"), "{screen:#?}");
    apply(&mut view, Action::PreviousPanel);
    assert_eq!(view.panel, Panel::Actuators);
    apply(&mut view, Action::Show(Panel::Vehicle));

    // Paused: the plots and the status line keep the row of the pause; the progress goes on.
    apply(&mut view, Action::TogglePause);
    for x in &samples[101..201] {
        view.ingest(x);
    }
    let screen = frame(&view);
    assert!(contains(&screen, &status), "the paused status changed");
    assert!(
        contains(
            &screen,
            "step 2000 of 4000 (50 %) · t 1.000 s · running · VIEW PAUSED"
        ),
        "{screen:#?}"
    );
    assert!(contains(&screen, "rows 201 (lost 0)"), "{screen:#?}");
    assert_eq!(view.shown().series.len(), 101);
    assert_eq!(view.shown().latest.unwrap().step, 1000);
    assert_eq!(view.live.series.len(), 201);
    // The paused plots end at 0.5 s; resumed, they reach 1 s: more of the yaw-rate plot drawn.
    let paused_cells = braille(&screen, 3..20, 0..70);
    apply(&mut view, Action::TogglePause);
    let screen = frame(&view);
    assert!(!contains(&screen, "PAUSED"));
    assert_eq!(view.shown().latest.unwrap().step, 2000);
    let resumed_cells = braille(&screen, 3..20, 0..70);
    assert!(
        resumed_cells > paused_cells + 5,
        "{paused_cells} cells paused, {resumed_cells} resumed"
    );

    // The rest, then the end sample: the run completed, said on screen.
    for x in &samples[201..] {
        view.ingest(x);
    }
    assert_eq!(view.end, RunEnd::Completed);
    assert_eq!(view.received, 401);
    let screen = frame(&view);
    assert!(
        contains(
            &screen,
            "step 4000 of 4000 (100 %) · t 2.000 s · the run completed; q quits"
        ),
        "{screen:#?}"
    );
    // The path reached the reference's end and the obstacle is where the scenario puts it.
    assert_eq!(
        view.run.obstacle,
        s.closed_loop
            .obstacle
            .map(|o| [o.x_min, o.x_max, o.y_min, o.y_max])
    );
    assert!(apply(&mut view, Action::Quit));
}

#[test]
fn lost_rows_are_counted_and_a_long_run_stays_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let (_, samples) = samples(dir.path(), 1.0);
    // 200 rows (of 201 and the end), so that the last one is kept: a row lost after the last
    // one received leaves no gap to count.
    let rows = &samples[..200];
    assert_eq!(199 % 3, 1);
    // A queue that lost rows: every third row missing (the monitor counts gaps in the rows'
    // steps, in units of the smallest step between two rows seen, 10 here).
    let mut view = MonitorView::new(MonitorView::header_of(&samples[0]));
    let kept: Vec<_> = rows
        .iter()
        .enumerate()
        .filter(|(i, _)| i % 3 != 2)
        .map(|(_, s)| *s)
        .collect();
    for s in &kept {
        view.ingest(s);
    }
    assert_eq!(view.received, kept.len() as u64);
    assert_eq!(view.lost, (rows.len() - kept.len()) as u64);
    assert!(contains(&frame(&view), &format!("(lost {})", view.lost)));

    // More rows than a series keeps: halved, never more than MAX_POINTS, the newest shown.
    let mut view = MonitorView::new(MonitorView::header_of(&samples[0]));
    let n = 3 * MAX_POINTS;
    for i in 0..n {
        let mut s = rows[i % rows.len()];
        s.truth.step = i as u64 * 10;
        s.truth.time = i as f64 * 0.005;
        view.ingest(&s);
    }
    let len = view.live.series.len();
    assert!((MAX_POINTS / 2..=MAX_POINTS).contains(&len), "{len} points");
    let newest = view.live.latest.unwrap();
    assert_eq!(newest.step, (n as u64 - 1) * 10);
}

#[test]
fn a_run_whose_supervisor_dies_is_said_so_on_screen() {
    let dir = tempfile::tempdir().unwrap();
    let (_, samples) = samples(dir.path(), 0.5);
    let mut view = MonitorView::new(MonitorView::header_of(&samples[0]));
    view.ingest(&samples[0]);
    view.gone("the supervisor of 14dof_20ms (pid 42) went away".into());
    let screen = frame(&view);
    assert!(
        contains(
            &screen,
            "the supervisor of 14dof_20ms (pid 42) went away; q quits"
        ),
        "{screen:#?}"
    );
    // A stopped run's end sample: said as such.
    let mut view = MonitorView::new(MonitorView::header_of(&samples[0]));
    let mut end = samples[samples.len() - 1];
    end.state = run_state::STOPPED;
    view.ingest(&end);
    assert!(contains(
        &frame(&view),
        "the run stopped early (see its summary.json)"
    ));
}

/// The live loop attached to a real paced run: it follows it to its end and draws the end.
#[test]
fn the_live_monitor_follows_a_real_run_to_its_end() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "14dof_20ms", 2.0);
    let out = dir.path().join("multi");
    // 2 s at real time: long enough to attach while it runs on a loaded machine.
    let sim = command(&file, &out, &["--pace", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut monitor =
        runtime::monitor::Monitor::attach(Some(&out), Duration::from_secs(30)).unwrap();
    let mut view = MonitorView::new(supervisor::tools::tui::view::RunHeader {
        scenario: monitor.info.scenario.clone(),
        controller: monitor.info.controller.clone(),
        out_dir: monitor.info.out_dir.display().to_string(),
        steps: monitor.info.steps,
        obstacle: None,
    });
    let mut terminal = Terminal::new(TestBackend::new(140, 40)).unwrap();
    let mut frames = 0;
    let mut keys = |t: Duration| {
        frames += 1;
        std::thread::sleep(t);
        Ok(None)
    };
    watch(
        &mut terminal,
        &mut monitor,
        &mut view,
        WatchOptions {
            frame_period: Duration::from_millis(50),
            leave_at_end: true,
            keys: &mut keys,
            stop: &|| false,
        },
    )
    .unwrap();
    let (o, _) = wait_exit(sim, Duration::from_secs(60));
    assert!(o.status.success(), "{}", stderr(&o));
    // Caused, whatever the timing: the end sample came (the run completed), and the last
    // frame drawn shows it with the run's last step.
    assert_eq!(view.end, RunEnd::Completed);
    assert!(view.received > 0);
    let screen = rows(terminal.backend().buffer());
    assert!(
        contains(
            &screen,
            "step 4000 of 4000 (100 %) · t 2.000 s · the run completed"
        ),
        "{screen:#?}"
    );
    assert!(view.run.obstacle.is_some());
}

/// `--tui` on a pipe says it needs a terminal, before it looks for a run.
#[test]
fn the_tui_needs_a_terminal() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args(["monitor", "--tui", "--wait-for", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--tui needs a terminal on standard output"),
        "{}",
        stderr(&o)
    );
}

/// The headless live monitor (what `supervisor bench` measures) follows a run through the
/// binary and says how it ended.
#[test]
fn the_headless_monitor_draws_frames_until_the_run_ends() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "3dof_16ms", 2.0);
    let out = dir.path().join("run");
    let sim = command(&file, &out, &["--pace", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let frames = dir.path().join("frames.out");
    let tui = std::process::Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args([
            "monitor",
            "--tui",
            "--headless",
            "100x30",
            "--wait-for",
            "30",
            "--out",
        ])
        .arg(&out)
        .stdout(std::fs::File::create(&frames).unwrap())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (o, _) = wait_exit(sim, Duration::from_secs(60));
    assert!(o.status.success(), "{}", stderr(&o));
    let (t, _) = wait_exit(tui, Duration::from_secs(30));
    assert!(t.status.success(), "{}", stderr(&t));
    let text = String::from_utf8_lossy(&std::fs::read(&frames).unwrap()).into_owned();
    assert!(text.contains("vdyn monitor"), "{text}");
    assert!(
        text.trim_end().ends_with("3dof_16ms: the run completed"),
        "{text}"
    );
}

/// Whether thread `tid` of process `pid` is in `write` (syscall 1 on x86-64, 64 on aarch64,
/// as /proc shows it): on a full pipe that nobody reads, blocked there for good.
fn in_write(pid: &str, tid: &str) -> bool {
    let write = if cfg!(target_arch = "aarch64") {
        "64"
    } else {
        "1"
    };
    std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/syscall"))
        .is_ok_and(|s| s.split(' ').next() == Some(write))
}

/// A terminal that takes no frame (a pipe that is full and never read: the monitor's first
/// write blocks for good) holds nothing up: the run ends with the bytes of the in-process run.
#[test]
fn a_terminal_that_never_reads_never_holds_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "14dof_20ms", 2.0);
    let reference = dir.path().join("in_process");
    let o = run(&file, &reference, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));

    // Fill the pipe: a thread writes until the pipe is full and its write blocks.
    let (reader, writer) = std::io::pipe().unwrap();
    let mut filler = writer.try_clone().unwrap();
    let (tid_tx, tid_rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        use std::io::Write;
        // "<pid>/task/<tid>": this thread's id.
        let me = std::fs::read_link("/proc/thread-self").unwrap();
        let _ = tid_tx.send(me.file_name().unwrap().to_string_lossy().into_owned());
        let chunk = [b'x'; 4096];
        // Ends when the reader is dropped (EPIPE).
        while filler.write_all(&chunk).is_ok() {}
    });
    let filler_tid = tid_rx.recv().unwrap();
    let start = std::time::Instant::now();
    while !in_write("self", &filler_tid) {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the pipe never filled"
        );
        std::thread::sleep(Duration::from_millis(5));
    }

    let out = dir.path().join("multi");
    let sim = command(&file, &out, &["--pace", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut tui = std::process::Command::new(env!("CARGO_BIN_EXE_supervisor"))
        .args([
            "monitor",
            "--tui",
            "--headless",
            "140x40",
            "--wait-for",
            "30",
            "--out",
        ])
        .arg(&out)
        .stdout(writer)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (o, _) = wait_exit(sim, Duration::from_secs(60));
    assert!(o.status.success(), "{}", stderr(&o));
    same_files(&reference, &out);
    // The monitor attached (or it would have left with an error within its 30 s) and is stuck
    // in its first frame's write: it can neither draw the end nor leave while the pipe is full.
    let pid = tui.id().to_string();
    let start = std::time::Instant::now();
    while !in_write(&pid, &pid) {
        assert!(
            tui.try_wait().unwrap().is_none(),
            "the monitor left though its terminal took nothing"
        );
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the monitor never wrote"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(tui.try_wait().unwrap().is_none());
    let _ = tui.kill();
    let _ = tui.wait();
    drop(reader);
}
