//! The open-loop run: a plant driven by the scenario's steering and pedal profiles, recorded.
//!
//! At step k the time is t_k = k·step (computed, never accumulated), the profiles give the
//! input at t_k, and the plant holds it over [t_k, t_k+1) (zero-order hold). The trace's first
//! row is the initial state; row k+1 is the state at t_k+1 with the actuation that acted over
//! the step that led there, and the tire forces evaluated at that state with that actuation.
//!
//! Nothing recorded is lost: when a step fails (a state turned non-finite) or a write fails, the
//! loop stops, the last good state goes to the trace, the trace is flushed, and `summary.json`
//! says `completed = false` with the reason, before the error is returned.
//!
//! # Examples
//! ```
//! use std::path::Path;
//! use supervisor::{run, scenario::Scenario};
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

use crate::binary::{BINARY_FILE, BinaryWriter, Header, Record};
use crate::closed_loop::{self, Tracker};
use crate::record::{LOOP_COLUMNS, LoopRow};
use crate::record::{
    RecordError, SUMMARY_FILE, TIMING_FILE, TRACE_FILE, Timing, TraceWriter, write_json,
};
use crate::scenario::Scenario;
use crate::summary::LoopFacts;
use crate::summary::{Extremes, RunFacts, Summary};
use controller::{Controller, ControllerBuildError, DriverOnly, DriverRequest, Telemetry};
use plant::{Effectiveness, Plant, PlantBuildError, PlantInput, TruthState};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The plant refused the scenario's settings.
    #[error("{file}: the plant cannot be built with these settings (fields {fields}): {source}")]
    Build {
        /// The scenario file.
        file: String,
        /// The scenario's fields that the plant's complaint is about.
        fields: &'static str,
        /// The plant's reason.
        source: PlantBuildError,
    },
    /// The controller could not be built.
    #[error("{file}: field `controller_file`: {source}")]
    Controller {
        /// The scenario file.
        file: String,
        /// The controller's reason.
        source: ControllerBuildError,
    },
    /// The multi-process runtime failed: a process died, exited, hung, or spoke another
    /// version; or Ctrl-C.
    #[error(transparent)]
    Runtime(Box<crate::runtime::multi::RuntimeError>),
    /// The binary trace could not be written.
    #[error(transparent)]
    Binary(Box<crate::binary::BinaryError>),
    /// The output directory could not be created.
    #[error("{dir}: cannot create the output directory: {source}")]
    OutputDir {
        /// The directory.
        dir: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// An output file could not be written.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A plant step failed; what came before it is in the trace.
    #[error(
        "{file}: the simulation stopped: {message}; the {rows} rows before it are in {trace}, and \
         {summary} has completed = false"
    )]
    Step {
        /// The scenario file.
        file: String,
        /// The plant's error, naming the step and the state variable.
        message: String,
        /// Rows written to the trace.
        rows: u64,
        /// The trace file.
        trace: String,
        /// The summary file.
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
    /// The output directory.
    pub out_dir: PathBuf,
}

/// Which scenario fields a plant build error is about.
fn build_fields(e: &PlantBuildError) -> &'static str {
    match e {
        PlantBuildError::InvalidStep(_) | PlantBuildError::Unstable { .. } => "`step`, `sub_steps`",
        PlantBuildError::InvalidSpeed(_) => "`initial_speed`, `linearization_speed`",
    }
}

/// Runs `scenario` in this one process and writes `trace.csv`, `summary.json` and `timing.json`
/// into `out_dir` (created if needed).
pub fn run(scenario: &Scenario, out_dir: &Path) -> Result<RunReport, RunError> {
    let mut stepper = InProcess::new(scenario)?;
    run_with(scenario, out_dir, &mut stepper)
}

/// Runs `scenario` with the plant and the controller in their own processes, in lock-step over
/// iceoryx2, and writes the same outputs as [`run`], to the byte.
pub fn run_multi(
    scenario: &Scenario,
    out_dir: &Path,
    options: &crate::runtime::multi::MultiOptions,
    observer: &mut dyn Observer,
) -> Result<RunReport, RunError> {
    // Refuse what the plant or the controller would refuse before any process starts.
    let _ = InProcess::new(scenario)?;
    let mut stepper = crate::runtime::multi::MultiProcess::launch(scenario, options)
        .map_err(|e| RunError::Runtime(Box::new(e)))?;
    run_observed(scenario, out_dir, &mut stepper, options.pace, observer)
}

