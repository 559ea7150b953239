//! The closed loop of a scenario: which controller drives, the events that change the plant's
//! secrets during the run (actuator effectiveness, road grip), an optional obstacle, and the
//! measures of how well the car followed what the driver asked.
//!
//! # The reference and the measures
//! The driver's intention is the reference yaw rate of (3.2), r_ref = δ_in V_x/(L + K_us V_x²),
//! with K_us of the controller file's vehicle model (or, without a controller file, of the
//! scenario's vehicle), never friction-limited here, so that every controller is measured
//! against the same request. The *reference path* integrates ψ_ref = ∫ r_ref dt and moves along
//! it at the car's actual speed: Ẋ_ref = V cos ψ_ref, Ẏ_ref = V sin ψ_ref. So it is the path the
//! driver asked for, driven at the speed the car really has.
//! - `lateral_deviation`: the car's offset from the reference position, across the reference
//!   heading, −sin ψ_ref (X − X_ref) + cos ψ_ref (Y − Y_ref) [m].
//! - `yaw_rate_rms_error`: √(mean (r − r_ref)²) over the whole run [rad/s].
//! - `spun`: |β| above 15° at any time, or the heading more than 45° off ψ_ref.
//! - `obstacle_cleared`: no contact point of the car (the four wheels at (x_i, y_i)) ever inside
//!   the obstacle's box.
//!
//! # Events
//! An event acts from the first step whose time t_k = k·step is at or after its `time`. The
//! controller is never told (SPEC section 5: no oracle).

use crate::run::Secrets;
use crate::scenario::ScenarioError;
use controller::{Chapter, ControllerConfig, ControllerKind, ControllerModel, LoadedController};
use plant::signals::{STATE_LEN, WHEELS, idx};
use plant::{Effectiveness, ModelKind, TruthState, VehicleParams};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Which actuator an effectiveness event changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Actuator {
    /// Steering angle.
    Steer,
    /// Drive torque.
    Torque,
    /// Active suspension force.
    Suspension,
}

/// What an event does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind {
    /// The actuators of `wheels` act with `factor` times their command.
    Effectiveness {
        /// The actuator.
        actuator: Actuator,
        /// Which wheels (1..4).
        wheels: [bool; WHEELS],
        /// The effectiveness, in [0, 1].
        factor: f64,
    },
    /// The road's grip under `wheels` becomes these factors (`None`: unchanged).
    Grip {
        /// Which wheels (1..4).
        wheels: [bool; WHEELS],
        /// Longitudinal grip factor.
        longitudinal: Option<f64>,
        /// Lateral grip factor.
        lateral: Option<f64>,
    },
}

/// An event at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// When [s].
    pub time: f64,
    /// What.
    pub kind: EventKind,
}

/// A box the car must not touch: x in [x_min, x_max], y in [y_min, y_max] (global frame) [m].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// [m].
    pub x_min: f64,
    /// [m].
    pub x_max: f64,
    /// [m].
    pub y_min: f64,
    /// [m].
    pub y_max: f64,
}

impl Obstacle {
    /// [x_min, x_max, y_min, y_max] [m].
    pub fn bounds(&self) -> [f64; 4] {
        [self.x_min, self.x_max, self.y_min, self.y_max]
    }
}

/// An event as written in the scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct EventTable {
    time: f64,
    kind: String,
    wheels: Vec<i64>,
    actuator: Option<Actuator>,
    factor: Option<f64>,
    longitudinal: Option<f64>,
    lateral: Option<f64>,
}

/// The closed-loop part of a scenario.
#[derive(Debug, Clone)]
pub struct LoopSpec {
    /// The controller.
    pub controller: ControllerKind,
    /// The controller file, resolved against the scenario's directory.
    pub controller_file: Option<PathBuf>,
    /// The loaded controller file.
    pub loaded: Option<LoadedController>,
    /// Events in time order.
    pub events: Vec<Event>,
    /// The obstacle, if any.
    pub obstacle: Option<Obstacle>,
    /// Simulated sensor and actuator delays (none by default).
    pub delay: Delay,
}

