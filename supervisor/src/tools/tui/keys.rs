//! The keys: what each does to the view. None of them reaches the run: the monitor is
//! read-only, and quitting it only detaches.

use super::view::{MonitorView, Panel};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

/// What a key asks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Pause the view, or resume it.
    TogglePause,
    /// Show the next panel.
    NextPanel,
    /// Show the previous panel.
    PreviousPanel,
    /// Show this panel.
    Show(Panel),
    /// Leave the monitor (the run goes on).
    Quit,
    /// Draw again (the terminal was resized).
    Redraw,
}

/// The action of a key press (`None`: a key that does nothing, or a release).
pub fn action(key: KeyEvent) -> Option<Action> {
    if key.kind == KeyEventKind::Release {
        return None;
    }
    let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
    match key.code {
        // Raw mode turns Ctrl-C into a key, not a signal.
        KeyCode::Char('c') if ctrl => Some(Action::Quit),
        KeyCode::Char('q') | KeyCode::Esc => Some(Action::Quit),
        KeyCode::Char('p') | KeyCode::Char(' ') => Some(Action::TogglePause),
        KeyCode::Tab | KeyCode::Right => Some(Action::NextPanel),
        KeyCode::BackTab | KeyCode::Left => Some(Action::PreviousPanel),
        KeyCode::Char(c @ '1'..='9') => {
            let i = c as usize - '1' as usize;
            Panel::ALL.get(i).map(|&p| Action::Show(p))
        }
        _ => None,
    }
}

/// Applies `action` to the view; `true` when it asks to quit.
pub fn apply(view: &mut MonitorView, action: Action) -> bool {
    match action {
        Action::TogglePause => view.toggle_pause(),
        Action::NextPanel => view.panel = view.panel.next(),
        Action::PreviousPanel => view.panel = view.panel.previous(),
        Action::Show(p) => view.panel = p,
        Action::Quit => return true,
        Action::Redraw => {}
    }
    false
}
