//! The supervisor: the user's entry point to the thesis' vehicle models and controllers.
//!
//! The work is in the crates below it; this crate is the command line and the tools:
//! - `simulation` (no processes): the scenario, the plant-side step, the run loop, the
//!   recording and replay.
//! - `runtime` (iceoryx2): the wire contract and the three processes' sides of the lock-step,
//!   and the monitor's side channel.
//! - [`cli`]: one module per subcommand, and the process's controls (Ctrl-C, stdin).
//! - [`studies`]: the study framework (a study as data, its runner, the sweep) and the studies:
//!   compare, sensitivity, results, esc, realtime.
//! - [`tools`]: the ESC test, plot, tire curves, the live monitor, MCAP export.
//! - [`mod@bench`]: round-trip latencies of the transports and the lock-step.
//!
//! docs/architecture.md draws the crates and says where each thesis section lives.
//!
//! # Examples
//! ```
//! use supervisor::tools::tire_curve::{CurveKind, TireCurve};
//! let curve = TireCurve::new(CurveKind::Longitudinal, 3800.0, 0.0, 0.2, 0.01).unwrap();
//! let p = plant::VehicleParams::thesis();
//! let points: Vec<(f64, f64)> = curve.points(&p).collect();
//! assert_eq!(points.len(), 21);
//! let peak = points.iter().map(|p| p.1).fold(0.0, f64::max);
//! assert!((peak - 4285.6).abs() < 1.0);
//! ```
#![warn(missing_docs)]

pub mod bench;
pub mod cli;
pub mod studies;
pub mod tools;
