//! A study as data: its cases (an index, a description, the folder its outputs go to, the
//! scenario to run), what the study's tables need of each finished case (an [`Outcome`]), and
//! how the outcomes merge into the tables ([`Study::merge`]).
//!
//! Keeping the cases apart from how they run is what lets one study run three ways with the
//! same bytes out:
//! - one command, the cases one after another or `--jobs N` at once
//!   ([`super::runner::Runner::run_all`], [`super::runner::Runner::run_study`]: outcomes collected by case index, the tables written in
//!   index order after the last case);
//! - case by case, in separate processes or on a cluster's nodes ([`super::sweep`]: each case
//!   writes its outcome beside its run outputs, a last step merges them).
//!
//! Every case of a study has its own folder under the study's output directory (the same
//! folder whichever way it runs), so cases never write to the same file, and the merge reads
//! the runs' traces (for the figures) from where the one-command run leaves them.
//!
//! # Adding a study
//! An ESC study, a real-time study: one type and three lines.
//! 1. A type holding the study's definition that implements [`Study`]: [`Study::cases`] lists
//!    every run in a fixed order (build the list once, in its constructor, so that a wrong
//!    setting is refused before anything runs), [`Study::merge`] writes its tables from the
//!    outcomes in that order. If a table needs a measure [`Outcome`] lacks, add it there (from
//!    `summary.json`'s [`simulation::record::summary::Summary`]). [`super::compare::Compare`] is the
//!    smallest example.
//! 2. Its command in `cli::studies`: parse, build the study, call
//!    [`super::runner::Runner::run_study`] with the [`Jobs`] the shared options give.
//! 3. A variant of `cli::sweep::SweepStudy` with the same definition arguments, so that
//!    `supervisor sweep <study> --list | --case <i> | --collect <dir>` knows it.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use simulation::run::{RunError, RunReport};
use simulation::scenario::Scenario;
use std::io::{IsTerminal, Write};
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

/// One run of a study.
#[derive(Debug, Clone)]
pub struct Case {
    /// One line: what the case is (`3dof_20ms adaptive mass_x1.2`).
    pub description: String,
    /// Its folder, relative to the study's output directory.
    pub dir: PathBuf,
    /// What it runs (as changed in memory by the study).
    pub scenario: Scenario,
}

/// What a study's tables need of one finished case: the measures of its `summary.json` and its
/// wall time. Written as JSON by `sweep --case` and read back by `sweep --collect`, bit for bit
/// (serde_json's `float_roundtrip`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Outcome {
    /// Whether the car spun.
    pub spun: bool,
    /// max |β| \[deg\].
    pub max_abs_side_slip_deg: f64,
    /// Yaw-rate RMS error [rad/s].
    pub yaw_rate_rms_error: f64,
    /// Max lateral deviation \[m\].
    pub max_lateral_deviation_m: f64,
    /// Whether the car stayed clear of the obstacle; `None` without one.
    pub obstacle_cleared: Option<bool>,
    /// max |φ| \[deg\].
    pub max_abs_roll_deg: f64,
    /// Final speed [m/s].
    pub final_speed: f64,
    /// Wall-clock time of the run loop \[s\] (not deterministic).
    pub wall_time_s: f64,
    /// Plant steps completed (`timing.json`'s).
    pub steps: u64,
    /// Whether the case ran as three processes (`--processes`) rather than in one.
    pub processes: bool,
}

impl Outcome {
    /// The outcome of a run's report, run as three processes or not.
    pub fn of(report: &RunReport, processes: bool) -> Self {
        let m = &report.summary;
        Self {
            spun: m.spun,
            max_abs_side_slip_deg: m.max_abs_side_slip_deg,
            yaw_rate_rms_error: m.yaw_rate_rms_error,
            max_lateral_deviation_m: m.max_lateral_deviation_m,
            obstacle_cleared: m.obstacle_cleared,
            max_abs_roll_deg: m.max_abs_roll_deg,
            final_speed: m.final_speed,
            wall_time_s: report.timing.wall_time_s,
            steps: report.timing.steps,
            processes,
        }
    }

    /// Wall time per plant step \[µs\].
    pub fn wall_us_per_step(&self) -> f64 {
        1e6 * self.wall_time_s / self.steps.max(1) as f64
    }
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
}

/// A study: its cases and how their outcomes become its tables.
pub trait Study {
    /// Why the study's tables could not be written (or the study not defined).
    type Error: std::error::Error + From<CaseError> + Send + Sync + 'static;

    /// The study's name on the command line (`compare`, `sensitivity`, `results`).
    fn name(&self) -> &'static str;

    /// Every case, in the order of the tables: a case's index is its place here.
    fn cases(&self) -> &[Case];

    /// Writes the tables (and figures) into `out` from the outcome of every case, in the order
    /// of [`Study::cases`]; prints on `w` what the one-command study prints.
    fn merge(&self, out: &Path, outcomes: &[Outcome], w: &mut dyn Write)
    -> Result<(), Self::Error>;
}

/// How many cases run at once, and the progress bar that shows them.
#[derive(Debug, Clone)]
pub struct Jobs {
    /// Cases at once.
    pub count: NonZeroUsize,
    /// Cases done, running, elapsed time and an estimate; hidden unless asked for.
    pub progress: ProgressBar,
}

impl Jobs {
    /// One case at a time, no progress bar.
    pub fn one() -> Self {
        Self {
            count: NonZeroUsize::MIN,
            progress: ProgressBar::hidden(),
        }
    }

    /// `count` cases at once (`None`: one per core this process may use), with a progress bar
    /// on stderr when stderr is a terminal (quiet in logs and CI).
    pub fn new(count: Option<NonZeroUsize>) -> Self {
        let count = count.unwrap_or_else(default_jobs);
        let target = if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let progress = ProgressBar::with_draw_target(None, target);
        if let Ok(style) = ProgressStyle::with_template(
            // Under 80 columns for a 3-digit study: a longer line wraps and redraws badly.
            "{elapsed_precise} [{bar:24}] {pos}/{len} cases done, {msg}, ETA {eta}",
        ) {
            progress.set_style(style.progress_chars("=> "));
        }
        Self { count, progress }
    }
}

/// The default `--jobs`: [`std::thread::available_parallelism`] (the cores this process may
/// use), 1 if unknown.
pub fn default_jobs() -> NonZeroUsize {
    std::thread::available_parallelism().unwrap_or(NonZeroUsize::MIN)
}
