//! The batch commands: `compare`, `sensitivity` and `results`, in this process or, with
//! `--processes`, each case as three processes, `--jobs` cases at once. Each study's
//! definition (its `*Study` arguments) is shared with `sweep`, so that both list the same cases.

use super::controls;
use super::error::CliError;
use super::options::{choice, seconds};
use crate::studies::compare::Compare;
use crate::studies::jobs::Jobs;
use crate::studies::results::{Parts, Results};
use crate::studies::runner::Runner;
use crate::studies::sensitivity::{Sensitivity, Studies};
use clap::Args;
use controller::ControllerKind;
use runtime::channel::WaitStrategy;
use runtime::supervisor::{DEFAULT_PEER_TIMEOUT, DEFAULT_WAIT, Layout, MultiOptions};
use std::io::Write;
use std::num::NonZeroUsize;
use std::path::PathBuf;

/// Where a batch runs its cases (`--processes`).
// The docs below are also the --help text (clap), where [..] marks units and defaults, not
// links: rustdoc must not resolve them, and escaping them would show in the help.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Clone, Args)]
pub struct ProcessArgs {
    /// Run each case as three processes (plant and controller receive the case as it is in
    /// memory) instead of in this process; the outputs are the same bytes.
    #[arg(long)]
    pub processes: bool,
    /// With --processes: how the processes wait for each other (block, spin,
    /// spin-then-block[:<µs>], yield-then-block[:<µs>]).
    #[arg(long, default_value_t = DEFAULT_WAIT, requires = "processes")]
    pub wait: WaitStrategy,
    /// With --processes: where the processes run.
    #[arg(
        long,
        value_parser = choice::<Layout>(),
        default_value_t = Layout::default(),
        requires = "processes"
    )]
    pub layout: Layout,
    /// With --processes: seconds to wait for an answer from a live process before calling it
    /// hung.
    #[arg(long, default_value_t = DEFAULT_PEER_TIMEOUT.as_secs_f64(), requires = "processes")]
    pub peer_timeout: f64,
}

/// The runner `--processes` asks for.
pub(super) fn runner(p: &ProcessArgs) -> Result<Runner, CliError> {
    if !p.processes {
        return Ok(Runner::InProcess);
    }
    let options = MultiOptions {
        wait: p.wait,
        timeout: seconds(p.peer_timeout, "peer-timeout", 0.001)?,
        layout: p.layout,
        ..MultiOptions::default()
    };
    Ok(Runner::Processes {
        options,
        controls: controls::shared().clone(),
    })
}

/// How many cases run at once (`--jobs`).
#[derive(Debug, Clone, Args)]
pub struct JobsArgs {
    /// Cases to run at once (threads; with --processes, each case's three processes) [default:
    /// the number of cores]. The outputs are the same bytes whatever the number.
    #[arg(long, short = 'j')]
    pub jobs: Option<NonZeroUsize>,
}

impl JobsArgs {
    /// The jobs and their progress bar (on stderr when it is a terminal).
    pub fn jobs(&self) -> Jobs {
        Jobs::new(self.jobs)
    }
}

/// What `compare` compares: the definition of its cases (shared with `sweep compare`).
#[derive(Debug, Clone, Args)]
pub struct CompareStudy {
    /// Scenario files.
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
}

impl CompareStudy {
    /// The study.
    pub fn study(&self) -> Result<Compare, CliError> {
        Ok(Compare::new(&self.scenarios).map_err(Box::new)?)
    }
}

/// Arguments of `supervisor compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The cases.
    #[command(flatten)]
    pub study: CompareStudy,
    /// Output directory: each run goes to `<out>/<scenario>/<controller>/`.
    #[arg(long)]
    pub out: PathBuf,
    /// In-process or three processes.
    #[command(flatten)]
    pub processes: ProcessArgs,
    /// Cases at once.
    #[command(flatten)]
    pub jobs: JobsArgs,
}

/// What `results` runs: the definition of its cases (shared with `sweep results`).
// The docs below are also the --help text (clap), where [..] marks units and defaults, not
// links: rustdoc must not resolve them, and escaping them would show in the help.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Clone, Args)]
pub struct ResultsStudy {
    /// The directory of the thesis cases [default: ./scenarios, or the source tree's].
    #[arg(long)]
    pub scenario_dir: Option<PathBuf>,
    /// Only these cases (names, comma-separated), in each part that has them.
    #[arg(long, value_delimiter = ',')]
    pub cases: Vec<String>,
    /// The dead times of the delay study [s], comma-separated [default: 1, 2, 5, 10, 20, 50 ms].
    #[arg(long, value_delimiter = ',')]
    pub dead_times: Vec<f64>,
}

