//! `supervisor replay`: turns a binary trace back into `trace.csv` and `summary.json` (the same
//! bytes as the recording run's, since they are made by the same run loop from the same numbers),
//! or checks it against a rerun of its scenario, step by step and bit for bit.
//!
//! A recording is trusted no further than it is checked. Before anything of it is used: its
//! frames' lengths and checksums ([`crate::record::binary`]); that it is not of a scenario
//! changed in memory; that the scenario file it names, rebuilt as the run was (its controller
//! included), still has the resolved run's digest that the header records; and record by record
//! that the values are what a run of that scenario can produce: an initial state, then steps
//! numbered from 0 at t_k = k·h with finite numbers, effectiveness in [0, 1] and grip in [0, 2],
//! then an end record that agrees with the step count. Both [`to_csv`] and [`check`] read the
//! file twice, once to check it whole and once to replay it, so that a damaged file writes no
//! outputs and runs nothing; each pass holds one record at a time. [`check`] takes its requests
//! from the scenario, never from the file, and compares the recorded ones with them, so that no
//! recorded value ever reaches a plant.

use crate::in_process::InProcess;
use crate::record::binary::{self, BinaryError, BinaryReader, Record};
use crate::record::schema::first_non_finite_truth;
use crate::run::{self, Controls, Outputs, RunError, RunReport};
use crate::scenario::{Scenario, ScenarioError, resolved};
use crate::schedule::Schedule;
use crate::step::{StepFailed, StepRequest, Stepper};
use controller::{ControllerKind, Telemetry};
use plant::TruthState;
use std::path::Path;

/// Why a replay failed: each a sentence that names the binary trace.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The binary trace is not readable, damaged or truncated.
    #[error(transparent)]
    Binary(#[from] BinaryError),
    /// The recording's scenario file is not usable any more.
    #[error("{trace}: the recording's scenario cannot be rebuilt: {source}")]
    Scenario {
        /// The binary trace, as named by the user.
        trace: String,
        /// Why the scenario could not be read.
        source: Box<ScenarioError>,
    },
    /// The scenario file the header names is not a regular file of a scenario's size.
    #[error("{trace}: the recording's scenario file {scenario} {reason}")]
    ScenarioFile {
        /// The binary trace, as named by the user.
        trace: String,
        /// The scenario file, as the header names it.
        scenario: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The header names a controller this program does not know.
    #[error("{trace}: the header names a controller this program does not know: {name:?}")]
    UnknownController {
        /// The binary trace, as named by the user.
        trace: String,
        /// The controller's name, as recorded.
        name: String,
    },
    /// The scenario (or its vehicle or controller file) is not what was recorded.
    #[error(
        "{trace}: the scenario file {scenario} (or the vehicle or controller file it names) \
         changed since the recording: the run it describes now has the digest {now}…, the \
         recorded run {recorded}… (a program that reads the same files into another run gives \
         this too); restore the files as they were, or record the run again"
    )]
    Changed {
        /// The binary trace, as named by the user.
        trace: String,
        /// The scenario file, as the header names it.
        scenario: String,
        /// The recorded digest's first 8 bytes, hex.
        recorded: String,
        /// The first 8 bytes of the digest of the run the files describe now, hex.
        now: String,
    },
    /// The command log beside a real-time recording is not readable or not what such a run logs.
    #[error("{trace}: the real-time run's command log beside it: {source}")]
    Log {
        /// The binary trace, as named by the user.
        trace: String,
        /// Why the log was refused.
        source: Box<crate::realtime::files::LogError>,
    },
    /// The command log beside the recording is missing, another run's, or beside a lock-step
    /// recording.
    #[error("{trace}: {reason} (in {dir})")]
    LogMismatch {
        /// The binary trace, as named by the user.
        trace: String,
        /// The directory of the recording.
        dir: String,
        /// What is wrong.
        reason: String,
    },
    /// A record holds what no run of the scenario can produce.
    #[error("{trace}: {record} is not what a run of its scenario records: {reason}")]
    Invalid {
        /// The binary trace, as named by the user.
        trace: String,
        /// Which record ("record 5 (step 4)").
        record: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The recorded run did not complete: its outputs were replayed up to where it stopped.
    #[error(
        "{trace}: the recorded run did not complete after {steps} steps ({reason}); the replayed \
         outputs up to there are in {out}"
    )]
    Incomplete {
        /// The binary trace, as named by the user.
        trace: String,
        /// Steps the recording holds.
        steps: u64,
        /// Why the recorded run stopped.
        reason: String,
        /// The output directory.
        out: String,
    },
    /// The replay's run could not start or write its outputs.
    #[error("{trace}: the replay failed: {source}")]
    Run {
        /// The binary trace, as named by the user.
        trace: String,
        /// The run loop's error (it names the output files).
        source: Box<RunError>,
    },
    /// The replay of a recording that passed every check did not end as the recorded run did
    /// (the recorded numbers make the run loop stop where the recorded run went on, or the
    /// other way round): only a forged recording does that.
    #[error(
        "{trace}: the replay does not end as the recorded run did ({recorded}): {replayed}; the \
         replayed outputs are in {out}"
    )]
    Diverged {
        /// The binary trace, as named by the user.
        trace: String,
        /// How the recorded run ended.
        recorded: String,
        /// How the replay ended.
        replayed: String,
        /// The output directory.
        out: String,
    },
    /// The recorded run's scenario was changed in memory: the file cannot rebuild it.
    #[error(
        "{file}: this recording is of a scenario changed in memory ({how}); its file cannot \
         rebuild that run, so it is not replayed"
    )]
    Modified {
        /// The binary trace, as named by the user.
        file: String,
        /// How the scenario was changed, as its header records it.
        how: String,
    },
    /// The rerun differs from the recording.
    #[error("{trace}: the rerun differs from the recording at {at}")]
    Mismatch {
        /// The binary trace, as named by the user.
        trace: String,
        /// Where ("step 4: the truth").
        at: String,
    },
}

