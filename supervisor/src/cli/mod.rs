//! The command line: one module per subcommand. Parsing is clap's; each module turns its parsed
//! command into work, and [`CliError`] is the one error whose message is all the user needs
//! (`main` prints it and exits non-zero). The process-wide controls (Ctrl-C, `pause`, `resume`,
//! `stop` on stdin) are owned here, in [`controls`], and handed to the run loop.
//!
//! # Examples
//! ```
//! use clap::Parser;
//! use supervisor::cli::{Cli, execute};
//! let cli = Cli::try_parse_from(["supervisor", "tire", "--kind", "lateral", "--fz", "3160",
//!     "--from", "-0.01", "--to", "0.01", "--step", "0.01"]).unwrap();
//! let mut out = Vec::new();
//! execute(cli, &mut out).unwrap();
//! let text = String::from_utf8(out).unwrap();
//! assert_eq!(text.lines().count(), 4); // header and three points
//! assert!(text.starts_with("slip,force\n-0.01,-"));
//! ```

pub mod bench;
pub mod child;
pub mod controls;
pub mod monitor;
pub mod plot;
pub mod replay;
pub mod run;
pub mod studies;
pub mod tire;

use clap::{Parser, Subcommand};
use controller::ControllerKind;
use plant::ParamsError;
use runtime::channel::{UnknownWaitStrategy, WaitStrategy};
use simulation::run::RunError;
use simulation::scenario::ScenarioError;
use std::io::Write;
use std::time::Duration;

/// The supervisor of the thesis' vehicle models.
#[derive(Debug, Parser)]
#[command(name = "supervisor", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print a pure-slip magic-formula tire curve as CSV (`slip,force`) on stdout.
    Tire(tire::TireArgs),
    /// Run a scenario (open-loop or with a controller); write trace.csv, summary.json and
    /// timing.json.
    Run(run::RunArgs),
    /// Run every controller (and comparator) over scenarios and print a Markdown outcome table.
    Compare(studies::CompareArgs),
    /// Every table and figure of the README's Results section, regenerated into one directory
    /// with a results.md.
    Results(studies::ResultsArgs),
    /// Sensitivity studies (Appendix B): plant mass off, noise on the controller's model, and
    /// sensor or actuator dead time; a Markdown table of the outcomes.
    Sensitivity(studies::SensitivityArgs),
    /// Turn a binary trace (trace.bin) back into trace.csv and summary.json, or check it against
    /// a rerun of its scenario.
    Replay(replay::ReplayArgs),
    /// Draw the thesis' figures (SVG) of one or more runs, overlaid: yaw rate against its
    /// reference, path, side slip, actuators, roll and pitch, ‖θ‖.
    Plot(plot::PlotArgs),
    /// Attach to a running simulation and show it live (read-only; detach with Ctrl-C), or list
    /// the running simulations.
    Monitor(monitor::MonitorArgs),
    /// Measure round-trip latencies on this machine: iceoryx2 pub-sub with each wait strategy
    /// and a UNIX socket between two processes, then the lock-step itself; print a Markdown table
    /// (µs) and optionally write every number as JSON.
    Bench(bench::BenchArgs),
    /// The plant process of a multi-process run (started by `run`, not by hand).
    #[command(hide = true)]
    PlantProcess(child::ChildArgs),
    /// The controller process of a multi-process run (started by `run`, not by hand).
    #[command(hide = true)]
    ControllerProcess(child::ChildArgs),
    /// The echo process of `bench` (started by `bench`, not by hand).
    #[command(hide = true)]
    BenchEcho(bench::BenchEchoArgs),
}

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The tire curve's arguments are not usable.
    #[error("tire: {0}")]
    TireArgs(#[from] crate::tools::tire_curve::TireCurveError),
    /// The vehicle file of `tire --vehicle` is not usable (the error names the file).
    #[error(transparent)]
    Vehicle(#[from] ParamsError),
    /// A command-line value is not usable.
    #[error("{0}")]
    Option(String),
    /// A `--wait` value names no wait strategy.
    #[error(transparent)]
    Wait(#[from] UnknownWaitStrategy),
    /// Standard output could not be written.
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
    /// The scenario file is not usable (the error names the file and the field).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The run failed (the error says where the partial outputs are).
    #[error(transparent)]
    Run(#[from] RunError),
    /// A replay failed.
    #[error(transparent)]
    Replay(#[from] Box<simulation::replay::ReplayError>),
    /// A comparison failed.
    #[error(transparent)]
    Compare(#[from] Box<crate::tools::compare::CompareError>),
    /// The results could not be made.
    #[error("results: {0}")]
    Results(#[from] Box<crate::tools::results::ResultsError>),
    /// A sensitivity study failed.
    #[error("sensitivity: {0}")]
    Sensitivity(#[from] Box<crate::tools::sensitivity::SensitivityError>),
    /// A figure could not be drawn.
    #[error("plot: {0}")]
    Plot(#[from] crate::tools::plot::PlotError),
    /// The monitor could not attach, or its run went away.
    #[error("monitor: {0}")]
    Monitor(#[from] runtime::monitor::MonitorError),
    /// A child process could not run its role (its message is printed by the child).
    #[error("{0}")]
    Child(String),
    /// A benchmark failed.
    #[error("bench: {0}")]
    Bench(#[from] Box<crate::tools::bench::BenchError>),
}

/// Carries out a parsed command; what the command prints goes to `stdout`.
pub fn execute(cli: Cli, stdout: &mut dyn Write) -> Result<(), CliError> {
    match cli.command {
        Command::Tire(args) => tire::tire(args, stdout),
        Command::Run(args) => run::run(args, stdout),
        Command::Replay(args) => replay::replay(args, stdout),
        Command::Monitor(args) => monitor::monitor(args, stdout),
        Command::Plot(args) => plot::plot(args, stdout),
        Command::Compare(args) => studies::compare(args, stdout),
        Command::Results(args) => studies::results(args, stdout),
        Command::Sensitivity(args) => studies::sensitivity(args, stdout),
        Command::Bench(args) => bench::bench(args, stdout),
        Command::PlantProcess(args) => child::child(args, runtime::wire::Role::Plant),
        Command::ControllerProcess(args) => child::child(args, runtime::wire::Role::Controller),
        Command::BenchEcho(args) => bench::bench_echo(args),
    }
}

/// Longest duration an option takes [s]: 11 days, beyond any run here.
const MAX_SECONDS: f64 = 1e6;

/// A duration option: a finite number of seconds from `min` to [`MAX_SECONDS`].
pub(crate) fn seconds(v: f64, option: &str, min: f64) -> Result<Duration, CliError> {
    if v.is_finite() && (min..=MAX_SECONDS).contains(&v) {
        Duration::try_from_secs_f64(v).map_err(|e| CliError::Option(format!("--{option}: {e}")))
    } else {
        Err(CliError::Option(format!(
            "--{option} must be a number of seconds from {min} to {MAX_SECONDS}, got {v}"
        )))
    }
}

/// A controller named on the command line.
pub(crate) fn controller_kind(name: &str) -> Result<ControllerKind, CliError> {
    ControllerKind::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        CliError::Option(format!(
            "--controller must be one of {}, got \"{name}\"",
            names.join(", ")
        ))
    })
}

/// A `--wait` value, refused (not defaulted) when it names no strategy.
pub(crate) fn wait_strategy(text: &str) -> Result<WaitStrategy, CliError> {
    Ok(text.parse::<WaitStrategy>()?)
}
