//! The regulatory ESC test: FMVSS 126's sine with dwell (49 CFR 571.126; UN GTR No. 8 and
//! UN R13-H use the same manoeuvre and criteria) for any controller of this project.
//!
//! The thesis judges its controllers with a manoeuvre of its own at 4° of road-wheel angle; the
//! industry judges a yaw-stability controller with this test, at demands up to 300° of
//! steering-wheel angle. A test of one controller on one vehicle is:
//!
//! 1. [`characterisation`]: the slowly increasing steer (S7.6) at 80 km/h, both directions,
//!    gives A, the steering-wheel angle of 0.3 g of steady lateral acceleration;
//! 2. [`series`]: the sine with dwell (S7.9) at 80 km/h, pedal released at the start of steer,
//!    of amplitude 1.5A, 2A, ... up to the larger of 6.5A and 270° (300° at most), both
//!    directions, each run a scenario run by the batch [`Runner`];
//! 3. [`criteria`]: S5.2.1-S5.2.3 computed from each run's `trace.csv`;
//! 4. [`report`]: the table (Markdown, CSV) and the figures of the worst run.
//!
//! [`stored`] keeps the results as JSON for a sweep (`supervisor sweep esc`,
//! [`crate::studies::esc`]).
//!
//! Beyond the regulation, the same series can run with a fault (the rear-right wheel's traction
//! and steering at 10 % from the start) and on a low-grip road ([`Case`]): the standard tests a
//! healthy car on a dry surface.
//!
//! Every run is a scenario written as TOML (kept beside its outputs as `scenario.toml`) and read
//! by [`Scenario::from_toml_str`], so it is checked like a user's file; the runs are the
//! deterministic runs of `supervisor run`, so the series gives the same bytes every time, and
//! whatever the number of runs at once (`--jobs`, [`series::test`]).

pub mod characterisation;
pub mod criteria;
pub mod figure;
pub mod processing;
pub mod report;
pub mod series;
pub mod signals;
pub mod stored;

use crate::studies::runner::Runner;
use crate::tools::controller_choice::ControllerChoice;
use plant::{ModelKind, VehicleParams};
use simulation::record::TRACE_FILE;
use simulation::record::reader::{TraceError, TraceReader};
use simulation::scenario::{Scenario, ScenarioError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The test speed, 80 km/h (S7.6, S7.9) \[m/s\].
pub const TEST_SPEED: f64 = 80.0 / 3.6;
/// The plant step of every run \[s\]: the thesis cases' 0.5 ms, which divides both controller
/// files' periods.
pub const STEP: f64 = 0.0005;
/// Every run's rows are this many steps apart: 2 ms, five times finer than the 10 ms the
/// criteria's interpolations need to be within 1e-3 of their values (see `criteria`' tests).
pub const RECORD_EVERY: u64 = 4;
/// When the manoeuvre begins \[s\]: the car has driven straight at the test speed before it, so
/// the controllers' integrators and θ start from straight driving, and the record holds the
/// whole 1.0 s zeroing range before the steer (S7.11.5, [`processing`]).
pub const STEER_START: f64 = 1.0;

/// Why the test could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum EscError {
    /// A run's scenario was refused (a wrong vehicle or controller file, an amplitude beyond the
    /// road wheels' 45°); the error names the file and the field.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// An output file or directory could not be written.
    #[error("{path}: {source}")]
    Write {
        /// The file or directory.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A run's trace could not be read (the reader's message names the file, line and column).
    #[error(transparent)]
    Trace(#[from] TraceError),
    /// The figure of a run could not be drawn.
    #[error("{file}: cannot draw the figure: {reason}")]
    Draw {
        /// The figure's file.
        file: String,
        /// The drawing's reason.
        reason: String,
    },
    /// The slowly increasing steer found no A.
    #[error("{0}")]
    Characterisation(String),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::tools::plot::PlotError),
    /// The run of the slowly increasing steer failed (a series' run that fails is a failed run in
    /// the table instead).
    #[error(transparent)]
    Run(#[from] simulation::run::RunError),
    /// The delay-aware law cannot be told this loop delay: `adaptive.loop_delay` must be a whole
    /// number of the controller's periods (the law pairs each allocation error with the command
    /// that many periods older).
    #[error(
        "{file}: field `adaptive.loop_delay`: --loop-delay {loop_delay} s is not a whole number \
         of the controller's periods of {period} s, which the delay-aware law needs; choose a \
         multiple of {period} s"
    )]
    LoopDelay {
        /// The controller file.
        file: String,
        /// The loop delay asked for \[s\].
        loop_delay: f64,
        /// The controller's period \[s\].
        period: f64,
    },
    /// Two runs of the test would write to the same folder (a controller, a case, a direction
    /// or an amplitude named twice, or two amplitudes the same to two decimals).
    #[error(
        "{0}: two runs of the test would write to this folder; name each controller, case, \
         direction and amplitude once"
    )]
    SameFolder(String),
    /// A run was never started: an earlier one failed first (whose error is reported instead).
    #[error("{0}: not run")]
    NotRun(String),
    /// A controller's test, run as a case of the study ([`crate::studies::esc`]), failed.
    #[error(transparent)]
    Case(#[from] crate::studies::study::CaseError),
}

