//! The command line: `supervisor tire ...` prints a tire curve, `supervisor run ...` runs a
//! scenario. Parsing is clap's; this module turns a parsed command into work and one error type
//! whose message is all the user needs (`main` prints it and exits non-zero).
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

use crate::run::{self, RunError};
use crate::runtime::channel::{INTERRUPTED, PAUSED, WaitStrategy};
use crate::runtime::multi::MultiOptions;
use crate::runtime::processes::{self, ChildOptions};
use crate::scenario::{Scenario, ScenarioError};
use crate::tire_curve::{CurveKind, TireCurve, TireCurveError};
use clap::{Args, Parser, Subcommand};
use controller::ControllerKind;
use plant::{ParamsError, VehicleParams};
use std::io::Write;
use std::path::PathBuf;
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
    Tire(TireArgs),
    /// Run a scenario (open-loop or with a controller); write trace.csv, summary.json and
    /// timing.json.
    Run(RunArgs),
    /// Run every controller (and comparator) over scenarios and print a Markdown outcome table.
    Compare(CompareArgs),
    /// Turn a binary trace (trace.bin) back into trace.csv and summary.json, or check it against
    /// a rerun of its scenario.
    Replay(ReplayArgs),
    /// The plant process of a multi-process run (started by `run`, not by hand).
    #[command(hide = true)]
    PlantProcess(ChildArgs),
    /// The controller process of a multi-process run (started by `run`, not by hand).
    #[command(hide = true)]
    ControllerProcess(ChildArgs),
}

/// Arguments of `supervisor replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The binary trace.
    pub trace: PathBuf,
    /// Write trace.csv and summary.json here.
    #[arg(long, required_unless_present = "check")]
    pub out: Option<PathBuf>,
    /// Rerun the scenario in-process and compare every step, bit for bit.
    #[arg(long)]
    pub check: bool,
}

/// Arguments of the child processes.
#[derive(Debug, Args)]
pub struct ChildArgs {
    /// The run's service prefix.
    #[arg(long)]
    pub prefix: String,
    /// The scenario file.
    #[arg(long)]
    pub scenario: PathBuf,
    /// The controller.
    #[arg(long)]
    pub controller: Option<String>,
    /// The wait strategy.
    #[arg(long, default_value = "block")]
    pub wait: String,
    /// Peer timeout [ms].
    #[arg(long, default_value_t = 10_000)]
    pub timeout_ms: u64,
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
}

/// Arguments of `supervisor tire`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct TireArgs {
    /// Longitudinal: force against the slip ratio (a ratio, not percent); lateral: force
    /// against the slip angle in radians.
    #[arg(long, value_enum)]
    pub kind: CurveKind,
    /// Tire load in N, > 0.
    #[arg(long)]
    pub fz: f64,
    /// First slip point [default: -0.5].
    #[arg(long)]
    pub from: Option<f64>,
    /// Last slip point [default: 0.5].
    #[arg(long)]
    pub to: Option<f64>,
    /// Slip step [default: 0.01 longitudinal, 0.005 rad lateral].
    #[arg(long)]
    pub step: Option<f64>,
    /// Vehicle parameter file whose tires to use [default: the bundled thesis vehicle].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
}

