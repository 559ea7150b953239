//! `supervisor compare`: every controller over a set of scenarios, as one outcome table.
//!
//! For each scenario and each controller (the adaptive allocation, its comparators with θ
//! frozen and with weighted least squares, the baseline with the (4.20) gain and with a fixed
//! ratio, and the driver alone) it runs the scenario (in this process, or as three processes
//! with `--processes`: [`super::runner`]), keeps its outputs under
//! `<out>/<scenario>/<controller>/`, and prints a Markdown table of the measures of
//! `summary.json` and the wall time per step (also as `<out>/compare.csv`). Runs are
//! deterministic, so the table is too, but for the time column. The thesis' figures of each
//! scenario, the adaptive allocation against the baseline and the driver alone, go to
//! `<out>/<scenario>/figures/` ([`crate::tools::plot`]).
//!
//! The comparison is a [`Study`] ([`Compare`]): its cases run one after another, `--jobs` at
//! once, or case by case with `supervisor sweep compare` ([`super::study`], [`super::sweep`]), the same tables
//! out.

use super::jobs::Jobs;
use super::runner::Runner;
use super::runs::{RunOutcome, Runs};
use super::study::{self, Case, CaseError, Study};
use crate::tools::plot;
use controller::ControllerKind;
use simulation::scenario::{Scenario, ScenarioError};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a comparison failed.
// Variant fields are named for what they hold (the directory, the file, the reason); each
// variant's doc and message say the rest.
#[allow(missing_docs)]
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A scenario is not usable.
    #[error(transparent)]
    Scenario(#[from] Box<ScenarioError>),
    /// A case failed.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// The output directory could not be created.
    #[error("{dir}: cannot create the output directory: {source}")]
    OutputDir { dir: String, source: std::io::Error },
    /// The table could not be written.
    #[error("cannot write the table: {0}")]
    Write(#[from] std::io::Error),
    /// `compare.csv` could not be written.
    #[error("{file}: cannot write: {source}")]
    Csv { file: String, source: csv::Error },
}

/// The outcome table as CSV in the output directory (one header row; the wall time is the only
/// column that differs between runs).
pub const COMPARE_CSV: &str = "compare.csv";

/// Writes `rows` as CSV with a header row (the field names), for MATLAB, pandas or a
/// spreadsheet.
pub fn write_csv<T: serde::Serialize>(file: &Path, rows: &[T]) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_path(file)?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}

/// The controllers whose runs the figures overlay, as the thesis' figures do.
pub const FIGURE_CONTROLLERS: [ControllerKind; 3] = [
    ControllerKind::Adaptive,
    ControllerKind::Baseline,
    ControllerKind::None,
];

/// One row of the table (and of `compare.csv`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: &'static str,
    /// Whether the car spun (`summary.json`'s `spun`).
    pub spun: bool,
    /// max |β| \[deg\].
    pub max_side_slip_deg: f64,
    /// Yaw-rate RMS error [rad/s].
    pub yaw_rate_rms_error: f64,
    /// Max lateral deviation \[m\].
    pub max_lateral_deviation_m: f64,
    /// Whether the car stayed clear of the obstacle; `None` without one.
    pub obstacle_cleared: Option<bool>,
    /// max |φ| \[deg\].
    pub max_roll_deg: f64,
    /// Final speed [m/s].
    pub final_speed: f64,
    /// Wall time per plant step \[µs\] (not deterministic).
    pub wall_us_per_step: f64,
}

/// The comparison as a [`Study`]: every controller over the scenarios, a case each (scenario
/// by scenario, the controllers in [`ControllerKind::ALL`]'s order), into
/// `<scenario>/<controller>/`.
#[derive(Debug, Clone)]
pub struct Compare {
    /// The scenarios as read.
    bases: Vec<Scenario>,
    /// Every case, and its scenario's name and controller.
    runs: Runs,
    keys: Vec<(String, ControllerKind)>,
}

