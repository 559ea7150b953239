//! The supervisor: the user's entry point to the thesis' vehicle models and controllers.
//!
//! It reads a scenario file, builds the plant and the controller, runs them in lock-step (in
//! this process, or as three processes over iceoryx2), and records what happened; it also
//! compares controllers, runs sensitivity studies, draws figures, monitors running
//! simulations, benchmarks the transport and prints tire curves.
//!
//! - [`scenario`]: the scenario file, parsed and validated (errors name the file and the field).
//! - [`profile`]: the driver's steering and pedal profiles as functions of time.
//! - [`closed_loop`]: events (faults, grip), the obstacle, the reference path and its metrics.
//! - [`delay`]: simulated sensor and actuator dead time inside the lock-step.
//! - [`run`]: the run loop, whatever runs the steps ([`run::Stepper`]).
//! - [`runtime`]: the multi-process lock-step over iceoryx2, and the monitor's side channel.
//! - [`record`], [`binary`], [`replay`]: `trace.csv`, `summary.json`, `timing.json`,
//!   `trace.bin`, and turning a binary trace back into CSV or checking it against a rerun.
//! - [`summary`]: the scalar results of a run that a vehicle engineer looks at first.
//! - [`compare`], [`sensitivity`], [`results`]: every controller over scenarios; Appendix B's
//!   studies; the README's whole Results section in one command.
//! - [`plot`]: the thesis' figures as SVG.
//! - [`latency`], [`bench`]: latency histograms, and the transport benchmarks.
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
pub mod results;
pub mod rng;
pub mod run;
pub mod runtime;
pub mod scenario;
pub mod sensitivity;
pub mod summary;
pub mod tire_curve;
