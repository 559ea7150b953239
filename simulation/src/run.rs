//! The run loop: whatever runs the steps ([`Stepper`]), driven by the scenario's driver
//! profiles and events, recorded as it goes.
//!
//! At step k the time is t_k = k·step (computed, never accumulated), the profiles give the
//! input at t_k, and the plant holds it over [t_k, t_k+1) (zero-order hold). The trace's first
//! row is the initial state; row k+1 is the state at t_k+1 with the actuation that acted over
//! the step that led there, and the tire forces evaluated at that state with that actuation.
//!
//! The controls (stop, pause, pace) are passed in ([`Controls`]): whoever owns the process's
//! signals and terminal (the command line) sets them; the loop only reads them between steps.
//!
//! Nothing recorded is lost: when a step fails (a state turned non-finite) or a write fails, the
//! loop stops, the last good state goes to the trace, the trace is flushed, and `summary.json`
//! says `completed = false` with the reason, before the error is returned.
//!
//! # Examples
//! ```
//! use std::path::Path;
//! use simulation::{run, scenario::Scenario};
//! let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/doc.toml");
//! let text = r#"
//!     name = "doc"
//!     model = "linear_three_dof"
//!     vehicle = "../vehicles/thesis.toml"
//!     initial_speed = 20.0
//!     duration = 0.5
//!     step = 0.001
//!     record_every = 100
//! "#;
//! let scenario = Scenario::from_toml_str(text, &file).unwrap();
//! let out = tempfile::tempdir().unwrap();
//! let report = run::run(&scenario, out.path()).unwrap();
//! assert!(report.summary.completed);
//! assert_eq!(report.summary.trace_rows, 6); // t = 0, 0.1, ..., 0.5
//! ```

use crate::in_process::InProcess;
use crate::realtime::StepTiming;
use crate::realtime::{CommandLog, RealtimeTiming};
use crate::record::binary::{self, BINARY_FILE, BinaryWriter, Header, Record};
use crate::record::latency::LatencyHistogram;
use crate::record::schema::first_non_finite_truth;
use crate::record::summary::{Extremes, LoopFacts, RunFacts, Summary};
use crate::record::trace::{LoopRow, TraceWriter};
use crate::record::{
    LockError, OutputLock, RecordError, SUMMARY_FILE, TIMING_FILE, TRACE_FILE, Timing,
    remove_earlier_outputs, write_json,
};
use crate::scenario::Scenario;
use crate::schedule::Schedule;
use crate::step::{StepFailed, StepRequest, Stepper};
use crate::tracker::Tracker;
use controller::Telemetry;
use plant::TruthState;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The plant or the controller could not be built from the scenario.
    #[error(transparent)]
    Build(#[from] crate::build::BuildError),
    /// The process runtime failed to start the run: a process could not be launched, did not
    /// connect, or spoke another version; or Ctrl-C during the start.
    #[error(transparent)]
    Runtime(Box<dyn std::error::Error + Send + Sync>),
    /// The binary trace could not be written.
    #[error(transparent)]
    Binary(Box<binary::BinaryError>),
    /// The output directory could not be created.
    #[error("{dir}: cannot create the output directory: {source}")]
    OutputDir {
        /// The output directory, as given to the run.
        dir: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// An output file could not be written.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The command log of a real-time run could not be written.
    #[error(transparent)]
    Log(#[from] crate::realtime::files::LogError),
    /// The output directory is in use by another running simulation, or cannot be locked.
    #[error(transparent)]
    Locked(#[from] LockError),
    /// A step failed (the plant's, a process's, or a stop); what came before it is in the trace.
    #[error(
        "{file}: the simulation stopped: {message}; the {rows} rows before it are in {trace}, and \
         {summary} has completed = false"
    )]
    Step {
        /// The scenario file, as named by the user.
        file: String,
        /// What stopped it, naming the step.
        message: String,
        /// Rows written to the trace.
        rows: u64,
        /// The path of `trace.csv` in the output directory.
        trace: String,
        /// The path of `summary.json` in the output directory.
        summary: String,
    },
}

/// What a completed run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// What went to `summary.json`.
    pub summary: Summary,
    /// What went to `timing.json`.
    pub timing: Timing,
    /// The directory the outputs were written to, as given to the run.
    pub out_dir: PathBuf,
}

