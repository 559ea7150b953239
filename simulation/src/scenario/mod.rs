//! The scenario file: which model, which vehicle, how long, how fine, and what the driver does.
//!
//! A scenario is TOML (the keys are documented in docs/file-formats.md, "Scenario file reference"). It is
//! read strictly: an unknown key is an error (a typo must not fall back silently to a default),
//! and so is a key the chosen model or steering kind does not use. Every error names the file, the
//! field and the reason, and says what is allowed. Paths inside the file (the vehicle) are taken
//! relative to the scenario file's own directory, so a scenario runs the same from anywhere.
//!
//! - [`profile`]: the driver's steering and pedal profiles as functions of time.
//! - [`events`]: faults and grip changes during the run (the plant's secrets).
//! - [`delay`]: simulated sensor and actuator dead times.
//! - [`closed_loop`]: the controller, its file, the obstacle.
//! - [`resolved`]: the whole resolved scenario as bytes, as the run's processes receive it.
//!
//! # Examples
//! ```
//! use std::path::Path;
//! use simulation::scenario::Scenario;
//! let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
//! let text = r#"
//!     name = "straight"
//!     model = "three_dof"
//!     vehicle = "../vehicles/thesis.toml"
//!     initial_speed = 20.0
//!     duration = 1.0
//!     step = 0.001
//!     [steering]
//!     kind = "step"
//!     amplitude_deg = 2.0
//!     start = 0.5
//! "#;
//! let s = Scenario::from_toml_str(text, &dir.join("straight.toml")).unwrap();
//! assert_eq!(s.steps, 1000);
//! assert_eq!(s.vehicle.name, "thesis");
//! assert!((s.profiles.steering.angle(0.7) - 2f64.to_radians()).abs() < 1e-15);
//!
//! let err = Scenario::from_toml_str(&text.replace("1.0", "-1.0"), Path::new("x.toml"));
//! assert_eq!(
//!     err.unwrap_err().to_string(),
//!     "x.toml: field `duration`: must be positive, got -1"
//! );
//! ```

pub mod closed_loop;
pub mod delay;
pub mod events;
mod field;
pub mod profile;
pub mod resolved;

pub use closed_loop::{LoopSpec, Obstacle, chapter};
pub use delay::{Delay, MAX_DELAY};
pub use events::{Actuator, Event, EventKind};
pub use profile::{Pedal, PedalSegment, Profiles, Steering};

use controller::{ControllerKind, DriverRequest};
use delay::DelayTable;
use events::EventTable;
use field::{FieldError, Range, in_range, invalid};
use files::{ErrorKind, FileError, FileKind};
use plant::params::shown;
use plant::plant::MAX_SUB_STEPS;
use plant::{ModelKind, PlantConfig, TireModel, VehicleParams};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The most plant steps one run may have: a bigger number is almost certainly a mistyped step.
pub const MAX_STEPS: u64 = 100_000_000;

/// The largest road-wheel steering amplitude a profile may have \[deg\].
pub const MAX_STEER_DEG: f64 = 45.0;

/// The largest steering-wheel amplitude a profile given at the steering wheel may have \[deg\]:
/// ten turns; the road-wheel angle it gives through the vehicle's ratio must also be at most
/// [`MAX_STEER_DEG`].
pub const MAX_STEERING_WHEEL_DEG: f64 = 3600.0;

/// Why a scenario file could not be used: the input files' one error ([`files::FileError`], of
/// kind [`files::FileKind::Scenario`]); a scenario whose vehicle or controller file is not usable
/// is [`files::ErrorKind::Named`] `vehicle` or `controller_file`, with that file's error.
pub type ScenarioError = FileError;

/// The scenario file as written; validated into a [`Scenario`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    model: ModelKind,
    tire_model: Option<TireModel>,
    vehicle: PathBuf,
    initial_speed: f64,
    duration: f64,
    step: f64,
    sub_steps: Option<u32>,
    record_every: Option<u64>,
    linearization_speed: Option<f64>,
    steering: Option<SteeringTable>,
    #[serde(default)]
    pedal: Vec<PedalTable>,
    controller: Option<String>,
    controller_file: Option<PathBuf>,
    #[serde(default)]
    event: Vec<EventTable>,
    obstacle: Option<Obstacle>,
    delay: Option<DelayTable>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SteeringTable {
    kind: SteeringKind,
    amplitude: Option<f64>,
    amplitude_deg: Option<f64>,
    start: Option<f64>,
    period: Option<f64>,
    ramp: Option<f64>,
    frequency: Option<f64>,
    dwell: Option<f64>,
    at: Option<SteeringAt>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum SteeringKind {
    None,
    Sine,
    Step,
    SineWithDwell,
}

impl SteeringKind {
    fn name(self) -> &'static str {
        match self {
            SteeringKind::None => "none",
            SteeringKind::Sine => "sine",
            SteeringKind::Step => "step",
            SteeringKind::SineWithDwell => "sine_with_dwell",
        }
    }
}