/// The plant's secrets at a step: what the scenario's events have set so far.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Secrets {
    /// Actuator effectiveness.
    pub effectiveness: Effectiveness,
    /// Grip (longitudinal, lateral) per wheel.
    pub grip: [[f64; 2]; 4],
}

impl Default for Secrets {
    /// Healthy actuators on a nominal road.
    fn default() -> Self {
        Self {
            effectiveness: Effectiveness::default(),
            grip: [[1.0; 2]; 4],
        }
    }
}

/// What the run loop asks of a stepper at step k.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepRequest {
    /// k.
    pub step: u64,
    /// t_k [s].
    pub time: f64,
    /// The driver's request at t_k.
    pub driver: DriverRequest,
    /// Whether the controller computes at this step.
    pub control: bool,
    /// The plant's secrets.
    pub secrets: Secrets,
}

/// Why a stepper could not complete a step.
#[derive(Debug)]
pub enum StepFailed {
    /// The plant's step failed (a state became non-finite or left its range): its message.
    Plant(String),
    /// The runtime failed (a process died, a timeout, Ctrl-C, the transport): the error.
    Runtime(RunError),
}

/// Plant and controller, wherever they run: the run loop's view of them.
pub trait Stepper {
    /// The truth before step 0.
    fn initial(&mut self) -> TruthState;
    /// Runs step k; returns the truth after it and the telemetry of the command that acted.
    fn step(&mut self, request: &StepRequest) -> Result<(TruthState, Telemetry), StepFailed>;
    /// Ends the run: stops the processes (nothing to do in-process).
    fn finish(&mut self) {}
}

/// Plant and controller in this process.
pub struct InProcess {
    plant: Plant,
    control: Box<dyn Controller + Send>,
    command: PlantInput,
    link: crate::delay::Link,
}

impl InProcess {
    /// Builds the scenario's plant and controller.
    pub fn new(scenario: &Scenario) -> Result<Self, RunError> {
        let file = scenario.file.display().to_string();
        let plant = build_plant(scenario)?;
        let control =
            build_controller(scenario).map_err(|source| RunError::Controller { file, source })?;
        Ok(Self {
            plant,
            control,
            command: PlantInput::default(),
            link: crate::delay::Link::new(&scenario.closed_loop.delay),
        })
    }
}

impl Stepper for InProcess {
    fn initial(&mut self) -> TruthState {
        self.plant.truth()
    }

    fn step(&mut self, r: &StepRequest) -> Result<(TruthState, Telemetry), StepFailed> {
        self.plant.set_effectiveness(r.secrets.effectiveness);
        self.plant.set_grip(r.secrets.grip);
        let plant = &self.plant;
        if let Some((m, driver)) = self
            .link
            .sense(r.control, || (plant.measurement(), r.driver))
        {
            self.command = self.control.control(&m, &driver);
        }
        let input = self.link.actuate(self.command);
        self.plant
            .step(&input)
            .map_err(|e| StepFailed::Plant(e.to_string()))?;
        Ok((self.plant.truth(), self.control.telemetry()))
    }
}

/// The scenario's plant.
pub fn build_plant(scenario: &Scenario) -> Result<Plant, RunError> {
    Plant::new(&scenario.vehicle, &scenario.plant_config()).map_err(|source| RunError::Build {
        file: scenario.file.display().to_string(),
        fields: build_fields(&source),
        source,
    })
}

/// The scenario's controller (the driver alone without a controller file).
pub fn build_controller(
    scenario: &Scenario,
) -> Result<Box<dyn Controller + Send>, ControllerBuildError> {
    let spec = &scenario.closed_loop;
    match &spec.loaded {
        Some(loaded) => controller::build(
            spec.controller,
            closed_loop::chapter(scenario.model),
            loaded,
        ),
        None => Ok(Box::new(DriverOnly)),
    }
}