/// What the user controls while a run goes: stop it, pause it, pace it. The flags are shared
/// (the command line's Ctrl-C handler and stdin reader set them, the multi-process runtime's
/// waits read `stop` too); the loop reads them between steps, so they change when the steps
/// run, never what they compute.
#[derive(Debug, Clone, Default)]
pub struct Controls {
    /// Set: the run ends before its next step (Ctrl-C, `stop`), with `completed = false`.
    pub stop: Arc<AtomicBool>,
    /// Set: the run holds before its next step until it is cleared (`pause`, `resume`).
    pub pause: Arc<AtomicBool>,
    /// `Some(r)`: step k starts no earlier than t_k/r seconds of wall-clock time after the start
    /// (r = 1 is real time); `None`: as fast as possible.
    pub pace: Option<f64>,
}

impl Controls {
    /// Whether the run has been asked to stop.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Whether the run is paused.
    pub fn paused(&self) -> bool {
        self.pause.load(Ordering::Relaxed)
    }
}

/// Which files a run writes beside `trace.csv`, `summary.json` and `timing.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outputs {
    /// Also `trace.bin`, which `replay` reads.
    WithBinary,
    /// No `trace.bin`: for batches of runs (`compare`, `sensitivity`, `results`), whose binary
    /// traces would take 18 MB a 10 s case and which replay does not need.
    WithoutBinary,
}

/// Sees every row the run records, as it records it (a monitor's publisher). It cannot change
/// the run: it gets copies, after the row is written.
pub trait Observer {
    /// A row was written to `trace.csv`.
    fn row(&mut self, truth: &TruthState, row: &LoopRow);
    /// The run ended (after its last row): `completed` as in `summary.json`.
    fn end(&mut self, completed: bool, truth: &TruthState, row: &LoopRow);
}

/// No observer.
impl Observer for () {
    fn row(&mut self, _: &TruthState, _: &LoopRow) {}
    fn end(&mut self, _: bool, _: &TruthState, _: &LoopRow) {}
}

/// Runs `scenario` in this one process and writes `trace.csv`, `summary.json`, `timing.json`
/// and `trace.bin` into `out_dir` (created if needed).
pub fn run(scenario: &Scenario, out_dir: &Path) -> Result<RunReport, RunError> {
    let mut stepper = InProcess::new(scenario)?;
    run_stepper(
        scenario,
        out_dir,
        &mut stepper,
        &Controls::default(),
        &mut (),
        Outputs::WithBinary,
    )
}

/// [`run`] without `trace.bin` ([`Outputs::WithoutBinary`]).
pub fn run_without_binary(scenario: &Scenario, out_dir: &Path) -> Result<RunReport, RunError> {
    let mut stepper = InProcess::new(scenario)?;
    run_stepper(
        scenario,
        out_dir,
        &mut stepper,
        &Controls::default(),
        &mut (),
        Outputs::WithoutBinary,
    )
}

/// The run loop: runs `scenario` with `stepper` under `controls`, shows every recorded row to
/// `observer`, and writes the outputs into `out_dir`.
///
/// The loop is four parts: the `Recorder` owns every output (trace, trace.bin, command log,
/// extremes, the observer), the `Pacer` holds the loop for pause and pace, `Loop::step` is
/// one step that returns `Err(Stop)` to end the run, and `finish` writes the summary and the
/// timing and decides which failure the run reports (the first, but for a summary that is not
/// finite, which makes a completed run a failed one).
pub fn run_stepper(
    scenario: &Scenario,
    out_dir: &Path,
    stepper: &mut dyn Stepper,
    controls: &Controls,
    observer: &mut dyn Observer,
    outputs: Outputs,
) -> Result<RunReport, RunError> {
    std::fs::create_dir_all(out_dir).map_err(|source| RunError::OutputDir {
        dir: out_dir.display().to_string(),
        source,
    })?;
    // This run's directory until it ends; what an earlier run left there goes first.
    let _lock = OutputLock::take(out_dir)?;
    remove_earlier_outputs(out_dir)?;
    crate::record::check_space(out_dir, scenario, outputs == Outputs::WithBinary)?;
    // A run whose timing decides when commands act (real time, or its replay) logs it.
    let mut recorder = Recorder::create(scenario, out_dir, outputs, stepper.timed(), observer)?;
    let mut pacer = Pacer::start(controls.pace);
    let mut run = Loop::start(scenario, out_dir, stepper);
    let mut failure = recorder.initial(&run.truth, &run.row).err();
    if failure.is_none() {
        for k in 0..scenario.steps {
            if let Err(stop) = run.step(k, &mut recorder, &mut pacer, controls) {
                failure = Some(stop);
                break;
            }
        }
    }
    run.stepper.finish();
    finish(run, recorder, &pacer, failure)
}

