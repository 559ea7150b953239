//! The batch commands: `compare`, `sensitivity` and `results`, in this process or, with
//! `--processes`, each case as three processes.

use super::controls;
use super::error::CliError;
use super::options::controller_kind;
use super::options::seconds;
use super::options::wait_strategy;
use crate::tools::runner::Runner;
use clap::Args;
use runtime::supervisor::{DEFAULT_WAIT, Layout, MultiOptions};
use std::io::Write;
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
    /// spin-then-block[:<µs>], yield-then-block[:<µs>]) [default: yield-then-block:200].
    #[arg(long, requires = "processes")]
    pub wait: Option<String>,
    /// With --processes: where the processes run (pair or free) [default: pair].
    #[arg(long, requires = "processes")]
    pub layout: Option<String>,
    /// With --processes: seconds to wait for an answer from a live process before calling it
    /// hung.
    #[arg(long, default_value_t = 10.0, requires = "processes")]
    pub peer_timeout: f64,
}

/// The runner `--processes` asks for.
pub(super) fn runner(p: &ProcessArgs) -> Result<Runner, CliError> {
    if !p.processes {
        return Ok(Runner::InProcess);
    }
    let options = MultiOptions {
        wait: match &p.wait {
            Some(text) => wait_strategy(text)?,
            None => DEFAULT_WAIT,
        },
        timeout: seconds(p.peer_timeout, "peer-timeout", 0.001)?,
        program: std::env::current_exe().map_err(CliError::Stdout)?,
        layout: match &p.layout {
            Some(text) => super::options::layout(text)?,
            None => Layout::Pair,
        },
    };
    Ok(Runner::Processes {
        options,
        controls: controls::shared().clone(),
    })
}

/// Arguments of `supervisor compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario files.
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Output directory: each run goes to `<out>/<scenario>/<controller>/`.
    #[arg(long)]
    pub out: PathBuf,
    /// In-process or three processes.
    #[command(flatten)]
    pub processes: ProcessArgs,
}

/// Arguments of `supervisor results`.
// The docs below are also the --help text (clap), where [..] marks units and defaults, not
// links: rustdoc must not resolve them, and escaping them would show in the help.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Args)]
pub struct ResultsArgs {
    /// Output directory (compare/, appendix_b/, dead_time/ and results.md in it).
    #[arg(long)]
    pub out: PathBuf,
    /// The directory of the thesis cases [default: ./scenarios, or the source tree's].
    #[arg(long)]
    pub scenario_dir: Option<PathBuf>,
    /// Only these cases (names, comma-separated), in each part that has them.
    #[arg(long, value_delimiter = ',')]
    pub cases: Vec<String>,
    /// The dead times of the delay study [s], comma-separated [default: 1, 2, 5, 10, 20, 50 ms].
    #[arg(long, value_delimiter = ',')]
    pub dead_times: Vec<f64>,
    /// In-process or three processes.
    #[command(flatten)]
    pub processes: ProcessArgs,
}

/// Arguments of `supervisor sensitivity`.
// The docs below are also the --help text (clap), where [..] marks units and defaults, not
// links: rustdoc must not resolve them, and escaping them would show in the help.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Args)]
pub struct SensitivityArgs {
    /// Scenario files.
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Output directory: each run goes to `<out>/<scenario>/<controller>/<study>/`.
    #[arg(long)]
    pub out: PathBuf,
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
    #[arg(long, value_delimiter = ',', default_value = "adaptive,baseline")]
    pub controllers: Vec<String>,
    /// In-process or three processes.
    #[command(flatten)]
    pub processes: ProcessArgs,
}

/// `supervisor compare`.
pub fn compare(args: CompareArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let runner = runner(&args.processes)?;
    crate::tools::compare::compare(&args.scenarios, &args.out, &runner, stdout)
        .map_err(Box::new)?;
    Ok(())
}

/// `supervisor results`.
pub fn results(args: ResultsArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let dir = args
        .scenario_dir
        .clone()
        .unwrap_or_else(crate::tools::results::scenario_dir);
    let mut parts = crate::tools::results::Parts::thesis(&dir);
    if !args.cases.is_empty() {
        parts = parts.only(&args.cases);
    }
    if !args.dead_times.is_empty() {
        parts.dead_times = args.dead_times;
    }
    let file =
        crate::tools::results::results(&parts, &args.out, &runner(&args.processes)?, &mut |line| {
            eprintln!("{line}")
        })
        .map_err(Box::new)?;
    let _ = writeln!(stdout, "{}", file.display());
    Ok(())
}

/// `supervisor sensitivity`.
pub fn sensitivity(args: SensitivityArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let controllers = args
        .controllers
        .iter()
        .map(|name| controller_kind(name))
        .collect::<Result<Vec<_>, _>>()?;
    let studies = crate::tools::sensitivity::Studies {
        mass_factors: args.mass_factors,
        noise: args.noise,
        samples: args.samples,
        seed: args.seed,
        delays: args.delays,
        controllers,
    };
    crate::tools::sensitivity::sensitivity(
        &args.scenarios,
        &args.out,
        &studies,
        &runner(&args.processes)?,
        stdout,
    )
    .map_err(Box::new)?;
    Ok(())
}
