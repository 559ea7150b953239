//! `supervisor replay`: a binary trace back into `trace.csv` and `summary.json`, or checked
//! against a rerun.

use super::error::CliError;
use clap::Args;
use runtime::supervisor::{MultiOptions, run_multi};
use simulation::in_process::InProcess;
use simulation::run::{Outputs, RunError, run_stepper};
use std::io::Write;
use std::path::PathBuf;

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
    /// Rerun the recorded run in the deterministic lock-step into --out (three processes unless
    /// --in-process): a real-time recording's command log beside the trace (commands.csv,
    /// overruns.csv) decides when each command acts, so that trace.csv, summary.json and the
    /// log come out bit for bit as the real-time run wrote them.
    #[arg(long, requires = "out", conflicts_with = "check")]
    pub rerun: bool,
    /// With --rerun: plant and controller in this one process.
    #[arg(long, requires = "rerun")]
    pub in_process: bool,
}

/// Replays or checks the recording.
pub fn replay(args: ReplayArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    if args.check {
        let c = simulation::replay::check(&args.trace).map_err(Box::new)?;
        let _ = match &c.stopped {
            None => writeln!(
                stdout,
                "{}: {} steps, every one the same bits as a rerun",
                args.trace.display(),
                c.steps
            ),
            Some(why) => writeln!(
                stdout,
                "{}: {} steps, every one the same bits as a rerun; the recorded run stopped                  there, {} steps short of its {}: {why}",
                args.trace.display(),
                c.steps,
                c.planned.saturating_sub(c.steps),
                c.planned
            ),
        };
    }
    if args.rerun
        && let Some(out) = &args.out
    {
        let (scenario, stopped) =
            simulation::replay::rerun_scenario(&args.trace).map_err(Box::new)?;
        let controls = super::controls::shared().clone();
        let ran = if args.in_process {
            let mut stepper = InProcess::new(&scenario).map_err(RunError::from)?;
            run_stepper(
                &scenario,
                out,
                &mut stepper,
                &controls,
                &mut (),
                Outputs::WithBinary,
            )
        } else {
            run_multi(
                &scenario,
                out,
                &MultiOptions::default(),
                &controls,
                &mut (),
                Outputs::WithBinary,
            )
        };
        // A recording of a run that stopped reruns to the same stop: its outputs are written,
        // and the replay says so and exits 1, as `--out` does.
        let report = match (ran, stopped) {
            (Err(RunError::Step { message, .. }), Some((steps, reason))) if message == reason => {
                return Err(CliError::Replay(Box::new(
                    simulation::replay::ReplayError::Incomplete {
                        trace: args.trace.display().to_string(),
                        steps,
                        reason,
                        out: out.display().to_string(),
                    },
                )));
            }
            (ran, _) => ran?,
        };
        let timing = if scenario.replayed_timing.is_some() {
            "with the real-time run's command timing"
        } else {
            "in the lock-step"
        };
        let _ = writeln!(
            stdout,
            "{}: rerun {timing}: {} of {} steps, {} trace rows in {}",
            args.trace.display(),
            report.summary.steps_completed,
            report.summary.steps,
            report.summary.trace_rows,
            out.display()
        );
        return Ok(());
    }
    if let Some(out) = &args.out {
        let r = simulation::replay::to_csv(&args.trace, out).map_err(Box::new)?;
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