/// Why the loop stopped before its end: the error the run returns, and its message for the
/// summary (a step's own message, or the error's text).
struct Stop {
    /// Boxed: a `Result<(), Stop>` is returned at every step.
    error: Box<RunError>,
    message: String,
}

impl Stop {
    /// A failure of an output or of the process runtime: its text is its message.
    fn of(error: impl Into<RunError>) -> Self {
        let error = error.into();
        Self {
            message: error.to_string(),
            error: Box::new(error),
        }
    }
}

impl From<binary::BinaryError> for RunError {
    fn from(e: binary::BinaryError) -> Self {
        RunError::Binary(Box::new(e))
    }
}

/// Everything a run writes as it goes: `trace.csv`, `trace.bin`, the command log of a timed
/// run, the extremes for the summary, and the observer that sees each row.
struct Recorder<'o> {
    trace: TraceWriter,
    binary: BinaryWriter,
    command_log: Option<CommandLog>,
    /// How late the steps started against the wall clock (a real-time run).
    lateness: LatencyHistogram,
    /// The command delay of the acting command, for the timed trace's last column.
    acting_delay: Option<u64>,
    extremes: Extremes,
    observer: &'o mut dyn Observer,
    /// The last step whose row is in the trace.
    recorded: Option<u64>,
    record_every: u64,
    steps: u64,
    out_dir: PathBuf,
}

impl<'o> Recorder<'o> {
    fn create(
        scenario: &Scenario,
        out_dir: &Path,
        outputs: Outputs,
        timed: bool,
        observer: &'o mut dyn Observer,
    ) -> Result<Self, RunError> {
        let trace_path = out_dir.join(TRACE_FILE);
        let trace = if timed {
            TraceWriter::create_timed(&trace_path)?
        } else {
            TraceWriter::create(&trace_path)?
        };
        // The header (with the resolved run's digest) only for a run that keeps its binary trace.
        let binary_path = out_dir.join(BINARY_FILE);
        let binary = if outputs == Outputs::WithBinary {
            Header::of(scenario).and_then(|h| BinaryWriter::create(&binary_path, &h))
        } else {
            BinaryWriter::none(&binary_path)
        }?;
        Ok(Self {
            trace,
            binary,
            command_log: timed.then(|| CommandLog::new(scenario.steps, scenario.control_ratio())),
            lateness: LatencyHistogram::new(),
            acting_delay: None,
            extremes: Extremes::default(),
            observer,
            recorded: None,
            record_every: scenario.record_every,
            steps: scenario.steps,
            out_dir: out_dir.to_path_buf(),
        })
    }

    /// The state before step 0: trace.bin's first record and the trace's first row. Both are
    /// tried; the first failure is the one reported.
    fn initial(&mut self, truth: &TruthState, row: &LoopRow) -> Result<(), Stop> {
        self.extremes.observe(truth);
        let binary = self
            .binary
            .write(&Record::Initial(*truth))
            .map_err(Stop::of);
        let trace = self.row(0, truth, row);
        binary.and(trace)
    }

    /// What timing decided at step k (a timed run).
    fn timing(&mut self, k: u64, timing: &StepTiming) {
        if let Some(log) = &mut self.command_log {
            log.observe(k, timing);
            self.acting_delay = timing.acting.map(|a| a.delay);
            if let Some(ns) = timing.late_ns {
                self.lateness.record(Duration::from_nanos(ns));
            }
        }
    }

    /// Keeps step k's record in trace.bin and its truth in the extremes.
    fn keep(
        &mut self,
        request: StepRequest,
        truth: TruthState,
        telemetry: Telemetry,
    ) -> Result<(), Stop> {
        self.binary
            .write(&Record::Step {
                request,
                truth,
                telemetry,
            })
            .map_err(Stop::of)?;
        self.extremes.observe(&truth);
        Ok(())
    }