/// A series' conditions: the regulation's, or one of the cases beyond it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Case {
    /// The regulation's: a healthy car on a dry road.
    Regulation,
    /// The rear-right wheel's drive torque and steering act at 10 % from t = 0 (the thesis'
    /// combined fault, without its grip loss).
    Fault,
    /// Every tire's grip, longitudinal and lateral, at [`LOW_GRIP`] of nominal from t = 0.
    LowGrip,
}

/// The grip factor of [`Case::LowGrip`]: about a wet asphalt's against a dry one's.
pub const LOW_GRIP: f64 = 0.5;

impl Case {
    /// Every case, in report order.
    pub const ALL: [Case; 3] = [Case::Regulation, Case::Fault, Case::LowGrip];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Case::Regulation => "regulation",
            Case::Fault => "fault",
            Case::LowGrip => "low_grip",
        }
    }

    /// The case called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// What the case is, for reports.
    pub fn describe(self) -> &'static str {
        match self {
            Case::Regulation => "the regulation's: healthy car, dry road",
            Case::Fault => "rear-right traction and steering at 10 % from the start",
            Case::LowGrip => "every tire's grip at 50 % (a wet road) from the start",
        }
    }

    /// The scenario's `[[event]]` tables of the case.
    fn events(self) -> String {
        match self {
            Case::Regulation => String::new(),
            Case::Fault => ["torque", "steer"]
                .iter()
                .map(|a| {
                    format!(
                        "\n[[event]]\ntime = 0.0\nkind = \"effectiveness\"\nactuator = \"{a}\"\n\
                         wheels = [4]\nfactor = 0.1\n"
                    )
                })
                .collect(),
            Case::LowGrip => format!(
                "\n[[event]]\ntime = 0.0\nkind = \"grip\"\nwheels = [1, 2, 3, 4]\n\
                 longitudinal = {LOW_GRIP:?}\nlateral = {LOW_GRIP:?}\n"
            ),
        }
    }
}

/// The first steer's direction (S7.9: one series counterclockwise, one clockwise).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Direction {
    /// Counterclockwise first: to the left (positive angles).
    Left,
    /// Clockwise first: to the right.
    Right,
}

impl Direction {
    /// Both, in report order.
    pub const BOTH: [Direction; 2] = [Direction::Left, Direction::Right];

    /// +1 or −1.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Left => 1.0,
            Direction::Right => -1.0,
        }
    }

    /// The name used in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Left => "left",
            Direction::Right => "right",
        }
    }

    /// The direction called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::BOTH.into_iter().find(|d| d.name() == name)
    }
}

/// What a test runs: the vehicle, the model, the controller and its file.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The plant's vehicle file.
    pub vehicle_file: PathBuf,
    /// Its parameters (for the hold torque and the GVWR's limit).
    pub vehicle: VehicleParams,
    /// The plant model.
    pub model: ModelKind,
    /// The controller, and whether the adaptive law is told [`Self::loop_delay`]
    /// (`adaptive_delay_aware`).
    pub controller: ControllerChoice,
    /// The controller file (also for `none`, whose runs do not use it).
    pub controller_file: PathBuf,
    /// Limit the yaw-rate reference to 0.85 μ g/V (the controller file's
    /// `reference.friction_limit`, off in the thesis): forced on when set, as the file says
    /// otherwise.
    pub friction_limited_reference: bool,
    /// The loop's dead time \[s\]: every run's actuators act this much late (the scenario's
    /// `[delay] actuator`, a whole number of plant steps of [`STEP`]); 0 (none, the
    /// lock-step's) writes no `[delay]`. The delay-aware law is told it.
    pub loop_delay: f64,
}

