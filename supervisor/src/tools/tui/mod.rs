//! `supervisor monitor --tui`: a live terminal monitor of a running run (ratatui), read-only and
//! lossy as the CSV monitor is.
//!
//! - [`view`]: the state: the run, the plotted series, the newest row, the panel, the pause;
//!   [`view::MonitorView::ingest`] is the one update of the live path and of the tests.
//! - [`draw`]: one frame as a pure function of the view (so ratatui's `TestBackend` renders
//!   exactly what a terminal shows).
//! - [`keys`]: pause the view, switch panels, quit (never touching the run).
//! - [`live`]: the loop: drain the samples, redraw at most every frame period, take keys.
//! - [`terminal`]: the real terminal, restored on every way out (a panic too).

pub mod draw;
pub mod keys;
pub mod live;
pub mod terminal;
pub mod view;
