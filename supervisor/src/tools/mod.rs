//! The tools built on the simulation core and the runtime, none of them imported by the core or
//! the runtime (the studies that run them are [`crate::studies`]).
//!
//! - [`controller_choice`]: a controller as the studies name it (`adaptive_delay_aware` too).
//! - [`esc`]: FMVSS 126's sine-with-dwell test of any controller.
//! - [`plot`]: the thesis' figures as SVG.
//! - [`tire_curve`]: pure-slip magic-formula curves, as CSV.
//! - [`tui`]: the live terminal monitor (`supervisor monitor --tui`).
//! - [`export`]: a run's recording as MCAP (`supervisor export --mcap`).
//! - [`destination`]: where a tool may write a file the user named.

pub mod controller_choice;
pub mod destination;
pub mod esc;
pub mod export;
pub mod plot;
pub mod tire_curve;
pub mod tui;