/// What [`check`] found: every recorded step the same bits as the rerun's.
#[derive(Debug, Clone, PartialEq)]
pub struct Checked {
    /// Steps compared.
    pub steps: u64,
    /// Planned steps of the scenario.
    pub planned: u64,
    /// Why the recorded run stopped early, if it did (`summary.json`'s `error`).
    pub stopped: Option<String>,
}

/// One checked item of a recording after its initial state.
#[allow(clippy::large_enum_variant)]
enum Item {
    Step(StepRequest, TruthState, Telemetry),
    /// The end record, checked against the steps before it: why the run stopped, if it did.
    End(Option<String>),
}

fn first_non_finite_telemetry(m: &Telemetry) -> Option<(String, f64)> {
    let named = [
        ("yaw_rate_ref", m.yaw_rate_ref),
        ("theta_norm", m.theta_norm),
    ];
    let arrays: [(&str, &[f64]); 3] = [
        ("virtual_demand", &m.virtual_demand),
        ("virtual_produced", &m.virtual_produced),
        ("actuators", &m.actuators),
    ];
    named
        .iter()
        .find(|(_, v)| !v.is_finite())
        .map(|(n, v)| (n.to_string(), *v))
        .or_else(|| {
            arrays.iter().find_map(|(n, a)| {
                a.iter()
                    .position(|v| !v.is_finite())
                    .map(|i| (format!("{n}[{i}]"), a[i]))
            })
        })
}

/// The first thing wrong with a recorded request at step `k` of `scenario`, if any.
fn request_fault(r: &StepRequest, k: u64, scenario: &Scenario) -> Option<String> {
    if r.step != k {
        return Some(format!(
            "its request is numbered step {}, and steps are consecutive from 0",
            r.step
        ));
    }
    let t = k as f64 * scenario.step;
    if r.time.to_bits() != t.to_bits() {
        return Some(format!(
            "its request's time is {} s, not k·h = {t} s",
            r.time
        ));
    }
    let d = &r.driver;
    for (name, v) in [
        ("front_steer", d.front_steer),
        ("drive_torque", d.drive_torque),
        ("brake_torque", d.brake_torque),
    ] {
        if !v.is_finite() {
            return Some(format!("the driver's {name} is {v}, not a finite number"));
        }
    }
    let e = &r.secrets.effectiveness;
    for (name, values) in [
        ("steering", &e.steer),
        ("drive torque", &e.wheel_torque),
        ("suspension", &e.suspension),
    ] {
        if let Some(w) = values.iter().position(|v| !(0.0..=1.0).contains(v)) {
            return Some(format!(
                "the {name} effectiveness of wheel {} is {}, outside [0, 1]",
                w + 1,
                values[w]
            ));
        }
    }
    for (w, g) in r.secrets.grip.iter().enumerate() {
        for (name, v) in [("longitudinal", g[0]), ("lateral", g[1])] {
            if !(0.0..=2.0).contains(&v) {
                return Some(format!(
                    "the {name} grip under wheel {} is {v}, outside [0, 2]",
                    w + 1
                ));
            }
        }
    }
    None
}

