//! A controller as the studies name it on the command line: one of the controller kinds, or
//! `adaptive_delay_aware`, the adaptive law told the loop delay (`adaptive.loop_delay` of the
//! controller file).
//!
//! The delay-aware law is not a kind of its own: it is the adaptive allocation with a setting
//! changed, and only the study knows the delay to tell it (`realtime-study` the delay measured,
//! `esc` its `--loop-delay`). With no delay in the loop it is the adaptive law.
//!
//! # Examples
//! ```
//! use controller::ControllerKind;
//! use supervisor::tools::controller_choice::ControllerChoice;
//! let c = ControllerChoice::parse("adaptive_delay_aware").unwrap();
//! assert_eq!((c.kind, c.delay_aware), (ControllerKind::Adaptive, true));
//! assert_eq!(c.name(), "adaptive_delay_aware");
//! assert_eq!(ControllerChoice::parse("wls").unwrap().name(), "wls");
//! assert!(ControllerChoice::parse("fuzzy").is_none());
//! ```

use controller::ControllerKind;
use std::sync::OnceLock;

/// A controller kind, and whether the adaptive law is told the loop delay.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerChoice {
    /// The controller.
    pub kind: ControllerKind,
    /// The adaptive law told the loop delay (`adaptive_delay_aware`; only with
    /// [`ControllerKind::Adaptive`]).
    pub delay_aware: bool,
}

impl ControllerChoice {
    /// The name of the delay-aware adaptive law.
    pub const DELAY_AWARE: &'static str = "adaptive_delay_aware";

    /// Parses a controller name, or [`Self::DELAY_AWARE`].
    pub fn parse(text: &str) -> Option<Self> {
        if text == Self::DELAY_AWARE {
            return Some(Self {
                kind: ControllerKind::Adaptive,
                delay_aware: true,
            });
        }
        ControllerKind::from_name(text).map(Self::from)
    }

    /// The name [`Self::parse`] reads.
    pub fn name(&self) -> &'static str {
        if self.delay_aware {
            Self::DELAY_AWARE
        } else {
            self.kind.name()
        }
    }

    /// Every choice [`Self::parse`] reads, in report order (the delay-aware law after the
    /// adaptive one).
    pub fn all() -> &'static [ControllerChoice] {
        static ALL: OnceLock<Vec<ControllerChoice>> = OnceLock::new();
        ALL.get_or_init(|| {
            let mut all = Vec::new();
            for kind in ControllerKind::ALL {
                all.push(Self::from(kind));
                if kind == ControllerKind::Adaptive {
                    all.push(Self {
                        kind,
                        delay_aware: true,
                    });
                }
            }
            all
        })
    }
}

impl From<ControllerKind> for ControllerChoice {
    /// The controller as its file has it (not told any delay).
    fn from(kind: ControllerKind) -> Self {
        Self {
            kind,
            delay_aware: false,
        }
    }
}