    /// The row after `done` steps, if it is due (every `record_every` steps, and the last).
    fn row_if_due(&mut self, done: u64, truth: &TruthState, row: &LoopRow) -> Result<(), Stop> {
        if done.is_multiple_of(self.record_every) || done == self.steps {
            self.row(done, truth, row)?;
        }
        Ok(())
    }

    fn row(&mut self, done: u64, truth: &TruthState, row: &LoopRow) -> Result<(), Stop> {
        self.trace
            .write_timed(truth, row, self.acting_delay)
            .map_err(Stop::of)?;
        self.observer.row(truth, row);
        self.recorded = Some(done);
        Ok(())
    }

    /// Ends the trace: a run stopped by a step (not by the trace itself) ends its trace with
    /// the last good state. Returns the rows written; a flush failure is reported unless the
    /// run failed before.
    fn close_trace(
        &mut self,
        done: u64,
        truth: &TruthState,
        row: &LoopRow,
        failure: &mut Option<Stop>,
    ) -> u64 {
        let trace_failed = failure
            .as_ref()
            .is_some_and(|f| matches!(*f.error, RunError::Record(_)));
        if failure.is_some() && !trace_failed && self.recorded != Some(done) {
            // A write error here is reported by the flush below, or drowned by the step error.
            let _ = self.row(done, truth, row);
        }
        if let Err(e) = self.trace.flush()
            && failure.is_none()
        {
            *failure = Some(Stop::of(e));
        }
        self.trace.rows()
    }
}

/// Holds the loop for the user's pause, and to the user's pace.
struct Pacer {
    started: Instant,
    pace: Option<f64>,
}

impl Pacer {
    fn start(pace: Option<f64>) -> Self {
        Self {
            started: Instant::now(),
            pace,
        }
    }

    /// Holds while paused (checking that the stepper can still run: a process that dies during
    /// a pause is reported then, not at the resume), then until step k's time t at the pace.
    fn before_step(
        &mut self,
        t: f64,
        controls: &Controls,
        stepper: &mut dyn Stepper,
    ) -> Result<(), StepFailed> {
        let mut paused_for = Duration::ZERO;
        while controls.paused() && !controls.stopped() {
            std::thread::sleep(Duration::from_millis(5));
            paused_for += Duration::from_millis(5);
            if paused_for.as_millis().is_multiple_of(50)
                && let Err(failed) = stepper.check()
            {
                self.started += paused_for;
                return Err(failed);
            }
        }
        // A paced run resumes at its pace, not by catching up on the pause.
        self.started += paused_for;
        if let Some(rate) = self.pace {
            let due = self.started + Duration::from_secs_f64(t / rate);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        Ok(())
    }

    /// Wall-clock seconds since the start, pauses left out.
    fn wall(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }
}

/// The closed loop's state between steps.
struct Loop<'a> {
    scenario: &'a Scenario,
    out_dir: &'a Path,
    stepper: &'a mut dyn Stepper,
    tracker: Tracker,
    schedule: Schedule<'a>,
    truth: TruthState,
    row: LoopRow,
    /// Steps completed.
    done: u64,
    events_applied: usize,
    /// Wall time of each step as the loop saw it.
    latency: LatencyHistogram,
}

impl<'a> Loop<'a> {
    fn start(scenario: &'a Scenario, out_dir: &'a Path, stepper: &'a mut dyn Stepper) -> Self {
        let spec = &scenario.closed_loop;
        let reference_vehicle = spec.loaded.as_ref().map_or(&scenario.vehicle, |l| &l.model);
        let mut tracker = Tracker::new(reference_vehicle, scenario.model, spec.obstacle);
        let truth = stepper.initial();
        let driver = scenario.driver_at(0.0);
        tracker.start(&truth, driver.front_steer);
        let row = LoopRow::new(
            &driver,
            scenario.vehicle.steering.ratio,
            &tracker,
            &Telemetry::default(),
            0,
            0,
        );
        Self {
            scenario,
            out_dir,
            stepper,
            tracker,
            schedule: Schedule::new(scenario),
            truth,
            row,
            done: 0,
            events_applied: 0,
            latency: LatencyHistogram::new(),
        }
    }

