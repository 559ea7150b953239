//! The resolved run crosses the process boundary as bytes: every shipped scenario, and scenarios
//! changed in memory as the studies change them, must come back equal to the last bit, or the
//! plant and controller processes would build something other than what the supervisor
//! validated.

use simulation::scenario::{Scenario, resolved};
use std::path::Path;

fn shipped() -> Vec<Scenario> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            out.push(Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}")));
        }
    }
    assert!(
        out.len() >= 11,
        "the eight thesis cases and three model checks"
    );
    out
}

/// Equality is structural (`PartialEq` on every field, f64 by value); comparing the encodings
/// too catches a NaN or a signed zero that `==` would let pass.
fn round_trips(s: &Scenario) {
    let bytes = resolved::encode(s).unwrap();
    let back = resolved::decode(&bytes).unwrap();
    assert_eq!(&back, s, "{}", s.name);
    assert_eq!(resolved::encode(&back).unwrap(), bytes, "{}", s.name);
}

#[test]
fn every_shipped_scenario_round_trips_exactly() {
    for s in shipped() {
        round_trips(&s);
    }
}

#[test]
fn scenarios_changed_in_memory_round_trip_with_their_changes() {
    for s in shipped() {
        let mut v = s.clone().with_delay(0.002, 0.001).unwrap();
        v.vehicle.mass.sprung *= 1.2;
        // An irrational-looking factor, as a noise draw gives, to exercise every mantissa bit.
        if let Some(l) = &mut v.closed_loop.loaded {
            l.model.inertia.yaw *= 1.0 + 0.1 * std::f64::consts::FRAC_1_SQRT_2;
            l.config.adaptive.loop_delay = l.config.period * 2.0;
        }
        round_trips(&v);
        assert_ne!(v, s);
    }
}

#[test]
fn damaged_or_oversized_bytes_are_errors_not_panics() {
    let s = &shipped()[0];
    let bytes = resolved::encode(s).unwrap();
    for cut in [0, 1, bytes.len() / 2, bytes.len() - 1] {
        assert!(resolved::decode(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    let mut flipped = bytes.clone();
    flipped[0] ^= 0xff;
    assert!(resolved::decode(&flipped).is_err());
    let huge = vec![0u8; resolved::MAX_RESOLVED_BYTES + 1];
    assert!(matches!(
        resolved::decode(&huge),
        Err(resolved::ResolvedError::TooLarge { .. })
    ));
}
