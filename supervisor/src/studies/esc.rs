//! `supervisor esc` as a study: FMVSS 126's sine with dwell ([`crate::tools::esc`]) of one or
//! more controllers, a case per controller (its [`Setup`]).
//!
//! A case is a controller's whole test: its slowly increasing steers, A from them, then every
//! run of its series under every case of the [`Options`] (the amplitudes follow from A, so a
//! controller's runs cannot be listed before its A is known, and its series cannot be cases
//! of their own). Its outcome is the controller's series ([`SeriesResult`], their runs' folders
//! relative to the output directory, so that a sweep collects them on another node), and the
//! merge writes the report ([`crate::tools::esc::report`]) of every controller in order.
//!
//! The one-command study runs every controller's runs at once ([`series::test`], `--jobs`
//! across controllers), as before; `supervisor sweep esc --case <i>` runs one controller's
//! test (its runs as many at once as the node has cores), `--collect` writes the report.

use super::jobs::Jobs;
use super::runner::Runner;
use super::study::{Case, CaseError, Study};
use crate::tools::esc::series::{self, Options, SeriesResult};
use crate::tools::esc::{EscError, Setup, report};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::Path;

/// The folder of the runs under the output directory.
pub const RUNS_DIR: &str = "runs";

/// The test as a study.
#[derive(Debug, Clone)]
pub struct Esc {
    setups: Vec<Setup>,
    options: Options,
    cases: Vec<Case>,
}

impl Esc {
    /// The test of every setup under `options`, a case each, into `runs/<label>/`.
    pub fn new(setups: Vec<Setup>, options: Options) -> Self {
        let cases = setups
            .iter()
            .map(|s| Case {
                description: s.label(),
                dir: Path::new(RUNS_DIR).join(s.label()),
            })
            .collect();
        Self {
            setups,
            options,
            cases,
        }
    }

    /// The setups, in the report's order.
    pub fn setups(&self) -> &[Setup] {
        &self.setups
    }

    /// Runs `setups`' tests into `out/runs/` with `jobs` runs at once; the series with their
    /// runs' folders relative to `out`.
    fn test(
        &self,
        setups: &[Setup],
        out: &Path,
        runner: &Runner,
        jobs: &Jobs,
    ) -> Result<Vec<SeriesResult>, EscError> {
        // Above the progress bar, when there is one.
        let progress = |line: &str| jobs.progress.suspend(|| eprintln!("{line}"));
        let mut all = series::test(
            setups,
            &self.options,
            runner,
            jobs,
            &out.join(RUNS_DIR),
            &progress,
        )?;
        for run in all.iter_mut().flat_map(|s| s.runs.iter_mut()) {
            if let Ok(relative) = run.dir.strip_prefix(out) {
                run.dir = relative.to_path_buf();
            }
        }
        Ok(all)
    }
}

/// A controller's series (one a case of the [`Options`]).
pub type EscOutcome = Vec<SeriesResult>;

impl Study for Esc {
    type Outcome = EscOutcome;
    type Error = EscError;

    fn name(&self) -> &'static str {
        "esc"
    }

    fn cases(&self) -> &[Case] {
        &self.cases
    }

    /// The setup (the vehicle's parameters, the model, the controller, its file's text, the
    /// reference and the loop delay) and the options, without the files' paths.
    fn fingerprint(&self, index: usize) -> Result<String, String> {
        let s = self
            .setups
            .get(index)
            .ok_or_else(|| format!("no case {index}"))?;
        let controller_file = std::fs::read_to_string(&s.controller_file)
            .map_err(|e| format!("{}: {e}", s.controller_file.display()))?;
        let text = format!(
            "{:?}\n{}\n{}\n{controller_file}\n{}\n{:?}\n{:?}",
            s.vehicle,
            s.model.name(),
            s.controller.name(),
            s.friction_limited_reference,
            s.loop_delay,
            self.options,
        );
        Ok(Sha256::digest(text.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect())
    }

    fn run_case(&self, index: usize, out: &Path, runner: &Runner) -> Result<EscOutcome, CaseError> {
        let case = |source: EscError| CaseError::Study {
            case: self.cases[index].description.clone(),
            source: Box::new(source),
        };
        let setup = self.setups.get(index).ok_or_else(|| CaseError::NotRun {
            case: format!("case {index}"),
        })?;
        self.test(std::slice::from_ref(setup), out, runner, &Jobs::new(None))
            .map_err(case)
    }

    /// Every controller's runs at once ([`series::test`]): the outcomes of the cases one by
    /// one, the same runs and files.
    fn run_all(
        &self,
        out: &Path,
        runner: &Runner,
        jobs: &Jobs,
    ) -> Result<Vec<EscOutcome>, EscError> {
        let all = self.test(&self.setups, out, runner, jobs)?;
        // Each setup's series, one per case of the options, in the setups' order.
        let per = self.options.cases.len();
        if per == 0 {
            return Ok(vec![Vec::new(); self.setups.len()]);
        }
        Ok(all.chunks(per).map(<[SeriesResult]>::to_vec).collect())
    }

    /// The report into `out`; prints the verdicts and the report's path on `w`.
    fn merge(
        &self,
        out: &Path,
        outcomes: &[EscOutcome],
        w: &mut dyn Write,
    ) -> Result<(), EscError> {
        let mut all: Vec<SeriesResult> = outcomes.iter().flatten().cloned().collect();
        for run in all.iter_mut().flat_map(|s| s.runs.iter_mut()) {
            run.dir = out.join(&run.dir);
        }
        report::write(out, &self.setups, &all)?;
        let _ = write!(w, "{}", report::verdicts(&all));
        let _ = writeln!(w, "{}", out.join(report::MARKDOWN_FILE).display());
        Ok(())
    }
}
