//! The simulation core: everything a run is, whatever runs it, without processes or transport.
//!
//! Read it in this order (each module uses only the ones above it):
//! - [`rng`]: the seeded generator of every draw (jitter, sensitivity noise).
//! - [`step`]: the step interface ([`step::StepRequest`], [`step::Secrets`],
//!   [`step::Stepper`]): a leaf that the loop, the recording and every stepper share.
//! - [`link`]: the simulated sensor and actuator buses (dead time and jitter).
//! - [`scenario`]: the scenario file, validated (errors name the file and the field): driver
//!   profiles, events, delays, the controller file, and the resolved run as bytes.
//! - [`build`]: a scenario's plant and controller.
//! - [`plant_side`]: the plant's side of one step, written once for the in-process run and the
//!   plant process.
//! - [`in_process`]: plant and controller in this process.
//! - [`tracker`]: the driver's reference (3.2), the reference path and the measures.
//! - [`record`]: `trace.csv`, `summary.json`, `timing.json`, `trace.bin`.
//! - [`run`]: the run loop, with its controls (stop, pause, pace) passed in.
//! - [`replay`]: a recording back into its outputs, or checked against a rerun.
//!
//! The process runtime (crate `runtime`) implements [`step::Stepper`] across processes and
//! calls [`plant_side::PlantSide`] in the plant process; nothing here knows it exists.
//!
//! # Examples
//! ```
//! use simulation::{run, scenario::Scenario};
//! let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
//!     .join("../scenarios/lane_change_3dof_20ms.toml");
//! let scenario = Scenario::from_file(&file).unwrap();
//! let out = tempfile::tempdir().unwrap();
//! let report = run::run(&scenario, out.path()).unwrap();
//! assert!(report.summary.completed);
//! assert_eq!(report.summary.steps_completed, scenario.steps);
//! ```
#![warn(missing_docs)]

pub mod build;
pub mod in_process;
pub mod link;
pub mod plant_side;
pub mod realtime;
pub mod record;
pub mod replay;
pub mod rng;
pub mod run;
pub mod scenario;
pub mod schedule;
pub mod step;
pub mod tracker;
