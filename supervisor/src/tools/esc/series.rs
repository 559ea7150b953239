//! The sine-with-dwell series (49 CFR 571.126 S7.9) of one controller: its amplitudes, its runs
//! and their criteria.
//!
//! S7.9: a 0.7 Hz sine whose second peak is held for 500 ms (Figure 2 of the standard;
//! [`simulation::scenario::Steering::SineWithDwell`]), at the steering wheel, one series
//! counterclockwise first and one clockwise first. S7.9.1: the steer begins with the car
//! coasting in high gear at 80 km/h: here the pedal holds 80 km/h until [`super::STEER_START`]
//! and is released there. S7.9.2-S7.9.3: the first run's amplitude is 1.5A, each next one 0.5A
//! more; S7.9.4: the last one is the larger of 6.5A and 270°, or 300° when a 0.5A step up to
//! 6.5A would be beyond 300° ([`amplitudes`]). S7.9.5: the data are then processed as S7.11 says
//! ([`super::processing`]).
//!
//! Read against GB/T 30677-2014 clauses 7.7.3-7.7.7 (see [`super::criteria`]), which carry
//! S7.9-S7.9.5 in the same order; the FMVSS sub-clause numbers are ours from the regulation.
//!
//! Each run is judged by [`super::criteria`] from its trace; a run that fails (the plant leaves
//! its range, a value turns non-finite) or whose trace gives no criteria is a failed run in the
//! table, with the reason. Every run's `scenario.toml` and `summary.json` are kept; the traces
//! (some 3 MB each) are removed once judged, except the worst run's of each series (drawn by
//! [`super::report`]) and, with [`Options::keep_traces`], all.

use super::characterisation::{self, Characterisation};
use super::criteria::{self, DISPLACEMENT_FROM_K, Limits, Metrics, Verdict};
use super::{Case, Direction, EscError, STEER_START, Setup, TraceSignals, run_case};
use crate::studies::jobs::Jobs;
use crate::studies::runner::Runner;
use simulation::record::TRACE_FILE;
use simulation::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// S7.9.1: the sine's frequency \[Hz\].
pub const FREQUENCY: f64 = 0.7;
/// S7.9.1: how long the second peak is held \[s\].
pub const DWELL: f64 = 0.5;
/// S7.9.3: the first run's amplitude, in A.
pub const FIRST_K: f64 = 1.5;
/// S7.9.4: the increment from run to run, in A.
pub const K_STEP: f64 = 0.5;
/// S7.9.4: the last run is at least 6.5A ...
pub const LAST_K: f64 = 6.5;
/// ... and at least this \[deg\] ...
pub const LAST_AT_LEAST_DEG: f64 = 270.0;
/// ... and at most this \[deg\].
pub const LAST_AT_MOST_DEG: f64 = 300.0;
/// A run lasts this long \[s\]: the steer (from 1.0 s, 1/f + dwell = 1.93 s long), the 1.75 s
/// after it that S5.2.2 needs, and 0.32 s more (a whole number of steps, and room for the
/// filters' end effects, which reach about 0.1 s into the record).
pub const RUN_DURATION: f64 = 5.0;

/// What a test runs beyond its setup.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The cases.
    pub cases: Vec<Case>,
    /// The first steer's directions.
    pub directions: Vec<Direction>,
    /// The amplitudes in A to run instead of the regulation's ([`amplitudes`]); `None`: the
    /// regulation's.
    pub k: Option<Vec<f64>>,
    /// Keep every run's trace.
    pub keep_traces: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            cases: Case::ALL.to_vec(),
            directions: Direction::BOTH.to_vec(),
            k: None,
            keep_traces: false,
        }
    }
}

