//! `supervisor`: runs scenarios and the tools built on them (see README.md and docs/cli.md, and `--help` for
//! the commands). The work is in the library; this only parses the command line, prints the
//! error and sets the exit code.

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;
use supervisor::cli::{Cli, execute};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = execute(cli, &mut out);
    let _ = out.flush();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::FAILURE
        }
    }
}
