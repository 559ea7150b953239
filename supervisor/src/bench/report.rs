//! What the benchmark measured: its rows, the two ratios against their targets, the report, and
//! the report as Markdown.

use runtime::channel::WaitStrategy;
use runtime::supervisor::{DEFAULT_WAIT, Layout};
use serde::Serialize;
use simulation::record::latency::Latency;

/// The lowest steps per second of the default three-process run, as a fraction of the
/// in-process run's (the target).
pub const STEPS_TARGET: f64 = 0.7;
/// The highest hand-off p50 of the default three-process run, as a multiple of the raw
/// ping-pong p50 of the same layout and wait strategy (the target).
pub const HANDOFF_TARGET: f64 = 1.5;

/// One row of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Entry {
    /// `iceoryx2`, `unix-socket`, `lock-step` or `in-process`.
    pub transport: String,
    /// Where the processes ran: `free`, `pair` (see the module doc), or `pinned` (every
    /// process on core 0).
    pub layout: String,
    /// The wait strategy (`blocking read` for the socket, `none` in-process).
    pub wait: String,
    /// A monitor process was attached for the whole run.
    pub monitored: bool,
    /// Which monitor: `csv` (`monitor --csv`) or `tui` (`monitor --tui`); `None` without one.
    pub monitor: Option<String>,
    /// What one sample of `latency` is: `round trip` or `step`.
    pub unit: String,
    /// Processes taking part.
    pub processes: u32,
    /// Cores available to them.
    pub cores: usize,
    /// The latency of one round trip or step.
    pub latency: Latency,
    /// Across processes, the lock-step's hand-off to the controller at each control step as the
    /// plant process timed it (measurement out to command back); `None` for the other rows.
    pub handoff: Option<Latency>,
    /// Round trips or steps per wall-clock second.
    pub per_second: f64,
    /// Wall-clock time of the recorded part \[s\].
    pub wall_s: f64,
}

/// The two figures of merit of the default three-process run (module doc).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Ratios {
    /// The default layout of a three-process run.
    pub layout: String,
    /// The default wait strategy of a three-process run.
    pub wait: String,
    /// The default run's steps per second over the in-process run's (`None`: one of the two
    /// did not run).
    pub steps_per_second: Option<f64>,
    /// [`STEPS_TARGET`].
    pub steps_per_second_target: f64,
    /// The default run's hand-off p50 over the p50 of the iceoryx2 ping-pong in the same layout
    /// with the same wait strategy (`None`: one of the two did not run).
    pub handoff_p50: Option<f64>,
    /// [`HANDOFF_TARGET`].
    pub handoff_p50_target: f64,
}

/// Everything `supervisor bench` measured (what `--out` and `--json` write).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// Cores available to this process.
    pub cores: usize,
    /// The core of the `pair` rows (the last allowed), `None` with fewer than 2 cores allowed
    /// (no `pair` rows then).
    pub pair_core: Option<usize>,
    /// Recorded round trips per transport row.
    pub round_trips: u64,
    /// Unrecorded round trips before them.
    pub warmup: u64,
    /// Bytes of a ping, a lock-step measurement sample.
    pub ping_bytes: usize,
    /// Bytes of a pong, a lock-step command sample.
    pub pong_bytes: usize,
    /// The lock-step's scenario file, if it ran.
    pub scenario: Option<String>,
    /// The lock-step's steps, if it ran.
    pub scenario_steps: Option<u64>,
    /// The rows, in the order measured.
    pub entries: Vec<Entry>,
    /// The default run against the in-process run and the raw ping-pong.
    pub ratios: Ratios,
}

impl BenchReport {
    /// The three-process lock-step row of `layout` and `wait`, without a monitor.
    pub fn lockstep(&self, layout: Layout, wait: WaitStrategy) -> Option<&Entry> {
        self.entries.iter().find(|e| {
            e.transport == "lock-step"
                && !e.monitored
                && e.layout == layout.name()
                && e.wait == wait.name()
        })
    }

