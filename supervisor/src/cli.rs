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
use crate::runtime::monitor::{self, MonitorPublisher};
use crate::runtime::multi::MultiOptions;
use crate::runtime::processes::{self, ChildOptions};
use crate::scenario::{Scenario, ScenarioError};
use crate::tire_curve::{CurveKind, TireCurve, TireCurveError};
use clap::{Args, Parser, Subcommand};
use controller::ControllerKind;
use plant::{ParamsError, VehicleParams};
use std::io::Write;
use std::path::{Path, PathBuf};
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
    /// Every table and figure of the README's Results section, regenerated into one directory
    /// with a results.md.
    Results(ResultsArgs),
    /// Sensitivity studies (Appendix B): plant mass off, noise on the controller's model, and
    /// sensor or actuator dead time; a Markdown table of the outcomes.
    Sensitivity(SensitivityArgs),
    /// Turn a binary trace (trace.bin) back into trace.csv and summary.json, or check it against
    /// a rerun of its scenario.
    Replay(ReplayArgs),
    /// Draw the thesis' figures (SVG) of one or more runs, overlaid: yaw rate against its
    /// reference, path, side slip, actuators, roll and pitch, ‖θ‖.
    Plot(PlotArgs),
    /// Attach to a running simulation and show it live (read-only; detach with Ctrl-C), or list
    /// the running simulations.
    Monitor(MonitorArgs),
    /// Measure round-trip latencies on this machine: iceoryx2 pub-sub with each wait strategy
    /// and a UNIX socket between two processes, then the lock-step itself; print a Markdown table
    /// (µs) and optionally write every number as JSON.
    Bench(BenchArgs),
    /// The plant process of a multi-process run (started by `run`, not by hand).
    #[command(hide = true)]
    PlantProcess(ChildArgs),
    /// The controller process of a multi-process run (started by `run`, not by hand).
    #[command(hide = true)]
    ControllerProcess(ChildArgs),
    /// The echo process of `bench` (started by `bench`, not by hand).
    #[command(hide = true)]
    BenchEcho(BenchEchoArgs),
}

/// Arguments of `supervisor bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Recorded round trips per transport and wait strategy (after the warm-up).
    #[arg(long, default_value_t = 100_000)]
    pub round_trips: u64,
    /// Round trips run and thrown away before recording, per transport and wait strategy.
    #[arg(long, default_value_t = 1000)]
    pub warmup: u64,
    /// The scenario of the lock-step rows [default: scenarios/14dof_20ms_combined_fault.toml,
    /// 20 000 steps].
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Also run the lock-step with `--wait spin` (three spinners on two cores: about 100 s).
    #[arg(long)]
    pub with_spin: bool,
    /// Measure the transports only, not the lock-step.
    #[arg(long, conflicts_with_all = ["skip_transports", "scenario", "with_spin"])]
    pub skip_lockstep: bool,
    /// Measure the lock-step only, not the transports.
    #[arg(long)]
    pub skip_transports: bool,
    /// Write every number to this JSON file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seconds to wait for an answer from a live process before calling it hung.
    #[arg(long, default_value_t = 10.0)]
    pub peer_timeout: f64,
}

/// Arguments of the echo process of `bench`.
#[derive(Debug, Args)]
pub struct BenchEchoArgs {
    /// Answer over iceoryx2 under this service prefix.
    #[arg(long, required_unless_present = "socket", conflicts_with = "socket")]
    pub prefix: Option<String>,
    /// Answer over the UNIX socket at this path.
    #[arg(long)]
    pub socket: Option<PathBuf>,
    /// The wait strategy (iceoryx2).
    #[arg(long, default_value = "block")]
    pub wait: String,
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

/// Arguments of `supervisor results`.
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
}

/// Arguments of `supervisor sensitivity`.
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
}

/// Arguments of `supervisor plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Run output directories (each holding trace.csv); the first one's reference is drawn.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Directory for the figures (created if needed).
    #[arg(long)]
    pub out: PathBuf,
    /// The scenario file the runs ran: its obstacle is drawn on the path.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Figure title [default: the scenario name in the first run's summary.json].
    #[arg(long)]
    pub title: Option<String>,
}

