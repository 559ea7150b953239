//! `supervisor realtime-study`: what the machine's own timing does to the adaptive allocation,
//! and whether the seeded jitter model of `[delay]` predicts it.
//!
//! Every case runs in real time (`run --realtime`, [`simulation::realtime`]) through three
//! processes, for each controller, rate, load and layout asked: the machine idle, a CPU hog on
//! every core (busy threads of this process, at the scheduler's normal priority), or a monitor
//! attached (`supervisor monitor --csv`, reading every row); the plant and the controller on one
//! core (`pair`) or wherever the scheduler puts them (`free`). Each run's command delays are then
//! fitted by the seeded model (an actuator delay of n steps plus a uniform jitter of 0..=j
//! steps: n the shortest delay measured, j from the mean, n + j/2 = mean) and the case rerun
//! with it in the deterministic lock-step. The table sets the two side by side.
//!
//! The delay-aware law is the adaptive law told the loop delay that the adaptive law's run of
//! the same case, rate, load and layout measured (its p99 command delay, rounded up to whole
//! control periods, at least one: the law needs a whole number of periods), so list `adaptive`
//! before `adaptive_delay_aware`.
//!
//! A row whose plant overran more than half its steps did not keep its rate: its delays then
//! measure the controller's throughput against the plant's, not the rate's budget, and the table
//! says so. The thesis' controllers integrate one control period per call, so a measurement the
//! controller skipped (`never arrived`) is time their adaptation never sees: the seeded model
//! moves commands but skips none, which is where it cannot predict a loaded loop.

use super::jobs::Jobs;
use super::runner::Runner;
use super::study::{Case, CaseError, Study};
use crate::tools::controller_choice::ControllerChoice;
use runtime::monitor::MonitorPublisher;
use runtime::supervisor::{Layout, MultiOptions, run_multi};
use simulation::realtime::CommandTimingSummary;
use simulation::record::SUMMARY_FILE;
use simulation::record::summary::Summary;
use simulation::run::{Controls, Observer, Outputs, RunError};
use simulation::scenario::Scenario;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Why the study failed.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A scenario could not be read or changed.
    #[error(transparent)]
    Scenario(#[from] Box<simulation::scenario::ScenarioError>),
    /// The report or a table could not be written.
    #[error("{path}: {source}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A monitor could not be started.
    #[error("cannot start the monitor: {0}")]
    Monitor(std::io::Error),
    /// A case failed.
    #[error(transparent)]
    Case(#[from] CaseError),
}

/// The machine's load during a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Load {
    /// Nothing else of this study runs.
    Idle,
    /// A busy thread on every core.
    Hog,
    /// A monitor process attached, reading every row.
    Monitor,
}

impl Load {
    /// Every load, in the study's order.
    pub const ALL: [Load; 3] = [Load::Idle, Load::Hog, Load::Monitor];

    /// Parses `idle`, `hog` or `monitor`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "idle" => Some(Self::Idle),
            "hog" => Some(Self::Hog),
            "monitor" => Some(Self::Monitor),
            _ => None,
        }
    }

    /// The text [`Self::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Hog => "hog",
            Self::Monitor => "monitor",
        }
    }
}

/// What the study runs.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Scenario files.
    pub scenarios: Vec<PathBuf>,
    /// Controllers.
    pub controllers: Vec<ControllerChoice>,
    /// Rates (simulated seconds per wall second).
    pub rates: Vec<f64>,
    /// Loads.
    pub loads: Vec<Load>,
    /// Layouts.
    pub layouts: Vec<Layout>,
    /// The supervisor executable (the children's program and the monitor's).
    pub program: PathBuf,
    /// Output directory.
    pub out: PathBuf,
    /// The runs' controls (the binary's Ctrl-C).
    pub controls: Controls,
}

/// One row of the study.
#[derive(Debug, Clone)]
struct Row {
    case: String,
    controller: String,
    rate: f64,
    load: Load,
    layout: Layout,
    steps: u64,
    completed: bool,
    spun: bool,
    yaw_rate_rms_error: f64,
    timing: Option<CommandTimingSummary>,
    fit: Option<(u64, u64)>,
    fitted_spun: Option<bool>,
    fitted_rms: Option<f64>,
}