/// The first thing wrong with a recorded truth after `steps` steps of `scenario`, if any.
fn truth_fault(t: &TruthState, steps: u64, scenario: &Scenario) -> Option<String> {
    if let Some((column, v)) = first_non_finite_truth(t) {
        return Some(format!(
            "the truth's `{column}` is {v}, not a finite number"
        ));
    }
    if t.step != steps {
        return Some(format!(
            "the truth is numbered step {}, not {steps}",
            t.step
        ));
    }
    let time = steps as f64 * scenario.step;
    if t.time.to_bits() != time.to_bits() {
        return Some(format!("the truth's time is {} s, not {time} s", t.time));
    }
    None
}

/// A recording's items, each checked against its scenario before it is handed on.
struct Items<'a> {
    reader: BinaryReader,
    scenario: &'a Scenario,
    /// What the scenario asks at each step, to compare the recorded requests with.
    schedule: Schedule<'a>,
    /// Step records so far.
    steps: u64,
    /// A real-time run's log digests, from its timing record.
    timing: Option<crate::realtime::files::LogDigests>,
}

impl<'a> Items<'a> {
    fn new(reader: BinaryReader, scenario: &'a Scenario) -> Self {
        Self {
            reader,
            scenario,
            schedule: Schedule::new(scenario),
            steps: 0,
            timing: None,
        }
    }

    fn trace(&self) -> String {
        self.reader.path().to_string()
    }

    fn invalid(&self, record: String, reason: String) -> ReplayError {
        ReplayError::Invalid {
            trace: self.trace(),
            record,
            reason,
        }
    }

    fn next(&mut self) -> Result<Item, ReplayError> {
        loop {
            let index = self.reader.index();
            let Some(record) = self.reader.next_record()? else {
                return Err(self.invalid(
                    format!("record {index}"),
                    "it follows the end record".into(),
                ));
            };
            match record {
                Record::Timing { commands, overruns } => {
                    if self.timing.is_some() {
                        return Err(self
                            .invalid(format!("record {index}"), "a second timing record".into()));
                    }
                    self.timing = Some((commands, overruns));
                }
                Record::End { .. } | Record::Initial(_) | Record::Step { .. }
                    if self.timing.is_some() && !matches!(record, Record::End { .. }) =>
                {
                    return Err(self.invalid(
                        format!("record {index}"),
                        "only the end record may follow the timing record".into(),
                    ));
                }
                record => return self.item(index, record),
            }
        }
    }

    fn item(&mut self, index: u64, record: Record) -> Result<Item, ReplayError> {
        let planned = self.scenario.steps;
        match record {
            Record::Initial(_) => {
                Err(self.invalid(format!("record {index}"), "a second initial state".into()))
            }
            Record::Step {
                request,
                truth,
                telemetry,
            } => {
                let k = self.steps;
                let name = format!("record {index} (step {k})");
                if k >= planned {
                    return Err(self.invalid(
                        name,
                        format!("a step beyond the scenario's {planned} steps"),
                    ));
                }
                let fault = request_fault(&request, k, self.scenario)
                    .or_else(|| truth_fault(&truth, k + 1, self.scenario))
                    .or_else(|| {
                        first_non_finite_telemetry(&telemetry).map(|(name, v)| {
                            format!("the telemetry's `{name}` is {v}, not a finite number")
                        })
                    });
                if let Some(reason) = fault {
                    return Err(self.invalid(name, reason));
                }
                if bytes(&request) != bytes(&self.schedule.next_request()) {
                    return Err(self.invalid(
                        name,
                        "its request is not what the scenario asks at that step (the driver's \
                         request, the events' secrets or the control flag differ)"
                            .into(),
                    ));
                }
                self.steps += 1;
                Ok(Item::Step(request, truth, telemetry))
            }
            Record::Timing { .. } => Err(self.invalid(
                format!("record {index}"),
                "a timing record out of place".into(),
            )),
            Record::End { completed, error } => {
                let steps = self.steps;
                let fault = match (completed, &error) {
                    (true, Some(_)) => Some("it says the run completed, with an error".into()),
                    (false, None) => Some("it says the run did not complete, without why".into()),
                    (true, None) if steps != planned => Some(format!(
                        "it says the run completed, after {steps} of {planned} steps"
                    )),
                    _ => None,
                };
                if let Some(reason) = fault {
                    return Err(self.invalid(format!("record {index} (the end record)"), reason));
                }
                Ok(Item::End(error))
            }
        }
    }

