//! The hidden child roles of a multi-process run: `plant-process` and `controller-process`,
//! started by `run` (and the batch tools with `--processes`), never by hand. They take only the
//! run's service prefix and how to wait; the scenario comes over the handshake.

use super::controls;
use super::error::CliError;
use clap::Args;
use runtime::channel::WaitStrategy;
use runtime::child_side::{ChildOptions, exit_code};
use runtime::wire::Role;
use std::time::Duration;

/// Arguments of the child processes.
// The docs below are also the --help text (clap), where [..] marks units and defaults, not
// links: rustdoc must not resolve them, and escaping them would show in the help.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Args)]
pub struct ChildArgs {
    /// The run's service prefix.
    #[arg(long)]
    pub prefix: String,
    /// The wait strategy (a bad one is refused, not defaulted: the supervisor never sends one).
    #[arg(long, default_value_t = WaitStrategy::Block)]
    pub wait: WaitStrategy,
    /// Peer timeout [ms].
    #[arg(long, default_value_t = 10_000)]
    pub timeout_ms: u64,
    /// A real-time run at this rate.
    #[arg(long)]
    pub realtime: Option<f64>,
}

/// Runs the child's role; exits with its own code (never returns).
pub fn child(args: ChildArgs, role: Role) -> Result<(), CliError> {
    controls::ignore_ctrl_c();
    let o = ChildOptions {
        prefix: args.prefix,
        wait: args.wait,
        timeout: Duration::from_millis(args.timeout_ms),
        realtime: args.realtime,
    };
    let result = match role {
        Role::Plant => runtime::plant_process::plant_main(&o),
        Role::Controller => runtime::controller_process::controller_main(&o),
        other => return Err(CliError::Child(format!("{other} is not a child role"))),
    };
    std::process::exit(exit_code(role, result));
}
