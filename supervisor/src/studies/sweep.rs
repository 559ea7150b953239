//! `supervisor sweep <study>`: a study run case by case, for job arrays on a cluster (Slurm,
//! Kubernetes Indexed Jobs: `deploy/`) or by hand.
//!
//! - [`list`]: the study's cases, one line each: the index and the description.
//! - [`run_case`]: runs case `i` into its folder under the output directory (the folder the
//!   one-command study gives it) and, once its run has written its outputs, its outcome
//!   ([`CASE_FILE`], atomically: a case killed half-way has none).
//! - [`collect`]: reads every case's outcome back and merges them into the study's tables, the
//!   same bytes as the one-command study (but for its wall times); names every missing case.
//!
//! The study is rebuilt from the same arguments in every step, so the indices agree; a case file
//! records its study, index and description, and one that belongs to another case or study is
//! refused rather than merged. iceoryx2 is host-local: a case with `--processes` runs its three
//! processes on the node it was given.

use super::runner::Runner;
use super::study::{CaseError, Study};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The outcome of a case, in its folder.
pub const CASE_FILE: &str = "sweep-case.json";

/// While a case of a study whose cases run one at a time ([`Study::one_at_a_time`]) runs, this
/// file in the sweep's output directory says which (removed when it ends).
pub const LOCK_FILE: &str = "sweep-running.lock";

/// What [`CASE_FILE`] holds: whose outcome it is, and the outcome (the study's own
/// [`Study::Outcome`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CaseFile<O> {
    /// The study's name.
    pub study: String,
    /// The case's index in the study.
    pub index: usize,
    /// The case's description.
    pub description: String,
    /// SHA-256 of everything the case was built from ([`Study::fingerprint`]): a case file
    /// left by another definition of the study (another seed, an edited vehicle file) is
    /// refused.
    pub scenario_sha256: String,
    /// What the study's tables need of it.
    pub outcome: O,
}

/// Why a sweep step failed.
// Variant fields are named for what they hold (the study, the file, the reason); each variant's
// doc and message say the rest.
#[allow(missing_docs)]
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// No case has this index.
    #[error("{study} has {count} cases (0 to {last}), not a case {index}", last = count.saturating_sub(1))]
    NoSuchCase {
        study: &'static str,
        index: usize,
        count: usize,
    },
    /// The case's run failed.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// A case's scenario could not be encoded for its fingerprint.
    #[error("{case}: {reason}")]
    Fingerprint { case: String, reason: String },
    /// A case file could not be written or removed.
    #[error("{file}: cannot write: {reason}")]
    Write { file: String, reason: String },
    /// A case file could not be read.
    #[error("{file}: cannot read the case's outcome: {reason}")]
    Read { file: String, reason: String },
    /// A case file belongs to another case or study.
    #[error(
        "{file}: field `{field}` is {found:?}, this study's case there has {expected:?}: the \
         folder holds another study's cases, or the study's arguments or files changed since \
         the case ran"
    )]
    Other {
        file: String,
        field: &'static str,
        expected: String,
        found: String,
    },
    /// Cases have no outcome yet.
    #[error(
        "{study}: {} of {total} cases have no outcome ({CASE_FILE}) in {dir}: {}; run them with \
         `supervisor sweep {study} ... --case <index> --out {dir}`",
        missing.len(),
        ranges(missing)
    )]
    Missing {
        study: &'static str,
        dir: String,
        missing: Vec<usize>,
        total: usize,
    },
    /// The study's tables could not be written.
    #[error("{0}")]
    Study(Box<dyn std::error::Error + Send + Sync>),
    /// Another case of a study whose cases run one at a time is running in the same output
    /// directory (or its lock was left by a case that was killed).
    #[error(
        "{study}: case {index} refused: {lock} exists, another case runs there now (or one \
         was killed: remove the file); its cases run one at a time: {reason}"
    )]
    Busy {
        study: &'static str,
        index: usize,
        lock: String,
        reason: &'static str,
    },
    /// Standard output could not be written.
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
}

/// The fingerprint of case `index` of `study` ([`Study::fingerprint`]).
pub fn fingerprint<S: Study>(study: &S, index: usize) -> Result<String, SweepError> {
    study
        .fingerprint(index)
        .map_err(|reason| SweepError::Fingerprint {
            case: study
                .cases()
                .get(index)
                .map_or_else(|| format!("case {index}"), |c| c.description.clone()),
            reason,
        })
}

/// The lock of a study whose cases run one at a time: [`LOCK_FILE`] made new, removed when
/// dropped.
struct Lock(PathBuf);

