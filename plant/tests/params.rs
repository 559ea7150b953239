//! A malformed or impossible vehicle file gives an error that names the file and the field.

use files::ErrorKind;
use plant::{ParamsError, VehicleParams};

const THESIS: &str = include_str!("../../vehicles/thesis.toml");

fn load(text: &str) -> Result<VehicleParams, ParamsError> {
    VehicleParams::from_toml_str(text, "my_car.toml")
}

/// The thesis file with one `key = value` line of `table` replaced.
fn with(table: &str, key: &str, value: &str) -> String {
    let mut out = String::new();
    let mut current = String::new();
    let mut replaced = false;
    for line in THESIS.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            current = t.trim_matches(['[', ']']).to_string();
        }
        if current == table && t.split('=').next().map(str::trim) == Some(key) {
            out.push_str(&format!("{key} = {value}\n"));
            replaced = true;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(replaced, "{table}.{key} not in the thesis file");
    out
}

#[test]
fn the_thesis_file_loads_with_spec_values() {
    let p = load(THESIS).unwrap();
    assert_eq!(p.mass.sprung, 1300.0);
    assert_eq!(p.geometry.cg_to_front_axle, 1.054);
    let n = p.static_loads();
    // N_f = m g b/(2L) + m_u g = 3982.47 N, N_r = 2982.63 N (C.1 lines 44-45).
    assert!((n[0] - 3982.4676).abs() < 1e-3 && (n[2] - 2982.6324).abs() < 1e-3);
    assert!((n.iter().sum::<f64>() - p.total_mass() * 9.81).abs() < 1e-9);
}

#[test]
fn impossible_values_name_the_file_and_field() {
    let cases = [
        ("mass", "sprung", "0.0", "mass.sprung"),
        ("mass", "unsprung", "-30.0", "mass.unsprung"),
        ("inertia", "yaw", "-1.0", "inertia.yaw"),
        (
            "geometry",
            "cg_to_front_axle",
            "2.5",
            "geometry.cg_to_front_axle",
        ),
        (
            "geometry",
            "cg_to_front_axle",
            "3.0",
            "geometry.cg_to_front_axle",
        ),
        (
            "suspension",
            "front_spring",
            "-21000.0",
            "suspension.front_spring",
        ),
        (
            "suspension",
            "rear_damper",
            "-1.0",
            "suspension.rear_damper",
        ),
        ("tire.linear", "friction", "0.0", "tire.linear.friction"),
        ("aero", "frontal_area", "nan", "aero.frontal_area"),
        ("tire.longitudinal", "b2", "-1225.0", "tire.longitudinal.b1"),
    ];
    for (table, key, value, field) in cases {
        let err = load(&with(table, key, value)).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err.kind, ErrorKind::Invalid(_)), "{msg}");
        assert!(
            msg.starts_with("my_car.toml: field `") && msg.contains(field),
            "{table}.{key} = {value}: {msg}"
        );
    }
}

#[test]
fn unknown_missing_and_mistyped_keys_name_the_file_and_key() {
    // A typo must not fall back to a default.
    let typo = THESIS.replace("front_spring =", "front_sprnig =");
    let msg = load(&typo).unwrap_err().to_string();
    assert!(
        msg.starts_with("my_car.toml:") && msg.contains("front_sprnig"),
        "{msg}"
    );

    let missing = THESIS.replace("cg_height = 0.375", "");
    let msg = load(&missing).unwrap_err().to_string();
    assert!(
        msg.contains("my_car.toml") && msg.contains("cg_height"),
        "{msg}"
    );

    let mistyped = with("mass", "sprung", "\"heavy\"");
    let msg = load(&mistyped).unwrap_err().to_string();
    assert!(
        msg.contains("my_car.toml") && msg.contains("sprung"),
        "{msg}"
    );

    let msg = load("this is not toml").unwrap_err().to_string();
    assert!(msg.starts_with("my_car.toml:"), "{msg}");

    let msg = VehicleParams::from_file("/nonexistent/car.toml")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("/nonexistent/car.toml") && msg.contains("cannot read"),
        "{msg}"
    );
}

#[test]
fn a_rear_steer_rate_limit_is_read_checked_and_optional() {
    // Absent (every bundled file): none, and the file resolves as before it existed.
    assert_eq!(load(THESIS).unwrap().steering.rear_rate_limit, None);
    let with_limit = |value: &str| {
        THESIS.replace(
            "[steering]\n",
            &format!("[steering]\nrear_rate_limit = {value}\n"),
        )
    };
    assert_eq!(
        load(&with_limit("0.7")).unwrap().steering.rear_rate_limit,
        Some(0.7)
    );
    // Zero (the wheels could never move), negative, infinite and NaN are refused by name.
    for bad in ["0.0", "-0.7", "inf", "nan", "1e9"] {
        let msg = load(&with_limit(bad)).unwrap_err().to_string();
        assert!(
            msg.starts_with("my_car.toml: field `steering.rear_rate_limit`"),
            "{bad}: {msg}"
        );
    }
}