    /// The iceoryx2 ping-pong row of `layout` (its name) and `wait`.
    pub fn ping_pong(&self, layout: &str, wait: &str) -> Option<&Entry> {
        self.entries
            .iter()
            .find(|e| e.transport == "iceoryx2" && e.layout == layout && e.wait == wait)
    }

    /// The in-process row.
    pub fn in_process(&self) -> Option<&Entry> {
        self.entries.iter().find(|e| e.transport == "in-process")
    }

    pub(super) fn ratios(&self) -> Ratios {
        let (layout, wait) = (Layout::default(), DEFAULT_WAIT);
        let default = self.lockstep(layout, wait);
        let steps_per_second = match (default, self.in_process()) {
            (Some(d), Some(i)) if i.per_second > 0.0 => Some(d.per_second / i.per_second),
            _ => None,
        };
        let raw = self.ping_pong(layout.name(), &wait.name());
        let handoff_p50 = match (default.and_then(|d| d.handoff), raw) {
            (Some(h), Some(r)) if r.latency.p50_us > 0.0 => Some(h.p50_us / r.latency.p50_us),
            _ => None,
        };
        Ratios {
            layout: layout.name().into(),
            wait: wait.name(),
            steps_per_second,
            steps_per_second_target: STEPS_TARGET,
            handoff_p50,
            handoff_p50_target: HANDOFF_TARGET,
        }
    }
}

/// A latency in µs, with the digits that mean something.
fn us(v: f64) -> String {
    if v < 10.0 {
        format!("{v:.2}")
    } else if v < 1000.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.0}")
    }
}

/// p50 | p90 | p99 | p99.9 | p99.99 | max, in µs.
fn percentiles(l: &Latency) -> String {
    [
        l.p50_us, l.p90_us, l.p99_us, l.p999_us, l.p9999_us, l.max_us,
    ]
    .map(us)
    .join(" | ")
}

/// A row's wait strategy, with the monitor if one was attached.
fn wait_label(e: &Entry) -> String {
    match &e.monitor {
        Some(kind) => format!("{}, {kind} monitor", e.wait),
        None if e.monitored => format!("{}, monitored", e.wait),
        None => e.wait.clone(),
    }
}

