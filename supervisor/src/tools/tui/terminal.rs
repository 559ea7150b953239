//! The terminal the monitor draws on: the user's (raw mode, the alternate screen, its keys),
//! restored on every way out, or a headless one of a fixed size that writes its frames to
//! standard output without keys (what `supervisor bench` measures).
//!
//! Restoring: [`Interactive`]'s drop restores the terminal on every return, an error's
//! included, and ratatui's panic hook (installed by [`ratatui::try_init`]) restores it before a
//! panic's message is printed.

use super::keys::{self, Action};
use ratatui::backend::CrosstermBackend;
use ratatui::crossterm::event::{self, Event};
use ratatui::layout::Rect;
use ratatui::{DefaultTerminal, Terminal, TerminalOptions, Viewport};
use std::io::{IsTerminal, Stdout};
use std::time::Duration;

/// Why the terminal could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum TerminalError {
    /// Standard output is not a terminal.
    #[error(
        "--tui needs a terminal on standard output (use `supervisor monitor --csv` to pipe a run's rows)"
    )]
    NotATerminal,
    /// Raw mode or the alternate screen could not be entered.
    #[error("the terminal could not be set up: {0}")]
    Setup(#[source] std::io::Error),
}

/// The user's terminal in raw mode on the alternate screen, restored when dropped.
pub struct Interactive {
    /// The terminal to draw on.
    pub terminal: DefaultTerminal,
}

impl Interactive {
    /// Enters raw mode and the alternate screen (and installs the panic hook that leaves them).
    pub fn enter() -> Result<Self, TerminalError> {
        if !std::io::stdout().is_terminal() {
            return Err(TerminalError::NotATerminal);
        }
        match ratatui::try_init() {
            Ok(terminal) => Ok(Self { terminal }),
            Err(e) => {
                // Raw mode may be on even though the alternate screen failed.
                ratatui::restore();
                Err(TerminalError::Setup(e))
            }
        }
    }
}

impl Drop for Interactive {
    fn drop(&mut self) {
        ratatui::restore();
    }
}

/// The next key's action, waiting up to `timeout` (a resize asks for a redraw).
pub fn read_key(timeout: Duration) -> std::io::Result<Option<Action>> {
    if !event::poll(timeout)? {
        return Ok(None);
    }
    Ok(match event::read()? {
        Event::Key(k) => keys::action(k),
        Event::Resize(..) => Some(Action::Redraw),
        _ => None,
    })
}

/// A terminal of `width` × `height` cells that writes its frames to standard output, without
/// raw mode or keys.
pub fn headless(width: u16, height: u16) -> std::io::Result<Terminal<CrosstermBackend<Stdout>>> {
    Terminal::with_options(
        CrosstermBackend::new(std::io::stdout()),
        TerminalOptions {
            viewport: Viewport::Fixed(Rect::new(0, 0, width, height)),
        },
    )
}
