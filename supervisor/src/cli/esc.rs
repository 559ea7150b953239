//! `supervisor esc`: FMVSS 126's sine-with-dwell test of one or more controllers
//! ([`crate::tools::esc`]).

use super::error::CliError;
use super::options::choice;
use super::studies::{JobsArgs, ProcessArgs, runner};
use crate::studies::esc::Esc;
use crate::tools::controller_choice::ControllerChoice;
use crate::tools::esc::{self, Case, Direction, Setup, series};
use clap::Args;
use controller::ControllerKind;
use plant::ModelKind;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `supervisor esc`.
// The docs below are also the --help text (clap), where [..] marks units and defaults, not
// links: rustdoc must not resolve them, and escaping them would show in the help.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(Debug, Args)]
pub struct EscArgs {
    /// The test.
    #[command(flatten)]
    pub study: EscStudy,
    /// Output directory: esc.md, esc.csv, characterisation.csv, figures/, and every run under
    /// runs/<controller>/.
    #[arg(long)]
    pub out: PathBuf,
    /// In-process or three processes.
    #[command(flatten)]
    pub processes: ProcessArgs,
    /// Runs at once.
    #[command(flatten)]
    pub jobs: JobsArgs,
}

/// What `supervisor esc` (and `supervisor sweep esc`) tests.
// The docs below are also the --help text (clap), where [..] marks units and defaults, not
// links: rustdoc must not resolve them, and escaping them would show in the help.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(Debug, Args)]
pub struct EscStudy {
    /// The plant's vehicle file.
    #[arg(long)]
    pub vehicle: PathBuf,
    /// Controllers, comma-separated (adaptive_delay_aware: the adaptive law told
    /// --loop-delay).
    #[arg(long, value_enum, value_delimiter = ',', required = true)]
    pub controller: Vec<ControllerChoice>,
    /// The plant model.
    #[arg(
        long,
        value_parser = choice::<ModelKind>(),
        default_value = ModelKind::FourteenDof.name()
    )]
    pub model: ModelKind,
    /// The controller file [default: the bundled one of the model's chapter,
    /// controllers/fourteen_dof.toml or controllers/three_dof.toml].
    #[arg(long)]
    pub controller_file: Option<PathBuf>,
    /// Cases, comma-separated: the regulation's and beyond it.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = Case::ALL)]
    pub cases: Vec<Case>,
    /// First-steer directions, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = Direction::BOTH)]
    pub directions: Vec<Direction>,
    /// Only these amplitudes, in A, comma-separated [default: the regulation's, 1.5A in steps
    /// of 0.5A to the larger of 6.5A and 270°].
    #[arg(long, value_delimiter = ',')]
    pub k: Vec<f64>,
    /// Also run each controller that tracks the yaw-rate reference (adaptive,
    /// adaptive_delay_aware, adaptive_frozen, wls) with it limited to 0.85 μ g/V (the controller
    /// file's reference.friction_limit set to true), as "<name>+friction_limit".
    #[arg(long)]
    pub friction_limited_reference: bool,
    /// Keep every run's trace.csv (by default only each series' worst run keeps it).
    #[arg(long)]
    pub keep_traces: bool,
    /// The loop's dead time [s] (0: none): every run's actuators act this much late (the
    /// scenario's [delay] actuator, a whole number of 0.5 ms plant steps), and
    /// adaptive_delay_aware is the adaptive law told it (adaptive.loop_delay, whole control
    /// periods).
    #[arg(long, default_value_t = 0.0)]
    pub loop_delay: f64,
}

/// Refuses a value of `option` given twice, by the name of its folder (for --k, two amplitudes
/// of the same folder).
fn twice<S: AsRef<str>>(option: &str, names: &[S]) -> Result<(), CliError> {
    for (i, v) in names.iter().enumerate() {
        if names[..i].iter().any(|w| w.as_ref() == v.as_ref()) {
            return Err(CliError::Option(format!(
                "{option}: {} is named twice (the two would run into the same folder)",
                v.as_ref()
            )));
        }
    }
    Ok(())
}

/// `supervisor esc`.
pub fn esc(args: EscArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let study = args.study.study()?;
    let runner = runner(&args.processes)?;
    crate::studies::study::run(&study, &runner, &args.out, &args.jobs.jobs(), stdout)
        .map_err(Box::new)?;
    Ok(())
}

impl EscStudy {
    /// The test as a study, every option checked.
    pub fn study(&self) -> Result<Esc, CliError> {
        let args = self;
        let model = args.model;
        let controller_file = args
            .controller_file
            .clone()
            .unwrap_or_else(|| esc::bundled_controller_file(model));
        if let Some(k) = args.k.iter().find(|k| !(k.is_finite() && **k > 0.0)) {
            return Err(CliError::Option(format!(
                "--k: an amplitude in A must be a positive number, got {k}"
            )));
        }
        // A run's folder is named by its case, direction and k (to two decimals), and runs at once
        // must not share one.
        twice(
            "--cases",
            &args.cases.iter().map(|c| c.name()).collect::<Vec<_>>(),
        )?;
        twice(
            "--directions",
            &args.directions.iter().map(|d| d.name()).collect::<Vec<_>>(),
        )?;
        twice(
            "--k",
            &args
                .k
                .iter()
                .map(|k| series::k_folder(*k))
                .collect::<Vec<_>>(),
        )?;
        let options = series::Options {
            cases: args.cases.clone(),
            directions: args.directions.clone(),
            k: (!args.k.is_empty()).then(|| args.k.clone()),
            keep_traces: args.keep_traces,
        };
        // The range and the whole steps are the scenario's to check (its error names the file and
        // `delay.actuator`); a number it could not even be written as is refused here.
        if !args.loop_delay.is_finite() {
            return Err(CliError::Option(format!(
                "--loop-delay must be a number of seconds, got {}",
                args.loop_delay
            )));
        }
        let mut setups: Vec<Setup> = Vec::new();
        for &choice in &args.controller {
            let name = choice.name();
            // Each controller's runs go to its own folder, and runs at once must not share one.
            if setups.iter().any(|s| s.controller == choice) {
                return Err(CliError::Option(format!(
                    "--controller: {name} is named twice (the two would run into the same folder)"
                )));
            }
            if choice.delay_aware && args.loop_delay <= 0.0 {
                return Err(CliError::Option(format!(
                    "--controller {name} needs --loop-delay <seconds> above 0: it is the adaptive \
                 law told the loop's delay, and without one it is `adaptive`"
                )));
            }
            let mut setup =
                Setup::new(&args.vehicle, model, choice, &controller_file).map_err(Box::new)?;
            setup.loop_delay = args.loop_delay;
            if args.friction_limited_reference {
                let mut limited = setup.clone();
                limited.friction_limited_reference = true;
                setups.push(setup);
                // Only the controllers whose virtual control tracks r_ref use it: the baselines
                // steer the rear wheels by a gain and the driver alone has no reference.
                if matches!(
                    choice.kind,
                    ControllerKind::Adaptive | ControllerKind::AdaptiveFrozen | ControllerKind::Wls
                ) {
                    setups.push(limited);
                }
            } else {
                setups.push(setup);
            }
        }
        Ok(Esc::new(setups, options))
    }
}