/// Where a scenario's steering amplitude is given (`steering.at`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SteeringAt {
    /// The front road-wheel angle δ (the default; the thesis' manoeuvres).
    #[default]
    RoadWheels,
    /// The steering-wheel angle δ_SW, turned into δ = δ_SW / i_s by the vehicle's
    /// `steering.ratio` (FMVSS 126's manoeuvres are given at the steering wheel).
    SteeringWheel,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PedalTable {
    start: f64,
    end: Option<f64>,
    #[serde(default)]
    brake_torque: f64,
    #[serde(default)]
    drive_torque: f64,
}

/// A validated scenario with its vehicle and controller file loaded: everything a run needs,
/// and, serialized ([`resolved`]), what the plant and controller processes receive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// The scenario file, as named by the user (for messages).
    pub file: PathBuf,
    /// A name for reports.
    pub name: String,
    /// Which plant model runs; it also decides the controller's chapter ([`chapter`]).
    pub model: ModelKind,
    /// The tire law of the 14-DOF model (the magic formula unless the file says otherwise).
    pub tire_model: TireModel,
    /// The vehicle file, resolved against the scenario's directory.
    pub vehicle_file: PathBuf,
    /// The vehicle's parameters, loaded from `vehicle_file`: the plant's truth.
    pub vehicle: VehicleParams,
    /// Initial forward speed [m/s].
    pub initial_speed: f64,
    /// Simulated time \[s\].
    pub duration: f64,
    /// Plant step \[s\].
    pub step: f64,
    /// RK4 sub-steps per plant step.
    pub sub_steps: u32,
    /// Every n-th step goes to the trace (the first and the last always do).
    pub record_every: u64,
    /// V_0 of the linear models; `None` takes the initial speed [m/s].
    pub linearization_speed: Option<f64>,
    /// Number of plant steps, round(duration/step).
    pub steps: u64,
    /// The driver's steering and pedal profiles.
    pub profiles: Profiles,
    /// The controller, the events, the obstacle and the simulated delays.
    pub closed_loop: LoopSpec,
    /// How the scenario differs from its file, when changed in memory (a sensitivity study, a
    /// delay set by a caller): such a run cannot be replayed from the file, and its binary trace
    /// says so. `None` for a scenario as read (a `--controller` override is recorded apart).
    pub modified: Option<String>,
    /// The command timing of a real-time run that this run replays in the lock-step
    /// ([`crate::realtime`]): set by the replay, never by a file, and absent from the encoding
    /// (and the digest) of every other run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replayed_timing: Option<Box<crate::realtime::CommandLog>>,
    /// Where the recording this run replays stopped (the step, and its recorded reason): a
    /// rerun stops there too, with that reason. Set by the replay, never by a file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replayed_stop: Option<(u64, String)>,
}

/// The fields of a scenario that are checked before its vehicle is loaded.
struct Checked {
    name: String,
    model: ModelKind,
    tire_model: TireModel,
    initial_speed: f64,
    duration: f64,
    step: f64,
    sub_steps: u32,
    record_every: u64,
    linearization_speed: Option<f64>,
    steps: u64,
    profiles: Profiles,
    steering_at: SteeringAt,
}

/// The initial speed: the plant's ±100 m/s (360 km/h, beyond which no tire data holds).
const INITIAL_SPEED: Range = (-100.0, 100.0, "m/s");
/// V_0 of the linear models: from 1 m/s (their slips divide by it) to the plant's 100 m/s.
const LINEARIZATION_SPEED: Range = (1.0, 100.0, "m/s");
/// The longest plant step \[s\]: the plant's own limit.
pub const MAX_STEP: f64 = 0.1;
/// A pedal segment's total drive torque at the wheels: a car's 2e3-5e3 N m, a truck's 1e5.
const DRIVE_TORQUE: Range = (-1e6, 1e6, "N m");

fn positive(field: &str, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be positive, got {v}")))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be zero or positive, got {v}")))
    }
}

fn finite(field: &str, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be a finite number, got {v}")))
    }
}

