//! A study as data: its cases (an index, a description, the folder its outputs go to), how one
//! case runs and what it gives (the study's own [`Study::Outcome`]), and how the outcomes merge
//! into the study's tables ([`Study::merge`]).
//!
//! Keeping the cases apart from how they run is what lets one study run three ways with the
//! same bytes out:
//! - one command, the cases one after another or `--jobs N` at once ([`run`]: outcomes
//!   collected by case index, the tables written in index order after the last case);
//! - case by case, in separate processes or on a cluster's nodes ([`super::sweep`]: each case
//!   writes its outcome beside its run outputs, a last step merges them).
//!
//! Every case of a study has its own folder under the study's output directory (the same
//! folder whichever way it runs), so cases never write to the same file, and the merge reads
//! the runs' traces (for the figures) from where the one-command run leaves them.
//!
//! # Adding a study
//! 1. A type holding the study's definition that implements [`Study`]: [`Study::cases`] lists
//!    every case in a fixed order (build the list once, in its constructor, so that a wrong
//!    setting is refused before anything runs); [`Study::Outcome`] is what the tables need of
//!    one finished case (serde, so that a sweep can write it beside the case and read it back);
//!    [`Study::run_case`] runs one case into its folder; [`Study::fingerprint`] digests what a
//!    case is built from; [`Study::merge`] writes the tables from the outcomes in case order. A
//!    study whose case is one scenario run keeps its cases in a [`super::runs::Runs`], which
//!    does the last three (its outcome is [`super::runs::RunOutcome`]);
//!    [`super::compare::Compare`] is the smallest example, [`super::esc::Esc`] one whose case is
//!    more than a run.
//! 2. Its command in `cli::studies` (or a module of its own): parse, build the study, call
//!    [`run`] with the [`Jobs`] the shared options give.
//! 3. A variant of `cli::sweep::SweepStudy` with the same definition arguments, so that
//!    `supervisor sweep <study> --list | --case <i> | --collect <dir>` knows it.

use super::jobs::Jobs;
use super::runner::Runner;
use simulation::run::RunError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One case of a study, as its listing and its folder say it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Case {
    /// One line: what the case is (`3dof_20ms adaptive mass_x1.2`).
    pub description: String,
    /// Its folder, relative to the study's output directory.
    pub dir: PathBuf,
}

/// A case that could not run (or, in a sweep, whose outcome is not there).
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The run failed.
    #[error("{case}: {source}")]
    Run {
        /// The case's description.
        case: String,
        /// Why.
        source: Box<RunError>,
    },
    /// The case was never started (an earlier case failed first).
    #[error("{case}: not run")]
    NotRun {
        /// The case's description.
        case: String,
    },
    /// The case failed otherwise (a study whose case is more than a run: its own error).
    #[error("{case}: {source}")]
    Study {
        /// The case's description.
        case: String,
        /// Why.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The study's cases must not run at once, and more than one was asked for.
    #[error("{study}: its cases run one at a time, not {jobs} at once: {reason}")]
    OneAtATime {
        /// The study's name.
        study: &'static str,
        /// The cases at once asked for.
        jobs: usize,
        /// Why (the study's [`Study::one_at_a_time`]).
        reason: &'static str,
    },
}

/// A study: its cases, how each runs, and how their outcomes become its tables.
pub trait Study: Sync {
    /// What the study's tables need of one finished case. Written as JSON by `sweep --case`
    /// and read back by `sweep --collect`, bit for bit (serde_json's `float_roundtrip`).
    type Outcome: serde::Serialize + serde::de::DeserializeOwned + Send;

    /// Why the study's tables could not be written (or the study not defined).
    type Error: std::error::Error + From<CaseError> + Send + Sync + 'static;

    /// The study's name on the command line (`compare`, `sensitivity`, `results`, `esc`,
    /// `realtime-study`).
    fn name(&self) -> &'static str;

    /// Every case, in the order of the tables: a case's index is its place here.
    fn cases(&self) -> &[Case];

    /// SHA-256 (hex) of everything case `index` is built from, without paths that may differ
    /// between the node that ran it and the one that collects it: a sweep refuses an outcome
    /// left by another definition of the case. `Err`: why it cannot be computed.
    fn fingerprint(&self, index: usize) -> Result<String, String>;

    /// Runs case `index` into its folder under `out` with `runner`: its outcome.
    fn run_case(
        &self,
        index: usize,
        out: &Path,
        runner: &Runner,
    ) -> Result<Self::Outcome, CaseError>;

    /// Runs every case into `out`, `jobs` at once, their outcomes in the cases' order. The
    /// default runs [`Study::run_case`] on [`Runner::run_each`]'s workers; a study whose cases
    /// share work (ESC's runs of several controllers at once) runs them its own way, the same
    /// outcomes out.
    fn run_all(
        &self,
        out: &Path,
        runner: &Runner,
        jobs: &Jobs,
    ) -> Result<Vec<Self::Outcome>, Self::Error> {
        let cases = self.cases();
        let indices: Vec<usize> = (0..cases.len()).collect();
        runner
            .run_each(
                &indices,
                jobs,
                |&i| self.run_case(i, out, runner),
                |&i| CaseError::NotRun {
                    case: cases[i].description.clone(),
                },
            )
            .map_err(Self::Error::from)
    }

    /// Writes the tables (and figures) into `out` from the outcome of every case, in the order
    /// of [`Study::cases`]; prints on `w` what the one-command study prints.
    fn merge(
        &self,
        out: &Path,
        outcomes: &[Self::Outcome],
        w: &mut dyn Write,
    ) -> Result<(), Self::Error>;

    /// Why the study's cases must run one at a time on a machine, if they must (a study that
    /// measures the machine's own timing): [`run`] then refuses more than one at once, and a
    /// sweep refuses a case while another of the same output directory runs.
    fn one_at_a_time(&self) -> Option<&'static str> {
        None
    }
}

/// Runs every case of `study` into `out` (`jobs` at once) and merges the outcomes into its
/// tables: the one-command study.
pub fn run<S: Study>(
    study: &S,
    runner: &Runner,
    out: &Path,
    jobs: &Jobs,
    w: &mut dyn Write,
) -> Result<(), S::Error> {
    if let Some(reason) = study.one_at_a_time()
        && jobs.count.get() > 1
    {
        return Err(CaseError::OneAtATime {
            study: study.name(),
            jobs: jobs.count.get(),
            reason,
        }
        .into());
    }
    let outcomes = study.run_all(out, runner, jobs)?;
    study.merge(out, &outcomes, w)
}
