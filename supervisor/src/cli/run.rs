//! `supervisor run`: one scenario, as three processes (the default) or in this one.

use super::controls;
use super::error::CliError;
use super::options::{choice, seconds};
use clap::Args;
use clap::builder::ArgPredicate;
use controller::ControllerKind;
use runtime::channel::WaitStrategy;
use runtime::monitor::MonitorPublisher;
use runtime::supervisor::{DEFAULT_PEER_TIMEOUT, DEFAULT_WAIT, Layout, MultiOptions, run_multi};
use simulation::in_process::InProcess;
use simulation::run::{Controls, Observer, Outputs, RunError, run_stepper};
use simulation::scenario::Scenario;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `supervisor run`.
// The docs below are also the --help text (clap), where [..] marks units and defaults, not
// links: rustdoc must not resolve them, and escaping them would show in the help.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (TOML; see docs/file-formats.md, "Scenario file reference").
    pub scenario: PathBuf,
    /// Output directory (created if needed; trace.csv, summary.json and timing.json in it are
    /// replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// Use this controller instead of the scenario's (adaptive_frozen, wls and baseline_fixed are
    /// the comparators).
    #[arg(long, value_parser = choice::<ControllerKind>())]
    pub controller: Option<ControllerKind>,
    /// Run plant and controller in this one process instead of three processes.
    #[arg(long)]
    pub in_process: bool,
    /// How the processes wait for each other: block, spin, spin-then-block[:<µs>] or
    /// yield-then-block[:<µs>] (block with --pin).
    // On one core a spinning process only delays the one it waits for: block there.
    #[arg(
        long,
        default_value_t = DEFAULT_WAIT,
        default_value_if("pin", ArgPredicate::IsPresent, "block")
    )]
    pub wait: WaitStrategy,
    /// Where the processes run: pair (the plant and the controller take turns on one core, the
    /// supervisor records on the others) or free (wherever the scheduler puts them; free with
    /// --pin).
    #[arg(
        long,
        value_parser = choice::<Layout>(),
        default_value_t = Layout::default(),
        default_value_if("pin", ArgPredicate::IsPresent, "free")
    )]
    pub layout: Layout,
    /// Seconds to wait for an answer from a live process before calling it hung.
    #[arg(long, default_value_t = DEFAULT_PEER_TIMEOUT.as_secs_f64())]
    pub peer_timeout: f64,
    /// Pace the run: simulated seconds per wall-clock second (1 is real time) [default: as fast
    /// as possible].
    #[arg(long)]
    pub pace: Option<f64>,
    /// Keep no trace.bin (which `replay` reads; about 930 bytes a step whatever record_every
    /// says): an older trace.bin in the output directory is removed.
    #[arg(long)]
    pub no_trace_bin: bool,
    /// Pin the supervisor, the plant and the controller to this CPU core (with --wait block,
    /// the fastest on a VM whose cross-core wake-ups are slow; see docs/performance.md) [default: no pin].
    #[arg(long)]
    pub pin: Option<usize>,
    /// Run in real time at this rate (simulated seconds per wall second; 1 if no rate is given):
    /// the plant steps on the wall clock and never waits for the controller, which runs free;
    /// each command acts from the step at which it arrived. Writes the command log
    /// (commands.csv, overruns.csv), which `replay --rerun` reruns bit for bit.
    #[arg(long, num_args = 0..=1, default_missing_value = "1", value_name = "RATE")]
    pub realtime: Option<f64>,
}

