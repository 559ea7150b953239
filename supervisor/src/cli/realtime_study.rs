//! `supervisor realtime-study`: real timing against the seeded jitter model
//! ([`crate::studies::realtime`]).

use super::controls;
use super::error::CliError;
use super::options::choice;
use crate::studies::realtime::{Load, Plan, Realtime, study};
use crate::tools::controller_choice::ControllerChoice;
use clap::Args;
use controller::ControllerKind;
use runtime::supervisor::Layout;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `supervisor realtime-study`.
// The docs below are also the --help text (clap), where [..] marks defaults, not links.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Args)]
pub struct RealtimeStudyArgs {
    /// The cases.
    #[command(flatten)]
    pub study: RealtimeStudyDef,
    /// Output directory: a folder per run, realtime_study.md and realtime_study.csv.
    #[arg(long)]
    pub out: PathBuf,
}

/// What `supervisor realtime-study` (and `supervisor sweep realtime-study`) runs.
// The docs below are also the --help text (clap), where [..] marks defaults, not links.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Args)]
pub struct RealtimeStudyDef {
    /// Scenario files [default: the 3-DOF rear-right traction loss and the 14-DOF combined
    /// fault].
    pub scenarios: Vec<PathBuf>,
    /// Controllers, comma-separated (adaptive_delay_aware: the adaptive law told the delay
    /// measured).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_values_t = default_controllers()
    )]
    pub controllers: Vec<ControllerChoice>,
    /// Rates (simulated seconds per wall second), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,10,50")]
    pub rates: Vec<f64>,
    /// Loads, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = Load::ALL)]
    pub loads: Vec<Load>,
    /// Layouts, comma-separated: pair (plant and controller pinned to one core), free.
    #[arg(
        long,
        value_delimiter = ',',
        value_parser = choice::<Layout>(),
        default_values_t = [Layout::Pair, Layout::Free]
    )]
    pub layouts: Vec<Layout>,
}

/// The controllers the study runs unless told: the adaptive law, told the delay and not, its
/// comparators and the baseline.
fn default_controllers() -> [ControllerChoice; 5] {
    let delay_aware = ControllerChoice {
        kind: ControllerKind::Adaptive,
        delay_aware: true,
    };
    [
        ControllerKind::Adaptive.into(),
        delay_aware,
        ControllerKind::AdaptiveFrozen.into(),
        ControllerKind::Wls.into(),
        ControllerKind::Baseline.into(),
    ]
}

/// Runs the study and prints its table.
pub fn realtime_study(args: RealtimeStudyArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let plan = args.study.plan(args.out)?;
    study(&plan, stdout).map_err(|e| CliError::RealtimeStudy(Box::new(e)))
}

impl RealtimeStudyDef {
    /// The study, its scenarios read now.
    pub fn study(self) -> Result<Realtime, CliError> {
        let plan = self.plan(PathBuf::new())?;
        Realtime::new(plan).map_err(|e| CliError::RealtimeStudy(Box::new(e)))
    }

    /// The plan, into `out`, every option checked.
    fn plan(self, out: PathBuf) -> Result<Plan, CliError> {
        let args = self;
        for &r in &args.rates {
            if !(r.is_finite() && (1e-3..=1e6).contains(&r)) {
                return Err(CliError::Option(format!(
                    "--rates: {r} is not a rate from 0.001 to 1e6"
                )));
            }
        }
        let scenarios = if args.scenarios.is_empty() {
            // The repository's scenarios, from its top directory (or from the build's, as a
            // fallback for `cargo run` elsewhere).
            let here = PathBuf::from("scenarios");
            let dir = if here.is_dir() {
                here
            } else {
                PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
            };
            vec![
                dir.join("3dof_20ms_rear_right_traction_loss.toml"),
                dir.join("14dof_20ms_combined_fault.toml"),
            ]
        } else {
            args.scenarios
        };
        let plan = Plan {
            scenarios,
            controllers: args.controllers,
            rates: args.rates,
            loads: args.loads,
            layouts: args.layouts,
            program: std::env::current_exe().map_err(CliError::Stdout)?,
            out,
            controls: controls::shared().clone(),
        };
        Ok(plan)
    }
}