impl Lock {
    fn take<S: Study>(
        study: &S,
        index: usize,
        out: &Path,
        reason: &'static str,
    ) -> Result<Self, SweepError> {
        let file = out.join(LOCK_FILE);
        let name = || file.display().to_string();
        std::fs::create_dir_all(out).map_err(|e| SweepError::Write {
            file: out.display().to_string(),
            reason: e.to_string(),
        })?;
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&file)
        {
            Ok(mut f) => {
                let _ = writeln!(
                    f,
                    "{} case {index}, process {}",
                    study.name(),
                    std::process::id()
                );
                Ok(Self(file))
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(SweepError::Busy {
                study: study.name(),
                index,
                lock: name(),
                reason,
            }),
            Err(e) => Err(SweepError::Write {
                file: name(),
                reason: e.to_string(),
            }),
        }
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Indices as ranges: `0, 3-5, 9`.
fn ranges(indices: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if j == i {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    parts.join(", ")
}

/// Prints the cases of `study`, one a line: `<index> <description>`.
pub fn list<S: Study>(study: &S, w: &mut dyn Write) -> Result<(), SweepError> {
    for (i, case) in study.cases().iter().enumerate() {
        writeln!(w, "{i} {}", case.description).map_err(SweepError::Stdout)?;
    }
    Ok(())
}

/// Runs case `index` of `study` into its folder under `out` and writes its [`CASE_FILE`]
/// there; the folder. An earlier case file there is removed first, so a failed rerun leaves
/// none. A study whose cases run one at a time refuses a case while another runs under `out`
/// ([`LOCK_FILE`]).
pub fn run_case<S: Study>(
    study: &S,
    index: usize,
    out: &Path,
    runner: &Runner,
) -> Result<PathBuf, SweepError> {
    let cases = study.cases();
    let case = cases.get(index).ok_or(SweepError::NoSuchCase {
        study: study.name(),
        index,
        count: cases.len(),
    })?;
    let dir = out.join(&case.dir);
    let file = dir.join(CASE_FILE);
    match std::fs::remove_file(&file) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => {
            return Err(SweepError::Write {
                file: file.display().to_string(),
                reason: e.to_string(),
            });
        }
    }
    let scenario_sha256 = fingerprint(study, index)?;
    let _lock = match study.one_at_a_time() {
        Some(reason) => Some(Lock::take(study, index, out, reason)?),
        None => None,
    };
    let outcome = study.run_case(index, out, runner)?;
    let record = CaseFile {
        study: study.name().to_string(),
        index,
        description: case.description.clone(),
        scenario_sha256,
        outcome,
    };
    simulation::record::write_json(&file, &record).map_err(|e| SweepError::Write {
        file: file.display().to_string(),
        reason: e.to_string(),
    })?;
    Ok(dir)
}

/// Reads the outcome of every case of `study` under `dir` and merges them into the study's
/// tables there (printing on `w` what the one-command study prints). Refused, naming every
/// missing case, unless all are there.
pub fn collect<S: Study>(study: &S, dir: &Path, w: &mut dyn Write) -> Result<(), SweepError> {
    let cases = study.cases();
    let mut outcomes = Vec::with_capacity(cases.len());
    let mut missing = Vec::new();
    for (index, case) in cases.iter().enumerate() {
        let file = dir.join(&case.dir).join(CASE_FILE);
        let name = || file.display().to_string();
        let text = match plant::params::read_input_file(&file) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                missing.push(index);
                continue;
            }
            Err(e) => {
                return Err(SweepError::Read {
                    file: name(),
                    reason: e.to_string(),
                });
            }
        };
        let record: CaseFile<S::Outcome> =
            serde_json::from_str(&text).map_err(|e| SweepError::Read {
                file: name(),
                reason: e.to_string(),
            })?;
        for (field, expected, found) in [
            ("study", study.name().to_string(), record.study.clone()),
            ("index", index.to_string(), record.index.to_string()),
            (
                "description",
                case.description.clone(),
                record.description.clone(),
            ),
            (
                "scenario_sha256",
                fingerprint(study, index)?,
                record.scenario_sha256.clone(),
            ),
        ] {
            if expected != found {
                return Err(SweepError::Other {
                    file: name(),
                    field,
                    expected,
                    found,
                });
            }
        }
        outcomes.push(record.outcome);
    }
    if !missing.is_empty() {
        return Err(SweepError::Missing {
            study: study.name(),
            dir: dir.display().to_string(),
            missing,
            total: cases.len(),
        });
    }
    study
        .merge(dir, &outcomes, w)
        .map_err(|e| SweepError::Study(Box::new(e)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::runs::RunOutcome;

    #[test]
    fn missing_cases_read_as_ranges() {
        assert_eq!(ranges(&[0, 3, 4, 5, 9]), "0, 3-5, 9");
        assert_eq!(ranges(&[7]), "7");
        assert_eq!(ranges(&[]), "");
    }

    /// The outcome goes through its JSON file and comes back with the very bits: the merged
    /// CSV prints every digit, so a last-bit error from parsing would show there. Values whose
    /// shortest decimal form has 17 digits, or is subnormal, are where a fast, inexact parser
    /// slips.
    #[test]
    fn an_outcome_comes_back_from_its_file_bit_for_bit() {
        let hard = [
            0.1 + 0.2,
            1.0 / 3.0,
            std::f64::consts::PI * 1e-300,
            f64::MIN_POSITIVE / 3.0,
            9007199254740993.0,
            2.225073858507201e-308,
            1.7976931348623157e308,
            0.30000000000000004,
        ];
        for (k, &v) in hard.iter().enumerate() {
            let record = CaseFile {
                study: "compare".into(),
                index: k,
                description: "x".into(),
                scenario_sha256: "0".repeat(64),
                outcome: RunOutcome {
                    spun: k % 2 == 0,
                    max_abs_side_slip_deg: v,
                    yaw_rate_rms_error: v / 7.0,
                    max_lateral_deviation_m: -v,
                    obstacle_cleared: None,
                    max_abs_roll_deg: v * 0.5,
                    final_speed: 1.0 - v,
                    wall_time_s: v,
                    steps: k as u64,
                    processes: false,
                },
            };
            let text = serde_json::to_string_pretty(&record).unwrap();
            let back: CaseFile<RunOutcome> = serde_json::from_str(&text).unwrap();
            let bits = |o: &RunOutcome| {
                [
                    o.max_abs_side_slip_deg,
                    o.yaw_rate_rms_error,
                    o.max_lateral_deviation_m,
                    o.max_abs_roll_deg,
                    o.final_speed,
                    o.wall_time_s,
                ]
                .map(f64::to_bits)
            };
            assert_eq!(bits(&back.outcome), bits(&record.outcome), "{v:e}");
            assert_eq!(back, record);
        }
    }
}
