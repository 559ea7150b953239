//! How many cases of a study run at once, and the progress bar that shows them.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::num::NonZeroUsize;

/// How many cases run at once, and the progress bar that shows them.
#[derive(Debug, Clone)]
pub struct Jobs {
    /// Cases at once.
    pub count: NonZeroUsize,
    /// Cases done, running, elapsed time and an estimate; hidden unless asked for.
    pub progress: ProgressBar,
}

impl Jobs {
    /// One case at a time, no progress bar.
    pub fn one() -> Self {
        Self {
            count: NonZeroUsize::MIN,
            progress: ProgressBar::hidden(),
        }
    }

    /// `count` cases at once (`None`: one per core this process may use), with a progress bar
    /// on stderr when stderr is a terminal (quiet in logs and CI).
    pub fn new(count: Option<NonZeroUsize>) -> Self {
        let count = count.unwrap_or_else(default_jobs);
        let target = if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let progress = ProgressBar::with_draw_target(None, target);
        if let Ok(style) = ProgressStyle::with_template(
            // Under 80 columns for a 3-digit study: a longer line wraps and redraws badly.
            "{elapsed_precise} [{bar:24}] {pos}/{len} cases done, {msg}, ETA {eta}",
        ) {
            progress.set_style(style.progress_chars("=> "));
        }
        Self { count, progress }
    }
}

/// The default `--jobs`: [`std::thread::available_parallelism`] (the cores this process may
/// use), 1 if unknown.
pub fn default_jobs() -> NonZeroUsize {
    std::thread::available_parallelism().unwrap_or(NonZeroUsize::MIN)
}