/// Runs the scenario and prints the report line.
pub fn run(args: RunArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let mut scenario = Scenario::from_file(&args.scenario)?;
    if let Some(kind) = args.controller {
        scenario = scenario.with_controller(kind)?;
    }
    // A rate below 0.001 (a thousand wall seconds per simulated one) is no pace but a stall.
    if let Some(p) = args.pace
        && !(p.is_finite() && (1e-3..=1e6).contains(&p))
    {
        return Err(CliError::Option(format!(
            "--pace must be a rate from 0.001 to 1e6 (simulated seconds per wall second), got {p}"
        )));
    }
    if let Some(r) = args.realtime {
        if !(r.is_finite() && (1e-3..=1e6).contains(&r)) {
            return Err(CliError::Option(format!(
                "--realtime must be a rate from 0.001 to 1e6 (simulated seconds per wall \
                 second), got {r}"
            )));
        }
        if args.in_process || args.pace.is_some() {
            return Err(CliError::Option(
                "--realtime runs three processes on the wall clock: it takes neither \
                 --in-process nor --pace"
                    .into(),
            ));
        }
    }
    // Pinned before anything starts: the children inherit it.
    let _pin = args
        .pin
        .map(runtime::affinity::pin_to)
        .transpose()
        .map_err(|e| CliError::Option(e.to_string()))?;
    let controls = Controls {
        pace: args.pace,
        ..controls::shared().clone()
    };
    controls::listen_to_stdin(&controls);
    // A monitor is a courtesy: a run goes on without one if iceoryx2 cannot offer it.
    let mut publisher = match MonitorPublisher::open(&scenario, &args.out) {
        Ok(p) => Some(p),
        Err(e) => {
            eprintln!("warning: no monitor can attach to this run: {e}");
            None
        }
    };
    let observer: &mut dyn Observer = match &mut publisher {
        Some(p) => p,
        None => &mut (),
    };
    let outputs = if args.no_trace_bin {
        Outputs::WithoutBinary
    } else {
        Outputs::WithBinary
    };
    let report = if args.in_process {
        let mut stepper = InProcess::new(&scenario).map_err(RunError::from)?;
        run_stepper(
            &scenario,
            &args.out,
            &mut stepper,
            &controls,
            observer,
            outputs,
        )?
    } else {
        let options = MultiOptions {
            wait: args.wait,
            timeout: seconds(args.peer_timeout, "peer-timeout", 0.001)?,
            layout: args.layout,
            realtime: args.realtime,
            ..MultiOptions::default()
        };
        run_multi(&scenario, &args.out, &options, &controls, observer, outputs)?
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
    if let Some(c) = &s.command_timing {
        let _ = writeln!(
            stdout,
            "real time at {}x: {} of {} commands acted, delay p50 {} / p99 {} / max {} steps \
             (mean {:.2}), {} superseded, {} never arrived; {} overruns (latest {:.3} ms late); \
             log in commands.csv and overruns.csv",
            args.realtime.unwrap_or(1.0),
            c.commands_acted,
            c.control_periods,
            c.delay_steps_p50.map_or("-".into(), |d| d.to_string()),
            c.delay_steps_p99.map_or("-".into(), |d| d.to_string()),
            c.delay_steps_max.map_or("-".into(), |d| d.to_string()),
            c.delay_steps_mean,
            c.commands_superseded,
            c.commands_never_arrived,
            c.overruns,
            c.max_overrun_late_s * 1e3,
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{Cli, Command};
    use clap::Parser;
    use runtime::channel::WaitStrategy;
    use runtime::supervisor::{Layout, MultiOptions};
    use std::time::Duration;

    fn parse(extra: &[&str]) -> super::RunArgs {
        let args = [&["supervisor", "run", "s.toml", "--out", "o"], extra].concat();
        match Cli::try_parse_from(args).unwrap().command {
            Command::Run(args) => args,
            other => panic!("{other:?}"),
        }
    }

    /// The runtime's defaults, but on one pinned core the processes block, in no pair.
    #[test]
    fn defaults_are_the_runtimes_and_a_pin_changes_them() {
        let d = MultiOptions::default();
        let a = parse(&[]);
        assert_eq!((a.wait, a.layout), (d.wait, d.layout));
        assert_eq!(Duration::from_secs_f64(a.peer_timeout), d.timeout);
        let a = parse(&["--pin", "0"]);
        assert_eq!((a.wait, a.layout), (WaitStrategy::Block, Layout::Free));
        let a = parse(&["--pin", "0", "--wait", "spin", "--layout", "pair"]);
        assert_eq!((a.wait, a.layout), (WaitStrategy::Spin, Layout::Pair));
    }
}
