//! The closed loop of a scenario: which controller drives (and its file), the events, the
//! obstacle and the simulated delays.

use super::delay::Delay;
use super::events::Event;
use super::field::{FieldError, Range, in_range};
use crate::step::Secrets;
use controller::{Chapter, ControllerConfig, ControllerKind, LoadedController};
use files::ErrorKind;
use plant::ModelKind;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A box the car must not touch: x in [x_min, x_max], y in [y_min, y_max], all in metres in the
/// global frame (that of X and Y in the trace); no wheel's contact point may enter it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// The box's smallest x.
    pub x_min: f64,
    /// The box's largest x, more than `x_min`.
    pub x_max: f64,
    /// The box's smallest y.
    pub y_min: f64,
    /// The box's largest y, more than `y_min`.
    pub y_max: f64,
}

impl Obstacle {
    /// [x_min, x_max, y_min, y_max] \[m\].
    pub fn bounds(&self) -> [f64; 4] {
        [self.x_min, self.x_max, self.y_min, self.y_max]
    }
}

/// The closed-loop part of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopSpec {
    /// Which controller closes the loop: the scenario's `controller` or its command-line
    /// override; `none` when neither names one.
    pub controller: ControllerKind,
    /// The controller file, resolved against the scenario's directory.
    pub controller_file: Option<PathBuf>,
    /// The controller file and its vehicle model, loaded once (`None` without a file).
    pub loaded: Option<LoadedController>,
    /// Events in time order.
    pub events: Vec<Event>,
    /// The obstacle, if any.
    pub obstacle: Option<Obstacle>,
    /// Simulated sensor and actuator delays (none by default).
    pub delay: Delay,
}

/// The controller chapter of a plant model.
pub fn chapter(model: ModelKind) -> Chapter {
    match model {
        ModelKind::ThreeDof | ModelKind::LinearThreeDof => Chapter::ThreeDof,
        ModelKind::FourteenDof | ModelKind::LinearFourteenDof => Chapter::FourteenDof,
    }
}

/// An obstacle's coordinates: within 1000 km of the start (the thesis' box is 80 m ahead; at the
/// plant's top speed of 100 m/s a run takes almost three hours to get that far).
const OBSTACLE_COORDINATE: Range = (-1e6, 1e6, "m");

/// Validates an obstacle.
pub(crate) fn obstacle(o: Option<Obstacle>) -> Result<Option<Obstacle>, FieldError> {
    let Some(o) = o else { return Ok(None) };
    for (k, v) in [
        ("x_min", o.x_min),
        ("x_max", o.x_max),
        ("y_min", o.y_min),
        ("y_max", o.y_max),
    ] {
        in_range(&format!("obstacle.{k}"), v, OBSTACLE_COORDINATE)?;
    }
    if o.x_min >= o.x_max {
        return Err(FieldError::new(
            "obstacle.x_max",
            format!("must be more than x_min ({}), got {}", o.x_min, o.x_max),
        ));
    }
    if o.y_min >= o.y_max {
        return Err(FieldError::new(
            "obstacle.y_max",
            format!("must be more than y_min ({}), got {}", o.y_min, o.y_max),
        ));
    }
    Ok(Some(o))
}

/// Resolves the controller of a scenario: the kind (the scenario's, unless overridden) and the
/// controller file, which the adaptive and baseline controllers need.
pub(crate) fn controller(
    base: &Path,
    kind: Option<&str>,
    controller_file: Option<&Path>,
) -> Result<(ControllerKind, Option<PathBuf>, Option<LoadedController>), ErrorKind> {
    let invalid = |field: &str, reason: String| ErrorKind::Invalid(FieldError::new(field, reason));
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
            let loaded = ControllerConfig::from_file(&path).map_err(|e| ErrorKind::Named {
                field: "controller_file".into(),
                source: Box::new(e),
            })?;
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
    pub fn apply_events(&self, secrets: &mut Secrets, t: f64, next: usize) -> usize {
        super::events::apply(&self.events, secrets, t, next)
    }
}
