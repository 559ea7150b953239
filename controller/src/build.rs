//! Building a controller of a kind from a loaded controller file.

use crate::config::LoadedController;
use crate::interface::{Controller, ControllerKind, DriverOnly};
use crate::model::Chapter;

/// A controller could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerBuildError {
    /// The Lyapunov equation of the adaptive law has no usable solution.
    #[error("adaptive allocation: {0}")]
    Lyapunov(#[from] crate::lyapunov::LyapunovError),
    /// The loop delay of `adaptive.loop_delay` needs a history longer than memory allows.
    #[error("adaptive.loop_delay: {0}")]
    LoopDelay(#[from] crate::delay_line::DelayLineTooLong),
}

impl From<crate::allocation::adaptive::AdaptiveBuildError> for ControllerBuildError {
    fn from(e: crate::allocation::adaptive::AdaptiveBuildError) -> Self {
        use crate::allocation::adaptive::AdaptiveBuildError as E;
        match e {
            E::Lyapunov(e) => Self::Lyapunov(e),
            E::LoopDelay(e) => Self::LoopDelay(e),
        }
    }
}

/// Builds the controller of `kind` for a chapter from a loaded controller file.
pub fn build(
    kind: ControllerKind,
    chapter: Chapter,
    loaded: &LoadedController,
) -> Result<Box<dyn Controller + Send>, ControllerBuildError> {
    let v = &loaded.model;
    let mut c = loaded.config.clone();
    match kind {
        ControllerKind::AdaptiveFrozen => c.adaptive.adapt = false,
        ControllerKind::BaselineFixed => c.baseline.rear_steer = crate::config::RearSteerLaw::Fixed,
        _ => {}
    }
    let c = &c;
    Ok(match (kind, chapter) {
        (ControllerKind::None, _) => Box::new(DriverOnly),
        (ControllerKind::Baseline | ControllerKind::BaselineFixed, ch) => {
            Box::new(crate::baseline::Baseline::new(c, v, ch))
        }
        (ControllerKind::Wls, ch) => Box::new(crate::allocation::wls::WlsController::new(c, v, ch)),
        (ControllerKind::Adaptive | ControllerKind::AdaptiveFrozen, Chapter::ThreeDof) => {
            Box::new(crate::allocation::three_dof::AdaptiveThreeDof::new(c, v)?)
        }
        (ControllerKind::Adaptive | ControllerKind::AdaptiveFrozen, Chapter::FourteenDof) => {
            Box::new(crate::allocation::fourteen_dof::AdaptiveFourteenDof::new(
                c, v,
            )?)
        }
    })
}