/// Arguments of `supervisor monitor`.
#[derive(Debug, Args)]
pub struct MonitorArgs {
    /// Attach to the run writing to this output directory [default: the only run going].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// List the running simulations and exit.
    #[arg(long)]
    pub list: bool,
    /// Print every row received as trace.csv rows (the same columns and bytes), header first.
    #[arg(long)]
    pub csv: bool,
    /// Seconds between status lines (without --csv).
    #[arg(long, default_value_t = 0.5)]
    pub period: f64,
    /// Seconds to wait for the run to appear.
    #[arg(long, default_value_t = 10.0)]
    pub wait_for: f64,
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
    /// How the processes wait for each other: block, spin, or spin-then-block[:<µs>]
    /// [default: spin-then-block:20, or block with --pin].
    #[arg(long)]
    pub wait: Option<String>,
    /// Seconds to wait for an answer from a live process before calling it hung.
    #[arg(long, default_value_t = 10.0)]
    pub peer_timeout: f64,
    /// Pace the run: simulated seconds per wall-clock second (1 is real time) [default: as fast
    /// as possible].
    #[arg(long)]
    pub pace: Option<f64>,
    /// Pin the supervisor, the plant and the controller to this CPU core (with --wait block,
    /// the fastest on a VM whose cross-core wake-ups are slow; see README) [default: no pin].
    #[arg(long)]
    pub pin: Option<usize>,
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
    /// The results could not be made.
    #[error("results: {0}")]
    Results(#[from] Box<crate::results::ResultsError>),
    /// A sensitivity study failed.
    #[error("sensitivity: {0}")]
    Sensitivity(#[from] Box<crate::sensitivity::SensitivityError>),
    /// A figure could not be drawn.
    #[error("plot: {0}")]
    Plot(#[from] crate::plot::PlotError),
    /// The monitor could not attach, or its run went away.
    #[error("monitor: {0}")]
    Monitor(#[from] crate::runtime::monitor::MonitorError),
    /// A benchmark failed.
    #[error("bench: {0}")]
    Bench(#[from] Box<crate::bench::BenchError>),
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
        Command::Monitor(args) => monitor(args, stdout),
        Command::Plot(args) => plot(args, stdout),
        Command::Results(args) => {
            let dir = args
                .scenario_dir
                .clone()
                .unwrap_or_else(crate::results::scenario_dir);
            let mut parts = crate::results::Parts::thesis(&dir);
            if !args.cases.is_empty() {
                parts = parts.only(&args.cases);
            }
            if !args.dead_times.is_empty() {
                parts.dead_times = args.dead_times;
            }
            let file = crate::results::results(&parts, &args.out, &mut |line| eprintln!("{line}"))
                .map_err(Box::new)?;
            let _ = writeln!(stdout, "{}", file.display());
            Ok(())
        }
        Command::Sensitivity(args) => {
            let controllers = args
                .controllers
                .iter()
                .map(|name| controller_kind(name))
                .collect::<Result<Vec<_>, _>>()?;
            let studies = crate::sensitivity::Studies {
                mass_factors: args.mass_factors,
                noise: args.noise,
                samples: args.samples,
                seed: args.seed,
                delays: args.delays,
                controllers,
            };
            crate::sensitivity::sensitivity(&args.scenarios, &args.out, &studies, stdout)
                .map_err(Box::new)?;
            Ok(())
        }
        Command::PlantProcess(args) => child(args, "plant"),
        Command::ControllerProcess(args) => child(args, "controller"),
        Command::Bench(args) => bench(args, stdout),
        Command::BenchEcho(args) => bench_echo(args),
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

/// Longest duration an option takes [s]: 11 days, beyond any run here.
const MAX_SECONDS: f64 = 1e6;

/// A duration option: a finite number of seconds from `min` to [`MAX_SECONDS`].
fn seconds(v: f64, option: &str, min: f64) -> Result<Duration, CliError> {
    if v.is_finite() && (min..=MAX_SECONDS).contains(&v) {
        Duration::try_from_secs_f64(v).map_err(|e| CliError::Controller(format!("--{option}: {e}")))
    } else {
        Err(CliError::Controller(format!(
            "--{option} must be a number of seconds from {min} to {MAX_SECONDS}, got {v}"
        )))
    }
}

/// A controller named on the command line.
fn controller_kind(name: &str) -> Result<ControllerKind, CliError> {
    ControllerKind::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        CliError::Controller(format!(
            "--controller must be one of {}, got \"{name}\"",
            names.join(", ")
        ))
    })
}

fn run_scenario(args: RunArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let mut scenario = Scenario::from_file(&args.scenario)?;
    if let Some(name) = &args.controller {
        scenario = scenario.with_controller(controller_kind(name)?)?;
    }
    // A rate below 0.001 (a thousand wall seconds per simulated one) is no pace but a stall.
    if let Some(p) = args.pace
        && !(p.is_finite() && (1e-3..=1e6).contains(&p))
    {
        return Err(CliError::Controller(format!(
            "--pace must be a rate from 0.001 to 1e6 (simulated seconds per wall second), got {p}"
        )));
    }
    // Pinned before anything starts: the children inherit it.
    let _pin = args
        .pin
        .map(crate::runtime::affinity::pin_to)
        .transpose()
        .map_err(|e| CliError::Controller(e.to_string()))?;
    install_ctrl_c();
    listen_to_stdin();
    // A monitor is a courtesy: a run goes on without one if iceoryx2 cannot offer it.
    let mut publisher = match MonitorPublisher::open(&scenario, &args.out) {
        Ok(p) => Some(p),
        Err(e) => {
            eprintln!("warning: no monitor can attach to this run: {e}");
            None
        }
    };
    let observer: &mut dyn run::Observer = match &mut publisher {
        Some(p) => p,
        None => &mut (),
    };
    let report = if args.in_process {
        let mut stepper = run::InProcess::new(&scenario)?;
        run::run_observed(&scenario, &args.out, &mut stepper, args.pace, observer)?
    } else {
        // On one core a spinning process only delays the one it waits for: block there.
        let default_wait = if args.pin.is_some() {
            "block"
        } else {
            "spin-then-block:20"
        };
        let text = args.wait.as_deref().unwrap_or(default_wait);
        let wait = WaitStrategy::parse(text).ok_or_else(|| {
            CliError::Controller(format!(
                "--wait must be block, spin, spin-then-block or spin-then-block:<microseconds>, got \"{text}\""
            ))
        })?;
        let timeout = seconds(args.peer_timeout, "peer-timeout", 0.001)?;
        let program = std::env::current_exe().map_err(CliError::Stdout)?;
        let options = MultiOptions {
            wait,
            timeout,
            program,
            pace: args.pace,
        };
        run::run_multi(&scenario, &args.out, &options, observer)?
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

/// What a run directory's `summary.json` says of it: (scenario, controller), if readable.
fn run_names(dir: &Path) -> Option<(String, String)> {
    let text = std::fs::read_to_string(dir.join(crate::record::SUMMARY_FILE)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    Some((
        v.get("scenario")?.as_str()?.to_string(),
        v.get("controller")?.as_str()?.to_string(),
    ))
}

/// `supervisor plot`: the figures of runs, each labelled with its controller.
fn plot(args: PlotArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let obstacle = match &args.scenario {
        Some(path) => Scenario::from_file(path)?.closed_loop.obstacle,
        None => None,
    };
    let names: Vec<Option<(String, String)>> = args.runs.iter().map(|d| run_names(d)).collect();
    let runs: Vec<crate::plot::Run> = args
        .runs
        .iter()
        .zip(&names)
        .map(|(dir, n)| crate::plot::Run {
            label: n
                .as_ref()
                .map_or_else(|| dir.display().to_string(), |n| n.1.clone()),
            dir: dir.clone(),
        })
        .collect();
    let title = args
        .title
        .or_else(|| names.first().cloned().flatten().map(|n| n.0))
        .unwrap_or_default();
    let written = crate::plot::plot_runs(&runs, &args.out, &title, obstacle.map(|o| o.bounds()))?;
    for f in written {
        let _ = writeln!(stdout, "{}", f.display());
    }
    Ok(())
}

/// `supervisor monitor`: list the runs, or attach to one and print it until it ends.
fn monitor(args: MonitorArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    use crate::runtime::wire::run_state;
    // A status line more often than every 10 ms would only burn the core the run needs.
    let period = seconds(args.period, "period", 0.01)?;
    let wait = seconds(args.wait_for, "wait-for", 0.0)?;
    let out = |e: std::io::Error| CliError::Stdout(e);
    if args.list {
        let runs = monitor::list_runs()?;
        if runs.is_empty() {
            writeln!(stdout, "no simulation is running").map_err(out)?;
        }
        for r in runs {
            writeln!(
                stdout,
                "{}: {} controller, step {} of {}, pid {}, writing to {}",
                r.scenario,
                r.controller,
                r.step,
                r.steps,
                r.pid,
                r.out_dir.display()
            )
            .map_err(out)?;
        }
        return Ok(());
    }
    install_ctrl_c();
    let mut m = monitor::Monitor::attach(args.out.as_deref(), wait)?;
    /// Where the monitor writes: trace rows, or status lines.
    enum Sink<'a> {
        Csv(Box<crate::record::TraceWriter<&'a mut dyn Write>>),
        Text(&'a mut dyn Write),
    }
    let mut sink = if args.csv {
        Sink::Csv(Box::new(
            crate::record::TraceWriter::to_writer(stdout, Path::new("standard output"))
                .map_err(|e| CliError::Controller(e.to_string()))?,
        ))
    } else {
        writeln!(
            stdout,
            "attached to {} ({} controller, {} steps) writing to {}",
            m.info.scenario,
            m.info.controller,
            m.info.steps,
            m.info.out_dir.display()
        )
        .map_err(out)?;
        Sink::Text(stdout)
    };
    // The CSV mode prints every row, so it polls often; a status line needs only the latest.
    let poll = match sink {
        Sink::Csv(_) => Duration::from_millis(10),
        Sink::Text(_) => period,
    };
    let mut samples = Vec::with_capacity(monitor::MONITOR_QUEUE);
    let mut last_step = None;
    loop {
        m.drain(&mut samples)?;
        // The final sample repeats the last row with the run's end state.
        let end = samples
            .iter()
            .map(|s| s.state)
            .find(|&state| state != run_state::RUNNING);
        // A reader that stops (`| head`) ends the monitor, not the run.
        let written = match &mut sink {
            Sink::Csv(w) => samples
                .iter()
                .filter(|s| s.state == run_state::RUNNING)
                .try_for_each(|s| w.write_loop(&s.truth, &s.row))
                .and_then(|()| w.flush())
                .is_ok(),
            Sink::Text(w) => match samples.last() {
                Some(s) if last_step != Some(s.truth.step) => {
                    last_step = Some(s.truth.step);
                    writeln!(w, "{}", status_line(s)).is_ok()
                }
                _ => true,
            },
        };
        if !written {
            return Ok(());
        }
        if let Some(state) = end {
            if let Sink::Text(w) = &mut sink {
                let how = if state == run_state::COMPLETED {
                    "completed"
                } else {
                    "stopped early (see its summary.json)"
                };
                let _ = writeln!(w, "the run {how}");
            }
            return Ok(());
        }
        if INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed) {
            return Ok(());
        }
        std::thread::sleep(poll);
    }
}

/// One line of what a vehicle engineer watches: time, speed, yaw rate against its reference,
/// side slip, distance from the path, ‖θ‖.
fn status_line(s: &crate::runtime::wire::MonitorSample) -> String {
    let t = &s.truth;
    let vx = t.state[plant::signals::idx::VX];
    let r = t.state[plant::signals::idx::R];
    format!(
        "t {:7.3} s (step {} of {})  vx {:6.2} m/s  r {:+.4} rad/s (ref {:+.4})  beta {:+6.2} deg  \
         off path {:+6.2} m  |theta| {:.3}",
        t.time,
        t.step,
        s.steps,
        vx,
        r,
        s.row[3],
        t.side_slip().to_degrees(),
        s.row[7],
        s.row[30],
    )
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

/// `supervisor bench`: measures, prints the table, writes the JSON.
fn bench(args: BenchArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    use crate::bench::{self, BenchError, BenchOptions};
    let invalid = |m: String| CliError::Bench(Box::new(BenchError::Invalid(m)));
    if !(args.peer_timeout.is_finite() && args.peer_timeout > 0.0) {
        return Err(invalid(format!(
            "--peer-timeout must be a positive number of seconds, got {}",
            args.peer_timeout
        )));
    }
    let scenario = if args.skip_lockstep {
        None
    } else {
        let path = args
            .scenario
            .clone()
            .unwrap_or_else(bench::default_scenario);
        Some(Scenario::from_file(&path)?)
    };
    let options = BenchOptions {
        round_trips: args.round_trips,
        warmup: args.warmup,
        transports: !args.skip_transports,
        scenario,
        with_spin: args.with_spin,
        timeout: seconds(args.peer_timeout, "peer-timeout", 0.001)?,
        program: std::env::current_exe().map_err(CliError::Stdout)?,
    };
    install_ctrl_c();
    let report = bench::run(&options, &mut |what| eprintln!("bench: {what}")).map_err(Box::new)?;
    if let Some(out) = &args.out {
        crate::record::write_json(out, &report).map_err(|e| CliError::Bench(Box::new(e.into())))?;
    }
    let mut text = format!(
        "{} cores; latencies in µs; transports: {} round trips after {} unrecorded, {} B out and \
         {} B back",
        report.cores,
        report.round_trips,
        report.warmup,
        bench::PING_BYTES,
        bench::PONG_BYTES
    );
    if let (Some(file), Some(steps)) = (&report.scenario, report.scenario_steps) {
        text.push_str(&format!(
            "; lock-step: {file}, {steps} steps (per s: steps)"
        ));
    }
    let _ = writeln!(stdout, "{text}\n\n{}", bench::markdown(&report));
    Ok(())
}

/// The echo process of `bench` (never returns).
fn bench_echo(args: BenchEchoArgs) -> Result<(), CliError> {
    // Ctrl-C reaches the whole process group: the echo leaves stopping to the benchmark.
    let _ = ctrlc::set_handler(|| {});
    let result = match (args.prefix, args.socket) {
        (_, Some(path)) => Ok(crate::bench::EchoOptions::Socket(path)),
        (Some(prefix), None) => WaitStrategy::parse(&args.wait)
            .map(|wait| crate::bench::EchoOptions::Iceoryx2 { prefix, wait })
            .ok_or_else(|| format!("unknown wait strategy {}", args.wait)),
        (None, None) => Err("--prefix or --socket is required".to_string()),
    }
    .and_then(|o| crate::bench::echo_main(&o));
    std::process::exit(processes::child_exit("bench-echo", result));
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