    /// A failed step, named by the step (a plant's message names it already).
    fn step_failed(&self, message: String) -> Stop {
        Stop {
            error: Box::new(RunError::Step {
                file: self.scenario.file.display().to_string(),
                message: message.clone(),
                rows: 0,
                trace: self.out_dir.join(TRACE_FILE).display().to_string(),
                summary: self.out_dir.join(SUMMARY_FILE).display().to_string(),
            }),
            message,
        }
    }

    /// Step k: wait for it (pause, pace), run it, check its row is finite, record it.
    fn step(
        &mut self,
        k: u64,
        recorder: &mut Recorder,
        pacer: &mut Pacer,
        controls: &Controls,
    ) -> Result<(), Stop> {
        let scenario = self.scenario;
        let t = k as f64 * scenario.step;
        let health = pacer.before_step(t, controls, &mut *self.stepper);
        let request = self.schedule.next_request();
        self.events_applied = self.schedule.events_applied();
        let driver = request.driver;
        // Ctrl-C (or `stop` on stdin) ends the run between steps, wherever the steps run.
        let outcome = match health {
            Err(failed) => Err(failed),
            Ok(()) if controls.stopped() => Err(StepFailed::Runtime(Box::new(Interrupted))),
            Ok(()) => {
                let began = Instant::now();
                let outcome = self.stepper.step(&request);
                self.latency.record(began.elapsed());
                outcome
            }
        };
        let (after, telemetry) = outcome.map_err(|failed| {
            // The plant's message names its step; a runtime failure gets it here.
            self.step_failed(match failed {
                StepFailed::Plant(message) => message,
                StepFailed::Runtime(error) => format!("step {k} (t = {t:.6} s): {error}"),
            })
        })?;
        // The step's row, before anything of it is kept: a value that is not finite (a
        // command, a virtual control, a reference, a tire force) stops the run here, with
        // every row before it kept and this one not written.
        let mut next = self.tracker.clone();
        next.step(&after, driver.front_steer, scenario.step);
        let next_row = LoopRow::new(
            &driver,
            scenario.vehicle.steering.ratio,
            &next,
            &telemetry,
            self.events_applied,
            self.schedule.controller_steps(),
        );
        if let Some((column, value)) =
            first_non_finite_truth(&after).or_else(|| next_row.first_non_finite())
        {
            return Err(self.step_failed(format!(
                "step {k} (t = {t:.6} s): `{column}` = {value} is not a finite number, so the \
                 run stops before recording the step"
            )));
        }
        self.truth = after;
        self.done = k + 1;
        if recorder.command_log.is_some() {
            recorder.timing(k, &self.stepper.timing().unwrap_or_default());
        }
        recorder.keep(request, self.truth, telemetry)?;
        self.tracker = next;
        self.row = next_row;
        recorder.row_if_due(self.done, &self.truth, &self.row)
    }
}