/// Simulated dead times inside the lock-step ([`crate::delay`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Delay {
    /// Sensor delay \[s\].
    pub sensor: f64,
    /// Actuator delay \[s\].
    pub actuator: f64,
    /// Sensor delay in plant steps, n_s.
    pub sensor_steps: u64,
    /// Actuator delay in plant steps, n_a.
    pub actuator_steps: u64,
    /// Sensor jitter: the largest extra delay \[s\].
    pub sensor_jitter: f64,
    /// Actuator jitter: the largest extra delay \[s\].
    pub actuator_jitter: f64,
    /// Sensor jitter in plant steps.
    pub sensor_jitter_steps: u64,
    /// Actuator jitter in plant steps.
    pub actuator_jitter_steps: u64,
    /// Seed of the jitter.
    pub seed: u64,
}

/// The `[delay]` table as written in the scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DelayTable {
    #[serde(default)]
    pub(crate) sensor: f64,
    #[serde(default)]
    pub(crate) actuator: f64,
    #[serde(default)]
    pub(crate) sensor_jitter: f64,
    #[serde(default)]
    pub(crate) actuator_jitter: f64,
    pub(crate) seed: Option<u64>,
}

/// Longest delay a scenario may ask for \[s\].
pub const MAX_DELAY: f64 = 1.0;

/// Checks the `[delay]` table against the plant step.
pub(crate) fn delay(table: Option<&DelayTable>, step: f64) -> Result<Delay, FieldError> {
    let Some(t) = table else {
        return Ok(Delay::default());
    };
    let steps = |field: &str, v: f64| -> Result<u64, FieldError> {
        let field = format!("delay.{field}");
        if !(v.is_finite() && (0.0..=MAX_DELAY).contains(&v)) {
            return Err((
                field,
                format!("must be a delay in seconds from 0 to {MAX_DELAY}, got {v}"),
            ));
        }
        if !(step.is_finite() && step > 0.0) {
            // The step itself is refused with its own field.
            return Ok(0);
        }
        controller::config::whole_multiple(v, step).ok_or_else(|| {
            (
                field,
                format!("{v} s is not a whole number of plant steps of {step} s"),
            )
        })
    };
    Ok(Delay {
        sensor: t.sensor,
        actuator: t.actuator,
        sensor_steps: steps("sensor", t.sensor)?,
        actuator_steps: steps("actuator", t.actuator)?,
        sensor_jitter: t.sensor_jitter,
        actuator_jitter: t.actuator_jitter,
        sensor_jitter_steps: steps("sensor_jitter", t.sensor_jitter)?,
        actuator_jitter_steps: steps("actuator_jitter", t.actuator_jitter)?,
        seed: t.seed.unwrap_or(1),
    })
}

/// The controller chapter of a plant model.
pub fn chapter(model: ModelKind) -> Chapter {
    match model {
        ModelKind::ThreeDof | ModelKind::LinearThreeDof => Chapter::ThreeDof,
        ModelKind::FourteenDof | ModelKind::LinearFourteenDof => Chapter::FourteenDof,
    }
}

type FieldError = (String, String);

fn factor(field: String, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() && (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err((field, format!("must be a factor in [0, 1], got {v}")))
    }
}

fn grip(field: String, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() && (0.0..=2.0).contains(&v) {
        Ok(v)
    } else {
        Err((
            field,
            format!("must be a grip factor in [0, 2] (1 is nominal), got {v}"),
        ))
    }
}