/// The seeded model's fit of a measured delay distribution: (n, j) steps, n the shortest delay,
/// n + j/2 the mean.
pub fn fit(t: &CommandTimingSummary) -> Option<(u64, u64)> {
    let n = t.delay_steps_histogram.iter().position(|&c| c > 0)? as u64;
    let max = t.delay_steps_max.unwrap_or(n);
    let j = (2.0 * (t.delay_steps_mean - n as f64)).round().max(0.0) as u64;
    Some((n, j.min(max - n)))
}

/// Busy threads, one per core, until dropped.
struct Hog {
    stop: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl Hog {
    fn start() -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let threads = (0..cores)
            .map(|_| {
                let stop = stop.clone();
                std::thread::spawn(move || {
                    let mut x = 1u64;
                    while !stop.load(Ordering::Relaxed) {
                        x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                        std::hint::black_box(x);
                    }
                })
            })
            .collect();
        Self { stop, threads }
    }
}

impl Drop for Hog {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

fn real_time_run(
    plan: &Plan,
    scenario: &Scenario,
    rate: f64,
    load: Load,
    layout: Layout,
    out: &Path,
) -> Result<simulation::run::RunReport, RunError> {
    let options = MultiOptions {
        program: plan.program.clone(),
        layout,
        realtime: Some(rate),
        ..MultiOptions::default()
    };
    let _hog = (load == Load::Hog).then(Hog::start);
    let mut publisher = match load {
        Load::Monitor => Some(
            MonitorPublisher::open(scenario, out)
                .map_err(|e| RunError::Runtime(format!("the study's monitor: {e}").into()))?,
        ),
        _ => None,
    };
    let mut monitor = match load {
        Load::Monitor => Some(
            std::process::Command::new(&plan.program)
                .arg("monitor")
                .arg("--out")
                .arg(out)
                .arg("--csv")
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .map_err(|e| RunError::Runtime(format!("the study's monitor: {e}").into()))?,
        ),
        _ => None,
    };
    if monitor.is_some() {
        // Give the monitor its moment to attach before the run starts.
        std::thread::sleep(Duration::from_millis(300));
    }
    let observer: &mut dyn Observer = match &mut publisher {
        Some(p) => p,
        None => &mut (),
    };
    let report = run_multi(
        scenario,
        out,
        &options,
        &plan.controls,
        observer,
        Outputs::WithoutBinary,
    );
    if let Some(m) = &mut monitor {
        let _ = m.kill();
        let _ = m.wait();
    }
    report
}

/// What the table needs of one finished case (a row without its keys).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RealtimeOutcome {
    /// The run completed.
    pub completed: bool,
    /// The car spun.
    pub spun: bool,
    /// Yaw-rate RMS error [rad/s]; `None` where the stopped run's summary did not say it.
    pub yaw_rate_rms_error: Option<f64>,
    /// The measured command timing (`None` for a stopped run).
    pub timing: Option<CommandTimingSummary>,
    /// The seeded model's fit (n, j) of the measured delays.
    pub fit: Option<(u64, u64)>,
    /// Whether the seeded rerun spun.
    pub fitted_spun: Option<bool>,
    /// The seeded rerun's yaw-rate RMS error [rad/s].
    pub fitted_rms: Option<f64>,
}

/// One case's definition: the scenario (its controller set) and where it runs.
#[derive(Debug, Clone)]
struct Key {
    base: String,
    controller: ControllerChoice,
    scenario: Scenario,
    rate: f64,
    load: Load,
    layout: Layout,
    /// For the delay-aware law: the adaptive law's case of the same scenario, rate, load and
    /// layout, listed before it (whose measured p99 it is told).
    adaptive: Option<usize>,
}

/// The study: every scenario, controller, rate, load and layout of a [`Plan`], a case each,
/// in that order.
#[derive(Debug, Clone)]
pub struct Realtime {
    plan: Plan,
    cases: Vec<Case>,
    keys: Vec<Key>,
}