    /// Record 0, which must be the initial state.
    fn initial(&mut self) -> Result<TruthState, ReplayError> {
        let Some(Record::Initial(truth)) = self.reader.next_record()? else {
            return Err(self.invalid(
                "record 0".into(),
                "a recording starts with the initial state, and this is not one".into(),
            ));
        };
        if let Some(reason) = truth_fault(&truth, 0, self.scenario) {
            return Err(self.invalid("record 0 (the initial state)".into(), reason));
        }
        Ok(truth)
    }
}

fn bytes<T: serde::Serialize>(v: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(v, bincode::config::standard()).unwrap_or_default()
}

/// The largest scenario file replay reads \[bytes\].
const MAX_SCENARIO_FILE_BYTES: u64 = resolved::MAX_RESOLVED_BYTES as u64;

/// Opens the recording and rebuilds its scenario, refusing a recording of a scenario changed in
/// memory or since.
fn open(bin: &Path) -> Result<(Scenario, BinaryReader), ReplayError> {
    let trace = bin.display().to_string();
    let reader = BinaryReader::open(bin)?;
    let header = reader.header().clone();
    if let Some(how) = header.modified {
        return Err(ReplayError::Modified { file: trace, how });
    }
    let kind = ControllerKind::from_name(&header.controller).ok_or_else(|| {
        ReplayError::UnknownController {
            trace: trace.clone(),
            name: header.controller.clone(),
        }
    })?;
    let file = &header.scenario_file;
    let scenario_file = |reason: String| ReplayError::ScenarioFile {
        trace: trace.clone(),
        scenario: file.display().to_string(),
        reason,
    };
    // A header names any path: read only a file of a scenario's size (not a device, a pipe).
    match std::fs::metadata(file) {
        Ok(m) if !m.is_file() => return Err(scenario_file("is not a regular file".into())),
        Ok(m) if m.len() > MAX_SCENARIO_FILE_BYTES => {
            return Err(scenario_file(format!(
                "is {} bytes, more than a scenario file's limit of {MAX_SCENARIO_FILE_BYTES}",
                m.len()
            )));
        }
        // A missing file is reported by the scenario's reader, in its words.
        _ => {}
    }
    let scenario = Scenario::from_file(file)
        .and_then(|s| s.with_controller(kind))
        .map_err(|e| ReplayError::Scenario {
            trace: trace.clone(),
            source: Box::new(e),
        })?;
    let now = binary::digest(&scenario)?;
    if now != header.digest {
        return Err(ReplayError::Changed {
            trace,
            scenario: file.display().to_string(),
            recorded: binary::hex(&header.digest[..8]),
            now: binary::hex(&now[..8]),
        });
    }
    if header.steps != scenario.steps || header.scenario != scenario.name {
        return Err(ReplayError::Invalid {
            trace,
            record: "the header".into(),
            reason: format!(
                "it says {} steps of {:?}, and the scenario has {} steps of {:?}",
                header.steps, header.scenario, scenario.steps, scenario.name
            ),
        });
    }
    Ok((scenario, reader))
}

/// What a whole pass over a recording found: the steps it holds, why it stopped (if it did),
/// and a real-time run's log digests.
struct Whole {
    steps: u64,
    stopped: Option<String>,
    timing: Option<crate::realtime::files::LogDigests>,
}

