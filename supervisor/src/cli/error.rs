//! The one error of the command line, whose message is all the user needs.

use simulation::run::RunError;
use simulation::scenario::ScenarioError;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The tire curve's arguments are not usable.
    #[error("tire: {0}")]
    TireArgs(#[from] crate::tools::tire_curve::TireCurveError),
    /// A command-line value is not usable.
    #[error("{0}")]
    Option(String),
    /// Standard output could not be written.
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
    /// An input file is not usable: the scenario, or the vehicle file of `tire --vehicle` (the
    /// error names the file and the field).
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
    Compare(#[from] Box<crate::studies::compare::CompareError>),
    /// The results could not be made.
    #[error("results: {0}")]
    Results(#[from] Box<crate::studies::results::ResultsError>),
    /// A sensitivity study failed.
    #[error("sensitivity: {0}")]
    Sensitivity(#[from] Box<crate::studies::sensitivity::SensitivityError>),
    /// A sweep step failed.
    #[error("sweep: {0}")]
    Sweep(#[from] Box<crate::studies::sweep::SweepError>),
    /// A figure could not be drawn.
    #[error("plot: {0}")]
    Plot(#[from] crate::tools::plot::PlotError),
    /// The monitor could not attach, or its run went away.
    #[error("monitor: {0}")]
    Monitor(#[from] runtime::monitor::MonitorError),
    /// The live monitor's terminal could not be set up.
    #[error("monitor: {0}")]
    Terminal(#[from] crate::tools::tui::terminal::TerminalError),
    /// The run's supervisor went away while the live monitor watched (shown, then reported).
    #[error("monitor: {0}")]
    RunGone(String),
    /// The live monitor failed while it watched.
    #[error("monitor: {0}")]
    Watch(#[from] crate::tools::tui::live::WatchError),
    /// A run's recording could not be exported.
    #[error("export: {0}")]
    Export(#[from] crate::tools::export::ExportError),
    /// A child process could not run its role (its message is printed by the child).
    #[error("{0}")]
    Child(String),
    /// The ESC test could not be carried out.
    #[error("esc: {0}")]
    Esc(#[from] Box<crate::tools::esc::EscError>),
    /// A benchmark failed.
    #[error("bench: {0}")]
    Bench(#[from] Box<crate::bench::BenchError>),
    /// The real-time study failed.
    #[error("realtime-study: {0}")]
    RealtimeStudy(#[from] Box<crate::studies::realtime::StudyError>),
}
