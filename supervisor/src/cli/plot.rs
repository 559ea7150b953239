//! `supervisor plot`: the thesis' figures of one or more runs, overlaid.

use super::error::CliError;
use clap::Args;
use simulation::scenario::Scenario;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `supervisor plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Run output directories (each holding trace.csv); the first one's reference is drawn.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Directory for the figures (created if needed).
    #[arg(long)]
    pub out: PathBuf,
    /// The scenario file the runs ran: its obstacle is drawn on the path.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Figure title [default: the scenario name in the first run's summary.json].
    #[arg(long)]
    pub title: Option<String>,
}

/// What a run directory's `summary.json` says of it: (scenario, controller), if readable.
fn run_names(dir: &Path) -> Option<(String, String)> {
    let text = std::fs::read_to_string(dir.join(simulation::record::SUMMARY_FILE)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    Some((
        v.get("scenario")?.as_str()?.to_string(),
        v.get("controller")?.as_str()?.to_string(),
    ))
}

/// `supervisor plot`: the figures of runs, each labelled with its controller.
pub fn plot(args: PlotArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let obstacle = match &args.scenario {
        Some(path) => Scenario::from_file(path)?.closed_loop.obstacle,
        None => None,
    };
    let names: Vec<Option<(String, String)>> = args.runs.iter().map(|d| run_names(d)).collect();
    let runs: Vec<crate::tools::plot::Run> = args
        .runs
        .iter()
        .zip(&names)
        .map(|(dir, n)| crate::tools::plot::Run {
            label: n
                .as_ref()
                .map_or_else(|| dir.display().to_string(), |n| n.1.clone()),
            dir: dir.clone(),
        })
        .collect();
    let title = args
        .title
        .or_else(|| names.first().cloned().flatten().map(|n| n.0))
        .unwrap_or_default();
    let written =
        crate::tools::plot::plot_runs(&runs, &args.out, &title, obstacle.map(|o| o.bounds()))?;
    for f in written {
        let _ = writeln!(stdout, "{}", f.display());
    }
    Ok(())
}
