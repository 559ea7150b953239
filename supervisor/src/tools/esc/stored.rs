//! The test's results as JSON, for a sweep's case file (`supervisor sweep esc`): serde's
//! remote definitions of the criteria's types ([`super::criteria`] stays free of serde), and
//! numbers that may not be finite (a criterion of a run that went wrong) kept as text, since
//! JSON has no NaN. Read back, every number has its bits (serde_json's `float_roundtrip`).

use super::criteria::{Limits, Metrics, Verdict};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A number, or its text when it is not finite.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Number {
    Finite(f64),
    Text(String),
}

impl Number {
    fn of(v: f64) -> Self {
        if v.is_finite() {
            Number::Finite(v)
        } else {
            Number::Text(v.to_string())
        }
    }

    fn value<E: serde::de::Error>(self) -> Result<f64, E> {
        match self {
            Number::Finite(v) => Ok(v),
            Number::Text(t) => t
                .parse()
                .map_err(|_| E::custom(format!("not a number: {t:?}"))),
        }
    }
}

/// `f64` that may be NaN or infinite.
pub mod float {
    use super::*;

    /// Serializes `v`.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        Number::of(*v).serialize(s)
    }

    /// Deserializes what [`serialize`] wrote.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Number::deserialize(d)?.value()
    }
}

/// `Option<f64>` whose value may be NaN or infinite.
pub mod float_option {
    use super::*;

    /// Serializes `v`.
    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        v.map(Number::of).serialize(s)
    }

    /// Deserializes what [`serialize`] wrote.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Option::<Number>::deserialize(d)?
            .map(Number::value)
            .transpose()
    }
}

/// [`Limits`] as JSON.
#[derive(Serialize, Deserialize)]
#[serde(remote = "Limits")]
pub struct LimitsDef {
    #[serde(with = "float")]
    displacement: f64,
}

/// [`Metrics`] as JSON.
#[derive(Serialize, Deserialize)]
#[serde(remote = "Metrics")]
struct MetricsDef {
    #[serde(with = "float")]
    direction: f64,
    #[serde(with = "float")]
    beginning_of_steer: f64,
    #[serde(with = "float")]
    completion_of_steer: f64,
    #[serde(with = "float")]
    first_peak_yaw_rate: f64,
    #[serde(with = "float")]
    first_peak_time: f64,
    #[serde(with = "float")]
    ratio_1_00: f64,
    #[serde(with = "float")]
    ratio_1_75: f64,
    #[serde(with = "float")]
    displacement: f64,
}

/// [`Verdict`] as JSON.
#[derive(Serialize, Deserialize)]
#[serde(remote = "Verdict")]
struct VerdictDef {
    yaw_1_00: bool,
    yaw_1_75: bool,
    displacement: Option<bool>,
}

/// A run's criteria and verdict, or why there are none.
#[derive(Serialize, Deserialize)]
enum Judged {
    Judged {
        #[serde(with = "MetricsDef")]
        metrics: Metrics,
        #[serde(with = "VerdictDef")]
        verdict: Verdict,
    },
    Failed(String),
}

/// A run's `Result<(Metrics, Verdict), String>`.
pub mod outcome {
    use super::*;

    /// Serializes `v`.
    pub fn serialize<S: Serializer>(
        v: &Result<(Metrics, Verdict), String>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        match v {
            Ok((metrics, verdict)) => Judged::Judged {
                metrics: *metrics,
                verdict: *verdict,
            },
            Err(e) => Judged::Failed(e.clone()),
        }
        .serialize(s)
    }

    /// Deserializes what [`serialize`] wrote.
    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Result<(Metrics, Verdict), String>, D::Error> {
        Ok(match Judged::deserialize(d)? {
            Judged::Judged { metrics, verdict } => Ok((metrics, verdict)),
            Judged::Failed(e) => Err(e),
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::tools::esc::Direction;
    use crate::tools::esc::criteria::{Metrics, Verdict};
    use crate::tools::esc::series::RunResult;
    use std::path::PathBuf;

    /// A run's numbers come back from JSON with their bits, a NaN and an infinity included
    /// (JSON has neither), and a failed run with its reason.
    #[test]
    fn a_run_comes_back_from_json_bit_for_bit() {
        let metrics = Metrics {
            direction: -1.0,
            beginning_of_steer: 1.0 / 3.0,
            completion_of_steer: 0.1 + 0.2,
            first_peak_yaw_rate: f64::INFINITY,
            first_peak_time: 2.225073858507201e-308,
            ratio_1_00: f64::NAN,
            ratio_1_75: 0.30000000000000004,
            displacement: 1.7976931348623157e308,
        };
        let verdict = Verdict {
            yaw_1_00: false,
            yaw_1_75: true,
            displacement: None,
        };
        let judged = RunResult {
            direction: Direction::Right,
            k: 2.5,
            amplitude_deg: 40.0,
            outcome: Ok((metrics, verdict)),
            max_side_slip_deg: f64::NAN,
            path_offset_m: Some(f64::NEG_INFINITY),
            zeroing_onset_held: Some(true),
            dir: PathBuf::from("runs/adaptive/regulation/right/k02.50"),
        };
        let failed = RunResult {
            outcome: Err("the run failed: spun".into()),
            path_offset_m: None,
            // NaN is no NaN's equal: the failed run compares whole.
            max_side_slip_deg: 0.0,
            ..judged.clone()
        };
        let text = serde_json::to_string(&[&judged, &failed]).unwrap();
        let back: Vec<RunResult> = serde_json::from_str(&text).unwrap();
        let bits = |m: &Metrics| {
            [
                m.direction,
                m.beginning_of_steer,
                m.completion_of_steer,
                m.first_peak_yaw_rate,
                m.first_peak_time,
                m.ratio_1_00,
                m.ratio_1_75,
                m.displacement,
            ]
            .map(f64::to_bits)
        };
        let Ok((m, v)) = &back[0].outcome else {
            panic!("{:?}", back[0].outcome)
        };
        assert_eq!(bits(m), bits(&metrics));
        assert_eq!(*v, verdict);
        assert!(back[0].max_side_slip_deg.is_nan());
        assert_eq!(back[0].path_offset_m, Some(f64::NEG_INFINITY));
        assert_eq!(back[1], failed);
    }
}
