//! Events: what changes the plant's secrets during a run (actuator effectiveness, road grip).
//!
//! An event acts from the first step whose time t_k = k·step is at or after its `time`. The
//! controller is never told (SPEC section 5: no oracle).

use super::field::FieldError;
use crate::step::Secrets;
use plant::Effectiveness;
use plant::signals::WHEELS;
use serde::{Deserialize, Serialize};

/// Which actuator an effectiveness event changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum EventKind {
    /// The actuators of `wheels` act with `factor` times their command.
    Effectiveness {
        /// Which of the wheels' actuators the factor scales.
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
        /// The new longitudinal grip factor, in [0, 2] (1 is nominal).
        longitudinal: Option<f64>,
        /// The new lateral grip factor, in [0, 2] (1 is nominal).
        lateral: Option<f64>,
    },
}

/// An event at a time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// When it acts \[s\], within the run: from the first step whose t_k is at or after it.
    pub time: f64,
    /// What it changes: an actuator's effectiveness or the road's grip.
    pub kind: EventKind,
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

fn factor(field: String, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() && (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(FieldError::new(
            field,
            format!("must be a factor in [0, 1], got {v}"),
        ))
    }
}

fn grip(field: String, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() && (0.0..=2.0).contains(&v) {
        Ok(v)
    } else {
        Err(FieldError::new(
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
            return Err(FieldError::new(
                f("time"),
                format!("must be within the run, 0 to {duration} s, got {}", t.time),
            ));
        }
        if t.wheels.is_empty() {
            return Err(FieldError::new(
                f("wheels"),
                "must name at least one wheel (1 FL, 2 FR, 3 RL, 4 RR)",
            ));
        }
        let mut wheels = [false; WHEELS];
        for &w in &t.wheels {
            if !(1..=4).contains(&w) {
                return Err(FieldError::new(
                    f("wheels"),
                    format!("wheels are 1 (front left) to 4 (rear right), got {w}"),
                ));
            }
            wheels[(w - 1) as usize] = true;
        }
        let unused = |k: &str| {
            Err(FieldError::new(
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
                    FieldError::new(
                        f("actuator"),
                        "is required: \"steer\", \"torque\" or \"suspension\"".to_string(),
                    )
                })?;
                let v = t.factor.ok_or_else(|| {
                    FieldError::new(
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
                    return Err(FieldError::new(
                        f("lateral"),
                        "a grip event needs `longitudinal`, `lateral` or both",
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
                return Err(FieldError::new(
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

/// Applies to `secrets` the events of `events` that fall due at time `t` (those at index
/// `next..`), returning the index of the first event still to come.
pub fn apply(events: &[Event], secrets: &mut Secrets, t: f64, mut next: usize) -> usize {
    while let Some(e) = events.get(next) {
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
