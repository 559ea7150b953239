//! Sensitivity studies (the thesis' Appendix B): does the closed loop stay stable when the
//! controller's model of the car is wrong?
//!
//! The thesis shows two studies as figures without numbers, in the grip-loss cases: "parameter
//! estimation noise" and "a different vehicle mass". Our reading, since the figures give no
//! values:
//!
//! - **Mass off**: the plant's true sprung mass is the controller's times a factor (0.8 and 1.2
//!   by default: an empty car and a loaded one), inertias unchanged; the controller keeps its
//!   nominal model and is never told.
//! - **Estimation noise**: the controller's own model parameters (m, I_x, I_y, I_z, a, h, C_αf,
//!   C_αr) are each off by a factor 1 + σ u, u uniform in [−1, 1], drawn per sample from a
//!   seeded generator (xorshift64*), so a study is the same bits on every machine; the plant
//!   keeps the truth.
//!
//! - **Dead time** (not in the thesis): sensor and actuator delays of the given lengths, one at
//!   a time, simulated inside the loop: what latency costs the allocator; for the adaptive
//!   allocation also with the delay made known to its adaptive law (`adaptive.loop_delay`,
//!   study names ending in `_aware`).
//!
//! Each run is a normal run (in this process, or as three processes with `--processes`:
//! [`super::runner`]) whose outputs are kept under
//! `<out>/<scenario>/<controller>/<study>/`; the table reports the measures of `summary.json`
//! (also as `<out>/sensitivity.csv`).
//!
//! The studies are a [`Study`] ([`Sensitivity`]): their cases run one after another, `--jobs`
//! at once, or case by case with `supervisor sweep sensitivity` ([`super::study`]).

use super::jobs::Jobs;
use super::runner::Runner;
use super::runs::{RunOutcome, Runs};
use super::study::{Case, CaseError, Study};
use controller::ControllerKind;
use plant::VehicleParams;
use simulation::scenario::{Scenario, ScenarioError};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The table as CSV in the output directory.
pub const SENSITIVITY_CSV: &str = "sensitivity.csv";

/// What to vary.
#[derive(Debug, Clone, PartialEq)]
pub struct Studies {
    /// Plant mass over the controller's assumed mass.
    pub mass_factors: Vec<f64>,
    /// σ of the controller's parameter errors (0.1 is up to ±10 %).
    pub noise: f64,
    /// Noise samples.
    pub samples: usize,
    /// Seed of the noise.
    pub seed: u64,
    /// Dead times \[s\] to simulate, each once in the sensors and once in the actuators
    /// ([`simulation::link`]): how latency costs the allocator.
    pub delays: Vec<f64>,
    /// Controllers to study.
    pub controllers: Vec<ControllerKind>,
}

impl Default for Studies {
    fn default() -> Self {
        Self {
            mass_factors: vec![0.8, 1.2],
            noise: 0.1,
            samples: 5,
            seed: 1,
            delays: Vec::new(),
            controllers: vec![ControllerKind::Adaptive, ControllerKind::Baseline],
        }
    }
}