impl Setup {
    /// A setup for `controller` on the vehicle in `vehicle_file`.
    pub fn new(
        vehicle_file: &Path,
        model: ModelKind,
        controller: impl Into<ControllerChoice>,
        controller_file: &Path,
    ) -> Result<Self, EscError> {
        let vehicle = VehicleParams::from_file(vehicle_file)?;
        Ok(Self {
            vehicle_file: absolute(vehicle_file),
            vehicle,
            model,
            controller: controller.into(),
            controller_file: absolute(controller_file),
            friction_limited_reference: false,
            loop_delay: 0.0,
        })
    }

    /// The controller's name in reports: its kind (or `adaptive_delay_aware`), and
    /// `+friction_limit` when the reference is forced to the friction limit.
    pub fn label(&self) -> String {
        if self.friction_limited_reference {
            format!("{}+friction_limit", self.controller.name())
        } else {
            self.controller.name().to_string()
        }
    }

    /// The drive torque that holds the test speed on a straight road [N m]: R times the
    /// aerodynamic drag ½ ρ C_d A_f V² and the rolling resistance the model has (2.37 in the
    /// 14-DOF model, C_r of 2.49 in the linearized one, none in the 3-DOF models).
    pub fn hold_torque(&self) -> f64 {
        let p = &self.vehicle;
        let v = TEST_SPEED;
        let drag =
            0.5 * p.environment.air_density * p.aero.drag_coefficient * p.aero.frontal_area * v * v;
        let weight = p.total_mass() * p.environment.gravity;
        let rolling = match self.model {
            ModelKind::FourteenDof => weight * p.rolling_resistance.coefficient(v),
            ModelKind::LinearFourteenDof => weight * p.rolling_resistance.linear,
            ModelKind::ThreeDof | ModelKind::LinearThreeDof => 0.0,
        };
        p.geometry.wheel_radius * (drag + rolling)
    }

    /// The scenario of one run: `name`, lasting `duration`, with this `[steering]` table (given
    /// at the steering wheel) and `[[pedal]]` tables, under `case`, with the `[delay]` of
    /// [`Self::loop_delay`], written to `dir` as `scenario.toml` and read back (so a dead time
    /// that is not a whole number of steps is refused by the scenario's own check, naming the
    /// file and `delay.actuator`).
    fn scenario(
        &self,
        dir: &Path,
        name: &str,
        duration: f64,
        steering: &str,
        pedal: &str,
        case: Case,
    ) -> Result<Scenario, EscError> {
        // Written only when there is a delay: without one the file is the lock-step's as before.
        let delay = if self.loop_delay == 0.0 {
            String::new()
        } else {
            format!(
                "\n[delay]   # the loop's dead time (--loop-delay)\nactuator = {:?}\n",
                self.loop_delay
            )
        };
        // What the run changes of the controller file in memory, said in the file too: the run
        // cannot be repeated from the file alone.
        let mut changes = Vec::new();
        if self.friction_limited_reference {
            changes.push("reference.friction_limit set to true".to_string());
        }
        if self.controller.delay_aware {
            changes.push(format!(
                "adaptive.loop_delay set to {} s (the delay-aware law)",
                self.loop_delay
            ));
        }
        let changed = if changes.is_empty() {
            String::new()
        } else {
            format!(
                "# The controller file as changed in memory: {}.\n",
                changes.join(", ")
            )
        };
        let mut text = String::new();
        let _ = write!(
            text,
            "# Written by `supervisor esc`: FMVSS 126 at 80 km/h ({}).\n{changed}\
             name = {name:?}\nmodel = \"{}\"\nvehicle = {:?}\ncontroller = \"{}\"\n\
             controller_file = {:?}\ninitial_speed = {TEST_SPEED:?}\nduration = {duration:?}\n\
             step = {STEP:?}\nrecord_every = {RECORD_EVERY}\n\n[steering]\n{steering}\n\
             {pedal}{delay}{}",
            case.describe(),
            self.model.name(),
            self.vehicle_file.display().to_string(),
            self.controller.kind.name(),
            self.controller_file.display().to_string(),
            case.events(),
        );
        std::fs::create_dir_all(dir).map_err(|source| EscError::Write {
            path: dir.display().to_string(),
            source,
        })?;
        let file = dir.join("scenario.toml");
        std::fs::write(&file, &text).map_err(|source| EscError::Write {
            path: file.display().to_string(),
            source,
        })?;
        let mut scenario = Scenario::from_toml_str(&text, &file)?;
        if let Some(loaded) = &mut scenario.closed_loop.loaded {
            if self.friction_limited_reference {
                loaded.config.reference.friction_limit = true;
            }
            if self.controller.delay_aware {
                let period = loaded.config.period;
                if controller::config::whole_multiple(self.loop_delay, period).is_none() {
                    return Err(EscError::LoopDelay {
                        file: self.controller_file.display().to_string(),
                        loop_delay: self.loop_delay,
                        period,
                    });
                }
                loaded.config.adaptive.loop_delay = self.loop_delay;
            }
            if !changes.is_empty() {
                scenario.modified = Some(changes.join(", "));
            }
        }
        Ok(scenario)
    }
}

