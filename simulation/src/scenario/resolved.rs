//! The resolved run as bytes: the whole [`Scenario`] (its vehicle, its controller file and model,
//! the driver's profiles, the events, the delays, and every change made in memory, such as a
//! sensitivity study's mass or noise) encoded once by the supervisor and decoded by the plant
//! and the controller processes, so that they build exactly what the supervisor validated,
//! without reading a file again.
//!
//! The encoding is CBOR (`ciborium`): self-describing, so the vehicle file's internally tagged
//! `powertrain` table round-trips, and exact for every `f64` (infinities included: a pedal
//! segment without an end lasts forever).
//!
//! # Examples
//! ```
//! use simulation::scenario::{Scenario, resolved};
//! let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
//!     .join("../scenarios/14dof_20ms_combined_fault.toml");
//! let mut s = Scenario::from_file(&file).unwrap();
//! s.vehicle.mass.sprung *= 1.2; // a change no file holds
//! let bytes = resolved::encode(&s).unwrap();
//! assert_eq!(resolved::decode(&bytes).unwrap(), s);
//! ```

use super::Scenario;

/// The largest resolved run a process accepts \[bytes\]: a scenario with its vehicle and controller
/// is a few kilobytes; thousands of events stay far below this.
pub const MAX_RESOLVED_BYTES: usize = 16 << 20;

/// Why a resolved run could not be encoded or decoded.
#[derive(Debug, thiserror::Error)]
pub enum ResolvedError {
    /// The scenario could not be encoded.
    #[error("cannot encode the resolved run: {0}")]
    Encode(String),
    /// The bytes are not a resolved run of this version.
    #[error("cannot decode the resolved run ({len} bytes): {message}")]
    Decode {
        /// How many bytes were given.
        len: usize,
        /// The decoder's reason.
        message: String,
    },
    /// More bytes than [`MAX_RESOLVED_BYTES`].
    #[error("the resolved run is {len} bytes, more than the limit of {MAX_RESOLVED_BYTES}")]
    TooLarge {
        /// The resolved run's length in bytes.
        len: usize,
    },
}

/// The scenario as CBOR bytes, refused when longer than [`MAX_RESOLVED_BYTES`].
pub fn encode(scenario: &Scenario) -> Result<Vec<u8>, ResolvedError> {
    let mut out = Vec::with_capacity(8192);
    ciborium::into_writer(scenario, &mut out).map_err(|e| ResolvedError::Encode(e.to_string()))?;
    if out.len() > MAX_RESOLVED_BYTES {
        return Err(ResolvedError::TooLarge { len: out.len() });
    }
    Ok(out)
}

/// The scenario of `bytes` (from [`encode`]).
pub fn decode(bytes: &[u8]) -> Result<Scenario, ResolvedError> {
    if bytes.len() > MAX_RESOLVED_BYTES {
        return Err(ResolvedError::TooLarge { len: bytes.len() });
    }
    ciborium::from_reader(bytes).map_err(|e| ResolvedError::Decode {
        len: bytes.len(),
        message: e.to_string(),
    })
}