/// Attaches the command log of a real-time recording (`commands.csv`, `overruns.csv` beside
/// it) to its scenario, refusing a log that is missing, not the one the recording names, or
/// beside a recording of the lock-step.
fn attach_log(bin: &Path, scenario: &mut Scenario, whole: &Whole) -> Result<(), ReplayError> {
    use crate::realtime::files;
    let trace = bin.display().to_string();
    let dir = bin.parent().unwrap_or(Path::new("."));
    let log_error = |e| ReplayError::Log {
        trace: trace.clone(),
        source: Box::new(e),
    };
    let found = files::digests(dir).map_err(log_error)?;
    let refuse = |reason: &str| ReplayError::LogMismatch {
        trace: trace.clone(),
        dir: dir.display().to_string(),
        reason: reason.to_string(),
    };
    match (whole.timing, found) {
        (None, None) => Ok(()),
        (None, Some(_)) => Err(refuse(
            "a command log lies beside a recording of the lock-step (remove commands.csv and \
             overruns.csv, or replay the real-time run's own recording)",
        )),
        (Some(_), None) => Err(refuse(
            "the recording is of a real-time run, and its command log (commands.csv, \
             overruns.csv) is not beside it: copy it with the recording",
        )),
        (Some(recorded), Some(now)) if recorded != now => Err(refuse(
            "the command log beside it is not the one the real-time run wrote (its digests \
             differ): copy the run's own commands.csv and overruns.csv with the recording",
        )),
        (Some(_), Some(_)) => {
            let log = files::read(dir, scenario.control_ratio(), whole.steps).map_err(log_error)?;
            scenario.replayed_timing = Some(Box::new(log));
            Ok(())
        }
    }
}

/// The recording's scenario as a rerun in the lock-step runs it: rebuilt from the files the
/// header names (refused when they changed since), with the command log of a real-time run
/// beside the recording (`commands.csv`, `overruns.csv`) attached, so that the rerun replays its
/// timing ([`crate::realtime`]), and, for a recording that stopped, its stop: the rerun writes
/// its `trace.csv` and `summary.json` bit for bit. The second value is why the recorded run
/// stopped, if it did.
pub fn rerun_scenario(bin: &Path) -> Result<(Scenario, Option<(u64, String)>), ReplayError> {
    let whole = check_whole(bin)?;
    let (mut scenario, _) = open(bin)?;
    attach_log(bin, &mut scenario, &whole)?;
    let stop = whole.stopped.clone().map(|reason| (whole.steps, reason));
    scenario.replayed_stop = stop.clone();
    Ok((scenario, stop))
}

/// The recording as the run loop's stepper: each step hands back the recorded truth and
/// telemetry, after checking that the run loop asks what the recording asked.
struct Recorded<'a> {
    items: Items<'a>,
    /// A real-time recording's timing, read from its log step by step.
    timing: Option<(crate::realtime::LogCursor<'a>, crate::realtime::StepTiming)>,
    initial: TruthState,
    /// The first problem met (the file changed between the passes); the run stops at it.
    failed: Option<ReplayError>,
}

impl Stepper for Recorded<'_> {
    fn initial(&mut self) -> TruthState {
        self.initial
    }

    fn timed(&self) -> bool {
        self.timing.is_some()
    }

    fn timing(&self) -> Option<crate::realtime::StepTiming> {
        self.timing.as_ref().map(|(_, now)| *now)
    }

    fn step(&mut self, r: &StepRequest) -> Result<(TruthState, Telemetry), StepFailed> {
        let item = match self.items.next() {
            Ok(item) => item,
            Err(e) => {
                let message = e.to_string();
                self.failed = Some(e);
                return Err(StepFailed::Plant(message));
            }
        };
        match item {
            Item::Step(request, truth, telemetry) => {
                if let Some((cursor, now)) = &mut self.timing {
                    *now = cursor.step(r.step);
                }
                if bytes(&request) != bytes(r) {
                    let e = ReplayError::Mismatch {
                        trace: self.items.trace(),
                        at: format!(
                            "step {}: the scenario asks something else than the recording did",
                            r.step
                        ),
                    };
                    let message = e.to_string();
                    self.failed = Some(e);
                    return Err(StepFailed::Plant(message));
                }
                Ok((truth, telemetry))
            }
            // The recorded run stopped here: its own reason, so the summary says what it said.
            Item::End(error) => {
                Err(StepFailed::Plant(error.unwrap_or_else(|| {
                    format!("the recording ends before step {}", r.step)
                })))
            }
        }
    }
}

/// Reads the whole recording once, checking every record; returns the steps it holds and its
/// end record's error.
fn check_whole(bin: &Path) -> Result<Whole, ReplayError> {
    let (scenario, reader) = open(bin)?;
    let mut items = Items::new(reader, &scenario);
    items.initial()?;
    loop {
        match items.next()? {
            Item::Step(..) => {}
            Item::End(error) => {
                return Ok(Whole {
                    steps: items.steps,
                    stopped: error,
                    timing: items.timing,
                });
            }
        }
    }
}