/// Ends the run: the trace closed, the summary, the command log, the timing and trace.bin's
/// end written; returns the report, or the failure that wins (the first).
fn finish(
    run: Loop,
    mut recorder: Recorder,
    pacer: &Pacer,
    mut failure: Option<Stop>,
) -> Result<RunReport, RunError> {
    let out_dir = recorder.out_dir.clone();
    let rows = recorder.close_trace(run.done, &run.truth, &run.row, &mut failure);
    let wall = pacer.wall();
    let mut summary = summary_of(&run, &recorder.extremes, rows, &failure);
    // The command log, whatever the run's end: what timing decided over the steps that ran.
    if let Some(log) = &mut recorder.command_log {
        log.truncate(run.done);
    }
    let command_timing = recorder.command_log.as_ref().map(|log| log.summary());
    summary.command_timing = command_timing.clone();
    let mut log_digests = None;
    if let Some(log) = &recorder.command_log {
        match crate::realtime::files::write(&out_dir, log) {
            Ok(d) => log_digests = Some(d),
            Err(e) if failure.is_none() => {
                failure = Some(Stop::of(e));
                summary.completed = false;
                summary.error = failure.as_ref().map(|f| f.message.clone());
            }
            Err(_) => {}
        }
    }
    // A run that says it completed holds only finite numbers, its summary's included.
    if summary.completed
        && let Some(metric) = summary.first_non_finite()
    {
        let message = format!(
            "the summary's `{metric}` is not a finite number: the run's outputs are not to be \
             trusted"
        );
        summary.completed = false;
        summary.error = Some(message.clone());
        failure = Some(run.step_failed(message));
    }
    let timing = timing_of(&run, &recorder, wall, rows, command_timing);
    // The end marker (after the log's digests, in a real-time run); a failure to write it
    // leaves a file that still reads up to its last step.
    let Recorder {
        mut binary,
        observer,
        ..
    } = recorder;
    let timing_written = match log_digests {
        Some((commands, overruns)) => binary.write(&Record::Timing { commands, overruns }),
        None => Ok(()),
    };
    let ended = timing_written
        .and_then(|()| {
            binary.write(&Record::End {
                completed: summary.completed,
                error: summary.error.clone(),
            })
        })
        .and_then(|()| binary.finish());
    if let (Err(e), None) = (ended, &failure) {
        failure = Some(Stop::of(e));
    }
    let summary_path = out_dir.join(SUMMARY_FILE);
    let written = write_json(&summary_path, &summary)
        .and_then(|()| write_json(&out_dir.join(TIMING_FILE), &timing));
    observer.end(
        failure.is_none() && written.is_ok() && summary.completed,
        &run.truth,
        &run.row,
    );
    match (failure, written) {
        (Some(mut stop), _) => {
            if let RunError::Step { rows: r, .. } = stop.error.as_mut() {
                *r = rows;
            }
            Err(*stop.error)
        }
        (None, Err(e)) => Err(e.into()),
        (None, Ok(())) => Ok(RunReport {
            summary,
            timing,
            out_dir,
        }),
    }
}

/// `summary.json` of the run as it ended.
fn summary_of(run: &Loop, extremes: &Extremes, rows: u64, failure: &Option<Stop>) -> Summary {
    let scenario = run.scenario;
    let spec = &scenario.closed_loop;
    let tracker = &run.tracker;
    let facts = RunFacts {
        scenario: scenario.name.clone(),
        model: scenario.model.name(),
        tire_model: scenario.tire_model_name(),
        vehicle: scenario.vehicle.name.clone(),
        step: scenario.step,
        sub_steps: scenario.sub_steps,
        duration: scenario.duration,
        steps: scenario.steps,
        initial_speed: scenario.initial_speed,
    };
    let closed = LoopFacts {
        controller: spec.controller.name().to_string(),
        controller_file: spec
            .controller_file
            .as_ref()
            .map(|p| p.display().to_string()),
        adaptation: spec.controller == controller::ControllerKind::Adaptive
            && spec
                .loaded
                .as_ref()
                .is_some_and(|l| l.config.adaptive.adapt),
        spun: tracker.spun,
        yaw_rate_rms_error: tracker.yaw_rate_rms_error(),
        max_lateral_deviation_m: tracker.max_lateral_deviation,
        max_abs_heading_error: tracker.max_heading_error,
        obstacle_cleared: tracker.obstacle_cleared(),
        final_theta_norm: run.row.theta_norm,
        events_applied: run.events_applied,
        delay: spec.delay,
    };
    let message = failure.as_ref().map(|f| f.message.clone());
    Summary::new(
        &facts, extremes, &run.truth, run.done, rows, message, &closed,
    )
}

/// `timing.json` of the run: wall time, the step latencies, the hand-offs and real time.
fn timing_of(
    run: &Loop,
    recorder: &Recorder,
    wall: f64,
    rows: u64,
    command_timing: Option<crate::realtime::CommandTimingSummary>,
) -> Timing {
    let done = run.done;
    let simulated = run.truth.time;
    Timing {
        wall_time_s: wall,
        steps: done,
        steps_per_second: if wall > 0.0 { done as f64 / wall } else { 0.0 },
        simulated_time_s: simulated,
        real_time_factor: if wall > 0.0 { simulated / wall } else { 0.0 },
        trace_rows: rows,
        step_latency: run.latency.summary(),
        controller_handoff: run.stepper.handoff(),
        realtime: command_timing.map(|command_timing| {
            let rate = run.stepper.realtime_rate();
            RealtimeTiming {
                rate,
                step_budget_s: rate.map(|r| run.scenario.step / r),
                command_timing,
                step_start_lateness: rate.map(|_| recorder.lateness.summary()),
            }
        }),
    }
}

/// The run was stopped between steps (Ctrl-C, `stop`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;
