//! `supervisor replay`: a binary trace back into `trace.csv` and `summary.json`, or checked
//! against a rerun.

use super::error::CliError;
use clap::Args;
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
