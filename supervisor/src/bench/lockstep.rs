//! The lock-step rows: a scenario in-process or as three processes, with a monitor attached or
//! not.

use super::error::{BenchError, temp_dir};
use super::options::{BenchOptions, cores};
use super::report::Entry;
use runtime::channel::WaitStrategy;
use runtime::child::ChildProcess;
use runtime::supervisor::{Layout, MultiOptions, run_multi};
use simulation::run::{self, Controls, Outputs, RunError};
use simulation::scenario::Scenario;
use std::time::Duration;

/// A monitor process a lock-step row attaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum MonitorKind {
    /// `monitor --csv`: every row printed.
    Csv,
    /// `monitor --tui`, headless: the live plots drawn every frame period.
    Tui,
}

impl MonitorKind {
    pub(super) fn name(self) -> &'static str {
        match self {
            MonitorKind::Csv => "csv",
            MonitorKind::Tui => "tui",
        }
    }

    /// The monitor's arguments after `--out <dir>`.
    fn args(self) -> &'static [&'static str] {
        match self {
            MonitorKind::Csv => &["--csv"],
            MonitorKind::Tui => &["--tui", "--headless", "120x40"],
        }
    }
}

/// One lock-step run: three processes in `multi`'s layout with its wait strategy, or in-process
/// with `None`; with its monitor service published as every `supervisor run` does, and with
/// `monitor` that monitor process attached to it for the whole run.
pub(super) fn lockstep(
    o: &BenchOptions,
    scenario: &Scenario,
    multi: Option<(Layout, WaitStrategy)>,
    monitor: Option<MonitorKind>,
) -> Result<Entry, BenchError> {
    let monitored = monitor.is_some();
    let dir = temp_dir()?;
    let mut publisher = runtime::monitor::MonitorPublisher::open(scenario, dir.path()).ok();
    let observer: &mut dyn run::Observer = match &mut publisher {
        Some(p) => p,
        None => &mut (),
    };
    let kind = monitor;
    let monitor = match kind {
        Some(kind) => {
            let mut args = vec!["monitor".to_string(), "--out".into()];
            args.push(dir.path().display().to_string());
            args.extend(kind.args().iter().map(|a| a.to_string()));
            Some(ChildProcess::spawn_quiet("monitor", &o.program, &args)?)
        }
        None => None,
    };
    let controls = Controls {
        stop: o.stop.clone(),
        ..Controls::default()
    };
    let report = match multi {
        None => simulation::in_process::InProcess::new(scenario)
            .map_err(RunError::from)
            .and_then(|mut s| {
                run::run_stepper(
                    scenario,
                    dir.path(),
                    &mut s,
                    &controls,
                    observer,
                    Outputs::WithBinary,
                )
            }),
        Some((layout, wait)) => {
            let options = MultiOptions {
                wait,
                timeout: o.timeout,
                program: o.program.clone(),
                layout,
                ..MultiOptions::default()
            };
            run_multi(
                scenario,
                dir.path(),
                &options,
                &controls,
                observer,
                Outputs::WithBinary,
            )
        }
    }
    .map_err(|source| BenchError::Run {
        row: multi.map_or_else(
            || "in-process".to_string(),
            |(l, w)| format!("{}, {}", l.name(), w.name()),
        ),
        source: Box::new(source),
    })?;
    // The monitor leaves at the run's end sample; a monitor that never attached is killed.
    if let Some(mut m) = monitor {
        m.stop(Duration::from_secs(2));
    }
    let t = &report.timing;
    Ok(Entry {
        transport: if multi.is_some() {
            "lock-step".into()
        } else {
            "in-process".into()
        },
        layout: multi.map_or(Layout::Free, |(l, _)| l).name().into(),
        wait: multi.map_or_else(|| "none".to_string(), |(_, w)| w.name()),
        monitored,
        monitor: kind.map(|k| k.name().to_string()),
        unit: "step".into(),
        processes: if multi.is_some() { 3 } else { 1 } + u32::from(monitored),
        cores: cores(),
        latency: t.step_latency,
        handoff: t.controller_handoff,
        per_second: t.steps_per_second,
        wall_s: t.wall_time_s,
    })
}
