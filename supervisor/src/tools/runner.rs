//! Where a batch tool runs its cases: in this process, or each case as three processes (the
//! plant and the controller receive the case as it is in memory, so a study's changed mass,
//! noise or delay runs across processes with the same bytes as in one).

use runtime::supervisor::{MultiOptions, run_multi};
use simulation::run::{self, Controls, Outputs, RunError, RunReport};
use simulation::scenario::Scenario;
use std::path::Path;

/// How a batch runs each case.
#[derive(Debug, Clone, Default)]
pub enum Runner {
    /// Plant and controller in this process.
    #[default]
    InProcess,
    /// Plant and controller in their own processes, under these options and controls.
    Processes {
        /// The multi-process options.
        options: MultiOptions,
        /// Stop (Ctrl-C) reaches every case.
        controls: Controls,
    },
}

impl Runner {
    /// Runs one case into `out_dir` without `trace.bin` (a batch keeps none).
    pub fn run(&self, scenario: &Scenario, out_dir: &Path) -> Result<RunReport, RunError> {
        match self {
            Runner::InProcess => run::run_without_binary(scenario, out_dir),
            Runner::Processes { options, controls } => run_multi(
                scenario,
                out_dir,
                options,
                controls,
                &mut (),
                Outputs::WithoutBinary,
            ),
        }
    }

    /// "in-process" or "three processes", for reports.
    pub fn describe(&self) -> &'static str {
        match self {
            Runner::InProcess => "in-process",
            Runner::Processes { .. } => "in three processes",
        }
    }
}
