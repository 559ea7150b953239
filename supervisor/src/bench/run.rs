//! Every row of a benchmark, in order.

use super::error::BenchError;
use super::lockstep::{MonitorKind, lockstep};
use super::options::{BenchOptions, cores, lockstep_runs, pair_core, transport_waits};
use super::report::{BenchReport, Ratios};
use super::samples::{PING_BYTES, PONG_BYTES};
use super::transport::{iceoryx2_round_trips, socket_round_trips};
use runtime::affinity;
use runtime::channel::WaitStrategy;
use runtime::supervisor::{DEFAULT_WAIT, Layout};

/// Runs every benchmark of `o`, telling `progress` what starts and what is skipped.
pub fn run(o: &BenchOptions, progress: &mut dyn FnMut(&str)) -> Result<BenchReport, BenchError> {
    if o.transports && o.round_trips == 0 {
        return Err(BenchError::Invalid(
            "--round-trips must be at least 1".into(),
        ));
    }
    if o.round_trips.checked_add(o.warmup).is_none() {
        return Err(BenchError::Invalid(
            "--round-trips plus --warmup is too large".into(),
        ));
    }
    let pair = pair_core();
    let mut entries = Vec::new();
    if o.transports {
        for layout in [Layout::Free, Layout::Pair] {
            let core = match (layout, pair) {
                (Layout::Free, _) => None,
                (Layout::Pair, Some(core)) => Some(core),
                (Layout::Pair, None) => {
                    progress("iceoryx2 pub-sub, pair: skipped, fewer than 2 cores allowed");
                    continue;
                }
            };
            for wait in transport_waits(o.with_spin) {
                if core.is_some() && wait == WaitStrategy::Spin {
                    progress(
                        "iceoryx2 pub-sub, pair, spin: skipped, two spinners on one core take \
                         turns only when the scheduler preempts one, a tick each way",
                    );
                    continue;
                }
                progress(&format!(
                    "iceoryx2 pub-sub, {}{}, {}: {} round trips",
                    layout.name(),
                    core.map_or_else(String::new, |c| format!(" (core {c})")),
                    wait.name(),
                    o.round_trips
                ));
                entries.push(iceoryx2_round_trips(o, wait, core)?);
            }
        }
        progress(&format!(
            "UNIX stream socket, free, blocking read: {} round trips",
            o.round_trips
        ));
        entries.push(socket_round_trips(o)?);
    }
    if let Some(scenario) = &o.scenario {
        let what = |row: &str| {
            format!(
                "lock-step {} ({} steps), {row}",
                scenario.name, scenario.steps
            )
        };
        progress(&what("in-process"));
        entries.push(lockstep(o, scenario, None, None)?);
        for (layout, wait) in lockstep_runs(o.with_spin) {
            let row = format!("{}, {}", layout.name(), wait.name());
            if layout == Layout::Pair && pair.is_none() {
                progress(&what(&format!(
                    "{row}: skipped, fewer than 2 cores allowed"
                )));
                continue;
            }
            progress(&what(&row));
            entries.push(lockstep(o, scenario, Some((layout, wait)), None)?);
        }
        // All three processes on one core, blocking: every hand-off stays on the core.
        progress(&what("block, all three pinned to core 0"));
        match affinity::pin_to(0) {
            Ok(pin) => {
                let entry = lockstep(o, scenario, Some((Layout::Free, WaitStrategy::Block)), None);
                drop(pin);
                let mut entry = entry?;
                entry.layout = "pinned".into();
                entry.cores = 1;
                entries.push(entry);
            }
            Err(e) => progress(&format!("skipped: {e}")),
        }
        // The default run with a monitor attached for the whole run: what it costs the loop.
        let layout = match Layout::default() {
            Layout::Pair if pair.is_none() => Layout::Free,
            l => l,
        };
        for kind in [MonitorKind::Csv, MonitorKind::Tui] {
            progress(&what(&format!(
                "{}, {}, with a {} monitor attached",
                layout.name(),
                DEFAULT_WAIT.name(),
                kind.name()
            )));
            entries.push(lockstep(
                o,
                scenario,
                Some((layout, DEFAULT_WAIT)),
                Some(kind),
            )?);
        }
    }
    let mut report = BenchReport {
        cores: cores(),
        pair_core: pair,
        round_trips: o.round_trips,
        warmup: o.warmup,
        ping_bytes: PING_BYTES,
        pong_bytes: PONG_BYTES,
        scenario: o.scenario.as_ref().map(|s| s.file.display().to_string()),
        scenario_steps: o.scenario.as_ref().map(|s| s.steps),
        entries,
        ratios: Ratios::default(),
    };
    report.ratios = report.ratios();
    Ok(report)
}
