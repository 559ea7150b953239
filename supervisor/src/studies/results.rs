//! `supervisor results`: every table and figure of the README's Results section, regenerated in
//! one command, into one directory, with a `results.md` that gathers them.
//!
//! 1. `compare/`: every controller over the thesis cases ([`super::compare`]): the outcome
//!    table (`compare.csv`), each case's figures, every run's outputs.
//! 2. `appendix_b/`: the sensitivity studies over the grip-loss cases ([`super::sensitivity`]):
//!    plant mass ×0.8 and ×1.2, five seeded draws of ±10 % on the controller's model.
//! 3. `dead_time/`: sensor and actuator delays of 1 to 50 ms over the dead-time cases, the
//!    adaptive allocation with and without the delay made known to its law, and the baseline.
//!
//! Every run is deterministic, in this process or, with `--processes`, as three processes
//! ([`super::runner`]): the same tables to the digit on every machine, but for `compare`'s
//! wall-time column. The three parts are one [`Study`] ([`Results`]): all their cases run
//! `--jobs` at once, or case by case with `supervisor sweep results` ([`super::study`]).

use super::compare::{Compare, CompareError};
use super::jobs::Jobs;
use super::runner::Runner;
use super::runs::{RunOutcome, Runs};
use super::sensitivity::{Sensitivity, SensitivityError, Studies};
use super::study::{self, Case, CaseError, Study};
use controller::ControllerKind;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The eight thesis cases of SPEC section 6, under `scenarios/`.
pub const THESIS_CASES: [&str; 8] = [
    "3dof_16ms",
    "3dof_20ms",
    "3dof_20ms_rear_right_traction_loss",
    "3dof_20ms_right_grip_loss",
    "14dof_13ms",
    "14dof_20ms",
    "14dof_20ms_right_grip_loss",
    "14dof_20ms_combined_fault",
];

/// The cases of Appendix B's studies: the right-side grip loss of each model.
pub const APPENDIX_B_CASES: [&str; 2] = ["3dof_20ms_right_grip_loss", "14dof_20ms_right_grip_loss"];

/// The cases of the dead-time study.
pub const DEAD_TIME_CASES: [&str; 3] = [
    "3dof_20ms_rear_right_traction_loss",
    "3dof_20ms",
    "14dof_20ms_combined_fault",
];

/// The dead times of the study \[s\].
pub const DEAD_TIMES: [f64; 6] = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05];

/// The summary file in the output directory.
pub const RESULTS_FILE: &str = "results.md";