/// Why the cases run one at a time.
const ONE_AT_A_TIME: &str = "each case measures this machine's own timing (its command \
    delays and overruns), which a case running beside it would load; and a delay-aware case \
    is told the loop delay the adaptive case before it measured";

impl Realtime {
    /// The study of `plan`, its scenarios read and changed now.
    pub fn new(plan: Plan) -> Result<Self, StudyError> {
        let mut cases = Vec::new();
        let mut keys: Vec<Key> = Vec::new();
        for file in &plan.scenarios {
            let base = Scenario::from_file(file).map_err(Box::new)?;
            for c in &plan.controllers {
                let plain = base.clone().with_controller(c.kind).map_err(Box::new)?;
                for &rate in &plan.rates {
                    for &load in &plan.loads {
                        for &layout in &plan.layouts {
                            let adaptive = c
                                .delay_aware
                                .then(|| {
                                    keys.iter().position(|k| {
                                        k.base == base.name
                                            && k.controller.name() == "adaptive"
                                            && k.rate == rate
                                            && k.load == load
                                            && k.layout == layout
                                    })
                                })
                                .flatten();
                            let name = format!(
                                "{}/{}/rate_{rate}_{}_{}",
                                base.name,
                                c.name(),
                                load.name(),
                                layout.name()
                            );
                            cases.push(Case {
                                description: name.clone(),
                                dir: PathBuf::from(name),
                            });
                            keys.push(Key {
                                base: base.name.clone(),
                                controller: *c,
                                scenario: plain.clone(),
                                rate,
                                load,
                                layout,
                                adaptive,
                            });
                        }
                    }
                }
            }
        }
        Ok(Self { plan, cases, keys })
    }

    /// The scenario case `index` runs: for the delay-aware law, told the adaptive law's
    /// measured p99 (its case's `summary.json` under `out`), in whole periods (≥ 1).
    fn scenario(&self, index: usize, out: &Path) -> Result<Scenario, CaseError> {
        let key = &self.keys[index];
        let mut scenario = key.scenario.clone();
        if key.controller.delay_aware
            && let Some(l) = &mut scenario.closed_loop.loaded
        {
            let ratio = key.scenario.control_ratio().max(1);
            let p99 = match key.adaptive {
                None => 0,
                Some(a) => {
                    let file = out.join(&self.cases[a].dir).join(SUMMARY_FILE);
                    let summary = read_summary(&file).map_err(|reason| CaseError::Study {
                        case: self.cases[index].description.clone(),
                        source: format!(
                            "{reason}: the adaptive law's case {a} ({}) runs first, its \
                             measured p99 is this case's loop delay",
                            self.cases[a].description
                        )
                        .into(),
                    })?;
                    summary
                        .command_timing
                        .filter(|_| summary.completed)
                        .and_then(|t| t.delay_steps_p99)
                        .unwrap_or(0)
                }
            };
            let periods = p99.div_ceil(ratio).max(1);
            l.config.adaptive.loop_delay = periods as f64 * l.config.period;
            scenario.modified = Some(format!(
                "the adaptive law told {periods} periods of loop delay"
            ));
        }
        Ok(scenario)
    }
}

/// A run's `summary.json`, typed.
fn read_summary(file: &Path) -> Result<Summary, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", file.display()))
}

impl Study for Realtime {
    type Outcome = RealtimeOutcome;
    type Error = StudyError;