impl Compare {
    /// The comparison over the scenario files `scenarios` (each read and checked now).
    pub fn new(scenarios: &[PathBuf]) -> Result<Self, CompareError> {
        let mut me = Self {
            bases: Vec::new(),
            runs: Runs::default(),
            keys: Vec::new(),
        };
        for path in scenarios {
            let base = Scenario::from_file(path).map_err(Box::new)?;
            for kind in ControllerKind::ALL {
                let s = base.clone().with_controller(kind).map_err(Box::new)?;
                me.runs.push(
                    format!("{} {}", s.name, kind.name()),
                    Path::new(&s.name).join(kind.name()),
                    s.clone(),
                );
                me.keys.push((s.name, kind));
            }
            me.bases.push(base);
        }
        Ok(me)
    }
}

impl Compare {
    /// The cases' runs (for a study made of studies).
    pub fn runs(&self) -> &Runs {
        &self.runs
    }
}

impl Study for Compare {
    type Outcome = RunOutcome;
    type Error = CompareError;

    fn name(&self) -> &'static str {
        "compare"
    }

    fn cases(&self) -> &[Case] {
        self.runs.cases()
    }

    fn fingerprint(&self, index: usize) -> Result<String, String> {
        self.runs.fingerprint(index)
    }

    fn run_case(&self, index: usize, out: &Path, runner: &Runner) -> Result<RunOutcome, CaseError> {
        self.runs.run(index, out, runner)
    }

    /// The table on `w` and as `compare.csv`, and each scenario's figures.
    fn merge(
        &self,
        out: &Path,
        outcomes: &[RunOutcome],
        w: &mut dyn Write,
    ) -> Result<(), CompareError> {
        std::fs::create_dir_all(out).map_err(|source| CompareError::OutputDir {
            dir: out.display().to_string(),
            source,
        })?;
        let mut rows = Vec::new();
        writeln!(
            w,
            "| scenario | controller | spun | max abs beta (deg) | yaw-rate RMS error (rad/s) | max lateral deviation (m) | obstacle cleared | max abs roll (deg) | final speed (m/s) | wall time per step (us) |"
        )?;
        writeln!(w, "|---|---|---|---|---|---|---|---|---|---|")?;
        for ((scenario, kind), m) in self.keys.iter().zip(outcomes) {
            let row = Row {
                scenario: scenario.clone(),
                controller: kind.name(),
                spun: m.spun,
                max_side_slip_deg: m.max_abs_side_slip_deg,
                yaw_rate_rms_error: m.yaw_rate_rms_error,
                max_lateral_deviation_m: m.max_lateral_deviation_m,
                obstacle_cleared: m.obstacle_cleared,
                max_roll_deg: m.max_abs_roll_deg,
                final_speed: m.final_speed,
                wall_us_per_step: m.wall_us_per_step(),
            };
            writeln!(
                w,
                "| {} | {} | {} | {:.1} | {:.4} | {:.2} | {} | {:.2} | {:.1} | {:.2} |",
                row.scenario,
                row.controller,
                if row.spun { "**yes**" } else { "no" },
                row.max_side_slip_deg,
                row.yaw_rate_rms_error,
                row.max_lateral_deviation_m,
                match row.obstacle_cleared {
                    Some(true) => "yes",
                    Some(false) => "no",
                    None => "-",
                },
                row.max_roll_deg,
                row.final_speed,
                row.wall_us_per_step,
            )?;
            rows.push(row);
        }
        for base in &self.bases {
            let figures: Vec<plot::Run> = FIGURE_CONTROLLERS
                .iter()
                .map(|k| plot::Run {
                    label: k.name().to_string(),
                    dir: out.join(&base.name).join(k.name()),
                })
                .collect();
            plot::plot_runs(
                &figures,
                &out.join(&base.name).join("figures"),
                &base.name,
                base.closed_loop.obstacle.map(|o| o.bounds()),
            )?;
        }
        let file = out.join(COMPARE_CSV);
        write_csv(&file, &rows).map_err(|source| CompareError::Csv {
            file: file.display().to_string(),
            source,
        })?;
        Ok(())
    }
}

/// Runs every controller over `scenarios` one case at a time, writing outputs under `out`, and
/// the table to `w` ([`Compare`] run by [`study::run`], which also runs cases at once).
pub fn compare(
    scenarios: &[PathBuf],
    out: &Path,
    runner: &Runner,
    w: &mut dyn Write,
) -> Result<(), CompareError> {
    study::run(&Compare::new(scenarios)?, runner, out, &Jobs::one(), w)
}
