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
use crate::step::{StepFailed, Stepper};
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
pub fn run_stepper(
    scenario: &Scenario,
    out_dir: &Path,
    stepper: &mut dyn Stepper,
    controls: &Controls,
    observer: &mut dyn Observer,
    outputs: Outputs,
) -> Result<RunReport, RunError> {
    let file = scenario.file.display().to_string();
    let spec = &scenario.closed_loop;
    let pace = controls.pace;
    let reference_vehicle = spec.loaded.as_ref().map_or(&scenario.vehicle, |l| &l.model);
    let mut tracker = Tracker::new(reference_vehicle, scenario.model, spec.obstacle);
    let driver_at = |t: f64| scenario.driver_at(t);
    std::fs::create_dir_all(out_dir).map_err(|source| RunError::OutputDir {
        dir: out_dir.display().to_string(),
        source,
    })?;
    // This run's directory until it ends; what an earlier run left there goes first.
    let _lock = OutputLock::take(out_dir)?;
    remove_earlier_outputs(out_dir)?;
    crate::record::check_space(out_dir, scenario, outputs == Outputs::WithBinary)?;
    let trace_path = out_dir.join(TRACE_FILE);
    let summary_path = out_dir.join(SUMMARY_FILE);
    // A run whose timing decides when commands act (real time, or its replay) logs it.
    let timed = stepper.timed();
    let mut trace = if timed {
        TraceWriter::create_timed(&trace_path)?
    } else {
        TraceWriter::create(&trace_path)?
    };
    let mut command_log = timed.then(|| CommandLog::new(scenario.steps, scenario.control_ratio()));
    let mut lateness = LatencyHistogram::new();
    let mut acting_delay: Option<u64> = None;
    // The header (with the resolved run's digest) only for a run that keeps its binary trace.
    let header = (outputs == Outputs::WithBinary).then(|| Header::of(scenario));
    let binary_path = out_dir.join(BINARY_FILE);
    let mut binary = if let Some(header) = header {
        header.and_then(|h| BinaryWriter::create(&binary_path, &h))
    } else {
        BinaryWriter::none(&binary_path)
    }
    .map_err(|e| RunError::Binary(Box::new(e)))?;

    let mut latency = LatencyHistogram::new();
    let mut started = Instant::now();
    let mut extremes = Extremes::default();
    let mut truth = stepper.initial();
    extremes.observe(&truth);
    let mut driver = driver_at(0.0);
    tracker.start(&truth, driver.front_steer);
    let initial_written = binary.write(&Record::Initial(truth));
    let mut schedule = Schedule::new(scenario);
    let mut next_event = 0;
    let mut controller_steps = 0u64;
    let steering_ratio = scenario.vehicle.steering.ratio;
    let mut row = LoopRow::new(
        &driver,
        steering_ratio,
        &tracker,
        &Telemetry::default(),
        next_event,
        controller_steps,
    );
    let mut failure: Option<(RunError, String)> = None;
    if let Err(e) = initial_written {
        let message = e.to_string();
        failure = Some((RunError::Binary(Box::new(e)), message));
    }
    let mut recorded = match trace.write_timed(&truth, &row, acting_delay) {
        Ok(()) => {
            observer.row(&truth, &row);
            Some(0)
        }
        Err(e) => {
            let message = e.to_string();
            failure = Some((e.into(), message));
            None
        }
    };
    let mut done = 0;
    let step_error = |message: String| RunError::Step {
        file: file.clone(),
        message,
        rows: 0,
        trace: trace_path.display().to_string(),
        summary: summary_path.display().to_string(),
    };
    if failure.is_none() {
        for k in 0..scenario.steps {
            let t = k as f64 * scenario.step;
            let mut paused_for = Duration::ZERO;
            let mut health = Ok(());
            while controls.paused() && !controls.stopped() && health.is_ok() {
                std::thread::sleep(Duration::from_millis(5));
                paused_for += Duration::from_millis(5);
                // A process that dies during a pause is reported now, not at the resume.
                if paused_for.as_millis().is_multiple_of(50) {
                    health = stepper.check();
                }
            }
            // A paced run resumes at its pace, not by catching up on the pause.
            started += paused_for;
            if let Some(rate) = pace {
                let due = started + Duration::from_secs_f64(t / rate);
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
            }
            let request = schedule.next_request();
            next_event = schedule.events_applied();
            controller_steps = schedule.controller_steps();
            driver = request.driver;
            // Ctrl-C (or `stop` on stdin) ends the run between steps, wherever the steps run.
            let outcome = if let Err(failed) = health {
                Err(failed)
            } else if controls.stopped() {
                Err(StepFailed::Runtime(Box::new(Interrupted)))
            } else {
                let began = Instant::now();
                let outcome = stepper.step(&request);
                latency.record(began.elapsed());
                outcome
            };
            let (after, telemetry) = match outcome {
                Ok(stepped) => stepped,
                Err(failed) => {
                    // The plant's message names its step; a runtime failure gets it here.
                    let message = match failed {
                        StepFailed::Plant(message) => message,
                        StepFailed::Runtime(error) => format!("step {k} (t = {t:.6} s): {error}"),
                    };
                    failure = Some((step_error(message.clone()), message));
                    break;
                }
            };
            // The step's row, before anything of it is kept: a value that is not finite (a
            // command, a virtual control, a reference, a tire force) stops the run here, with
            // every row before it kept and this one not written.
            let mut next = tracker.clone();
            next.step(&after, driver.front_steer, scenario.step);
            let next_row = LoopRow::new(
                &driver,
                steering_ratio,
                &next,
                &telemetry,
                next_event,
                controller_steps,
            );
            let bad = first_non_finite_truth(&after).or_else(|| next_row.first_non_finite());
            if let Some((column, value)) = bad {
                let message = format!(
                    "step {k} (t = {t:.6} s): `{column}` = {value} is not a finite number, so the \
                     run stops before recording the step"
                );
                failure = Some((step_error(message.clone()), message));
                break;
            }
            truth = after;
            done = k + 1;
            if let Some(log) = &mut command_log {
                let timing = stepper.timing().unwrap_or_default();
                log.observe(k, &timing);
                acting_delay = timing.acting.map(|a| a.delay);
                if let Some(ns) = timing.late_ns {
                    lateness.record(Duration::from_nanos(ns));
                }
            }
            if let Err(e) = binary.write(&Record::Step {
                request,
                truth,
                telemetry,
            }) {
                let message = e.to_string();
                failure = Some((RunError::Binary(Box::new(e)), message));
                break;
            }
            extremes.observe(&truth);
            tracker = next;
            row = next_row;
            if done.is_multiple_of(scenario.record_every) || done == scenario.steps {
                if let Err(e) = trace.write_timed(&truth, &row, acting_delay) {
                    let message = e.to_string();
                    failure = Some((e.into(), message));
                    break;
                }
                observer.row(&truth, &row);
                recorded = Some(done);
            }
        }
    }
    stepper.finish();
    // A failed step leaves the plant at the last good state: make sure the trace ends with it.
    if failure.is_some()
        && !matches!(failure, Some((RunError::Record(_), _)))
        && recorded != Some(done)
    {
        // A write error here is reported by the flush below, or drowned by the step error.
        if trace.write_timed(&truth, &row, acting_delay).is_ok() {
            observer.row(&truth, &row);
        }
    }
    let rows = trace.rows();
    let flushed = trace.finish();
    let wall = started.elapsed().as_secs_f64();
    if let (Err(e), None) = (flushed, &failure) {
        let message = e.to_string();
        failure = Some((e.into(), message));
    }
    if let Some((RunError::Step { rows: r, .. }, _)) = &mut failure {
        *r = rows;
    }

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
    let message = failure.as_ref().map(|(_, m)| m.clone());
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
        final_theta_norm: row.theta_norm,
        events_applied: next_event,
        delay: spec.delay,
    };
    let mut summary = Summary::new(&facts, &extremes, &truth, done, rows, message, &closed);
    // The command log, whatever the run's end: what timing decided over the steps that ran.
    if let Some(log) = &mut command_log {
        log.truncate(done);
    }
    let command_timing = command_log.as_ref().map(|log| log.summary());
    summary.command_timing = command_timing.clone();
    let mut log_digests = None;
    if let Some(log) = &command_log {
        match crate::realtime::files::write(out_dir, log) {
            Ok(d) => log_digests = Some(d),
            Err(e) if failure.is_none() => {
                let message = e.to_string();
                failure = Some((RunError::Log(e), message));
                summary.completed = false;
                summary.error = failure.as_ref().map(|(_, m)| m.clone());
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
        let mut error = step_error(message.clone());
        if let RunError::Step { rows: r, .. } = &mut error {
            *r = rows;
        }
        failure = Some((error, message));
    }
    let simulated = truth.time;
    let timing = Timing {
        wall_time_s: wall,
        steps: done,
        steps_per_second: if wall > 0.0 { done as f64 / wall } else { 0.0 },
        simulated_time_s: simulated,
        real_time_factor: if wall > 0.0 { simulated / wall } else { 0.0 },
        trace_rows: rows,
        step_latency: latency.summary(),
        controller_handoff: stepper.handoff(),
        realtime: command_timing.map(|command_timing| {
            let rate = stepper.realtime_rate();
            RealtimeTiming {
                rate,
                step_budget_s: rate.map(|r| scenario.step / r),
                command_timing,
                step_start_lateness: rate.map(|_| lateness.summary()),
            }
        }),
    };
    // The end marker (after the log's digests, in a real-time run); a failure to write it
    // leaves a file that still reads up to its last step.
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
        let message = e.to_string();
        failure = Some((RunError::Binary(Box::new(e)), message));
    }
    let written = write_json(&summary_path, &summary)
        .and_then(|()| write_json(&out_dir.join(TIMING_FILE), &timing));
    observer.end(
        failure.is_none() && written.is_ok() && summary.completed,
        &truth,
        &row,
    );
    match (failure, written) {
        (Some((e, _)), _) => Err(e),
        (None, Err(e)) => Err(e.into()),
        (None, Ok(())) => Ok(RunReport {
            summary,
            timing,
            out_dir: out_dir.to_path_buf(),
        }),
    }
}

/// The run was stopped between steps (Ctrl-C, `stop`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;