/// Arguments of `supervisor run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (TOML; see README.md, "Scenario file reference").
    pub scenario: PathBuf,
    /// Output directory (created if needed; trace.csv, summary.json and timing.json in it are
    /// replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// Use this controller instead of the scenario's: adaptive, baseline, none, or a comparator
    /// (adaptive_frozen, wls, baseline_fixed).
    #[arg(long)]
    pub controller: Option<String>,
    /// Run plant and controller in this one process instead of three processes.
    #[arg(long)]
    pub in_process: bool,
    /// How the processes wait for each other: block, spin, or spin-then-block[:<µs>].
    #[arg(long, default_value = "spin-then-block:20")]
    pub wait: String,
    /// Seconds to wait for an answer from a live process before calling it hung.
    #[arg(long, default_value_t = 10.0)]
    pub peer_timeout: f64,
    /// Pace the run: simulated seconds per wall-clock second (1 is real time) [default: as fast
    /// as possible].
    #[arg(long)]
    pub pace: Option<f64>,
}

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The tire curve's arguments are not usable.
    #[error("tire: {0}")]
    TireArgs(#[from] TireCurveError),
    /// The vehicle file of `tire --vehicle` is not usable (the error names the file).
    #[error(transparent)]
    Vehicle(#[from] ParamsError),
    /// A command-line value is not usable.
    #[error("{0}")]
    Controller(String),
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
    Replay(#[from] Box<crate::replay::ReplayError>),
    /// A comparison failed.
    #[error(transparent)]
    Compare(#[from] Box<crate::compare::CompareError>),
}

/// Carries out a parsed command; what the command prints goes to `stdout`.
pub fn execute(cli: Cli, stdout: &mut dyn Write) -> Result<(), CliError> {
    match cli.command {
        Command::Tire(args) => tire(args, stdout),
        Command::Run(args) => run_scenario(args, stdout),
        Command::Replay(args) => {
            if args.check {
                let n = crate::replay::check(&args.trace).map_err(Box::new)?;
                let _ = writeln!(
                    stdout,
                    "{}: {n} steps, every one the same bits as a rerun",
                    args.trace.display()
                );
            }
            if let Some(out) = &args.out {
                let r = crate::replay::to_csv(&args.trace, out).map_err(Box::new)?;
                let _ = writeln!(
                    stdout,
                    "{}: {} trace rows in {}",
                    args.trace.display(),
                    r.summary.trace_rows,
                    out.display()
                );
            }
            Ok(())
        }
        Command::PlantProcess(args) => child(args, "plant"),
        Command::ControllerProcess(args) => child(args, "controller"),
        Command::Compare(args) => {
            crate::compare::compare(&args.scenarios, &args.out, stdout).map_err(Box::new)?;
            Ok(())
        }
    }
}

fn tire(args: TireArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let (from, to, step) = args.kind.default_range();
    let curve = TireCurve::new(
        args.kind,
        args.fz,
        args.from.unwrap_or(from),
        args.to.unwrap_or(to),
        args.step.unwrap_or(step),
    )?;
    let params = match &args.vehicle {
        Some(path) => VehicleParams::from_file(path)?,
        None => VehicleParams::thesis(),
    };
    match curve.write_csv(&params, stdout) {
        // A reader that stops early (`| head`) is not an error.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::Stdout(e)),
        Ok(()) => Ok(()),
    }
}

fn run_scenario(args: RunArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let mut scenario = Scenario::from_file(&args.scenario)?;
    if let Some(name) = &args.controller {
        let kind = ControllerKind::from_name(name).ok_or_else(|| {
            CliError::Controller(format!(
                "--controller must be adaptive, baseline, none, adaptive_frozen, wls or \
                 baseline_fixed, got \"{name}\""
            ))
        })?;
        scenario = scenario.with_controller(kind)?;
    }
    if let Some(p) = args.pace
        && !(p.is_finite() && p > 0.0)
    {
        return Err(CliError::Controller(format!(
            "--pace must be a positive rate, got {p}"
        )));
    }
    install_ctrl_c();
    listen_to_stdin();
    let report = if args.in_process {
        let mut stepper = run::InProcess::new(&scenario)?;
        run::run_paced(&scenario, &args.out, &mut stepper, args.pace)?
    } else {
        let wait = WaitStrategy::parse(&args.wait).ok_or_else(|| {
            CliError::Controller(format!(
                "--wait must be block, spin, spin-then-block or spin-then-block:<microseconds>, got \"{}\"",
                args.wait
            ))
        })?;
        if !(args.peer_timeout.is_finite() && args.peer_timeout > 0.0) {
            return Err(CliError::Controller(format!(
                "--peer-timeout must be a positive number of seconds, got {}",
                args.peer_timeout
            )));
        }
        let program = std::env::current_exe().map_err(CliError::Stdout)?;
        let options = MultiOptions {
            wait,
            timeout: Duration::from_secs_f64(args.peer_timeout),
            program,
            pace: args.pace,
        };
        run::run_multi(&scenario, &args.out, &options)?
    };
    let s = &report.summary;
    let t = &report.timing;
    // The report line is a courtesy: a closed stdout must not turn a good run into a failure.
    let _ = writeln!(
        stdout,
        "{}: {} of {} steps ({} model, {} controller, {} s simulated) in {:.3} s wall ({:.0} \
         steps/s); {} trace rows in {}; spun: {}, yaw-rate RMS error {:.4} rad/s, max lateral \
         deviation {:.2} m",
        s.scenario,
        s.steps_completed,
        s.steps,
        s.model,
        s.controller,
        s.final_time,
        t.wall_time_s,
        t.steps_per_second,
        s.trace_rows,
        report.out_dir.display(),
        s.spun,
        s.yaw_rate_rms_error,
        s.max_lateral_deviation_m,
    );
    Ok(())
}

/// Ctrl-C asks the run to stop: the run loop and every wait see the flag, stop the children,
/// flush the trace and mark the summary incomplete.
fn install_ctrl_c() {
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed));
}

/// Reads `pause`, `resume` and `stop` from standard input while a run goes (an interactive
/// terminal, or a program driving the supervisor). End of input changes nothing.
fn listen_to_stdin() {
    use std::io::BufRead;
    use std::sync::atomic::Ordering::Relaxed;
    std::thread::spawn(|| {
        for line in std::io::stdin().lock().lines() {
            let Ok(line) = line else { break };
            match line.trim() {
                "pause" | "p" => PAUSED.store(true, Relaxed),
                "resume" | "r" => PAUSED.store(false, Relaxed),
                "stop" | "q" => INTERRUPTED.store(true, Relaxed),
                _ => {}
            }
        }
    });
}

/// A child process: runs its role; exits with its own code (never returns).
fn child(args: ChildArgs, role: &str) -> Result<(), CliError> {
    // The terminal's Ctrl-C reaches the whole process group: the children leave stopping to the
    // supervisor, which tells them.
    let _ = ctrlc::set_handler(|| {});
    let wait = WaitStrategy::parse(&args.wait).unwrap_or_default();
    let o = ChildOptions {
        prefix: args.prefix,
        scenario: args.scenario,
        controller: args.controller,
        wait,
        timeout: Duration::from_millis(args.timeout_ms),
    };
    let result = if role == "plant" {
        processes::plant_main(&o)
    } else {
        processes::controller_main(&o)
    };
    std::process::exit(processes::child_exit(role, result));
}
