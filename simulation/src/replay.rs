//! `supervisor replay`: turns a binary trace back into `trace.csv` and `summary.json` (the same
//! bytes as the recording run's, since they are made by the same run loop from the same numbers),
//! or checks it against a rerun of its scenario, step by step and bit for bit.

use crate::in_process::InProcess;
use crate::record::binary::{self, BinaryError, Record};
use crate::run::{self, Controls, Outputs, RunError, RunReport};
use crate::scenario::{Scenario, ScenarioError};
use crate::step::{StepFailed, StepRequest, Stepper};
use controller::{ControllerKind, Telemetry};
use plant::TruthState;
use std::path::Path;

/// Why a replay failed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The binary trace is not readable.
    #[error(transparent)]
    Binary(#[from] BinaryError),
    /// The recording's scenario file is not usable any more.
    #[error("the recording's scenario: {0}")]
    Scenario(#[from] Box<ScenarioError>),
    /// The recording is not complete enough to replay.
    #[error("{0}")]
    Malformed(String),
    /// Writing the outputs failed.
    #[error(transparent)]
    Run(#[from] Box<RunError>),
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
    #[error("the rerun differs from the recording at {0}")]
    Mismatch(String),
}

struct Recorded {
    initial: TruthState,
    steps: Vec<(StepRequest, TruthState, Telemetry)>,
    next: usize,
    end_error: Option<String>,
}

impl Stepper for Recorded {
    fn initial(&mut self) -> TruthState {
        self.initial
    }

    fn step(&mut self, r: &StepRequest) -> Result<(TruthState, Telemetry), StepFailed> {
        let Some((request, truth, telemetry)) = self.steps.get(self.next) else {
            // The recording ended here: its own reason, or that it was cut short.
            let why = self
                .end_error
                .clone()
                .unwrap_or_else(|| format!("the recording ends before step {}", r.step));
            return Err(StepFailed::Plant(why));
        };
        if request != r {
            return Err(StepFailed::Plant(format!(
                "step {}: the scenario asks something else than the recording did (was the scenario file changed?)",
                r.step
            )));
        }
        self.next += 1;
        Ok((*truth, *telemetry))
    }
}

fn load(bin: &Path) -> Result<(Scenario, Recorded), ReplayError> {
    let (header, records) = binary::read(bin)?;
    if let Some(how) = header.modified {
        return Err(ReplayError::Modified {
            file: bin.display().to_string(),
            how,
        });
    }
    let kind = ControllerKind::from_name(&header.controller).ok_or_else(|| {
        ReplayError::Malformed(format!("unknown controller {}", header.controller))
    })?;
    let scenario = Scenario::from_file(&header.scenario_file)
        .and_then(|s| s.with_controller(kind))
        .map_err(Box::new)?;
    let mut it = records.into_iter();
    let initial = match it.next() {
        Some(Record::Initial(t)) => t,
        _ => {
            return Err(ReplayError::Malformed(format!(
                "{}: no initial state",
                bin.display()
            )));
        }
    };
    let mut steps = Vec::new();
    let mut end_error = None;
    for r in it {
        match r {
            Record::Step {
                request,
                truth,
                telemetry,
            } => steps.push((request, truth, telemetry)),
            Record::End { error, .. } => end_error = error,
            Record::Initial(_) => {
                return Err(ReplayError::Malformed("a second initial state".into()));
            }
        }
    }
    Ok((
        scenario,
        Recorded {
            initial,
            steps,
            next: 0,
            end_error,
        },
    ))
}

/// Writes the recording's `trace.csv`, `summary.json` (and a copy of `trace.bin`) into `out`.
pub fn to_csv(bin: &Path, out: &Path) -> Result<RunReport, ReplayError> {
    let (scenario, mut recorded) = load(bin)?;
    let ran = run::run_stepper(
        &scenario,
        out,
        &mut recorded,
        &Controls::default(),
        &mut (),
        Outputs::WithBinary,
    );
    match ran {
        Ok(report) => Ok(report),
        // A recording of a failed run replays to the same failure: its outputs are written.
        Err(RunError::Step { .. }) => Err(ReplayError::Malformed(format!(
            "the recording ends early (its run did not complete); the outputs up to there are in {}",
            out.display()
        ))),
        Err(e) => Err(Box::new(e).into()),
    }
}

fn bytes<T: serde::Serialize>(v: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(v, bincode::config::standard()).unwrap_or_default()
}

/// Reruns the recording's scenario in this process and compares every step, bit for bit.
/// Returns the number of steps compared.
pub fn check(bin: &Path) -> Result<u64, ReplayError> {
    let (scenario, recorded) = load(bin)?;
    let mut live = InProcess::new(&scenario).map_err(|e| Box::new(RunError::from(e)))?;
    if bytes(&live.initial()) != bytes(&recorded.initial) {
        return Err(ReplayError::Mismatch("the initial state".into()));
    }
    for (request, truth, telemetry) in &recorded.steps {
        let (t, m) = match live.step(request) {
            Ok(x) => x,
            Err(_) => {
                return Err(ReplayError::Mismatch(format!(
                    "step {}: the rerun failed",
                    request.step
                )));
            }
        };
        if bytes(&t) != bytes(truth) {
            return Err(ReplayError::Mismatch(format!(
                "step {}: the truth",
                request.step
            )));
        }
        if bytes(&m) != bytes(telemetry) {
            return Err(ReplayError::Mismatch(format!(
                "step {}: the controller's telemetry",
                request.step
            )));
        }
    }
    Ok(recorded.steps.len() as u64)
}
