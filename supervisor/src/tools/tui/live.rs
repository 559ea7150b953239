//! The live loop: drain the run's monitor samples into the view, redraw at most every frame
//! period, take keys, until the user quits (or, headless, the run ends).
//!
//! Lossy by construction: the samples wait in the monitor's own queue on the lossy service
//! ([`runtime::monitor`]); while a frame is written to a slow terminal the queue may overflow and
//! lose its oldest rows, which the view counts ([`super::view::MonitorView::lost`]); the run
//! never waits for the monitor.

use super::draw::draw;
use super::keys::{Action, apply};
use super::view::{MonitorView, RunEnd};
use ratatui::Terminal;
use ratatui::backend::Backend;
use runtime::monitor::{MONITOR_QUEUE, Monitor, MonitorError};
use std::time::{Duration, Instant};

/// How often the queue is drained: at 12 800 rows/s (the fastest recording) 10 ms fills 128 of
/// the queue's [`MONITOR_QUEUE`] places.
pub const DRAIN_PERIOD: Duration = Duration::from_millis(10);

/// Why the live monitor stopped.
#[derive(Debug, thiserror::Error)]
pub enum WatchError {
    /// Drawing to the terminal failed.
    #[error("the terminal could not be drawn to: {0}")]
    Terminal(String),
    /// Reading keys failed.
    #[error("the terminal's keys could not be read: {0}")]
    Keys(#[source] std::io::Error),
    /// The monitor channel failed (not the run's end: that is shown).
    #[error(transparent)]
    Monitor(#[from] MonitorError),
}

/// How the loop ends and where its keys come from.
pub struct WatchOptions<'a> {
    /// Least time between two frames.
    pub frame_period: Duration,
    /// Leave as soon as the run ended and its last frame is drawn (headless use); otherwise the
    /// end is shown until the user quits.
    pub leave_at_end: bool,
    /// Waits up to the given time for a key and returns its action (`None`: no key, or one
    /// that does nothing).
    pub keys: &'a mut dyn FnMut(Duration) -> std::io::Result<Option<Action>>,
    /// Set: leave now (SIGTERM, Ctrl-C outside raw mode).
    pub stop: &'a dyn Fn() -> bool,
}

/// Watches the run `monitor` is attached to, drawing `view` on `terminal`, until the user quits,
/// the process is asked to stop, or (with `leave_at_end`) the run ends.
pub fn watch<B: Backend>(
    terminal: &mut Terminal<B>,
    monitor: &mut Monitor,
    view: &mut MonitorView,
    o: WatchOptions<'_>,
) -> Result<(), WatchError>
where
    B::Error: std::fmt::Display,
{
    let mut samples = Vec::with_capacity(MONITOR_QUEUE);
    let mut last_frame: Option<Instant> = None;
    let mut dirty = true;
    loop {
        if view.end == RunEnd::Running {
            match monitor.drain(&mut samples) {
                Ok(()) => {
                    dirty |= !samples.is_empty();
                    for s in &samples {
                        view.ingest(s);
                    }
                }
                Err(e @ MonitorError::SupervisorGone { .. }) => {
                    view.gone(e.to_string());
                    dirty = true;
                }
                Err(e) => return Err(e.into()),
            }
        }
        let due = last_frame.is_none_or(|t| t.elapsed() >= o.frame_period);
        let ended = view.end != RunEnd::Running;
        if dirty && (due || ended) {
            terminal
                .draw(|f| draw(f, view))
                .map_err(|e| WatchError::Terminal(e.to_string()))?;
            last_frame = Some(Instant::now());
            dirty = false;
        }
        if ended && o.leave_at_end && !dirty {
            return Ok(());
        }
        if (o.stop)() {
            return Ok(());
        }
        if let Some(action) = (o.keys)(DRAIN_PERIOD).map_err(WatchError::Keys)? {
            if apply(view, action) {
                return Ok(());
            }
            dirty = true;
        }
    }
}
