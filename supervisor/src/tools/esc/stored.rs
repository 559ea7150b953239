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