/// The series' amplitudes for this A \[deg\]: (k, k·A in degrees), S7.9.3-S7.9.4.
///
/// # Examples
/// ```
/// use supervisor::tools::esc::series::amplitudes;
/// let a = amplitudes(20.0);
/// assert_eq!(a[0], (1.5, 30.0));
/// assert_eq!(a[1], (2.0, 40.0));
/// // 6.5A = 130° < 270°: on in steps of 0.5A (10°) while below 270°, then 270°.
/// assert_eq!(a[a.len() - 2], (13.0, 260.0));
/// assert_eq!(a[a.len() - 1], (13.5, 270.0));
/// // 6.5A = 292.5° is between 270° and 300°: the last run is 6.5A.
/// assert_eq!(amplitudes(45.0).last(), Some(&(6.5, 292.5)));
/// // 6.5A beyond 300°: the last run is 300°.
/// let a = amplitudes(50.0);
/// assert_eq!(a.last(), Some(&(6.0, 300.0)));
/// assert_eq!(a[a.len() - 2], (5.5, 275.0));
/// ```
pub fn amplitudes(a_deg: f64) -> Vec<(f64, f64)> {
    let six_and_a_half = LAST_K * a_deg;
    let last = if six_and_a_half <= LAST_AT_MOST_DEG {
        six_and_a_half.max(LAST_AT_LEAST_DEG)
    } else {
        LAST_AT_MOST_DEG
    };
    let mut out = Vec::new();
    for j in 0.. {
        let k = FIRST_K + K_STEP * j as f64;
        // Within rounding of the last run: it is the last run.
        if k * a_deg >= last * (1.0 - 1e-12) {
            break;
        }
        out.push((k, k * a_deg));
    }
    out.push((last / a_deg, last));
    out
}

/// One run of a series.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    /// The first steer's direction.
    pub direction: Direction,
    /// The amplitude in A.
    pub k: f64,
    /// The steering-wheel amplitude \[deg\].
    pub amplitude_deg: f64,
    /// The criteria's numbers and verdict, or why there are none (the run failed).
    #[serde(with = "super::stored::outcome")]
    pub outcome: Result<(Metrics, Verdict), String>,
    /// The largest |β| of the run \[deg\] (0 for a failed run without a trace).
    #[serde(with = "super::stored::float")]
    pub max_side_slip_deg: f64,
    /// The centre of gravity's offset at BOS + 1.07 s from the straight line it drove on at
    /// BOS, in the direction of the first steer \[m\] ([`TraceSignals::path_offset`]); `None`
    /// where the run gave no criteria.
    #[serde(with = "super::stored::float_option")]
    pub path_offset_m: Option<f64>,
    /// Whether the steering-wheel rate held above 75°/s for 200 ms at the zeroing range's end
    /// (S7.11.5; [`super::processing::Processed::onset_held`]); `None` where the run gave no
    /// criteria.
    pub zeroing_onset_held: Option<bool>,
    /// The run's output directory.
    pub dir: PathBuf,
}

impl RunResult {
    /// Whether every criterion that applies holds (a failed run fails).
    pub fn passed(&self) -> bool {
        self.outcome.as_ref().is_ok_and(|(_, v)| v.passed())
    }

    /// How far the run is from failing, as the largest of each criterion's value over its limit
    /// (S5.2.1, S5.2.2 ratios over 0.35 and 0.20; 1.83 m over the displacement where it
    /// applies): above 1 fails. A failed run is infinitely bad.
    pub fn severity(&self, limits: &Limits) -> f64 {
        match &self.outcome {
            Err(_) => f64::INFINITY,
            Ok((m, v)) => {
                let mut s = (m.ratio_1_00 / criteria::YAW_RATIO_LIMIT_1_00)
                    .max(m.ratio_1_75 / criteria::YAW_RATIO_LIMIT_1_75);
                if v.displacement.is_some() {
                    let d = if m.displacement > 0.0 {
                        limits.displacement / m.displacement
                    } else {
                        f64::INFINITY
                    };
                    s = s.max(d);
                }
                s
            }
        }
    }
}