/// Why a study failed.
// Variant fields are named for what they hold (the scenario, study and controller names, the
// directory, the file, the reason); each variant's doc and message say the rest.
#[allow(missing_docs)]
#[derive(Debug, thiserror::Error)]
pub enum SensitivityError {
    /// A scenario is not usable.
    #[error(transparent)]
    Scenario(#[from] Box<ScenarioError>),
    /// A study's settings are not usable.
    #[error("{0}")]
    Settings(String),
    /// A perturbed model is impossible (a noise so large that a ≥ L, say).
    #[error("{scenario} {study}: the perturbed vehicle is impossible: field {field}: {reason}")]
    Impossible {
        scenario: String,
        study: String,
        /// The vehicle field, as a dotted path.
        field: String,
        reason: String,
    },
    /// A case failed.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// The output directory could not be created.
    #[error("{dir}: cannot create the output directory: {source}")]
    OutputDir { dir: String, source: std::io::Error },
    /// The table could not be written.
    #[error("cannot write the table: {0}")]
    Write(#[from] std::io::Error),
    /// `sensitivity.csv` could not be written.
    #[error("{file}: cannot write: {source}")]
    Csv { file: String, source: csv::Error },
}

/// One run of a study (and a row of `sensitivity.csv`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    /// The scenario's name.
    pub scenario: String,
    /// The controller's name.
    pub controller: &'static str,
    /// `nominal`, `mass_x1.2`, `noise_10pct_3`, `sensor_20ms`...
    pub study: String,
    /// Whether the car spun (`summary.json`'s `spun`).
    pub spun: bool,
    /// max |β| \[deg\].
    pub max_side_slip_deg: f64,
    /// Yaw-rate RMS error [rad/s].
    pub yaw_rate_rms_error: f64,
    /// Max lateral deviation \[m\].
    pub max_lateral_deviation_m: f64,
    /// Final speed [m/s].
    pub final_speed: f64,
}

/// The controller's model with every estimated parameter off by a factor 1 + σ u.
pub fn perturbed(
    model: &VehicleParams,
    sigma: f64,
    noise: &mut impl FnMut() -> f64,
) -> VehicleParams {
    let mut m = model.clone();
    let mut off = |v: &mut f64| *v *= 1.0 + sigma * noise();
    off(&mut m.mass.sprung);
    off(&mut m.inertia.roll);
    off(&mut m.inertia.pitch);
    off(&mut m.inertia.yaw);
    off(&mut m.geometry.cg_to_front_axle);
    off(&mut m.geometry.cg_height);
    off(&mut m.tire.linear.front_cornering);
    off(&mut m.tire.linear.rear_cornering);
    m
}

/// The studies of `s` for one controller: (study name, scenario to run).
fn variants(s: &Scenario, studies: &Studies) -> Result<Vec<(String, Scenario)>, SensitivityError> {
    let mut out = vec![("nominal".to_string(), s.clone())];
    for &f in &studies.mass_factors {
        let mut v = s.clone();
        v.vehicle.mass.sprung *= f;
        out.push((format!("mass_x{f}"), v));
    }
    let mut noise = simulation::rng::XorShift::new(studies.seed);
    for k in 1..=studies.samples {
        let mut v = s.clone();
        if let Some(loaded) = &mut v.closed_loop.loaded {
            loaded.model = perturbed(&loaded.model, studies.noise, &mut || noise.symmetric());
        }
        let pct = (studies.noise * 100.0).round();
        out.push((format!("noise_{pct}pct_{k}"), v));
    }
    for &d in &studies.delays {
        let ms = d * 1000.0;
        for (name, sensor, actuator) in [("sensor", d, 0.0), ("actuator", 0.0, d)] {
            let delayed = s.clone().with_delay(sensor, actuator).map_err(Box::new)?;
            // The adaptive law told the loop's dead time (`adaptive.loop_delay`): whether
            // aligning the adaptation with it recovers what the delay cost.
            if s.closed_loop.controller == ControllerKind::Adaptive
                && let Some(loaded) = &s.closed_loop.loaded
            {
                let period = loaded.config.period;
                if controller::config::whole_multiple(d, period).is_none() {
                    return Err(SensitivityError::Settings(format!(
                        "a delay of {d} s is not a whole number of the controller's periods of \
                         {period} s, which the delay-aware study needs"
                    )));
                }
                let mut aware = delayed.clone();
                if let Some(l) = &mut aware.closed_loop.loaded {
                    l.config.adaptive.loop_delay = d;
                }
                out.push((format!("{name}_{ms}ms"), delayed));
                out.push((format!("{name}_{ms}ms_aware"), aware));
            } else {
                out.push((format!("{name}_{ms}ms"), delayed));
            }
        }
    }
    for (study, v) in out.iter_mut().skip(1) {
        v.modified = Some(format!("sensitivity study {study}"));
    }
    for (study, v) in &out {
        let check = v.vehicle.validate().and_then(|()| {
            v.closed_loop
                .loaded
                .as_ref()
                .map_or(Ok(()), |l| l.model.validate())
        });
        if let Err(e) = check {
            return Err(SensitivityError::Impossible {
                scenario: s.name.clone(),
                study: study.clone(),
                field: e.field,
                reason: e.reason,
            });
        }
    }
    Ok(out)
}

/// The studies as a [`Study`]: for each scenario, each controller, each variant (nominal,
/// mass, noise, delays), a case into `<scenario>/<controller>/<study>/`.
#[derive(Debug, Clone)]
pub struct Sensitivity {
    runs: Runs,
    /// Each case's scenario name, controller and study name.
    keys: Vec<(String, ControllerKind, String)>,
}

impl Sensitivity {
    /// The studies over the scenario files `scenarios`, every setting and every perturbed
    /// model checked now.
    pub fn new(scenarios: &[PathBuf], studies: &Studies) -> Result<Self, SensitivityError> {
        if studies
            .mass_factors
            .iter()
            .any(|f| !(f.is_finite() && *f > 0.0))
        {
            return Err(SensitivityError::Settings(
                "every mass factor must be a positive number".into(),
            ));
        }
        if !(studies.noise.is_finite() && (0.0..0.9).contains(&studies.noise)) {
            return Err(SensitivityError::Settings(format!(
                "the noise must be from 0 to 0.9 (a fraction of each parameter), got {}",
                studies.noise
            )));
        }
        let mut me = Self {
            runs: Runs::default(),
            keys: Vec::new(),
        };
        for path in scenarios {
            let base = Scenario::from_file(path).map_err(Box::new)?;
            for &kind in &studies.controllers {
                let s = base.clone().with_controller(kind).map_err(Box::new)?;
                for (study, v) in variants(&s, studies)? {
                    me.runs.push(
                        format!("{} {} {study}", s.name, kind.name()),
                        Path::new(&s.name).join(kind.name()).join(&study),
                        v,
                    );
                    me.keys.push((s.name.clone(), kind, study));
                }
            }
        }
        Ok(me)
    }
}

impl Sensitivity {
    /// The cases' runs (for a study made of studies).
    pub fn runs(&self) -> &Runs {
        &self.runs
    }
}

impl Study for Sensitivity {
    type Outcome = RunOutcome;
    type Error = SensitivityError;