/// Validates the events of a scenario (`duration` for their times).
pub(crate) fn events(tables: &[EventTable], duration: f64) -> Result<Vec<Event>, FieldError> {
    let mut out = Vec::with_capacity(tables.len());
    for (n, t) in tables.iter().enumerate() {
        let f = |k: &str| format!("event[{n}].{k}");
        if !(t.time.is_finite() && t.time >= 0.0 && t.time <= duration) {
            return Err((
                f("time"),
                format!("must be within the run, 0 to {duration} s, got {}", t.time),
            ));
        }
        if t.wheels.is_empty() {
            return Err((
                f("wheels"),
                "must name at least one wheel (1 FL, 2 FR, 3 RL, 4 RR)".into(),
            ));
        }
        let mut wheels = [false; WHEELS];
        for &w in &t.wheels {
            if !(1..=4).contains(&w) {
                return Err((
                    f("wheels"),
                    format!("wheels are 1 (front left) to 4 (rear right), got {w}"),
                ));
            }
            wheels[(w - 1) as usize] = true;
        }
        let unused = |k: &str| {
            Err((
                f(k),
                format!("is not used by kind = \"{}\"; remove it", t.kind),
            ))
        };
        let kind = match t.kind.as_str() {
            "effectiveness" => {
                if t.longitudinal.is_some() {
                    return unused("longitudinal");
                }
                if t.lateral.is_some() {
                    return unused("lateral");
                }
                let actuator = t.actuator.ok_or_else(|| {
                    (
                        f("actuator"),
                        "is required: \"steer\", \"torque\" or \"suspension\"".to_string(),
                    )
                })?;
                let v = t.factor.ok_or_else(|| {
                    (
                        f("factor"),
                        "is required (1 is healthy, 0.1 is 10 %)".to_string(),
                    )
                })?;
                EventKind::Effectiveness {
                    actuator,
                    wheels,
                    factor: factor(f("factor"), v)?,
                }
            }
            "grip" => {
                if t.actuator.is_some() {
                    return unused("actuator");
                }
                if t.factor.is_some() {
                    return unused("factor");
                }
                if t.longitudinal.is_none() && t.lateral.is_none() {
                    return Err((
                        f("lateral"),
                        "a grip event needs `longitudinal`, `lateral` or both".into(),
                    ));
                }
                EventKind::Grip {
                    wheels,
                    longitudinal: t
                        .longitudinal
                        .map(|v| grip(f("longitudinal"), v))
                        .transpose()?,
                    lateral: t.lateral.map(|v| grip(f("lateral"), v)).transpose()?,
                }
            }
            other => {
                return Err((
                    f("kind"),
                    format!("must be \"effectiveness\" or \"grip\", got \"{other}\""),
                ));
            }
        };
        out.push(Event { time: t.time, kind });
    }
    // Stable: events at the same time act in the order written.
    out.sort_by(|a, b| a.time.total_cmp(&b.time));
    Ok(out)
}

/// Validates an obstacle.
pub(crate) fn obstacle(o: Option<Obstacle>) -> Result<Option<Obstacle>, FieldError> {
    let Some(o) = o else { return Ok(None) };
    for (k, v) in [
        ("x_min", o.x_min),
        ("x_max", o.x_max),
        ("y_min", o.y_min),
        ("y_max", o.y_max),
    ] {
        if !v.is_finite() {
            return Err((
                format!("obstacle.{k}"),
                format!("must be a finite number, got {v}"),
            ));
        }
    }
    if o.x_min >= o.x_max {
        return Err((
            "obstacle.x_max".into(),
            format!("must be more than x_min ({}), got {}", o.x_min, o.x_max),
        ));
    }
    if o.y_min >= o.y_max {
        return Err((
            "obstacle.y_max".into(),
            format!("must be more than y_min ({}), got {}", o.y_min, o.y_max),
        ));
    }
    Ok(Some(o))
}

