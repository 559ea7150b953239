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
mod error;
pub mod esc;
pub mod export;
pub mod monitor;
mod options;
pub mod plot;
pub mod realtime_study;
pub mod replay;
pub mod run;
pub mod studies;
pub mod sweep;
pub mod tire;

pub use error::CliError;

use clap::{Parser, Subcommand};
use std::io::Write;

/// The supervisor of the thesis' vehicle models.
#[derive(Debug, Parser)]
#[command(name = "supervisor", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands, one module each; the hidden ones are the child processes of a
/// multi-process run and of `bench`.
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
    /// FMVSS 126's sine-with-dwell ESC test of controllers: the slowly increasing steer's A,
    /// the series at 80 km/h in both directions, the regulation's criteria per run (S5.2.1-3),
    /// beyond-regulation cases (a fault, a low-grip road); a Markdown and CSV report and the
    /// worst runs' figures.
    Esc(esc::EscArgs),
    /// Sensitivity studies (Appendix B): plant mass off, noise on the controller's model, and
    /// sensor or actuator dead time; a Markdown table of the outcomes.
    Sensitivity(studies::SensitivityArgs),
    /// Real timing against its seeded model: every controller in real time at several rates,
    /// loads and layouts, then the lock-step with the seeded `[delay]` jitter fitted to each
    /// run's measured command delays; a Markdown and a CSV table.
    RealtimeStudy(realtime_study::RealtimeStudyArgs),
    /// A study case by case, for a cluster's job arrays: list its cases, run one into its own
    /// folder, or collect the finished ones into the study's tables.
    Sweep(sweep::SweepArgs),
    /// Turn a binary trace (trace.bin) back into trace.csv and summary.json, or check it against
    /// a rerun of its scenario.
    Replay(replay::ReplayArgs),
    /// Draw the thesis' figures (SVG) of one or more runs, overlaid: yaw rate against its
    /// reference, path, side slip, actuators, roll and pitch, ‖θ‖.
    Plot(plot::PlotArgs),
    /// Attach to a running simulation and show it live (read-only; detach with Ctrl-C), as
    /// status lines, CSV rows or live plots (--tui), or list the running simulations.
    Monitor(monitor::MonitorArgs),
    /// Write a run's recording (trace.csv, and trace.bin at every step) as an MCAP file with
    /// JSON-schema channels, for Foxglove and the ROS 2 tools.
    Export(export::ExportArgs),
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

/// Carries out a parsed command; what the command prints goes to `stdout`.
pub fn execute(cli: Cli, stdout: &mut dyn Write) -> Result<(), CliError> {
    match cli.command {
        Command::Tire(args) => tire::tire(args, stdout),
        Command::Run(args) => run::run(args, stdout),
        Command::Replay(args) => replay::replay(args, stdout),
        Command::Monitor(args) => monitor::monitor(args, stdout),
        Command::Plot(args) => plot::plot(args, stdout),
        Command::Export(args) => export::export(args, stdout),
        Command::Compare(args) => studies::compare(args, stdout),
        Command::Results(args) => studies::results(args, stdout),
        Command::Sensitivity(args) => studies::sensitivity(args, stdout),
        Command::RealtimeStudy(args) => realtime_study::realtime_study(args, stdout),
        Command::Sweep(args) => sweep::sweep(args, stdout),
        Command::Esc(args) => esc::esc(args, stdout),
        Command::Bench(args) => bench::bench(args, stdout),
        Command::PlantProcess(args) => child::child(args, runtime::wire::Role::Plant),
        Command::ControllerProcess(args) => child::child(args, runtime::wire::Role::Controller),
        Command::BenchEcho(args) => bench::bench_echo(args),
    }
}