/// The report as Markdown, latencies in µs: a table of every row's round trip or step, a table
/// of the three-process rows' controller hand-offs, each against the ping-pong of the same
/// layout and wait strategy, and the [`Ratios`] against their targets.
pub fn markdown(r: &BenchReport) -> String {
    let mut s = String::new();
    s.push_str(
        "| transport | layout | wait | processes / cores | p50 | p90 | p99 | p99.9 | p99.99 | max \
         | per s |\n",
    );
    s.push_str("|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for e in &r.entries {
        s.push_str(&format!(
            "| {} | {} | {} | {} / {} | {} | {:.0} |\n",
            e.transport,
            e.layout,
            wait_label(e),
            e.processes,
            e.cores,
            percentiles(&e.latency),
            e.per_second,
        ));
    }
    let handoffs: Vec<(&Entry, Latency)> = r
        .entries
        .iter()
        .filter_map(|e| e.handoff.map(|h| (e, h)))
        .collect();
    if !handoffs.is_empty() {
        s.push_str(
            "\nController hand-off of the lock-step rows (measurement out, command back, timed \
             by the plant process), µs; against the p50 of the iceoryx2 ping-pong of the same \
             layout and wait:\n\n",
        );
        s.push_str(
            "| layout | wait | hand-offs | p50 | p90 | p99 | p99.9 | p99.99 | max | p50 / \
             ping-pong p50 |\n",
        );
        s.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
        for (e, h) in handoffs {
            let ratio = r
                .ping_pong(&e.layout, &e.wait)
                .filter(|p| p.latency.p50_us > 0.0)
                .map_or_else(
                    || "-".to_string(),
                    |p| format!("{:.2}x", h.p50_us / p.latency.p50_us),
                );
            s.push_str(&format!(
                "| {} | {} | {} | {} | {ratio} |\n",
                e.layout,
                wait_label(e),
                h.samples,
                percentiles(&h),
            ));
        }
    }
    if r.scenario.is_some() {
        let q = &r.ratios;
        let verdict = |met: bool| if met { "met" } else { "missed" };
        let steps = q.steps_per_second.map_or_else(
            || "steps/s against in-process not measured".to_string(),
            |v| {
                format!(
                    "{:.0} % of the in-process steps/s (target at least {:.0} %: {})",
                    100.0 * v,
                    100.0 * q.steps_per_second_target,
                    verdict(v >= q.steps_per_second_target)
                )
            },
        );
        let handoff = q.handoff_p50.map_or_else(
            || {
                "hand-off p50 against the ping-pong not measured (needs the transport rows)"
                    .to_string()
            },
            |v| {
                format!(
                    "hand-off p50 {v:.2}x the raw {} {} ping-pong p50 (target at most {:.1}x: {})",
                    q.layout,
                    q.wait,
                    q.handoff_p50_target,
                    verdict(v <= q.handoff_p50_target)
                )
            },
        );
        s.push_str(&format!(
            "\nDefault three-process run ({}, {}): {steps}; {handoff}.\n",
            q.layout, q.wait
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::samples::{PING_BYTES, PONG_BYTES};

    fn latency(p50_us: f64) -> Latency {
        Latency {
            samples: 10,
            mean_us: p50_us,
            p50_us,
            p90_us: p50_us,
            p99_us: p50_us,
            p999_us: p50_us,
            p9999_us: p50_us,
            max_us: p50_us,
        }
    }

    fn entry(transport: &str, layout: &str, wait: &str, p50_us: f64, per_second: f64) -> Entry {
        Entry {
            transport: transport.into(),
            layout: layout.into(),
            wait: wait.into(),
            monitored: false,
            monitor: None,
            unit: "step".into(),
            processes: 3,
            cores: 2,
            // `p50_us` is a lock-step row's hand-off, another row's round trip.
            latency: latency(if transport == "lock-step" {
                1.0
            } else {
                p50_us
            }),
            handoff: (transport == "lock-step").then(|| latency(p50_us)),
            per_second,
            wall_s: 1.0,
        }
    }

    fn report(entries: Vec<Entry>) -> BenchReport {
        let mut r = BenchReport {
            cores: 2,
            pair_core: Some(1),
            round_trips: 10,
            warmup: 0,
            ping_bytes: PING_BYTES,
            pong_bytes: PONG_BYTES,
            scenario: Some("s.toml".into()),
            scenario_steps: Some(10),
            entries,
            ratios: Ratios::default(),
        };
        r.ratios = r.ratios();
        r
    }

    #[test]
    fn the_ratios_compare_the_default_with_in_process_and_the_ping_pong() {
        let ytb = DEFAULT_WAIT.name();
        let r = report(vec![
            entry("iceoryx2", "pair", &ytb, 2.0, 1.0),
            entry("iceoryx2", "free", &ytb, 1.0, 1.0),
            entry("in-process", "free", "none", 0.0, 1000.0),
            entry("lock-step", "free", &ytb, 9.0, 500.0),
            entry("lock-step", "pair", &ytb, 3.0, 800.0),
        ]);
        assert_eq!(r.ratios.steps_per_second, Some(0.8));
        assert_eq!(r.ratios.handoff_p50, Some(1.5));
        let md = markdown(&r);
        assert!(
            md.contains("| lock-step | pair | yield-then-block:200 | 3 / 2 |"),
            "{md}"
        );
        // Each hand-off against the ping-pong of its own layout and wait.
        assert!(
            md.contains("| pair | yield-then-block:200 | 10 | 3.00 |"),
            "{md}"
        );
        assert!(md.contains("| 1.50x |") && md.contains("| 9.00x |"), "{md}");
        assert!(md.contains("80 % of the in-process steps/s"), "{md}");
        assert!(
            md.contains("1.50x the raw pair yield-then-block:200"),
            "{md}"
        );
        let r = report(vec![entry("in-process", "free", "none", 0.0, 1000.0)]);
        assert_eq!(
            (r.ratios.steps_per_second, r.ratios.handoff_p50),
            (None, None)
        );
        assert!(markdown(&r).contains("not measured"));
    }
}