    fn name(&self) -> &'static str {
        "sensitivity"
    }

    fn cases(&self) -> &[Case] {
        self.runs.cases()
    }

    fn fingerprint(&self, index: usize) -> Result<String, String> {
        self.runs.fingerprint(index)
    }

    fn run_case(&self, index: usize, out: &Path, runner: &Runner) -> Result<RunOutcome, CaseError> {
        self.runs.run(index, out, runner)
    }

    /// The table on `w` and as `sensitivity.csv`.
    fn merge(
        &self,
        out: &Path,
        outcomes: &[RunOutcome],
        w: &mut dyn Write,
    ) -> Result<(), SensitivityError> {
        std::fs::create_dir_all(out).map_err(|source| SensitivityError::OutputDir {
            dir: out.display().to_string(),
            source,
        })?;
        writeln!(
            w,
            "| scenario | controller | study | spun | max abs beta (deg) | yaw-rate RMS error (rad/s) | max lateral deviation (m) | final speed (m/s) |"
        )?;
        writeln!(w, "|---|---|---|---|---|---|---|---|")?;
        let rows = rows(&self.keys, outcomes);
        for row in &rows {
            writeln!(
                w,
                "| {} | {} | {} | {} | {:.1} | {:.4} | {:.2} | {:.1} |",
                row.scenario,
                row.controller,
                row.study,
                if row.spun { "**yes**" } else { "no" },
                row.max_side_slip_deg,
                row.yaw_rate_rms_error,
                row.max_lateral_deviation_m,
                row.final_speed
            )?;
        }
        let file = out.join(SENSITIVITY_CSV);
        super::compare::write_csv(&file, &rows).map_err(|source| SensitivityError::Csv {
            file: file.display().to_string(),
            source,
        })?;
        Ok(())
    }
}

/// The table's rows: each case's names beside its outcome.
fn rows(keys: &[(String, ControllerKind, String)], outcomes: &[RunOutcome]) -> Vec<Row> {
    keys.iter()
        .zip(outcomes)
        .map(|((scenario, kind, study), m)| Row {
            scenario: scenario.clone(),
            controller: kind.name(),
            study: study.clone(),
            spun: m.spun,
            max_side_slip_deg: m.max_abs_side_slip_deg,
            yaw_rate_rms_error: m.yaw_rate_rms_error,
            max_lateral_deviation_m: m.max_lateral_deviation_m,
            final_speed: m.final_speed,
        })
        .collect()
}

/// Runs the studies over `scenarios` one case at a time, writing outputs under `out`, and a
/// Markdown table to `w` ([`Sensitivity`] run by [`super::study::run`], which also runs
/// cases at once); the table's rows.
pub fn sensitivity(
    scenarios: &[PathBuf],
    out: &Path,
    studies: &Studies,
    runner: &Runner,
    w: &mut dyn Write,
) -> Result<Vec<Row>, SensitivityError> {
    let study = Sensitivity::new(scenarios, studies)?;
    let outcomes = study.run_all(out, runner, &Jobs::one())?;
    study.merge(out, &outcomes, w)?;
    Ok(rows(&study.keys, &outcomes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_perturbed_model_moves_only_the_estimated_parameters_within_sigma() {
        let p = VehicleParams::thesis();
        let mut n = simulation::rng::XorShift::new(3);
        let q = perturbed(&p, 0.1, &mut || n.symmetric());
        let ratio = |a: f64, b: f64| b / a;
        for (a, b) in [
            (p.mass.sprung, q.mass.sprung),
            (p.inertia.yaw, q.inertia.yaw),
            (p.geometry.cg_to_front_axle, q.geometry.cg_to_front_axle),
            (p.tire.linear.rear_cornering, q.tire.linear.rear_cornering),
        ] {
            let r = ratio(a, b);
            assert!((0.9..=1.1).contains(&r) && r != 1.0, "{r}");
        }
        assert_eq!(p.geometry.wheelbase, q.geometry.wheelbase);
        assert_eq!(p.mass.unsprung, q.mass.unsprung);
        assert_eq!(p.tire.lateral, q.tire.lateral);
    }
}