impl ResultsStudy {
    /// The parts to run.
    pub fn parts(&self) -> Parts {
        let dir = self
            .scenario_dir
            .clone()
            .unwrap_or_else(crate::studies::results::scenario_dir);
        let mut parts = Parts::thesis(&dir);
        if !self.cases.is_empty() {
            parts = parts.only(&self.cases);
        }
        if !self.dead_times.is_empty() {
            parts.dead_times = self.dead_times.clone();
        }
        parts
    }

    /// The study, run by `runner`.
    pub fn study(&self, runner: &Runner) -> Result<Results, CliError> {
        Ok(Results::new(&self.parts(), runner).map_err(Box::new)?)
    }
}

/// Arguments of `supervisor results`.
#[derive(Debug, Args)]
pub struct ResultsArgs {
    /// Output directory (compare/, appendix_b/, dead_time/ and results.md in it).
    #[arg(long)]
    pub out: PathBuf,
    /// The cases.
    #[command(flatten)]
    pub study: ResultsStudy,
    /// In-process or three processes.
    #[command(flatten)]
    pub processes: ProcessArgs,
    /// Cases at once.
    #[command(flatten)]
    pub jobs: JobsArgs,
}

/// What `sensitivity` varies: the definition of its cases (shared with `sweep sensitivity`).
// The docs below are also the --help text (clap), where [..] marks units and defaults, not
// links: rustdoc must not resolve them, and escaping them would show in the help.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Clone, Args)]
pub struct SensitivityStudy {
    /// Scenario files.
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Plant mass over the controller's assumed mass, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.8,1.2")]
    pub mass_factors: Vec<f64>,
    /// Largest relative error of each of the controller's model parameters (0.1: ±10 %).
    #[arg(long, default_value_t = 0.1)]
    pub noise: f64,
    /// Noise samples.
    #[arg(long, default_value_t = 5)]
    pub samples: usize,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Dead times [s] to simulate, each in the sensors and then in the actuators,
    /// comma-separated (whole numbers of plant steps) [default: none].
    #[arg(long, value_delimiter = ',')]
    pub delays: Vec<f64>,
    /// Controllers, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        value_parser = choice::<ControllerKind>(),
        default_values = [ControllerKind::Adaptive.name(), ControllerKind::Baseline.name()]
    )]
    pub controllers: Vec<ControllerKind>,
}

impl SensitivityStudy {
    /// The study.
    pub fn study(&self) -> Result<Sensitivity, CliError> {
        let studies = Studies {
            mass_factors: self.mass_factors.clone(),
            noise: self.noise,
            samples: self.samples,
            seed: self.seed,
            delays: self.delays.clone(),
            controllers: self.controllers.clone(),
        };
        Ok(Sensitivity::new(&self.scenarios, &studies).map_err(Box::new)?)
    }
}

/// Arguments of `supervisor sensitivity`.
#[derive(Debug, Args)]
pub struct SensitivityArgs {
    /// The cases.
    #[command(flatten)]
    pub study: SensitivityStudy,
    /// Output directory: each run goes to `<out>/<scenario>/<controller>/<study>/`.
    #[arg(long)]
    pub out: PathBuf,
    /// In-process or three processes.
    #[command(flatten)]
    pub processes: ProcessArgs,
    /// Cases at once.
    #[command(flatten)]
    pub jobs: JobsArgs,
}

/// `supervisor compare`.
pub fn compare(args: CompareArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let runner = runner(&args.processes)?;
    let study = args.study.study()?;
    crate::studies::study::run(&study, &runner, &args.out, &args.jobs.jobs(), stdout)
        .map_err(Box::new)?;
    Ok(())
}

/// `supervisor results`.
pub fn results(args: ResultsArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let runner = runner(&args.processes)?;
    let study = args.study.study(&runner)?;
    crate::studies::study::run(&study, &runner, &args.out, &args.jobs.jobs(), stdout)
        .map_err(Box::new)?;
    Ok(())
}

/// `supervisor sensitivity`.
pub fn sensitivity(args: SensitivityArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let runner = runner(&args.processes)?;
    let study = args.study.study()?;
    crate::studies::study::run(&study, &runner, &args.out, &args.jobs.jobs(), stdout)
        .map_err(Box::new)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{Cli, Command};
    use clap::Parser;
    use runtime::supervisor::MultiOptions;
    use std::time::Duration;

    /// `--processes` runs with the runtime's defaults unless told otherwise.
    #[test]
    fn processes_default_to_the_runtimes_options() {
        let args = [
            "supervisor",
            "compare",
            "s.toml",
            "--out",
            "o",
            "--processes",
        ];
        let Command::Compare(args) = Cli::try_parse_from(args).unwrap().command else {
            panic!("not compare");
        };
        let (p, d) = (args.processes, MultiOptions::default());
        assert_eq!((p.wait, p.layout), (d.wait, d.layout));
        assert_eq!(Duration::from_secs_f64(p.peer_timeout), d.timeout);
    }
}
