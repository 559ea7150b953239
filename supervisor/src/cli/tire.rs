//! `supervisor tire`: a pure-slip magic-formula curve as CSV.

use super::error::CliError;
use crate::tools::tire_curve::{CurveKind, TireCurve};
use clap::Args;
use plant::VehicleParams;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `supervisor tire`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct TireArgs {
    /// Longitudinal: force against the slip ratio (a ratio, not percent); lateral: force
    /// against the slip angle in radians.
    #[arg(long, value_enum)]
    pub kind: CurveKind,
    /// Tire load in N, > 0.
    #[arg(long)]
    pub fz: f64,
    /// First slip point [default: -0.5].
    #[arg(long)]
    pub from: Option<f64>,
    /// Last slip point [default: 0.5].
    #[arg(long)]
    pub to: Option<f64>,
    /// Slip step [default: 0.01 longitudinal, 0.005 rad lateral].
    #[arg(long)]
    pub step: Option<f64>,
    /// Vehicle parameter file whose tires to use [default: the bundled thesis vehicle].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
}

/// Prints the curve.
pub fn tire(args: TireArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    let (from, to, step) = args.kind.default_range();
    let curve = TireCurve::new(
        args.kind,
        args.fz,
        args.from.unwrap_or(from),
        args.to.unwrap_or(to),
        args.step.unwrap_or(step),
    )?;
    let params = match &args.vehicle {
        Some(path) => VehicleParams::from_file(path)?,
        None => VehicleParams::thesis(),
    };
    match curve.write_csv(&params, stdout) {
        // A reader that stops early (`| head`) is not an error.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::Stdout(e)),
        Ok(()) => Ok(()),
    }
}