/// Why the results could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    /// The comparison failed.
    #[error("compare: {0}")]
    Compare(#[from] Box<CompareError>),
    /// A sensitivity study failed.
    #[error("sensitivity: {0}")]
    Sensitivity(#[from] Box<SensitivityError>),
    /// A case failed.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// A file could not be written.
    #[error("{file}: cannot write: {source}")]
    Write {
        /// The path of `results.md` in the output directory.
        file: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// The scenario directory: `scenarios/` here, or the source tree's the binary was built from.
pub fn scenario_dir() -> PathBuf {
    let here = PathBuf::from("scenarios");
    if here.join("3dof_16ms.toml").is_file() {
        return here;
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    if built.is_dir() { built } else { here }
}

/// What to run: the cases of each part (scenario files).
#[derive(Debug, Clone, PartialEq)]
pub struct Parts {
    /// The comparison's cases.
    pub compare: Vec<PathBuf>,
    /// Appendix B's cases.
    pub appendix_b: Vec<PathBuf>,
    /// The dead-time cases.
    pub dead_time: Vec<PathBuf>,
    /// The dead times \[s\].
    pub dead_times: Vec<f64>,
}

impl Parts {
    /// Keeps only the cases named in `names` (file stems) in each part.
    pub fn only(mut self, names: &[String]) -> Self {
        let keep = |files: &mut Vec<PathBuf>| {
            files.retain(|f| {
                f.file_stem()
                    .is_some_and(|s| names.iter().any(|n| *n == s.to_string_lossy()))
            });
        };
        keep(&mut self.compare);
        keep(&mut self.appendix_b);
        keep(&mut self.dead_time);
        self
    }

    /// The README's: the thesis cases from `dir`.
    pub fn thesis(dir: &Path) -> Self {
        let files = |names: &[&str]| {
            names
                .iter()
                .map(|n| dir.join(format!("{n}.toml")))
                .collect()
        };
        Self {
            compare: files(&THESIS_CASES),
            appendix_b: files(&APPENDIX_B_CASES),
            dead_time: files(&DEAD_TIME_CASES),
            dead_times: DEAD_TIMES.to_vec(),
        }
    }
}

/// The three parts as one [`Study`]: the comparison's cases under `compare/`, Appendix B's
/// under `appendix_b/`, the dead-time study's under `dead_time/`, in that order.
#[derive(Debug, Clone)]
pub struct Results {
    compare: Compare,
    appendix_b: Sensitivity,
    dead_time: Sensitivity,
    /// Every part's cases, their folders and descriptions prefixed with the part's.
    runs: Runs,
    /// How the runs run, for `results.md` when there are none to say it.
    runner: &'static str,
    /// The comparison's cases, for the figures' links.
    compare_files: Vec<PathBuf>,
}

/// The parts' folders (and the prefixes of their cases' descriptions).
const COMPARE_DIR: &str = "compare";
const APPENDIX_B_DIR: &str = "appendix_b";
const DEAD_TIME_DIR: &str = "dead_time";

impl Results {
    /// The three parts of `parts`, every case defined (and checked) now; `runner` runs them.
    pub fn new(parts: &Parts, runner: &Runner) -> Result<Self, ResultsError> {
        let compare = Compare::new(&parts.compare).map_err(Box::new)?;
        let appendix_b =
            Sensitivity::new(&parts.appendix_b, &Studies::default()).map_err(Box::new)?;
        let dead = Studies {
            mass_factors: Vec::new(),
            samples: 0,
            delays: parts.dead_times.clone(),
            controllers: vec![ControllerKind::Adaptive, ControllerKind::Baseline],
            ..Studies::default()
        };
        let dead_time = Sensitivity::new(&parts.dead_time, &dead).map_err(Box::new)?;
        let mut runs = Runs::default();
        runs.extend_under(COMPARE_DIR, compare.runs());
        runs.extend_under(APPENDIX_B_DIR, appendix_b.runs());
        runs.extend_under(DEAD_TIME_DIR, dead_time.runs());
        Ok(Self {
            compare,
            appendix_b,
            dead_time,
            runs,
            runner: runner.describe(),
            compare_files: parts.compare.clone(),
        })
    }
}

impl Study for Results {
    type Outcome = RunOutcome;
    type Error = ResultsError;

    fn name(&self) -> &'static str {
        "results"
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

    /// Each part's tables into its folder, and `results.md`; prints its path on `w`.
    fn merge(
        &self,
        out: &Path,
        outcomes: &[RunOutcome],
        w: &mut dyn Write,
    ) -> Result<(), ResultsError> {
        let n = self.compare.cases().len();
        let m = n + self.appendix_b.cases().len();
        let part = |range: std::ops::Range<usize>| outcomes.get(range).unwrap_or(&[]);
        let mut compare_table = Vec::new();
        self.compare
            .merge(&out.join(COMPARE_DIR), part(0..n), &mut compare_table)
            .map_err(Box::new)?;
        let mut appendix_table = Vec::new();
        self.appendix_b
            .merge(&out.join(APPENDIX_B_DIR), part(n..m), &mut appendix_table)
            .map_err(Box::new)?;
        let mut dead_table = Vec::new();
        self.dead_time
            .merge(
                &out.join(DEAD_TIME_DIR),
                part(m..outcomes.len()),
                &mut dead_table,
            )
            .map_err(Box::new)?;

        let file = out.join(RESULTS_FILE);
        let text = |b: Vec<u8>| String::from_utf8_lossy(&b).into_owned();
        let mut md = String::new();
        md.push_str(&format!(
            "# Results\n\nMade by `supervisor results`; every run is {} and ",
            RunOutcome::describe(outcomes, self.runner)
        ));
        md.push_str("deterministic (but for the wall-time column).\n\n");
        md.push_str("## Every controller over the cases\n\n");
        md.push_str(&text(compare_table));
        md.push_str("\nFigures: `compare/<case>/figures/*.svg`; the table as CSV: ");
        md.push_str("`compare/compare.csv`.\n\n");
        for case in &self.compare_files {
            if let Some(name) = case.file_stem() {
                let name = name.to_string_lossy();
                md.push_str(&format!(
                    "![{name}: yaw rate](compare/{name}/figures/yaw_rate.svg)\n"
                ));
            }
        }
        md.push_str("\n## Appendix B: a wrong model\n\n");
        md.push_str(&text(appendix_table));
        md.push_str("\n## Dead time\n\n");
        md.push_str(&text(dead_table));
        std::fs::write(&file, md).map_err(|source| ResultsError::Write {
            file: file.display().to_string(),
            source,
        })?;
        writeln!(w, "{}", file.display()).map_err(|source| ResultsError::Write {
            file: "standard output".into(),
            source,
        })?;
        Ok(())
    }
}

/// Runs the three parts into `out` (`jobs` cases at once) and writes `results.md`; its path.
pub fn results(
    parts: &Parts,
    out: &Path,
    runner: &Runner,
    jobs: &Jobs,
) -> Result<PathBuf, ResultsError> {
    let study = Results::new(parts, runner)?;
    study::run(&study, runner, out, jobs, &mut std::io::sink())?;
    Ok(out.join(RESULTS_FILE))
}
