//! How the command line names its enumerated values, and the checks of the values shared by
//! several subcommands.
//!
//! Every enumerated option parses into its type here, by the names the type itself gives (its
//! `name()`), so that `--help` lists the possible values, a bad value gets clap's message with
//! them, and a handler receives the typed value. The supervisor's own enums implement
//! [`ValueEnum`]; the enums of the crates below it (which know nothing of clap, and whose
//! traits the supervisor may not implement for them) are read by [`choice`].
//!
//! # Examples
//! ```
//! use clap::Parser;
//! use controller::ControllerKind;
//! use supervisor::cli::{Cli, Command};
//! let cli = Cli::try_parse_from(["supervisor", "sensitivity", "s.toml", "--out", "o"]).unwrap();
//! let Command::Sensitivity(args) = cli.command else { unreachable!() };
//! assert_eq!(args.study.controllers, [ControllerKind::Adaptive, ControllerKind::Baseline]);
//! let err = Cli::try_parse_from(["supervisor", "sensitivity", "s.toml", "--out", "o",
//!     "--controllers", "adaptive,pid"]).unwrap_err().to_string();
//! assert!(err.contains("invalid value 'pid' for '--controllers <CONTROLLERS>'"), "{err}");
//! assert!(err.contains("[possible values: adaptive, adaptive_frozen, wls, baseline"), "{err}");
//! ```

use super::error::CliError;
use crate::studies::realtime::Load;
use crate::tools::controller_choice::ControllerChoice;
use crate::tools::esc::{Case, Direction};
use clap::ValueEnum;
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use controller::ControllerKind;
use plant::ModelKind;
use runtime::supervisor::Layout;
use std::time::Duration;

/// Longest duration an option takes \[s\]: 11 days, beyond any run here.
const MAX_SECONDS: f64 = 1e6;

/// A duration option: a finite number of seconds from `min` to [`MAX_SECONDS`].
pub(super) fn seconds(v: f64, option: &str, min: f64) -> Result<Duration, CliError> {
    if v.is_finite() && (min..=MAX_SECONDS).contains(&v) {
        Duration::try_from_secs_f64(v).map_err(|e| CliError::Option(format!("--{option}: {e}")))
    } else {
        Err(CliError::Option(format!(
            "--{option} must be a number of seconds from {min} to {MAX_SECONDS}, got {v}"
        )))
    }
}

/// An enum of a crate below the supervisor, named on the command line as it names itself.
pub trait Choice: Copy + Send + Sync + 'static {
    /// Every value, in the order `--help` lists them.
    const ALL: &'static [Self];
    /// The name the command line reads.
    fn name(self) -> &'static str;
}

impl Choice for ControllerKind {
    const ALL: &'static [Self] = &ControllerKind::ALL;
    fn name(self) -> &'static str {
        ControllerKind::name(&self)
    }
}

impl Choice for ModelKind {
    const ALL: &'static [Self] = &[
        ModelKind::FourteenDof,
        ModelKind::ThreeDof,
        ModelKind::LinearThreeDof,
        ModelKind::LinearFourteenDof,
    ];
    fn name(self) -> &'static str {
        ModelKind::name(&self)
    }
}

impl Choice for Layout {
    const ALL: &'static [Self] = &[Layout::Pair, Layout::Free];
    fn name(self) -> &'static str {
        Layout::name(&self)
    }
}

/// The value parser of a [`Choice`]: one of its names, listed in `--help` and in the message
/// for any other.
pub fn choice<T: Choice>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(T::ALL.iter().map(|v| v.name())).map(|name| {
        *T::ALL
            .iter()
            .find(|v| v.name() == name)
            .expect("the parser accepts only the names of ALL")
    })
}

impl ValueEnum for Case {
    fn value_variants<'a>() -> &'a [Self] {
        &Case::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()).help(self.describe()))
    }
}

impl ValueEnum for Direction {
    fn value_variants<'a>() -> &'a [Self] {
        &Direction::BOTH
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        let help = match self {
            Direction::Left => "counterclockwise first",
            Direction::Right => "clockwise first",
        };
        Some(PossibleValue::new(self.name()).help(help))
    }
}

impl ValueEnum for Load {
    fn value_variants<'a>() -> &'a [Self] {
        &Load::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        let help = match self {
            Load::Idle => "nothing else of the study runs",
            Load::Hog => "a busy thread on every core",
            Load::Monitor => "a monitor attached, reading every row",
        };
        Some(PossibleValue::new(self.name()).help(help))
    }
}

impl ValueEnum for ControllerChoice {
    fn value_variants<'a>() -> &'a [Self] {
        ControllerChoice::all()
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names clap reads are the names the types read and write elsewhere.
    #[test]
    fn every_value_parses_by_its_own_name() {
        for c in Case::ALL {
            assert_eq!(Case::from_str(c.name(), false), Ok(c));
            assert_eq!(Case::from_name(c.name()), Some(c));
        }
        for d in Direction::BOTH {
            assert_eq!(Direction::from_str(d.name(), false), Ok(d));
        }
        for l in Load::ALL {
            assert_eq!(Load::from_str(l.name(), false), Ok(l));
            assert_eq!(Load::parse(l.name()), Some(l));
        }
        for c in ControllerChoice::all() {
            assert_eq!(ControllerChoice::from_str(c.name(), false).as_ref(), Ok(c));
            assert_eq!(ControllerChoice::parse(c.name()).as_ref(), Some(c));
        }
        for k in <Layout as Choice>::ALL {
            assert_eq!(Layout::parse(k.name()), Some(*k));
        }
        for k in <ControllerKind as Choice>::ALL {
            assert_eq!(ControllerKind::from_name(k.name()), Some(*k));
        }
    }
}