/// The driver's request at time `t` from the scenario's profiles.
pub fn driver_at(scenario: &Scenario, t: f64) -> DriverRequest {
    let (brake, drive) = scenario.profiles.pedal.torques(t);
    DriverRequest {
        front_steer: scenario.profiles.steering.angle(t),
        drive_torque: drive,
        brake_torque: brake,
    }
}

/// Runs `scenario` with `stepper` and writes the outputs into `out_dir`.
pub fn run_with(
    scenario: &Scenario,
    out_dir: &Path,
    stepper: &mut dyn Stepper,
) -> Result<RunReport, RunError> {
    run_paced(scenario, out_dir, stepper, None)
}

/// [`run_with`], paced: with `pace = Some(r)`, step k starts no earlier than t_k/r seconds of
/// wall-clock time after the start (r = 1 is real time); `None` runs as fast as possible. Pacing
/// changes when the steps run, never what they compute.
pub fn run_paced(
    scenario: &Scenario,
    out_dir: &Path,
    stepper: &mut dyn Stepper,
    pace: Option<f64>,
) -> Result<RunReport, RunError> {
    run_observed(scenario, out_dir, stepper, pace, &mut ())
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

/// [`run_paced`], showing every recorded row to `observer`.
pub fn run_observed(
    scenario: &Scenario,
    out_dir: &Path,
    stepper: &mut dyn Stepper,
    pace: Option<f64>,
    observer: &mut dyn Observer,
) -> Result<RunReport, RunError> {
    run_recorded(scenario, out_dir, stepper, pace, observer, true)
}

/// [`run`] without `trace.bin`: for batches of runs (`compare`, `sensitivity`, `results`),
/// whose binary traces would take 18 MB a 10 s case and which replay does not need.
pub fn run_without_binary(scenario: &Scenario, out_dir: &Path) -> Result<RunReport, RunError> {
    let mut stepper = InProcess::new(scenario)?;
    run_recorded(scenario, out_dir, &mut stepper, None, &mut (), false)
}

/// The run loop; `binary` says whether to write `trace.bin`.
fn run_recorded(
    scenario: &Scenario,
    out_dir: &Path,
    stepper: &mut dyn Stepper,
    pace: Option<f64>,
    observer: &mut dyn Observer,
    binary: bool,
) -> Result<RunReport, RunError> {
    let file = scenario.file.display().to_string();
    let spec = &scenario.closed_loop;
    let ratio = scenario.control_ratio();
    let reference_vehicle = spec.loaded.as_ref().map_or(&scenario.vehicle, |l| &l.model);
    let mut tracker = Tracker::new(reference_vehicle, scenario.model, spec.obstacle);
    let driver_at = |t: f64| driver_at(scenario, t);
    std::fs::create_dir_all(out_dir).map_err(|source| RunError::OutputDir {
        dir: out_dir.display().to_string(),
        source,
    })?;
    let trace_path = out_dir.join(TRACE_FILE);
    let summary_path = out_dir.join(SUMMARY_FILE);
    let mut trace = TraceWriter::create(&trace_path)?;
    let header = Header {
        magic: crate::binary::MAGIC,
        wire_version: crate::runtime::wire::WIRE_VERSION,
        scenario_file: scenario.file.clone(),
        scenario: scenario.name.clone(),
        controller: spec.controller.name().to_string(),
        steps: scenario.steps,
        modified: scenario.modified.clone(),
    };
    let binary_path = out_dir.join(BINARY_FILE);
    let mut binary = if binary {
        BinaryWriter::create(&binary_path, &header)
    } else {
        BinaryWriter::none(&binary_path)
    }
    .map_err(|e| RunError::Binary(Box::new(e)))?;

    let mut latency = crate::latency::LatencyHistogram::new();
    let mut started = Instant::now();
    let mut extremes = Extremes::default();
    let mut truth = stepper.initial();
    extremes.observe(&truth);
    let mut driver = driver_at(0.0);
    tracker.start(&truth, driver.front_steer);
    let initial_written = binary.write(&Record::Initial(truth));
    let mut next_event = 0;
    let mut controller_steps = 0u64;
    let mut secrets = Secrets::default();
    let mut row = loop_row(
        &driver,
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
    let mut recorded = match trace.write_loop(&truth, &row) {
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
    if failure.is_none() {
        for k in 0..scenario.steps {
            let t = k as f64 * scenario.step;
            let mut paused_for = std::time::Duration::ZERO;
            while crate::runtime::channel::PAUSED.load(std::sync::atomic::Ordering::Relaxed)
                && !crate::runtime::channel::INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed)
            {
                std::thread::sleep(std::time::Duration::from_millis(5));
                paused_for += std::time::Duration::from_millis(5);
            }
            // A paced run resumes at its pace, not by catching up on the pause.
            started += paused_for;
            if let Some(rate) = pace {
                let due = started + std::time::Duration::from_secs_f64(t / rate);
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
            }
            next_event = spec.apply_events(&mut secrets, t, next_event);
            driver = driver_at(t);
            let control = k.is_multiple_of(ratio);
            controller_steps += u64::from(control);
            let request = StepRequest {
                step: k,
                time: t,
                driver,
                control,
                secrets,
            };
            // Ctrl-C (or `stop` on stdin) ends the run between steps, wherever the steps run.
            let outcome = if crate::runtime::channel::INTERRUPTED
                .load(std::sync::atomic::Ordering::Relaxed)
            {
                Err(StepFailed::Runtime(RunError::Runtime(Box::new(
                    crate::runtime::multi::RuntimeError::Peer(
                        crate::runtime::channel::RecvError::Interrupted,
                    ),
                ))))
            } else {
                let began = Instant::now();
                let outcome = stepper.step(&request);
                latency.record(began.elapsed());
                outcome
            };
            let telemetry = match outcome {
                Ok((after, telemetry)) => {
                    truth = after;
                    telemetry
                }
                Err(failed) => {
                    // The plant's message names its step; a runtime failure gets it here.
                    let message = match failed {
                        StepFailed::Plant(message) => message,
                        StepFailed::Runtime(error) => format!("step {k} (t = {t:.6} s): {error}"),
                    };
                    let error = RunError::Step {
                        file: file.clone(),
                        message: message.clone(),
                        rows: 0,
                        trace: trace_path.display().to_string(),
                        summary: summary_path.display().to_string(),
                    };
                    failure = Some((error, message));
                    break;
                }
            };
            done = k + 1;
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
            tracker.step(&truth, driver.front_steer, scenario.step);
            row = loop_row(&driver, &tracker, &telemetry, next_event, controller_steps);
            if done.is_multiple_of(scenario.record_every) || done == scenario.steps {
                if let Err(e) = trace.write_loop(&truth, &row) {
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
        if trace.write_loop(&truth, &row).is_ok() {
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
        final_theta_norm: row[30],
        events_applied: next_event,
        delay: spec.delay,
    };
    let summary = Summary::new(&facts, &extremes, &truth, done, rows, message, &closed);
    let simulated = truth.time;
    let timing = Timing {
        wall_time_s: wall,
        steps: done,
        steps_per_second: if wall > 0.0 { done as f64 / wall } else { 0.0 },
        simulated_time_s: simulated,
        real_time_factor: if wall > 0.0 { simulated / wall } else { 0.0 },
        trace_rows: rows,
        step_latency: latency.summary(),
    };
    // The end marker; a failure to write it leaves a file that still reads up to its last step.
    let ended = binary
        .write(&Record::End {
            completed: summary.completed,
            error: summary.error.clone(),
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

/// The closed-loop values of a trace row ([`LOOP_COLUMNS`]).
fn loop_row(
    driver: &DriverRequest,
    tracker: &Tracker,
    telemetry: &Telemetry,
    events: usize,
    controller_steps: u64,
) -> LoopRow {
    let mut row = [0.0; LOOP_COLUMNS.len()];
    row[0] = driver.front_steer;
    row[1] = driver.drive_torque;
    row[2] = driver.brake_torque;
    row[3] = tracker.yaw_rate_ref;
    row[4] = tracker.yaw_ref;
    row[5] = tracker.x_ref;
    row[6] = tracker.y_ref;
    row[7] = tracker.lateral_deviation;
    row[8..13].copy_from_slice(&telemetry.virtual_demand);
    row[13..18].copy_from_slice(&telemetry.virtual_produced);
    row[18..30].copy_from_slice(&telemetry.actuators);
    row[30] = telemetry.theta_norm;
    row[31] = events as f64;
    row[32] = controller_steps as f64;
    row
}