/// A controller's series under one case.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeriesResult {
    /// The controller's label ([`Setup::label`]).
    pub controller: String,
    /// The case.
    pub case: Case,
    /// A of the controller's car (characterised under the regulation's conditions, whatever the
    /// case: the amplitudes are the same in every case).
    pub characterisation: Characterisation,
    /// The criteria's limits.
    #[serde(with = "super::stored::LimitsDef")]
    pub limits: Limits,
    /// The runs, direction by direction, by amplitude.
    pub runs: Vec<RunResult>,
    /// The index of the worst run in `runs` (the largest [`RunResult::severity`], the first of
    /// equals).
    pub worst: Option<usize>,
}

impl SeriesResult {
    /// Every run passed.
    pub fn passed(&self) -> bool {
        self.runs.iter().all(RunResult::passed)
    }
}

/// Characterises every setup and runs its series under every case of `options`, into
/// `out/<controller>/` (`sis/<direction>/` and `<case>/<direction>/k<k>/`), `jobs` runs at once:
/// first every setup's slowly increasing steers (both directions of every setup,
/// [`characterisation::run_direction`]), then, each setup's A known, every run of every
/// series. `progress` gets a line per setup's A and per run, as they finish.
///
/// The results are in the setups' order, then the cases', each series' runs direction by
/// direction, by amplitude, whatever the number of jobs, and so are the files left behind: a
/// run's trace is removed as soon as a finished run of its series is worse (or as bad and
/// earlier), so each series keeps exactly its worst run's trace, the one the runs one after
/// another would keep, and the disk holds one trace per series and one per run going on.
pub fn test(
    setups: &[Setup],
    options: &Options,
    runner: &Runner,
    jobs: &Jobs,
    out: &Path,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<SeriesResult>, EscError> {
    let characterisations = characterise(setups, runner, jobs, out, progress)?;
    let (mut series, planned) = plan(setups, &characterisations, options, out)?;
    let runs = run_series(&planned, series.len(), options, runner, jobs, progress)?;
    for (p, run) in planned.iter().zip(runs) {
        series[p.series].runs.push(run);
    }
    for s in &mut series {
        let mut worst: Option<(usize, f64)> = None;
        for (i, run) in s.runs.iter().enumerate() {
            let r = (i, rank(run, &s.limits));
            if worst.is_none_or(|w| worse(r, w)) {
                worst = Some(r);
            }
        }
        s.worst = worst.map(|(i, _)| i);
    }
    Ok(series)
}

/// Every setup's two slowly increasing steers at once, then A per setup in the setups' order.
fn characterise(
    setups: &[Setup],
    runner: &Runner,
    jobs: &Jobs,
    out: &Path,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<Characterisation>, EscError> {
    let steers: Vec<(&Setup, Direction)> = setups
        .iter()
        .flat_map(|setup| Direction::BOTH.map(|d| (setup, d)))
        .collect();
    let mut fits = runner
        .run_each(
            &steers,
            jobs,
            |(setup, direction)| {
                let dir = out.join(setup.label()).join("sis");
                characterisation::run_direction(setup, *direction, runner, &dir)
            },
            |(setup, direction)| {
                EscError::NotRun(format!(
                    "the slowly increasing steer to the {} of {}",
                    direction.name(),
                    setup.label()
                ))
            },
        )?
        .into_iter();
    Ok(setups
        .iter()
        .map(|setup| {
            let c = characterisation::combine(fits.by_ref().take(Direction::BOTH.len()).collect());
            progress(&format!(
                "{}: A = {:.1}° ({})",
                setup.label(),
                c.a_deg,
                c.fits
                    .iter()
                    .map(|f| format!("{} {:.2}°", f.direction.name(), f.a_deg))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            c
        })
        .collect())
}

/// Every run's scenario, written and checked in the report's order before any runs (so a
/// refused one is the same error whatever the jobs), and the series they make, still empty.
fn plan<'a>(
    setups: &'a [Setup],
    characterisations: &[Characterisation],
    options: &Options,
    out: &Path,
) -> Result<(Vec<SeriesResult>, Vec<Planned<'a>>), EscError> {
    let mut series = Vec::new();
    let mut planned = Vec::new();
    for (setup, characterisation) in setups.iter().zip(characterisations) {
        let limits = Limits::for_mass(setup.vehicle.total_mass());
        let a = characterisation.a_deg;
        let ks: Vec<(f64, f64)> = match &options.k {
            None => amplitudes(a),
            Some(ks) => ks.iter().map(|&k| (k, k * a)).collect(),
        };
        for &case in &options.cases {
            let index = series.len();
            let mut position = 0;
            for &direction in &options.directions {
                for &(k, amplitude_deg) in &ks {
                    let dir = out
                        .join(setup.label())
                        .join(case.name())
                        .join(direction.name())
                        .join(k_folder(k));
                    if planned.iter().any(|p: &Planned| p.dir == dir) {
                        return Err(EscError::SameFolder(dir.display().to_string()));
                    }
                    let scenario = scenario(setup, case, direction, k, amplitude_deg, &dir)?;
                    planned.push(Planned {
                        series: index,
                        position,
                        setup,
                        case,
                        direction,
                        k,
                        amplitude_deg,
                        limits,
                        dir,
                        scenario,
                    });
                    position += 1;
                }
            }
            series.push(SeriesResult {
                controller: setup.label(),
                case,
                characterisation: characterisation.clone(),
                limits,
                runs: Vec::with_capacity(position),
                worst: None,
            });
        }
    }
    Ok((series, planned))
}

/// Runs every planned run (on the runner's workers), each judged as it finishes; unless the
/// traces are kept, a run's trace is removed as soon as a finished run of its series is worse.
fn run_series(
    planned: &[Planned],
    series: usize,
    options: &Options,
    runner: &Runner,
    jobs: &Jobs,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<RunResult>, EscError> {
    // The worst finished run of each series so far: (its place in the series, its rank, its
    // folder), the only one of the series whose trace is kept.
    let worst_so_far: Vec<Mutex<Option<(usize, f64, PathBuf)>>> =
        (0..series).map(|_| Mutex::new(None)).collect();
    runner.run_each(
        planned,
        jobs,
        |p| {
            let run = judge(p, runner);
            progress(&format!(
                "{} {} {} k = {:.2} ({:.1}°): {}",
                p.setup.label(),
                p.case.name(),
                p.direction.name(),
                p.k,
                p.amplitude_deg,
                match &run.outcome {
                    Ok((m, v)) => format!(
                        "{} (ratios {:.3}, {:.3}, displacement {:.2} m)",
                        if v.passed() { "pass" } else { "FAIL" },
                        m.ratio_1_00,
                        m.ratio_1_75,
                        m.displacement
                    ),
                    Err(e) => format!("FAIL ({e})"),
                }
            ));
            if !options.keep_traces {
                let rank = rank(&run, &p.limits);
                let mut worst = worst_so_far[p.series]
                    .lock()
                    .unwrap_or_else(|e| e.into_inner());
                let replaced = match &*worst {
                    Some((position, r, _)) if !worse((p.position, rank), (*position, *r)) => {
                        Some(p.dir.clone())
                    }
                    _ => {
                        let old = worst.replace((p.position, rank, p.dir.clone()));
                        old.map(|(_, _, dir)| dir)
                    }
                };
                if let Some(dir) = replaced {
                    remove_trace(&dir)?;
                }
            }
            Ok(run)
        },
        |p| EscError::NotRun(p.dir.display().to_string()),
    )
}

/// The folder of the run at `k` A: `k01.50`, two decimals.
pub fn k_folder(k: f64) -> String {
    format!("k{k:05.2}")
}

/// One run of a series, its scenario written and read back, waiting to run.
struct Planned<'a> {
    /// Its series' index in the results.
    series: usize,
    /// Its place in its series' runs.
    position: usize,
    setup: &'a Setup,
    case: Case,
    direction: Direction,
    k: f64,
    amplitude_deg: f64,
    limits: Limits,
    dir: PathBuf,
    scenario: Scenario,
}

/// A run's [`RunResult::severity`], a run whose criteria give no number (NaN) ranked with the
/// failed ones, as infinitely bad: ranks are then ordered, so the worst of a series is the same
/// whichever run finished first.
fn rank(run: &RunResult, limits: &Limits) -> f64 {
    let s = run.severity(limits);
    if s.is_nan() { f64::INFINITY } else { s }
}

/// Whether the run at place `a.0` of rank `a.1` is worse than `b`'s: of a higher rank, or of the
/// same and earlier in the series (the worst is the first of equals).
fn worse(a: (usize, f64), b: (usize, f64)) -> bool {
    a.1 > b.1 || (a.1 == b.1 && a.0 < b.0)
}

fn remove_trace(dir: &Path) -> Result<(), EscError> {
    let file = dir.join(TRACE_FILE);
    match std::fs::remove_file(&file) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(EscError::Write {
            path: file.display().to_string(),
            source,
        }),
    }
}

/// The `[steering]` and `[[pedal]]` tables of one sine-with-dwell run.
fn tables(setup: &Setup, direction: Direction, amplitude_deg: f64) -> (String, String) {
    let steering = format!(
        "kind = \"sine_with_dwell\"\nat = \"steering_wheel\"\namplitude_deg = {:?}\n\
         start = {STEER_START:?}\nfrequency = {FREQUENCY:?}\ndwell = {DWELL:?}\n",
        direction.sign() * amplitude_deg
    );
    let pedal = format!(
        "\n[[pedal]]   # 80 km/h held, released at the start of steer (S7.9: coasting)\n\
         start = 0.0\nend = {STEER_START:?}\ndrive_torque = {:?}\n",
        setup.hold_torque()
    );
    (steering, pedal)
}

/// The scenario of one sine-with-dwell run, written to `dir`.
fn scenario(
    setup: &Setup,
    case: Case,
    direction: Direction,
    k: f64,
    amplitude_deg: f64,
    dir: &Path,
) -> Result<Scenario, EscError> {
    let (steering, pedal) = tables(setup, direction, amplitude_deg);
    let name = format!(
        "esc_swd_{}_{}_{}_k{k:.2}",
        setup.label(),
        case.name(),
        direction.name()
    );
    setup.scenario(dir, &name, RUN_DURATION, &steering, &pedal, case)
}

/// Runs `p` and judges its trace by the criteria.
fn judge(p: &Planned, runner: &Runner) -> RunResult {
    let dir = &p.dir;
    let run = run_case(runner, &p.scenario, dir);
    let trace = TraceSignals::read(dir);
    let max_side_slip_deg = trace.as_ref().map_or(0.0, |t| {
        t.side_slip
            .iter()
            .fold(0.0_f64, |m, b| m.max(b.abs()))
            .to_degrees()
    });
    let mut path_offset_m = None;
    let mut zeroing_onset_held = None;
    let outcome = match (run, trace) {
        (Err(e), _) => Err(format!("the run failed: {e}")),
        (Ok(()), Err(e)) => Err(e.to_string()),
        (Ok(()), Ok(t)) => {
            criteria::judge(&t.signals, &p.limits, p.k >= DISPLACEMENT_FROM_K - 1e-9)
                .map(|(m, v, processed)| {
                    let bos = m.beginning_of_steer;
                    path_offset_m = t
                        .path_offset(bos, bos + criteria::DISPLACEMENT_TIME)
                        .map(|o| m.direction * o);
                    zeroing_onset_held = Some(processed.onset_held);
                    (m, v)
                })
                .map_err(|e| e.to_string())
        }
    };
    RunResult {
        direction: p.direction,
        k: p.k,
        amplitude_deg: p.amplitude_deg,
        outcome,
        max_side_slip_deg,
        path_offset_m,
        zeroing_onset_held,
        dir: dir.to_path_buf(),
    }
}