/// `path` made absolute against the working directory (the runs' scenarios live elsewhere).
fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// The columns of a trace the test reads.
#[derive(Debug, Clone, Default)]
pub struct TraceSignals {
    /// The criteria's signals (steering-wheel angle, yaw rate, a_y against t).
    pub signals: criteria::Signals,
    /// β \[rad\] at each row.
    pub side_slip: Vec<f64>,
    /// V_x \[m/s\] at each row.
    pub vx: Vec<f64>,
    /// The centre of gravity's position in the earth frame, x and y \[m\], at each row.
    pub position: (Vec<f64>, Vec<f64>),
    /// ψ, the heading \[rad\], at each row.
    pub heading: Vec<f64>,
}

impl TraceSignals {
    /// The centre of gravity's offset from the straight line it drove on at `from` (its
    /// position and heading then) at `to`, positive to the left \[m\]: the lateral displacement
    /// "with respect to its initial straight path" measured by position (GB/T 30677's GPS
    /// alternative), beside S5.2.3's double integral of a_y. `None` outside the trace.
    pub fn path_offset(&self, from: f64, to: f64) -> Option<f64> {
        let t = &self.signals.t;
        let (x, y) = &self.position;
        let at = |v: &[f64], when| criteria::interpolate(t, v, when);
        let heading = at(&self.heading, from)?;
        let (dx, dy) = (at(x, to)? - at(x, from)?, at(y, to)? - at(y, from)?);
        Some(dy * heading.cos() - dx * heading.sin())
    }
}

impl TraceSignals {
    /// Reads `trace.csv` of the run in `dir`.
    pub fn read(dir: &Path) -> Result<Self, EscError> {
        /// The columns the test reads, in the order they are taken apart below.
        const COLUMNS: [&str; 9] = [
            "t",
            "driver_steering_wheel",
            "yaw_rate",
            "ay",
            "side_slip",
            "vx",
            "x",
            "y",
            "yaw",
        ];
        let mut c = TraceReader::open(&dir.join(TRACE_FILE))?
            .select(&COLUMNS)?
            .columns()?;
        let [
            t,
            steering_wheel,
            yaw_rate,
            ay,
            side_slip,
            vx,
            x,
            y,
            heading,
        ] = COLUMNS.map(|n| c.take(n));
        Ok(Self {
            signals: criteria::Signals {
                t,
                steering_wheel,
                yaw_rate,
                ay,
            },
            side_slip,
            vx,
            position: (x, y),
            heading,
        })
    }
}

/// Runs `scenario` into `dir`; `Err` carries the run's error as text (a run that fails is a
/// result of the test, not an error of the tool).
fn run_case(runner: &Runner, scenario: &Scenario, dir: &Path) -> Result<(), String> {
    match runner.run(scenario, dir) {
        Ok(report) if report.summary.completed => Ok(()),
        Ok(report) => Err(report
            .summary
            .error
            .unwrap_or_else(|| "the run stopped before its end".into())),
        Err(e) => Err(e.to_string()),
    }
}

/// The bundled controller file of `model`'s chapter: `controllers/fourteen_dof.toml` or
/// `controllers/three_dof.toml`, here or in the source tree the binary was built from.
pub fn bundled_controller_file(model: ModelKind) -> PathBuf {
    let name = match simulation::scenario::chapter(model) {
        controller::Chapter::ThreeDof => "three_dof.toml",
        controller::Chapter::FourteenDof => "fourteen_dof.toml",
    };
    let here = Path::new("controllers").join(name);
    if here.is_file() {
        return here;
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../controllers")
        .join(name)
}
