//! The tools built on the simulation core and the runtime: each a command of the binary, none
//! of them imported by the core or the runtime.
//!
//! - [`runner`]: in-process or three processes, for the batch tools.
//! - [`compare`], [`sensitivity`], [`results`]: every controller over scenarios; Appendix B's
//!   studies and the dead-time study; the README's whole Results section in one command.
//! - [`esc`]: FMVSS 126's sine-with-dwell test of any controller.
//! - [`plot`]: the thesis' figures as SVG.
//! - [`tire_curve`]: pure-slip magic-formula curves, as CSV.
//! - [`mod@bench`]: round-trip latencies of the transports and the lock-step.

pub mod bench;
pub mod compare;
pub mod esc;
pub mod plot;
pub mod results;
pub mod runner;
pub mod sensitivity;
pub mod tire_curve;
