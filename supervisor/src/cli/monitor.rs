//! `supervisor monitor`: attach to a running simulation, read-only, and show it (status lines,
//! trace rows as CSV, or live plots with `--tui`); or list them.

use super::controls;
use super::error::CliError;
use super::options::seconds;
use crate::tools::tui;
use crate::tools::tui::view::{MonitorView, RunEnd, RunHeader};
use clap::Args;
use clap::builder::ArgPredicate;
use runtime::monitor;
use runtime::wire::{MonitorSample, run_state};
use simulation::record::trace::{LoopRow, TraceWriter};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Arguments of `supervisor monitor`.
#[derive(Debug, Args)]
pub struct MonitorArgs {
    /// Attach to the run writing to this output directory [default: the only run going].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// List the running simulations and exit.
    #[arg(long)]
    pub list: bool,
    /// Print every row received as trace.csv rows (the same columns and bytes), header first.
    #[arg(long)]
    pub csv: bool,
    /// Draw the run live in the terminal: yaw rate against its reference, side slip, the path
    /// with the obstacle, the steering angles and torques, ‖θ‖, speed, step latency, progress.
    /// Keys: p pauses the view, Tab or 1-3 switch panels, q quits (the run goes on).
    #[arg(long, conflicts_with = "csv")]
    pub tui: bool,
    /// With --tui: draw frames of this size (`<columns>x<rows>`) to standard output, without a
    /// terminal or keys, and leave when the run ends (what `supervisor bench` measures).
    #[arg(long, requires = "tui", hide = true)]
    pub headless: Option<String>,
    /// Seconds between status lines (without --csv), or least time between frames with --tui
    /// (whose default is 0.1).
    #[arg(
        long,
        default_value_t = 0.5,
        default_value_if("tui", ArgPredicate::IsPresent, "0.1")
    )]
    pub period: f64,
    /// Seconds to wait for the run to appear.
    #[arg(long, default_value_t = 10.0)]
    pub wait_for: f64,
}

