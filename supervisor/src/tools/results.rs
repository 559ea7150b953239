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
//! wall-time column.

use super::compare::{self, CompareError};
use super::runner::Runner;
use super::sensitivity::{self, SensitivityError, Studies};
use controller::ControllerKind;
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

/// Runs the three parts into `out` and writes `results.md`; `progress` hears what starts.
pub fn results(
    parts: &Parts,
    out: &Path,
    runner: &Runner,
    progress: &mut dyn FnMut(&str),
) -> Result<PathBuf, ResultsError> {
    progress("1/3 compare: every controller over the cases");
    let mut compare_table = Vec::new();
    let compare_dir = out.join("compare");
    compare::compare(&parts.compare, &compare_dir, runner, &mut compare_table).map_err(Box::new)?;

    progress("2/3 Appendix B: plant mass off, noise on the controller's model");
    let mut appendix_table = Vec::new();
    let appendix = Studies::default();
    sensitivity::sensitivity(
        &parts.appendix_b,
        &out.join("appendix_b"),
        &appendix,
        runner,
        &mut appendix_table,
    )
    .map_err(Box::new)?;

    progress("3/3 dead time: sensor and actuator delays");
    let mut dead_table = Vec::new();
    let dead = Studies {
        mass_factors: Vec::new(),
        samples: 0,
        delays: parts.dead_times.clone(),
        controllers: vec![ControllerKind::Adaptive, ControllerKind::Baseline],
        ..Studies::default()
    };
    sensitivity::sensitivity(
        &parts.dead_time,
        &out.join("dead_time"),
        &dead,
        runner,
        &mut dead_table,
    )
    .map_err(Box::new)?;

    let file = out.join(RESULTS_FILE);
    let text = |b: Vec<u8>| String::from_utf8_lossy(&b).into_owned();
    let mut md = String::new();
    md.push_str(&format!(
        "# Results\n\nMade by `supervisor results`; every run is {} and ",
        runner.describe()
    ));
    md.push_str("deterministic (but for the wall-time column).\n\n");
    md.push_str("## Every controller over the cases\n\n");
    md.push_str(&text(compare_table));
    md.push_str("\nFigures: `compare/<case>/figures/*.svg`; the table as CSV: ");
    md.push_str("`compare/compare.csv`.\n\n");
    for case in &parts.compare {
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
    Ok(file)
}