/// Resolves the controller of a scenario: the kind (the scenario's, unless overridden) and the
/// controller file, which the adaptive and baseline controllers need.
pub(crate) fn controller(
    file: &str,
    base: &Path,
    kind: Option<&str>,
    controller_file: Option<&Path>,
) -> Result<(ControllerKind, Option<PathBuf>, Option<LoadedController>), ScenarioError> {
    let invalid = |field: &str, reason: String| ScenarioError::Invalid {
        file: file.to_string(),
        field: field.to_string(),
        reason,
    };
    let kind = match kind {
        None => ControllerKind::None,
        Some(k) => ControllerKind::from_name(k).ok_or_else(|| {
            invalid(
                "controller",
                format!(
                    "must be \"adaptive\", \"baseline\", \"none\", or a comparator \
                     (\"adaptive_frozen\", \"wls\", \"baseline_fixed\"), got \"{k}\""
                ),
            )
        })?,
    };
    let (path, loaded) = match controller_file {
        None => (None, None),
        Some(p) => {
            let path = base.join(p);
            let loaded = ControllerConfig::from_file(&path)
                .map_err(|e| invalid("controller_file", e.to_string()))?;
            (Some(path), Some(loaded))
        }
    };
    if kind != ControllerKind::None && loaded.is_none() {
        return Err(invalid(
            "controller_file",
            format!(
                "controller = \"{}\" needs a controller file, e.g. controller_file = \
                 \"../controllers/fourteen_dof.toml\"",
                kind.name()
            ),
        ));
    }
    Ok((kind, path, loaded))
}

impl LoopSpec {
    /// Applies to `secrets` the events that fall due at time `t` (those at index `next..`),
    /// returning the index of the first event still to come.
    pub fn apply_events(&self, secrets: &mut Secrets, t: f64, mut next: usize) -> usize {
        while let Some(e) = self.events.get(next) {
            if e.time > t {
                break;
            }
            match e.kind {
                EventKind::Effectiveness {
                    actuator,
                    wheels,
                    factor,
                } => {
                    let eff: &mut Effectiveness = &mut secrets.effectiveness;
                    let target = match actuator {
                        Actuator::Steer => &mut eff.steer,
                        Actuator::Torque => &mut eff.wheel_torque,
                        Actuator::Suspension => &mut eff.suspension,
                    };
                    for i in 0..WHEELS {
                        if wheels[i] {
                            target[i] = factor;
                        }
                    }
                }
                EventKind::Grip {
                    wheels,
                    longitudinal,
                    lateral,
                } => {
                    for i in 0..WHEELS {
                        if wheels[i] {
                            if let Some(v) = longitudinal {
                                secrets.grip[i][0] = v;
                            }
                            if let Some(v) = lateral {
                                secrets.grip[i][1] = v;
                            }
                        }
                    }
                }
            }
            next += 1;
        }
        next
    }
}

/// Side slip above which a car has spun [rad] (15°).
pub const SPIN_SIDE_SLIP: f64 = 15.0 * std::f64::consts::PI / 180.0;
/// Heading error above which a car has spun [rad] (45°).
pub const SPIN_HEADING: f64 = 45.0 * std::f64::consts::PI / 180.0;

/// The driver's reference and the measures of how well the car followed it.
#[derive(Debug, Clone)]
pub struct Tracker {
    wheelbase: f64,
    understeer_gradient: f64,
    contact: [(f64, f64); WHEELS],
    obstacle: Option<Obstacle>,
    /// r_ref at the last observation [rad/s].
    pub yaw_rate_ref: f64,
    /// ψ_ref [rad].
    pub yaw_ref: f64,
    /// X_ref [m].
    pub x_ref: f64,
    /// Y_ref [m].
    pub y_ref: f64,
    /// The last lateral deviation [m].
    pub lateral_deviation: f64,
    sum_sq: f64,
    samples: u64,
    /// max |lateral deviation| [m].
    pub max_lateral_deviation: f64,
    /// max |ψ − ψ_ref| [rad].
    pub max_heading_error: f64,
    /// Whether the car spun.
    pub spun: bool,
    hit: bool,
}

