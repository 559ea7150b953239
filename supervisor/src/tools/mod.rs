//! The tools built on the simulation core and the runtime: each a command of the binary, none
//! of them imported by the core or the runtime.
//!
//! - [`study`]: a study as data (its cases, their outcomes, the merge into its tables); how to
//!   add a study.
//! - [`runner`]: in-process or three processes, one case or `--jobs` at once, for the studies.
//! - [`compare`], [`sensitivity`], [`results`]: every controller over scenarios; Appendix B's
//!   studies and the dead-time study; the README's whole Results section in one command.
//! - [`sweep`]: a study case by case, for a cluster's job arrays.
//! - [`controller_choice`]: a controller as the studies name it (`adaptive_delay_aware` too).
//! - [`esc`]: FMVSS 126's sine-with-dwell test of any controller.
//! - [`plot`]: the thesis' figures as SVG.
//! - [`tire_curve`]: pure-slip magic-formula curves, as CSV.
//! - [`tui`]: the live terminal monitor (`supervisor monitor --tui`).
//! - [`export`]: a run's recording as MCAP (`supervisor export --mcap`).
//! - [`destination`]: where a tool may write a file the user named.

pub mod compare;
pub mod controller_choice;
pub mod destination;
pub mod esc;
pub mod export;
pub mod plot;
pub mod realtime_study;
pub mod results;
pub mod runner;
pub mod sensitivity;
pub mod study;
pub mod sweep;
pub mod tire_curve;
pub mod tui;