/// Writes the recording's `trace.csv`, `summary.json` (and a copy of `trace.bin`) into `out`.
/// A recording of a run that did not complete replays to the same outputs and returns
/// [`ReplayError::Incomplete`].
pub fn to_csv(bin: &Path, out: &Path) -> Result<RunReport, ReplayError> {
    // First the whole file: a damaged one writes nothing.
    let whole = check_whole(bin)?;
    let (mut scenario, reader) = open(bin)?;
    attach_log(bin, &mut scenario, &whole)?;
    let (steps, stopped) = (whole.steps, whole.stopped);
    let mut items = Items::new(reader, &scenario);
    let initial = items.initial()?;
    let mut recorded = Recorded {
        items,
        timing: scenario
            .replayed_timing
            .as_deref()
            .map(|log| (crate::realtime::LogCursor::new(log), Default::default())),
        initial,
        failed: None,
    };
    let ran = run::run_stepper(
        &scenario,
        out,
        &mut recorded,
        &Controls::default(),
        &mut (),
        Outputs::WithBinary,
    );
    if let Some(e) = recorded.failed {
        return Err(e);
    }
    let trace = bin.display().to_string();
    let diverged = |recorded: String, replayed: String| ReplayError::Diverged {
        trace: trace.clone(),
        recorded,
        replayed,
        out: out.display().to_string(),
    };
    let replayed = match ran {
        Ok(report) => Ok(report),
        Err(RunError::Step { message, .. }) => Err(message),
        Err(e) => {
            return Err(ReplayError::Run {
                trace,
                source: Box::new(e),
            });
        }
    };
    match (replayed, stopped) {
        (Ok(report), None) => Ok(report),
        // A recording of a failed run replays to the same failure: its outputs are written.
        (Err(replayed), Some(reason)) if replayed == reason => Err(ReplayError::Incomplete {
            trace,
            steps,
            reason,
            out: out.display().to_string(),
        }),
        (Err(replayed), None) => Err(diverged("it completed".into(), replayed)),
        (Ok(_), Some(reason)) => Err(diverged(
            format!("it stopped: {reason}"),
            "the replay completed".into(),
        )),
        (Err(replayed), Some(reason)) => Err(diverged(format!("it stopped: {reason}"), replayed)),
    }
}

/// Reruns the recording's scenario in this process, with the scenario's own requests, and
/// compares every step with the recording, bit for bit.
pub fn check(bin: &Path) -> Result<Checked, ReplayError> {
    // First the whole file: damage is reported as such, before any rerun.
    let whole = check_whole(bin)?;
    let (mut scenario, reader) = open(bin)?;
    attach_log(bin, &mut scenario, &whole)?;
    let trace = bin.display().to_string();
    let mismatch = |at: String| ReplayError::Mismatch {
        trace: trace.clone(),
        at,
    };
    let mut items = Items::new(reader, &scenario);
    let initial = items.initial()?;
    let mut live = InProcess::new(&scenario).map_err(|e| ReplayError::Run {
        trace: trace.clone(),
        source: Box::new(RunError::from(e)),
    })?;
    if bytes(&live.initial()) != bytes(&initial) {
        return Err(mismatch("the initial state".into()));
    }
    let mut schedule = Schedule::new(&scenario);
    loop {
        match items.next()? {
            Item::Step(recorded, truth, telemetry) => {
                let request = schedule.next_request();
                let k = request.step;
                if bytes(&request) != bytes(&recorded) {
                    return Err(mismatch(format!(
                        "step {k}: the request (the driver, the events' secrets or the control \
                         flag)"
                    )));
                }
                let (t, m) = live
                    .step(&request)
                    .map_err(|_| mismatch(format!("step {k}: the rerun failed")))?;
                if bytes(&t) != bytes(&truth) {
                    return Err(mismatch(format!("step {k}: the truth")));
                }
                if bytes(&m) != bytes(&telemetry) {
                    return Err(mismatch(format!("step {k}: the controller's telemetry")));
                }
            }
            Item::End(error) => {
                return Ok(Checked {
                    steps: items.steps,
                    planned: scenario.steps,
                    stopped: error,
                });
            }
        }
    }
}