impl Tracker {
    /// A tracker whose reference uses the understeer gradient of `model_params` (the controller
    /// file's vehicle, or the scenario's) for the chapter of `model`.
    pub fn new(model_params: &VehicleParams, model: ModelKind, obstacle: Option<Obstacle>) -> Self {
        let m = ControllerModel::new(model_params, chapter(model));
        let g = &model_params.geometry;
        Self {
            wheelbase: g.wheelbase,
            understeer_gradient: m.understeer_gradient,
            contact: std::array::from_fn(|i| (g.x(i), g.y(i))),
            obstacle,
            yaw_rate_ref: 0.0,
            yaw_ref: 0.0,
            x_ref: 0.0,
            y_ref: 0.0,
            lateral_deviation: 0.0,
            sum_sq: 0.0,
            samples: 0,
            max_lateral_deviation: 0.0,
            max_heading_error: 0.0,
            spun: false,
            hit: false,
        }
    }

    /// r_ref for the driver's front steering and the car's speed (3.2).
    pub fn reference(&self, front_steer: f64, vx: f64) -> f64 {
        front_steer * vx / (self.wheelbase + self.understeer_gradient * vx * vx)
    }

    /// Starts the reference at the car's initial pose.
    pub fn start(&mut self, truth: &TruthState, front_steer: f64) {
        let s = &truth.state;
        self.x_ref = s[idx::X];
        self.y_ref = s[idx::Y];
        self.yaw_ref = s[idx::YAW];
        self.yaw_rate_ref = self.reference(front_steer, s[idx::VX]);
        self.observe_state(&truth.state, truth.side_slip());
    }

    /// Advances the reference over a step of `dt` during which the driver steered `front_steer`,
    /// and measures the car's state at the end of it.
    pub fn step(&mut self, truth: &TruthState, front_steer: f64, dt: f64) {
        let s = &truth.state;
        let speed = s[idx::VX].hypot(s[idx::VY]);
        // Midpoint rule for the heading over the step: the same r_ref acts over the step.
        let r = self.reference(front_steer, s[idx::VX]);
        let mid = self.yaw_ref + 0.5 * r * dt;
        self.x_ref += speed * mid.cos() * dt;
        self.y_ref += speed * mid.sin() * dt;
        self.yaw_ref += r * dt;
        self.yaw_rate_ref = r;
        self.observe_state(&truth.state, truth.side_slip());
    }

    fn observe_state(&mut self, s: &[f64; STATE_LEN], side_slip: f64) {
        let (sin, cos) = self.yaw_ref.sin_cos();
        self.lateral_deviation = -sin * (s[idx::X] - self.x_ref) + cos * (s[idx::Y] - self.y_ref);
        self.max_lateral_deviation = self.max_lateral_deviation.max(self.lateral_deviation.abs());
        let heading = (s[idx::YAW] - self.yaw_ref).abs();
        self.max_heading_error = self.max_heading_error.max(heading);
        if side_slip.abs() > SPIN_SIDE_SLIP || heading > SPIN_HEADING {
            self.spun = true;
        }
        let e = s[idx::R] - self.yaw_rate_ref;
        self.sum_sq += e * e;
        self.samples += 1;
        if let Some(o) = self.obstacle {
            let (sy, cy) = s[idx::YAW].sin_cos();
            for (x, y) in self.contact {
                let gx = s[idx::X] + cy * x - sy * y;
                let gy = s[idx::Y] + sy * x + cy * y;
                if (o.x_min..=o.x_max).contains(&gx) && (o.y_min..=o.y_max).contains(&gy) {
                    self.hit = true;
                }
            }
        }
    }

    /// √(mean (r − r_ref)²) over the observations [rad/s].
    pub fn yaw_rate_rms_error(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            (self.sum_sq / self.samples as f64).sqrt()
        }
    }

    /// Whether the obstacle was cleared (`None` without an obstacle).
    pub fn obstacle_cleared(&self) -> Option<bool> {
        self.obstacle.map(|_| !self.hit)
    }
}
