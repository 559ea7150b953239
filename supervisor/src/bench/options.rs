//! What to measure: the options, the rows' layouts and wait strategies, the cores, the default
//! lock-step scenario.

use runtime::affinity;
use runtime::channel::WaitStrategy;
use runtime::supervisor::{DEFAULT_WAIT, Layout};
use simulation::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// The wait strategies of the iceoryx2 rows, in order, each once: `spin` (only `with_spin`),
/// `spin-then-block:20`, the default ([`DEFAULT_WAIT`], `yield-then-block:200`) and `block`.
pub fn transport_waits(with_spin: bool) -> Vec<WaitStrategy> {
    let mut waits = Vec::new();
    if with_spin {
        waits.push(WaitStrategy::Spin);
    }
    for w in [
        WaitStrategy::SpinThenBlock(Duration::from_micros(20)),
        DEFAULT_WAIT,
        WaitStrategy::YieldThenBlock(Duration::from_micros(200)),
        WaitStrategy::Block,
    ] {
        if !waits.contains(&w) {
            waits.push(w);
        }
    }
    waits
}

/// The layouts and wait strategies of the three-process lock-step rows, in order, each once:
/// the default ([`Layout::default`] with [`DEFAULT_WAIT`]) first, then the pair layout with
/// `block` and `spin-then-block:20`, then the free layout with `yield-then-block:200`,
/// `spin-then-block:20` and `block`, and with `with_spin` the free layout with `spin` (three
/// spinners on two cores: one always holds a core its peer needs).
pub fn lockstep_runs(with_spin: bool) -> Vec<(Layout, WaitStrategy)> {
    let stb = WaitStrategy::SpinThenBlock(Duration::from_micros(20));
    let ytb = WaitStrategy::YieldThenBlock(Duration::from_micros(200));
    let mut runs = vec![(Layout::default(), DEFAULT_WAIT)];
    let mut rest = vec![
        (Layout::Pair, ytb),
        (Layout::Pair, WaitStrategy::Block),
        (Layout::Pair, stb),
        (Layout::Free, ytb),
        (Layout::Free, stb),
        (Layout::Free, WaitStrategy::Block),
    ];
    if with_spin {
        rest.push((Layout::Free, WaitStrategy::Spin));
    }
    for r in rest {
        if !runs.contains(&r) {
            runs.push(r);
        }
    }
    runs
}

/// The default scenario of the lock-step rows, relative to the repository.
pub const DEFAULT_SCENARIO: &str = "scenarios/14dof_20ms_combined_fault.toml";

/// What to measure.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Recorded round trips per transport row.
    pub round_trips: u64,
    /// Unrecorded round trips before them.
    pub warmup: u64,
    /// Measure the transports.
    pub transports: bool,
    /// Run this scenario as the lock-step rows (`None`: no lock-step rows).
    pub scenario: Option<Scenario>,
    /// Also measure `spin`: the iceoryx2 rows, and the lock-step in the free layout.
    pub with_spin: bool,
    /// How long to wait for an answer from a live process.
    pub timeout: Duration,
    /// The program to re-run as the echo and the lock-step's children (this executable).
    pub program: PathBuf,
    /// Set: the benchmark stops (Ctrl-C).
    pub stop: Arc<AtomicBool>,
}

/// The cores this process may run on.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The core of the `pair` rows: the last this thread may run on, as [`Layout::Pair`] chooses;
/// `None` with fewer than 2 (a pair would be the free layout).
pub fn pair_core() -> Option<usize> {
    let allowed = affinity::allowed_cores();
    (allowed.len() >= 2)
        .then(|| allowed.last().copied())
        .flatten()
}

/// The default lock-step scenario: [`DEFAULT_SCENARIO`] under the current directory, else in the
/// source tree this executable was built from.
pub fn default_scenario() -> PathBuf {
    let here = PathBuf::from(DEFAULT_SCENARIO);
    if here.is_file() {
        return here;
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(DEFAULT_SCENARIO);
    if built.is_file() { built } else { here }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_comes_first_and_each_row_once() {
        let runs = lockstep_runs(false);
        assert_eq!(runs[0], (Layout::default(), DEFAULT_WAIT));
        assert_eq!(runs.len(), 6);
        assert!(lockstep_runs(true).contains(&(Layout::Free, WaitStrategy::Spin)));
        let waits = transport_waits(false);
        assert_eq!(waits.len(), 3);
        assert!(waits.contains(&DEFAULT_WAIT) && !waits.contains(&WaitStrategy::Spin));
        assert_eq!(transport_waits(true)[0], WaitStrategy::Spin);
    }
}