/// `supervisor monitor`: list the runs, or attach to one and print it until it ends.
pub fn monitor(args: MonitorArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    // A status line or frame more often than every 10 ms would only burn the core the run needs.
    let period = seconds(args.period, "period", 0.01)?;
    let wait = seconds(args.wait_for, "wait-for", 0.0)?;
    let out = |e: std::io::Error| CliError::Stdout(e);
    if args.list {
        let runs = monitor::list_runs()?;
        if runs.is_empty() {
            writeln!(stdout, "no simulation is running").map_err(out)?;
        }
        for r in runs {
            writeln!(
                stdout,
                "{}: {} controller, step {} of {}, pid {}, writing to {}",
                r.scenario,
                r.controller,
                r.step,
                r.steps,
                r.pid,
                r.out_dir.display()
            )
            .map_err(out)?;
        }
        return Ok(());
    }
    if args.tui && args.headless.is_none() && !std::io::stdout().is_terminal() {
        return Err(tui::terminal::TerminalError::NotATerminal.into());
    }
    let controls = controls::shared();
    // Off the core where a run's plant and controller take turns (the pair layout's): a monitor
    // that took it would stall their hand-offs.
    let _pin = runtime::affinity::pin_off_the_pair_core();
    let mut m = monitor::Monitor::attach(args.out.as_deref(), wait)?;
    if args.tui {
        return live(&mut m, args.headless.as_deref(), period, controls, stdout);
    }
    /// Where the monitor writes: trace rows, or status lines.
    enum Sink<'a> {
        Csv(Box<TraceWriter<&'a mut dyn Write>>),
        Text(&'a mut dyn Write),
    }
    let mut sink = if args.csv {
        Sink::Csv(Box::new(
            TraceWriter::to_writer(stdout, Path::new("standard output"))
                .map_err(|e| CliError::Option(e.to_string()))?,
        ))
    } else {
        writeln!(
            stdout,
            "attached to {} ({} controller, {} steps) writing to {}",
            m.info.scenario,
            m.info.controller,
            m.info.steps,
            m.info.out_dir.display()
        )
        .map_err(out)?;
        Sink::Text(stdout)
    };
    // The CSV mode prints every row, so it polls often; a status line needs only the latest.
    let poll = match sink {
        Sink::Csv(_) => Duration::from_millis(10),
        Sink::Text(_) => period,
    };
    let mut samples = Vec::with_capacity(monitor::MONITOR_QUEUE);
    let mut last_step = None;
    loop {
        m.drain(&mut samples)?;
        // The final sample repeats the last row with the run's end state.
        let end = samples
            .iter()
            .map(|s| s.state)
            .find(|&state| state != run_state::RUNNING);
        // A reader that stops (`| head`) ends the monitor, not the run.
        let written = match &mut sink {
            Sink::Csv(w) => samples
                .iter()
                .filter(|s| s.state == run_state::RUNNING)
                .try_for_each(|s| w.write_loop(&s.truth, &LoopRow::from_values(&s.row)))
                .and_then(|()| w.flush())
                .is_ok(),
            Sink::Text(w) => match samples.last() {
                Some(s) if last_step != Some(s.truth.step) => {
                    last_step = Some(s.truth.step);
                    writeln!(w, "{}", status_line(s)).is_ok()
                }
                _ => true,
            },
        };
        if !written {
            return Ok(());
        }
        if let Some(state) = end {
            if let Sink::Text(w) = &mut sink {
                let how = if state == run_state::COMPLETED {
                    "completed"
                } else {
                    "stopped early (see its summary.json)"
                };
                let _ = writeln!(w, "the run {how}");
            }
            return Ok(());
        }
        if controls.stopped() {
            return Ok(());
        }
        std::thread::sleep(poll);
    }
}

/// `--tui`: the live monitor on this terminal (or headless), then one line saying how it ended.
fn live(
    m: &mut monitor::Monitor,
    headless: Option<&str>,
    frame_period: Duration,
    controls: &simulation::run::Controls,
    stdout: &mut dyn Write,
) -> Result<(), CliError> {
    let mut view = MonitorView::new(RunHeader {
        scenario: m.info.scenario.clone(),
        controller: m.info.controller.clone(),
        out_dir: m.info.out_dir.display().to_string(),
        steps: m.info.steps,
        obstacle: None,
    });
    let stop = || controls.stopped();
    match headless {
        Some(size) => {
            let (w, h) = size
                .split_once('x')
                .and_then(|(w, h)| Some((w.parse::<u16>().ok()?, h.parse::<u16>().ok()?)))
                .filter(|&(w, h)| (20..=1000).contains(&w) && (10..=1000).contains(&h))
                .ok_or_else(|| {
                    CliError::Option(format!(
                        "--headless must be <columns>x<rows>, 20 to 1000 columns and 10 to 1000 \
                         rows, got {size}"
                    ))
                })?;
            let mut terminal = tui::terminal::headless(w, h).map_err(CliError::Stdout)?;
            let mut keys = |t: Duration| {
                std::thread::sleep(t);
                Ok(None)
            };
            tui::live::watch(
                &mut terminal,
                m,
                &mut view,
                tui::live::WatchOptions {
                    frame_period,
                    leave_at_end: true,
                    keys: &mut keys,
                    stop: &stop,
                },
            )?;
        }
        None => {
            let mut screen = tui::terminal::Interactive::enter()?;
            tui::live::watch(
                &mut screen.terminal,
                m,
                &mut view,
                tui::live::WatchOptions {
                    frame_period,
                    leave_at_end: false,
                    keys: &mut tui::terminal::read_key,
                    stop: &stop,
                },
            )?;
            // The terminal is restored before the last line is printed.
            drop(screen);
        }
    }
    let how = match &view.end {
        RunEnd::Running => format!("detached from {}; the run goes on", view.run.scenario),
        RunEnd::Completed => format!("{}: the run completed", view.run.scenario),
        RunEnd::Stopped => format!(
            "{}: the run stopped early (see its summary.json)",
            view.run.scenario
        ),
        RunEnd::Gone(why) => return Err(CliError::RunGone(why.clone())),
    };
    writeln!(stdout, "{how}").map_err(CliError::Stdout)
}

/// One line of what a vehicle engineer watches: time, speed, yaw rate against its reference,
/// side slip, distance from the path, ‖θ‖.
fn status_line(s: &MonitorSample) -> String {
    let t = &s.truth;
    let row = LoopRow::from_values(&s.row);
    let vx = t.state[plant::signals::idx::VX];
    let r = t.state[plant::signals::idx::R];
    format!(
        "t {:7.3} s (step {} of {})  vx {:6.2} m/s  r {:+.4} rad/s (ref {:+.4})  beta {:+6.2} deg  \
         off path {:+6.2} m  |theta| {:.3}",
        t.time,
        t.step,
        s.steps,
        vx,
        r,
        row.yaw_rate_ref,
        t.side_slip().to_degrees(),
        row.lateral_deviation,
        row.theta_norm,
    )
}
