//! The supervisor: the user's entry point to the thesis' vehicle models.
//!
//! It reads a scenario file, builds a [`plant::Plant`], drives it with the driver's steering and
//! pedal profiles, and records what happened; it also prints tire curves. Controllers and the
//! multi-process runtime come later: the run loop is open-loop today, and the scenario format
//! leaves room for a `controller` key.
//!
//! - [`scenario`]: the scenario file, parsed and validated (errors name the file and the field).
//! - [`profile`]: the driver's steering and pedal profiles as functions of time.
//! - [`run`]: the open-loop run loop.
//! - [`record`]: `trace.csv`, `summary.json` and `timing.json` writers.
//! - [`summary`]: the scalar results of a run that a vehicle engineer looks at first.
//! - [`tire_curve`]: pure-slip magic-formula curves, as CSV.
//! - [`cli`]: the command line.
//!
//! # Examples
//! ```
//! use supervisor::tire_curve::{CurveKind, TireCurve};
//! let curve = TireCurve::new(CurveKind::Longitudinal, 3800.0, 0.0, 0.2, 0.01).unwrap();
//! let p = plant::VehicleParams::thesis();
//! let points: Vec<(f64, f64)> = curve.points(&p).collect();
//! assert_eq!(points.len(), 21);
//! let peak = points.iter().map(|p| p.1).fold(0.0, f64::max);
//! assert!((peak - 4285.6).abs() < 1.0);
//! ```
#![warn(missing_docs)]

pub mod bench;
pub mod binary;
pub mod cli;
pub mod closed_loop;
pub mod compare;
pub mod delay;
pub mod latency;
pub mod plot;
pub mod profile;
pub mod record;
pub mod replay;
pub mod run;
pub mod runtime;
pub mod scenario;
pub mod sensitivity;
pub mod summary;
pub mod tire_curve;
