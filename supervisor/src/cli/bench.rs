//! `supervisor bench`: round-trip latencies of the transports with the lock-step's sample sizes,
//! the lock-step's steps and controller hand-offs per layout and wait strategy; and the hidden
//! echo process it starts.

use super::controls;
use super::error::CliError;
use super::options::seconds;
use crate::bench::{self, BenchError, BenchOptions};
use clap::Args;
use runtime::channel::WaitStrategy;
use runtime::supervisor::DEFAULT_PEER_TIMEOUT;
use simulation::scenario::Scenario;
use std::io::Write;
use std::path::PathBuf;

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
    /// Also measure `--wait spin`: the iceoryx2 ping-pong and the lock-step, in the free layout
    /// only (spinners sharing a core take turns only when the scheduler preempts one).
    #[arg(long)]
    pub with_spin: bool,
    /// Measure the transports only, not the lock-step.
    #[arg(long, conflicts_with_all = ["skip_transports", "scenario"])]
    pub skip_lockstep: bool,
    /// Measure the lock-step only, not the transports.
    #[arg(long)]
    pub skip_transports: bool,
    /// Write every number to this JSON file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the report as JSON (what `--out` writes) instead of the Markdown tables.
    #[arg(long)]
    pub json: bool,
    /// Seconds to wait for an answer from a live process before calling it hung.
    #[arg(long, default_value_t = DEFAULT_PEER_TIMEOUT.as_secs_f64())]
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
    #[arg(long, default_value_t = WaitStrategy::Block)]
    pub wait: WaitStrategy,
}

/// `supervisor bench`: measures, prints the tables (or the JSON with `--json`), writes the JSON
/// to `--out`.
pub fn bench(args: BenchArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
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
        stop: controls::shared().stop.clone(),
    };
    let report = bench::run(&options, &mut |what| eprintln!("bench: {what}")).map_err(Box::new)?;
    if let Some(out) = &args.out {
        simulation::record::write_json(out, &report)
            .map_err(|e| CliError::Bench(Box::new(e.into())))?;
    }
    if args.json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| CliError::Stdout(std::io::Error::other(e)))?;
        writeln!(stdout, "{text}").map_err(CliError::Stdout)?;
        return Ok(());
    }
    let mut text = format!(
        "{} cores; latencies in µs; transports: {} round trips after {} unrecorded, {} B out (a \
         measurement sample) and {} B back (a command sample)",
        report.cores, report.round_trips, report.warmup, report.ping_bytes, report.pong_bytes
    );
    match report.pair_core {
        Some(core) => text.push_str(&format!("; pair: core {core}")),
        None => text.push_str("; pair: skipped (fewer than 2 cores allowed)"),
    }
    if let (Some(file), Some(steps)) = (&report.scenario, report.scenario_steps) {
        text.push_str(&format!(
            "; lock-step: {file}, {steps} steps (per s: steps)"
        ));
    }
    let _ = writeln!(stdout, "{text}\n\n{}", bench::markdown(&report));
    Ok(())
}

/// The echo process of `bench` (never returns).
pub fn bench_echo(args: BenchEchoArgs) -> Result<(), CliError> {
    controls::ignore_ctrl_c();
    let options = match (args.prefix, args.socket) {
        (_, Some(path)) => bench::EchoOptions::Socket(path),
        (Some(prefix), None) => bench::EchoOptions::Iceoryx2 {
            prefix,
            wait: args.wait,
        },
        (None, None) => return Err(CliError::Option("--prefix or --socket is required".into())),
    };
    let code = match bench::echo_main(&options) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("bench-echo process: {e}");
            runtime::child::CHILD_FAILED
        }
    };
    std::process::exit(code);
}
