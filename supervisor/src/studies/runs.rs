//! The cases of a study whose case is one scenario run (compare, sensitivity, results): each
//! case's scenario as the study changed it in memory, how it runs, its fingerprint, and what
//! the tables need of it ([`RunOutcome`]).

use super::runner::Runner;
use super::study::{Case, CaseError};
use simulation::run::RunReport;
use simulation::scenario::Scenario;
use std::path::{Path, PathBuf};

/// What a scenario study's tables need of one finished case: the measures of its
/// `summary.json` and its wall time.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunOutcome {
    /// Whether the car spun.
    pub spun: bool,
    /// max |β| \[deg\].
    pub max_abs_side_slip_deg: f64,
    /// Yaw-rate RMS error [rad/s].
    pub yaw_rate_rms_error: f64,
    /// Max lateral deviation \[m\].
    pub max_lateral_deviation_m: f64,
    /// Whether the car stayed clear of the obstacle; `None` without one.
    pub obstacle_cleared: Option<bool>,
    /// max |φ| \[deg\].
    pub max_abs_roll_deg: f64,
    /// Final speed [m/s].
    pub final_speed: f64,
    /// Wall-clock time of the run loop \[s\] (not deterministic).
    pub wall_time_s: f64,
    /// Plant steps completed (`timing.json`'s).
    pub steps: u64,
    /// Whether the case ran as three processes (`--processes`) rather than in one.
    pub processes: bool,
}

impl RunOutcome {
    /// The outcome of a run's report, run as three processes or not.
    pub fn of(report: &RunReport, processes: bool) -> Self {
        let m = &report.summary;
        Self {
            spun: m.spun,
            max_abs_side_slip_deg: m.max_abs_side_slip_deg,
            yaw_rate_rms_error: m.yaw_rate_rms_error,
            max_lateral_deviation_m: m.max_lateral_deviation_m,
            obstacle_cleared: m.obstacle_cleared,
            max_abs_roll_deg: m.max_abs_roll_deg,
            final_speed: m.final_speed,
            wall_time_s: report.timing.wall_time_s,
            steps: report.timing.steps,
            processes,
        }
    }

    /// Wall time per plant step \[µs\].
    pub fn wall_us_per_step(&self) -> f64 {
        1e6 * self.wall_time_s / self.steps.max(1) as f64
    }

    /// How `outcomes` ran, for a report: as [`Runner::describe`] says, or both ways when a
    /// collected sweep mixed them; `fallback` when there are none.
    pub fn describe(outcomes: &[RunOutcome], fallback: &'static str) -> &'static str {
        let processes = outcomes.iter().filter(|o| o.processes).count();
        match processes {
            _ if outcomes.is_empty() => fallback,
            0 => Runner::InProcess.describe(),
            n if n == outcomes.len() => "in three processes",
            _ => "in-process or in three processes (case by case)",
        }
    }
}

/// A scenario study's cases: each a [`Case`] and the scenario it runs.
#[derive(Debug, Clone, Default)]
pub struct Runs {
    cases: Vec<Case>,
    scenarios: Vec<Scenario>,
}

impl Runs {
    /// A case that runs `scenario` into `dir`.
    pub fn push(&mut self, description: String, dir: PathBuf, scenario: Scenario) {
        self.cases.push(Case { description, dir });
        self.scenarios.push(scenario);
    }

    /// Every case of `other`, its description after `prefix` and its folder under it (a
    /// study made of studies).
    pub fn extend_under(&mut self, prefix: &str, other: &Runs) {
        for (case, scenario) in other.cases.iter().zip(&other.scenarios) {
            self.push(
                format!("{prefix} {}", case.description),
                Path::new(prefix).join(&case.dir),
                scenario.clone(),
            );
        }
    }

    /// The cases.
    pub fn cases(&self) -> &[Case] {
        &self.cases
    }

    /// The scenario of case `index` (as changed in memory by the study).
    pub fn scenario(&self, index: usize) -> Option<&Scenario> {
        self.scenarios.get(index)
    }

    /// The case's fingerprint: SHA-256 of its resolved run (the scenario as changed by the
    /// study, its vehicle, its controller file and model), without the scenario file's path,
    /// which may differ between the nodes that ran the cases and the one that collects them.
    pub fn fingerprint(&self, index: usize) -> Result<String, String> {
        let mut s = self
            .scenarios
            .get(index)
            .ok_or_else(|| format!("no case {index}"))?
            .clone();
        s.file = PathBuf::new();
        simulation::record::binary::digest(&s)
            .map(|d| simulation::record::binary::hex(&d))
            .map_err(|e| e.to_string())
    }

    /// Runs case `index` into its folder under `out`: its outcome.
    pub fn run(&self, index: usize, out: &Path, runner: &Runner) -> Result<RunOutcome, CaseError> {
        let (Some(case), Some(scenario)) = (self.cases.get(index), self.scenarios.get(index))
        else {
            return Err(CaseError::NotRun {
                case: format!("case {index}"),
            });
        };
        runner
            .run(scenario, &out.join(&case.dir))
            .map(|report| RunOutcome::of(&report, matches!(runner, Runner::Processes { .. })))
            .map_err(|source| CaseError::Run {
                case: case.description.clone(),
                source: Box::new(source),
            })
    }
}
