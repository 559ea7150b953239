//! `supervisor export <out dir> --mcap <file>`: a run's recording as MCAP for Foxglove and the
//! ROS 2 tools ([`crate::tools::export`]).

use super::error::CliError;
use crate::tools::export::{ExportOptions, export as export_run};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `supervisor export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The run's output directory (its trace.csv, and trace.bin if it kept one).
    pub out_dir: PathBuf,
    /// Write the recording as this MCAP file. An existing regular file is replaced (only once the
    /// new one is complete); a directory, device, FIFO, socket, a symlink to outside its own
    /// folder, or the run's own trace.csv or trace.bin is refused.
    #[arg(long)]
    pub mcap: PathBuf,
    /// Only the trace's rows: leave out trace.bin's every step (the /steps channels).
    #[arg(long)]
    pub rows_only: bool,
}

/// `supervisor export`: writes the MCAP file and says what it holds.
pub fn export(args: ExportArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let options = ExportOptions {
        rows_only: args.rows_only,
    };
    let report = export_run(&args.out_dir, &args.mcap, &options)?;
    let total: u64 = report.messages.values().sum();
    let steps = match report.steps {
        Some(n) => format!(" and {n} steps of trace.bin"),
        None => String::new(),
    };
    writeln!(
        stdout,
        "{}: {} rows of trace.csv{steps} as {total} messages on {} channels",
        report.path.display(),
        report.rows,
        report.messages.len()
    )
    .map_err(CliError::Stdout)
}
