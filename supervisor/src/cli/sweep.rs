//! `supervisor sweep <study>`: a study case by case, for a cluster's job arrays
//! ([`crate::studies::sweep`]; `deploy/` has a Slurm script and a Kubernetes manifest). The
//! study's own arguments follow its name, as for the one-command study, so every step of a
//! sweep lists the same cases.
//!
//! ```text
//! supervisor sweep results --list                   # 0 compare 3dof_16ms adaptive ...
//! supervisor sweep results --case 7 --out sweep/    # one case (SLURM_ARRAY_TASK_ID, ...)
//! supervisor sweep results --collect sweep/         # the tables, or which cases are missing
//! supervisor sweep esc --vehicle v.toml --controller adaptive,baseline --list
//! ```

use super::error::CliError;
use super::esc::EscStudy;
use super::realtime_study::RealtimeStudyDef;
use super::studies::{CompareStudy, ProcessArgs, ResultsStudy, SensitivityStudy, runner};
use crate::studies::study::Study;
use crate::studies::sweep;
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `supervisor sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The study, with its own arguments.
    #[command(subcommand)]
    pub study: SweepStudy,
}

/// The studies a sweep knows (a new study adds its variant here: [`crate::studies::study`]).
#[derive(Debug, Subcommand)]
pub enum SweepStudy {
    /// `compare`'s cases: every controller over the scenarios.
    Compare {
        /// The cases.
        #[command(flatten)]
        study: CompareStudy,
        /// What to do.
        #[command(flatten)]
        step: Step,
    },
    /// `sensitivity`'s cases.
    Sensitivity {
        /// The cases.
        #[command(flatten)]
        study: SensitivityStudy,
        /// What to do.
        #[command(flatten)]
        step: Step,
    },
    /// `results`' cases: the comparison, Appendix B and the dead-time study.
    Results {
        /// The cases.
        #[command(flatten)]
        study: ResultsStudy,
        /// What to do.
        #[command(flatten)]
        step: Step,
    },
    /// `esc`'s cases: a controller's whole test each.
    Esc {
        /// The cases.
        #[command(flatten)]
        study: EscStudy,
        /// What to do.
        #[command(flatten)]
        step: Step,
    },
    /// `realtime-study`'s cases, run one at a time (each measures the machine's timing; a
    /// delay-aware case needs the adaptive case before it).
    RealtimeStudy {
        /// The cases.
        #[command(flatten)]
        study: RealtimeStudyDef,
        /// What to do.
        #[command(flatten)]
        step: Step,
    },
}

/// One step of a sweep: list, run one case, or collect.
#[derive(Debug, Args)]
pub struct Step {
    /// What to do.
    #[command(flatten)]
    pub what: What,
    /// With --case: the sweep's output directory; the case goes into its own folder in it (the
    /// one the one-command study gives it), with its outcome (sweep-case.json).
    #[arg(long, requires = "case")]
    pub out: Option<PathBuf>,
    /// With --case: in-process or three processes.
    #[command(flatten)]
    pub processes: ProcessArgs,
}

/// Exactly one of --list, --case, --collect.
#[derive(Debug, Args)]
#[group(required = true, multiple = false)]
pub struct What {
    /// Print the cases, one a line: the index and the description.
    #[arg(long)]
    pub list: bool,
    /// Run the case of this index (from 0; in a job array SLURM_ARRAY_TASK_ID or
    /// JOB_COMPLETION_INDEX) into its folder under --out.
    #[arg(long, value_name = "INDEX", requires = "out")]
    pub case: Option<usize>,
    /// Merge the finished cases under this directory into the study's tables there (the same
    /// as the one-command study); fails naming the cases that are missing.
    #[arg(long, value_name = "DIR")]
    pub collect: Option<PathBuf>,
}

/// `supervisor sweep`.
pub fn sweep(args: SweepArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    match args.study {
        SweepStudy::Compare { study, step } => {
            let study = study.study()?;
            one_step(&study, step, stdout)
        }
        SweepStudy::Sensitivity { study, step } => {
            let study = study.study()?;
            one_step(&study, step, stdout)
        }
        SweepStudy::Results { study, step } => {
            let study = study.study(&runner(&step.processes)?)?;
            one_step(&study, step, stdout)
        }
        SweepStudy::Esc { study, step } => {
            let study = study.study()?;
            one_step(&study, step, stdout)
        }
        SweepStudy::RealtimeStudy { study, step } => {
            let study = study.study()?;
            one_step(&study, step, stdout)
        }
    }
}

fn one_step<S: Study>(study: &S, step: Step, stdout: &mut dyn Write) -> Result<(), CliError> {
    let Step {
        what,
        out,
        processes,
    } = step;
    if what.list {
        sweep::list(study, stdout).map_err(Box::new)?;
    } else if let Some(index) = what.case {
        // clap requires --out with --case.
        let out = out.ok_or_else(|| CliError::Option("--case needs --out <DIR>".into()))?;
        let dir = sweep::run_case(study, index, &out, &runner(&processes)?).map_err(Box::new)?;
        writeln!(stdout, "{}", dir.display()).map_err(CliError::Stdout)?;
    } else if let Some(dir) = what.collect {
        sweep::collect(study, &dir, stdout).map_err(Box::new)?;
    }
    Ok(())
}