    fn name(&self) -> &'static str {
        "realtime-study"
    }

    fn cases(&self) -> &[Case] {
        &self.cases
    }

    /// The case's scenario (the delay-aware law's without the delay it is told, which it
    /// measures), its rate, load and layout, without the scenario file's path.
    fn fingerprint(&self, index: usize) -> Result<String, String> {
        let key = self
            .keys
            .get(index)
            .ok_or_else(|| format!("no case {index}"))?;
        let mut s = key.scenario.clone();
        s.file = PathBuf::new();
        s.name = format!(
            "{} {} {} {} {}",
            s.name,
            key.controller.name(),
            key.rate,
            key.load.name(),
            key.layout.name()
        );
        simulation::record::binary::digest(&s)
            .map(|d| simulation::record::binary::hex(&d))
            .map_err(|e| e.to_string())
    }

    /// Runs the case in real time through three processes (whatever `runner` says: the study
    /// is of real timing), then its seeded rerun in-process.
    fn run_case(
        &self,
        index: usize,
        out: &Path,
        _runner: &Runner,
    ) -> Result<RealtimeOutcome, CaseError> {
        let key = &self.keys[index];
        let name = &self.cases[index].description;
        let scenario = self.scenario(index, out)?;
        let out = out.join(&self.cases[index].dir);
        let report = real_time_run(&self.plan, &scenario, key.rate, key.load, key.layout, &out);
        let (completed, spun, rms, timing) = match report {
            Ok(r) => (
                true,
                r.summary.spun,
                Some(r.summary.yaw_rate_rms_error),
                r.summary.command_timing.clone(),
            ),
            Err(RunError::Step { .. }) => match read_summary(&out.join(SUMMARY_FILE)) {
                Ok(s) => (false, s.spun, Some(s.yaw_rate_rms_error), None),
                Err(_) => (false, false, None, None),
            },
            Err(e) => {
                return Err(CaseError::Run {
                    case: name.clone(),
                    source: Box::new(e),
                });
            }
        };
        let fitted = timing.as_ref().and_then(fit);
        let (fitted_spun, fitted_rms) = match fitted {
            Some((n, j)) => {
                let h = scenario.step;
                let seeded = scenario
                    .clone()
                    .with_jittery_actuator(0.0, n as f64 * h, j as f64 * h, Some(1))
                    .map_err(|e| CaseError::Study {
                        case: name.clone(),
                        source: Box::new(e),
                    })?;
                match Runner::InProcess.run(&seeded, &out.join("seeded")) {
                    Ok(r) => (Some(r.summary.spun), Some(r.summary.yaw_rate_rms_error)),
                    Err(_) => (None, None),
                }
            }
            None => (None, None),
        };
        eprintln!("{name}: rms {:.4}, spun {spun}", rms.unwrap_or(f64::NAN));
        Ok(RealtimeOutcome {
            completed,
            spun,
            yaw_rate_rms_error: rms,
            timing,
            fit: fitted,
            fitted_spun,
            fitted_rms,
        })
    }

    /// Writes `realtime_study.md` and `realtime_study.csv` into `out` and the Markdown table
    /// to `w`.
    fn merge(
        &self,
        out: &Path,
        outcomes: &[RealtimeOutcome],
        w: &mut dyn Write,
    ) -> Result<(), StudyError> {
        let rows: Vec<Row> = self
            .keys
            .iter()
            .zip(outcomes)
            .map(|(k, o)| Row {
                case: k.base.clone(),
                controller: k.controller.name().to_string(),
                rate: k.rate,
                load: k.load,
                layout: k.layout,
                steps: k.scenario.steps,
                completed: o.completed,
                spun: o.spun,
                yaw_rate_rms_error: o.yaw_rate_rms_error.unwrap_or(f64::NAN),
                timing: o.timing.clone(),
                fit: o.fit,
                fitted_spun: o.fitted_spun,
                fitted_rms: o.fitted_rms,
            })
            .collect();
        let md = markdown(&rows);
        let csv = csv_text(&rows);
        std::fs::create_dir_all(out).map_err(|source| StudyError::Write {
            path: out.display().to_string(),
            source,
        })?;
        for (file, text) in [("realtime_study.md", &md), ("realtime_study.csv", &csv)] {
            let path = out.join(file);
            std::fs::write(&path, text).map_err(|source| StudyError::Write {
                path: path.display().to_string(),
                source,
            })?;
        }
        let _ = w.write_all(md.as_bytes());
        Ok(())
    }

    fn one_at_a_time(&self) -> Option<&'static str> {
        Some(ONE_AT_A_TIME)
    }
}

/// Runs the plan one case after another; writes `realtime_study.md` and `realtime_study.csv`
/// into its output directory and the Markdown table to `w`.
pub fn study(plan: &Plan, w: &mut dyn Write) -> Result<(), StudyError> {
    let out = plan.out.clone();
    let study = Realtime::new(plan.clone())?;
    super::study::run(&study, &Runner::InProcess, &out, &Jobs::one(), w)
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or("-".into(), |v| v.to_string())
}

fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| case | controller | rate | load | layout | yaw-rate RMS [rad/s] | spun | delay p50/p99/max [steps] | mean | never arrived | overruns | seeded fit n + 0..=j | seeded RMS | seeded spun |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let t = r.timing.as_ref();
        let kept = t.is_none_or(|t| 2 * t.overruns <= r.steps);
        s.push_str(&format!(
            "| {} | {} | {}{} | {} | {} | {:.4}{} | {} | {}/{}/{} | {} | {} | {} | {} | {} | {} |\n",
            r.case,
            r.controller,
            r.rate,
            if kept { "" } else { " (not kept)" },
            r.load.name(),
            r.layout.name(),
            r.yaw_rate_rms_error,
            if r.completed { "" } else { " (stopped)" },
            r.spun,
            opt(t.and_then(|t| t.delay_steps_p50)),
            opt(t.and_then(|t| t.delay_steps_p99)),
            opt(t.and_then(|t| t.delay_steps_max)),
            t.map_or("-".into(), |t| format!("{:.2}", t.delay_steps_mean)),
            t.map_or("-".into(), |t| format!(
                "{:.0} %",
                100.0 * t.commands_never_arrived as f64 / t.control_periods.max(1) as f64
            )),
            opt(t.map(|t| t.overruns)),
            r.fit.map_or("-".into(), |(n, j)| format!("{n} + 0..={j}")),
            r.fitted_rms.map_or("-".into(), |v| format!("{v:.4}")),
            opt(r.fitted_spun),
        ));
    }
    s
}

fn csv_text(rows: &[Row]) -> String {
    let mut s = String::from(
        "case,controller,rate,load,layout,steps,completed,spun,yaw_rate_rms_error,delay_p50,delay_p99,delay_max,delay_mean,commands_never_arrived,control_periods,overruns,fit_n,fit_j,seeded_yaw_rate_rms_error,seeded_spun\n",
    );
    for r in rows {
        let t = r.timing.as_ref();
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.case,
            r.controller,
            r.rate,
            r.load.name(),
            r.layout.name(),
            r.steps,
            r.completed,
            r.spun,
            r.yaw_rate_rms_error,
            opt(t.and_then(|t| t.delay_steps_p50)),
            opt(t.and_then(|t| t.delay_steps_p99)),
            opt(t.and_then(|t| t.delay_steps_max)),
            opt(t.map(|t| t.delay_steps_mean)),
            opt(t.map(|t| t.commands_never_arrived)),
            opt(t.map(|t| t.control_periods)),
            opt(t.map(|t| t.overruns)),
            opt(r.fit.map(|f| f.0)),
            opt(r.fit.map(|f| f.1)),
            opt(r.fitted_rms),
            opt(r.fitted_spun),
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(histogram: Vec<u64>, mean: f64, max: u64) -> CommandTimingSummary {
        CommandTimingSummary {
            control_periods: 10,
            commands_acted: histogram.iter().sum(),
            commands_superseded: 0,
            commands_never_arrived: 0,
            delay_steps_mean: mean,
            delay_steps_p50: Some(0),
            delay_steps_p99: Some(max),
            delay_steps_max: Some(max),
            delay_steps_histogram: histogram,
            overruns: 0,
            max_overrun_late_s: 0.0,
        }
    }

    #[test]
    fn the_seeded_fit_matches_the_shortest_delay_and_the_mean() {
        // Delays 1, 1, 3: n = 1, mean 5/3 = n + j/2 → j = round(4/3) = 1.
        assert_eq!(fit(&summary(vec![0, 2, 0, 1], 5.0 / 3.0, 3)), Some((1, 1)));
        // All on time: no jitter.
        assert_eq!(fit(&summary(vec![7], 0.0, 0)), Some((0, 0)));
        // Never more jitter than the longest delay measured.
        assert_eq!(fit(&summary(vec![9, 0, 1], 2.0, 2)), Some((0, 2)));
        // Nothing acted: nothing to fit.
        assert_eq!(fit(&summary(vec![], 0.0, 0)), None);
    }
}