/// `v` rounded to 12 significant digits, for suggestions without float noise.
fn tidy(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(11 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}

fn is_linear(model: ModelKind) -> bool {
    matches!(
        model,
        ModelKind::LinearThreeDof | ModelKind::LinearFourteenDof
    )
}

impl Scenario {
    /// Reads, validates and resolves a scenario file, and loads its vehicle (each file at most
    /// [`plant::params::MAX_INPUT_FILE_BYTES`]).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = files::read(FileKind::Scenario, path)?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and validates scenario text; `file` names it in errors, and its directory is the
    /// base of the relative paths inside.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, ScenarioError> {
        let raw: ScenarioFile = files::parse(FileKind::Scenario, file, text)?;
        let fail = |kind: ErrorKind| FileError::new(FileKind::Scenario, file, kind);
        let invalid = |e: FieldError| fail(ErrorKind::Invalid(e));
        let base = file.parent().unwrap_or(Path::new(""));
        let vehicle_file = base.join(&raw.vehicle);
        // The scenario's own fields first: the events, the delays and the controller's period
        // are checked against the duration and the step, which must be valid to do so (a NaN
        // duration is `duration`, not the first event that is "not within the run").
        let checked = Self::check_fields(&raw).map_err(invalid)?;
        let events = events::events(&raw.event, checked.duration).map_err(invalid)?;
        let obstacle = closed_loop::obstacle(raw.obstacle).map_err(invalid)?;
        let delay = delay::delay(raw.delay.as_ref(), checked.step).map_err(invalid)?;
        let (controller, controller_file, loaded) = closed_loop::controller(
            base,
            raw.controller.as_deref(),
            raw.controller_file.as_deref(),
        )
        .map_err(fail)?;

        let vehicle = VehicleParams::from_file(&vehicle_file)
            .map_err(|source| FileError::named(FileKind::Scenario, file, "vehicle", source))?;
        let mut profiles = checked.profiles;
        if checked.steering_at == SteeringAt::SteeringWheel {
            profiles.steering =
                road_wheel_steering(profiles.steering, &vehicle, raw.steering.as_ref())
                    .map_err(invalid)?;
        }
        let scenario = Self {
            file: file.to_path_buf(),
            name: checked.name,
            model: checked.model,
            tire_model: checked.tire_model,
            vehicle_file,
            vehicle,
            initial_speed: checked.initial_speed,
            duration: checked.duration,
            step: checked.step,
            sub_steps: checked.sub_steps,
            record_every: checked.record_every,
            linearization_speed: checked.linearization_speed,
            steps: checked.steps,
            profiles,
            closed_loop: LoopSpec {
                controller,
                controller_file,
                loaded,
                events,
                obstacle,
                delay,
            },
            modified: None,
            replayed_timing: None,
            replayed_stop: None,
        };
        scenario.check_against_vehicle().map_err(invalid)?;
        scenario.check_controller_period().map_err(invalid)?;
        Ok(scenario)
    }

    /// Replaces the scenario's controller (the command line's `--controller`).
    pub fn with_controller(mut self, kind: ControllerKind) -> Result<Self, ScenarioError> {
        if kind != ControllerKind::None && self.closed_loop.loaded.is_none() {
            return Err(FileError::invalid(
                FileKind::Scenario,
                &self.file,
                invalid(
                    "controller_file",
                    format!(
                        "--controller {} needs a controller file in the scenario, e.g. \
                         controller_file = \"../controllers/fourteen_dof.toml\"",
                        kind.name()
                    ),
                ),
            ));
        }
        self.closed_loop.controller = kind;
        Ok(self)
    }

    /// Replaces the scenario's `[delay]` with these sensor and actuator delays in seconds (no
    /// jitter), checked as the file's would be.
    pub fn with_delay(self, sensor: f64, actuator: f64) -> Result<Self, ScenarioError> {
        self.with_jittery_actuator(sensor, actuator, 0.0, None)
    }

    /// Replaces the scenario's `[delay]` with these sensor and actuator delays and an actuator
    /// jitter of up to `actuator_jitter` seconds drawn from `seed` (a seeded model of a bus),
    /// checked as the file's would be.
    pub fn with_jittery_actuator(
        mut self,
        sensor: f64,
        actuator: f64,
        actuator_jitter: f64,
        seed: Option<u64>,
    ) -> Result<Self, ScenarioError> {
        let table = DelayTable {
            sensor,
            actuator,
            sensor_jitter: 0.0,
            actuator_jitter,
            seed,
        };
        self.closed_loop.delay = delay::delay(Some(&table), self.step)
            .map_err(|e| FileError::invalid(FileKind::Scenario, &self.file, e))?;
        self.modified = Some(if actuator_jitter > 0.0 {
            format!(
                "delay set to {sensor} s (sensor), {actuator} s (actuator) and up to \
                 {actuator_jitter} s of actuator jitter"
            )
        } else {
            format!("delay set to {sensor} s (sensor), {actuator} s (actuator)")
        });
        Ok(self)
    }

    /// Plant steps per control period: the controller file's period, or 1 for the driver
    /// alone (the `none` controller, or no controller file), whose request then reaches the
    /// plant at every step.
    pub fn control_ratio(&self) -> u64 {
        match (&self.closed_loop.loaded, self.closed_loop.controller) {
            (_, ControllerKind::None) | (None, _) => 1,
            (Some(l), _) => (l.config.period / self.step).round().max(1.0) as u64,
        }
    }

    /// The controller's period must be a whole number of plant steps.
    fn check_controller_period(&self) -> Result<(), FieldError> {
        if let Some(l) = &self.closed_loop.loaded
            && controller::config::whole_multiple(l.config.period, self.step).is_none_or(|n| n < 1)
        {
            return Err(invalid(
                "controller_file",
                format!(
                    "the controller's period of {} s is not a whole number of plant steps of {} \
                     s: make the step divide the period",
                    l.config.period, self.step
                ),
            ));
        }
        Ok(())
    }

    /// Checks every field that does not need the vehicle.
    fn check_fields(raw: &ScenarioFile) -> Result<Checked, FieldError> {
        if raw.name.trim().is_empty() {
            return Err(invalid("name", "must not be empty"));
        }
        if raw.vehicle.as_os_str().is_empty() {
            return Err(invalid(
                "vehicle",
                "must name a vehicle file, e.g. \"../vehicles/thesis.toml\"",
            ));
        }
        let initial_speed = in_range("initial_speed", raw.initial_speed, INITIAL_SPEED)?;
        let duration = positive("duration", raw.duration)?;
        let step = positive("step", raw.step)?;
        if step > MAX_STEP {
            return Err(invalid(
                "step",
                format!("must be at most {MAX_STEP} s, got {}", shown(step)),
            ));
        }
        let sub_steps = raw.sub_steps.unwrap_or(1);
        if !(1..=MAX_SUB_STEPS).contains(&sub_steps) {
            return Err(invalid(
                "sub_steps",
                format!("must be from 1 to {MAX_SUB_STEPS}, got {sub_steps}"),
            ));
        }
        let record_every = raw.record_every.unwrap_or(1);
        if record_every == 0 {
            return Err(invalid("record_every", "must be at least 1, got 0"));
        }

        let ratio = duration / step;
        // Finite inputs: the ratio is finite or +inf, never NaN.
        if ratio.round() > MAX_STEPS as f64 {
            return Err(invalid(
                "step",
                format!(
                    "{duration} s in steps of {step} s is {ratio:.0} steps, more than the limit of \
                     {MAX_STEPS}: use a larger step or a shorter duration"
                ),
            ));
        }
        let steps = ratio.round() as u64;
        if steps == 0 {
            return Err(invalid(
                "duration",
                format!("{duration} s is shorter than one step of {step} s"),
            ));
        }
        if (steps as f64 * step - duration).abs() > 1e-9 * duration {
            return Err(invalid(
                "duration",
                format!(
                    "{duration} s is not a whole number of steps of {step} s ({ratio} steps): use \
                     {} s or {} s",
                    tidy(ratio.floor() * step),
                    tidy(ratio.ceil() * step)
                ),
            ));
        }

        let tire_model = match (raw.tire_model, raw.model) {
            (None, _) => TireModel::MagicFormula,
            (Some(t), ModelKind::FourteenDof) => t,
            (Some(_), m) => {
                return Err(invalid(
                    "tire_model",
                    format!(
                        "is used only by model = \"fourteen_dof\" (the other models have linear \
                         tires); remove it for model = \"{}\"",
                        m.name()
                    ),
                ));
            }
        };
        let linearization_speed = match raw.linearization_speed {
            None => None,
            Some(v) if is_linear(raw.model) => {
                Some(in_range("linearization_speed", v, LINEARIZATION_SPEED)?)
            }
            Some(_) => {
                return Err(invalid(
                    "linearization_speed",
                    format!(
                        "is used only by the linear models (linear_three_dof, \
                         linear_fourteen_dof); remove it for model = \"{}\"",
                        raw.model.name()
                    ),
                ));
            }
        };

        let (steering, steering_at) = match &raw.steering {
            None => (Steering::None, SteeringAt::RoadWheels),
            Some(t) => steering(t)?,
        };
        let mut segments = Vec::with_capacity(raw.pedal.len());
        for (i, p) in raw.pedal.iter().enumerate() {
            segments.push(pedal_segment(i, p)?);
        }

        Ok(Checked {
            name: raw.name.clone(),
            model: raw.model,
            tire_model,
            initial_speed,
            duration,
            step,
            sub_steps,
            record_every,
            linearization_speed,
            steps,
            profiles: Profiles {
                steering,
                pedal: Pedal::new(segments),
            },
            steering_at,
        })
    }

    /// Checks what depends on the vehicle: the brake requests against the brakes' limit.
    fn check_against_vehicle(&self) -> Result<(), FieldError> {
        let max = self.vehicle.low_speed.max_brake_torque;
        for (i, s) in self.profiles.pedal.segments().iter().enumerate() {
            let per_wheel = 0.25 * s.brake_torque;
            if per_wheel > max {
                return Err(invalid(
                    format!("pedal[{i}].brake_torque"),
                    format!(
                        "{} N m split over four wheels is {per_wheel} N m per wheel, more than the \
                         vehicle's low_speed.max_brake_torque of {max} N m per wheel: ask for at \
                         most {} N m",
                        s.brake_torque,
                        4.0 * max
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The driver's request at time `t` from the scenario's profiles.
    pub fn driver_at(&self, t: f64) -> DriverRequest {
        let (brake, drive) = self.profiles.pedal.torques(t);
        DriverRequest {
            front_steer: self.profiles.steering.angle(t),
            drive_torque: drive,
            brake_torque: brake,
        }
    }

    /// The plant configuration of this scenario.
    pub fn plant_config(&self) -> PlantConfig {
        PlantConfig {
            model: self.model,
            tire_model: self.tire_model,
            step: self.step,
            sub_steps: self.sub_steps,
            initial_speed: self.initial_speed,
            linearization_speed: self.linearization_speed,
        }
    }

    /// The name of the tire law in use, for reports: the 14-DOF model's choice, or "linear".
    pub fn tire_model_name(&self) -> &'static str {
        match (self.model, self.tire_model) {
            (ModelKind::FourteenDof, TireModel::MagicFormula) => "magic_formula",
            _ => "linear",
        }
    }
}

/// A profile given at the steering wheel turned into road-wheel angles by the vehicle's ratio;
/// the road-wheel angle must stay within [`MAX_STEER_DEG`].
fn road_wheel_steering(
    at_wheel: Steering,
    vehicle: &VehicleParams,
    table: Option<&SteeringTable>,
) -> Result<Steering, FieldError> {
    let ratio = vehicle.steering.ratio;
    let road = at_wheel.scaled(1.0 / ratio);
    if road.max_abs_angle() > MAX_STEER_DEG.to_radians() {
        let field = match table.and_then(|t| t.amplitude_deg) {
            Some(_) => "steering.amplitude_deg",
            None => "steering.amplitude",
        };
        return Err(invalid(
            field,
            format!(
                "{}° at the steering wheel is {}° of road-wheel angle with the vehicle's \
                 steering.ratio of {ratio}, more than {MAX_STEER_DEG}°",
                tidy(at_wheel.max_abs_angle().to_degrees()),
                tidy(road.max_abs_angle().to_degrees()),
            ),
        ));
    }
    Ok(road)
}

/// The driver's steering of a `[steering]` table, and where it is given (road wheels or the
/// steering wheel); each kind refuses the fields it does not use.
fn steering(t: &SteeringTable) -> Result<(Steering, SteeringAt), FieldError> {
    let at = t.at.unwrap_or_default();
    let steering = match t.kind {
        SteeringKind::None => {
            unused_of(
                t,
                &[
                    ("amplitude", t.amplitude.is_some()),
                    ("amplitude_deg", t.amplitude_deg.is_some()),
                    ("start", t.start.is_some()),
                    ("period", t.period.is_some()),
                    ("ramp", t.ramp.is_some()),
                    ("frequency", t.frequency.is_some()),
                    ("dwell", t.dwell.is_some()),
                    ("at", t.at.is_some()),
                ],
            )?;
            Steering::None
        }
        SteeringKind::Sine => {
            unused_of(
                t,
                &[
                    ("ramp", t.ramp.is_some()),
                    ("frequency", t.frequency.is_some()),
                    ("dwell", t.dwell.is_some()),
                ],
            )?;
            let amplitude = steering_amplitude(t, at)?;
            let start = non_negative("steering.start", required(t, "start", t.start)?)?;
            let period = positive("steering.period", required(t, "period", t.period)?)?;
            Steering::Sine {
                amplitude,
                start,
                period,
            }
        }
        SteeringKind::Step => {
            unused_of(
                t,
                &[
                    ("period", t.period.is_some()),
                    ("frequency", t.frequency.is_some()),
                    ("dwell", t.dwell.is_some()),
                ],
            )?;
            let amplitude = steering_amplitude(t, at)?;
            let start = non_negative("steering.start", required(t, "start", t.start)?)?;
            let ramp = non_negative("steering.ramp", t.ramp.unwrap_or(0.0))?;
            Steering::Step {
                amplitude,
                start,
                ramp,
            }
        }
        SteeringKind::SineWithDwell => sine_with_dwell(t, at)?,
    };
    Ok((steering, at))
}

/// The first of `fields` given (the flag true), refused as unused by the table's kind.
fn unused_of(t: &SteeringTable, fields: &[(&str, bool)]) -> Result<(), FieldError> {
    match fields.iter().find(|(_, given)| *given) {
        Some((field, _)) => Err(invalid(
            format!("steering.{field}"),
            format!("is not used by kind = \"{}\"; remove it", t.kind.name()),
        )),
        None => Ok(()),
    }
}

/// `v`, which the table's kind requires.
fn required(t: &SteeringTable, field: &str, v: Option<f64>) -> Result<f64, FieldError> {
    v.ok_or_else(|| {
        invalid(
            format!("steering.{field}"),
            format!("is required for kind = \"{}\"", t.kind.name()),
        )
    })
}

/// The amplitude \[rad\], given as `amplitude` \[rad\] or `amplitude_deg` \[deg\] (one of them),
/// within the largest angle of where it is given.
fn steering_amplitude(t: &SteeringTable, at: SteeringAt) -> Result<f64, FieldError> {
    let (max_deg, where_) = match at {
        SteeringAt::RoadWheels => (MAX_STEER_DEG, "road-wheel angle"),
        SteeringAt::SteeringWheel => (MAX_STEERING_WHEEL_DEG, "steering-wheel angle"),
    };
    match (t.amplitude, t.amplitude_deg) {
        (Some(rad), None) => {
            finite("steering.amplitude", rad)?;
            if rad.abs() > max_deg.to_radians() {
                return Err(invalid(
                    "steering.amplitude",
                    format!(
                        "{rad} rad is more than {max_deg}° of {where_} (note: `amplitude` is \
                         in radians, `amplitude_deg` in degrees)"
                    ),
                ));
            }
            Ok(rad)
        }
        (None, Some(deg)) => {
            finite("steering.amplitude_deg", deg)?;
            if deg.abs() > max_deg {
                return Err(invalid(
                    "steering.amplitude_deg",
                    format!("{deg}° is more than {max_deg}° of {where_}"),
                ));
            }
            Ok(deg.to_radians())
        }
        (Some(_), Some(_)) => Err(invalid(
            "steering.amplitude",
            "give either `amplitude` [rad] or `amplitude_deg` [deg], not both",
        )),
        (None, None) => Err(invalid(
            "steering.amplitude",
            format!(
                "kind = \"{}\" needs `amplitude` [rad] or `amplitude_deg` [deg]",
                t.kind.name()
            ),
        )),
    }
}

/// FMVSS 126's sine with dwell: amplitude, start, a frequency and a dwell within what a driver
/// or a steering robot does.
fn sine_with_dwell(t: &SteeringTable, at: SteeringAt) -> Result<Steering, FieldError> {
    unused_of(
        t,
        &[("period", t.period.is_some()), ("ramp", t.ramp.is_some())],
    )?;
    let amplitude = steering_amplitude(t, at)?;
    let start = non_negative("steering.start", required(t, "start", t.start)?)?;
    let frequency = positive("steering.frequency", required(t, "frequency", t.frequency)?)?;
    if frequency > MAX_STEERING_FREQUENCY {
        return Err(invalid(
            "steering.frequency",
            format!(
                "must be at most {MAX_STEERING_FREQUENCY} Hz (a driver or a steering \
                 robot reaches some 2-5 Hz; FMVSS 126 uses 0.7), got {frequency}"
            ),
        ));
    }
    let dwell = non_negative("steering.dwell", required(t, "dwell", t.dwell)?)?;
    if dwell > MAX_DWELL {
        return Err(invalid(
            "steering.dwell",
            format!("must be at most {MAX_DWELL} s (FMVSS 126 uses 0.5), got {dwell}"),
        ));
    }
    Ok(Steering::SineWithDwell {
        amplitude,
        start,
        frequency,
        dwell,
    })
}

/// The highest frequency of a sine with dwell \[Hz\]: a steering robot's some 5 Hz, doubled.
const MAX_STEERING_FREQUENCY: f64 = 10.0;
/// The longest dwell of a sine with dwell \[s\]: FMVSS 126 holds for 0.5 s.
const MAX_DWELL: f64 = 100.0;

fn pedal_segment(i: usize, p: &PedalTable) -> Result<PedalSegment, FieldError> {
    let field = |name: &str| format!("pedal[{i}].{name}");
    let start = non_negative(&field("start"), p.start)?;
    let end = match p.end {
        None => f64::INFINITY,
        Some(end) => {
            let end = finite(&field("end"), end)?;
            if end <= start {
                return Err(invalid(
                    field("end"),
                    format!("must be after `start` ({start} s), got {end}"),
                ));
            }
            end
        }
    };
    let brake_torque = non_negative(&field("brake_torque"), p.brake_torque)?;
    let drive_torque = in_range(&field("drive_torque"), p.drive_torque, DRIVE_TORQUE)?;
    Ok(PedalSegment {
        start,
        end,
        brake_torque,
        drive_torque,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
name = "t"
model = "fourteen_dof"
vehicle = "../vehicles/thesis.toml"
initial_speed = 15.0
duration = 2.0
step = 0.0005
"#;

    fn scenario_path() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/test.toml")
    }

    fn load(extra: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml_str(&format!("{BASE}{extra}"), &scenario_path())
    }

    fn invalid_field(extra: &str) -> String {
        match load(extra) {
            Err(FileError {
                kind: ErrorKind::Invalid(FieldError { field, .. }),
                ..
            }) => field,
            other => panic!("expected an invalid field, got {other:?}"),
        }
    }

    #[test]
    fn defaults() {
        let s = load("").unwrap();
        assert_eq!(s.steps, 4000);
        assert_eq!(s.sub_steps, 1);
        assert_eq!(s.record_every, 1);
        assert_eq!(s.tire_model, TireModel::MagicFormula);
        assert_eq!(s.profiles, Profiles::default());
    }

    #[test]
    fn steering_kinds() {
        let s = load("[steering]\nkind = \"sine\"\namplitude = 0.05\nstart = 1.0\nperiod = 2.0\n")
            .unwrap();
        assert_eq!(
            s.profiles.steering,
            Steering::Sine {
                amplitude: 0.05,
                start: 1.0,
                period: 2.0
            }
        );
        let s = load("[steering]\nkind = \"none\"\n").unwrap();
        assert_eq!(s.profiles.steering, Steering::None);
        assert_eq!(
            invalid_field("[steering]\nkind = \"none\"\nstart = 1.0\n"),
            "steering.start"
        );
        assert_eq!(
            invalid_field(
                "[steering]\nkind = \"sine\"\namplitude = 0.1\namplitude_deg = 3.0\n\
                 start = 1.0\nperiod = 1.0\n"
            ),
            "steering.amplitude"
        );
        assert_eq!(
            invalid_field("[steering]\nkind = \"sine\"\namplitude_deg = 3.0\nstart = 1.0\n"),
            "steering.period"
        );
        assert_eq!(
            invalid_field(
                "[steering]\nkind = \"sine\"\namplitude_deg = 3.0\nstart = 1.0\nperiod = -1.0\n"
            ),
            "steering.period"
        );
        assert_eq!(
            invalid_field("[steering]\nkind = \"step\"\namplitude_deg = 90.0\nstart = 1.0\n"),
            "steering.amplitude_deg"
        );
        assert_eq!(
            invalid_field(
                "[steering]\nkind = \"step\"\namplitude = 0.1\nstart = 1.0\nperiod = 1.0\n"
            ),
            "steering.period"
        );
    }

    #[test]
    fn steering_given_at_the_steering_wheel_goes_through_the_ratio() {
        // thesis.toml's steering.ratio is 16: 160° at the wheel is 10° at the road wheels.
        let s = load(
            "[steering]\nkind = \"sine_with_dwell\"\namplitude_deg = 160.0\nstart = 1.0\n\
             frequency = 0.7\ndwell = 0.5\nat = \"steering_wheel\"\n",
        )
        .unwrap();
        match s.profiles.steering {
            Steering::SineWithDwell {
                amplitude,
                frequency,
                dwell,
                ..
            } => {
                assert!((amplitude - 10f64.to_radians()).abs() < 1e-15);
                assert_eq!((frequency, dwell), (0.7, 0.5));
            }
            other => panic!("expected a sine with dwell, got {other:?}"),
        }
        let s = load("[steering]\nkind = \"step\"\namplitude_deg = 8.0\nstart = 1.0\n").unwrap();
        assert_eq!(s.profiles.steering.max_abs_angle(), 8f64.to_radians());
        // 800° at the wheel is 50° at the road wheels: refused, naming both.
        let err = load(
            "[steering]\nkind = \"step\"\namplitude_deg = 800.0\nstart = 1.0\n\
             at = \"steering_wheel\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("field `steering.amplitude_deg`"), "{err}");
        assert!(err.contains("50° of road-wheel angle"), "{err}");
        assert_eq!(
            invalid_field(
                "[steering]\nkind = \"sine_with_dwell\"\namplitude_deg = 3.0\nstart = 1.0\n\
                 frequency = 0.7\n"
            ),
            "steering.dwell"
        );
        assert_eq!(
            invalid_field(
                "[steering]\nkind = \"sine\"\namplitude_deg = 3.0\nstart = 1.0\nperiod = 1.0\n\
                 dwell = 0.5\n"
            ),
            "steering.dwell"
        );
        assert_eq!(
            invalid_field("[steering]\nkind = \"none\"\nat = \"steering_wheel\"\n"),
            "steering.at"
        );
    }

    #[test]
    fn pedal_segments() {
        let s = load(
            "[[pedal]]\nstart = 1.0\nend = 2.0\nbrake_torque = 800.0\n\
             [[pedal]]\nstart = 0.0\ndrive_torque = 100.0\n",
        )
        .unwrap();
        assert_eq!(s.profiles.pedal.segments().len(), 2);
        assert_eq!(s.profiles.pedal.segments()[1].end, f64::INFINITY);
        assert_eq!(
            invalid_field("[[pedal]]\nstart = 2.0\nend = 1.0\n"),
            "pedal[0].end"
        );
        assert_eq!(
            invalid_field("[[pedal]]\nstart = 0.0\n[[pedal]]\nstart = 1.0\nbrake_torque = -5.0\n"),
            "pedal[1].brake_torque"
        );
        // 4 × 2000 N m is the thesis vehicle's limit.
        assert!(load("[[pedal]]\nstart = 0.0\nbrake_torque = 8000.0\n").is_ok());
        assert_eq!(
            invalid_field("[[pedal]]\nstart = 0.0\nbrake_torque = 8001.0\n"),
            "pedal[0].brake_torque"
        );
    }

    #[test]
    fn model_specific_keys() {
        assert_eq!(
            invalid_field("linearization_speed = 10.0\n"),
            "linearization_speed"
        );
        let text = BASE.replace("fourteen_dof", "three_dof");
        let err = Scenario::from_toml_str(
            &format!("{text}tire_model = \"linear\"\n"),
            &scenario_path(),
        );
        assert!(matches!(
            err,
            Err(FileError { kind: ErrorKind::Invalid(FieldError { field, .. }), .. })
                if field == "tire_model"
        ));
        let text = BASE.replace("fourteen_dof", "linear_fourteen_dof");
        let s = Scenario::from_toml_str(
            &format!("{text}linearization_speed = 12.0\n"),
            &scenario_path(),
        )
        .unwrap();
        assert_eq!(s.plant_config().linearization_speed, Some(12.0));
        assert_eq!(s.tire_model_name(), "linear");
    }

    #[test]
    fn duration_must_be_whole_steps() {
        let text = BASE.replace("duration = 2.0", "duration = 2.0001");
        let err = Scenario::from_toml_str(&text, &scenario_path()).unwrap_err();
        assert!(err.to_string().contains("whole number of steps"), "{err}");
        let text = BASE.replace("step = 0.0005", "step = 1e-9");
        let err = Scenario::from_toml_str(&text, &scenario_path()).unwrap_err();
        assert!(err.to_string().contains("field `step`"), "{err}");
    }

    #[test]
    fn a_delay_line_too_long_for_memory_is_refused_by_field_not_aborted() {
        // 1 s of sensor delay at a 1e-8 s step is 1e8 samples of several hundred bytes: tens of
        // GB, which an allocation would abort the process for.
        let text = BASE
            .replace("duration = 2.0", "duration = 0.5")
            .replace("step = 0.0005", "step = 1e-8");
        let err =
            Scenario::from_toml_str(&format!("{text}[delay]\nsensor = 1.0\n"), &scenario_path())
                .unwrap_err();
        match &err {
            FileError {
                kind: ErrorKind::Invalid(FieldError { field, reason }),
                ..
            } => {
                assert_eq!(field, "delay.sensor");
                assert!(reason.contains("use a larger step"), "{reason}");
            }
            other => panic!("expected an invalid field, got {other:?}"),
        }
        let err = Scenario::from_toml_str(
            &format!("{text}[delay]\nactuator = 1.0\n"),
            &scenario_path(),
        )
        .unwrap_err();
        assert!(err.to_string().contains("field `delay.actuator`"), "{err}");
    }

    #[test]
    fn parse_errors_name_the_file() {
        let err = load("colour = \"red\"\n").unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.starts_with(&scenario_path().display().to_string()),
            "{msg}"
        );
        assert!(msg.contains("colour"), "{msg}");
        let err = Scenario::from_toml_str(&BASE.replace("15.0", "\"fast\""), &scenario_path());
        assert!(matches!(
            err,
            Err(FileError {
                kind: ErrorKind::Parse(_),
                ..
            })
        ));
    }

    #[test]
    fn vehicle_errors() {
        let text = BASE.replace("thesis.toml", "nope.toml");
        let err = Scenario::from_toml_str(&text, &scenario_path()).unwrap_err();
        assert!(
            matches!(&err.kind, ErrorKind::Named { field, source }
                if field == "vehicle" && matches!(source.kind, ErrorKind::Io(_))),
            "{err:?}"
        );
        assert!(err.to_string().contains("field `vehicle`"), "{err}");
        assert!(err.to_string().contains("nope.toml"), "{err}");
    }
}
