//! Hostile controller files (issue 12): every number has a plausibility range and an impossible
//! one is refused by its own field; the file is read with a size limit.

use controller::{ControllerConfig, ControllerConfigError};
use files::{ErrorKind, FieldError};

const FILES: [(&str, &str); 2] = [
    (
        "three_dof.toml",
        include_str!("../../controllers/three_dof.toml"),
    ),
    (
        "fourteen_dof.toml",
        include_str!("../../controllers/fourteen_dof.toml"),
    ),
];

/// The dotted name and line index of every numeric `key = value` of a TOML text.
fn numeric_fields(text: &str) -> Vec<(String, usize)> {
    let mut table = String::new();
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let t = line.split('#').next().unwrap().trim();
        if t.starts_with('[') {
            table = t.trim_matches(['[', ']']).to_string();
            continue;
        }
        let Some((key, value)) = t.split_once('=') else {
            continue;
        };
        if value.trim().parse::<f64>().is_ok() {
            let key = key.trim();
            out.push((
                if table.is_empty() {
                    key.to_string()
                } else {
                    format!("{table}.{key}")
                },
                n,
            ));
        }
    }
    out
}

fn with_line(text: &str, n: usize, value: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            if i == n {
                let key = line.split('=').next().unwrap();
                format!("{key}= {value}\n")
            } else {
                format!("{line}\n")
            }
        })
        .collect()
}

#[test]
fn every_number_of_a_controller_file_has_a_range_and_an_impossible_one_names_its_field() {
    for (name, text) in FILES {
        let fields = numeric_fields(text);
        assert!(fields.len() > 60, "{name}: {}", fields.len());
        for (field, n) in fields {
            for value in ["1e308", "-1e308", "nan", "inf", "-inf"] {
                let bad = with_line(text, n, value);
                match ControllerConfig::from_toml_str(&bad, "c.toml") {
                    Err(
                        e @ ControllerConfigError {
                            kind: ErrorKind::Invalid(_),
                            ..
                        },
                    ) => {
                        let msg = e.to_string();
                        assert!(
                            msg.starts_with(&format!("c.toml: field `{field}`: ")),
                            "{name}: {field} = {value}: {msg}"
                        );
                    }
                    other => panic!("{name}: {field} = {value}: {other:?}"),
                }
            }
            for value in ["0.0", "-0.0", "5e-324", "-5e-324"] {
                let bad = with_line(text, n, value);
                match ControllerConfig::from_toml_str(&bad, "c.toml") {
                    Ok(_) => {}
                    Err(ControllerConfigError {
                        kind:
                            ErrorKind::Invalid(FieldError {
                                field: got, reason, ..
                            }),
                        ..
                    }) => {
                        // A group's init is checked against its bound: a bound of zero is the
                        // bound's own error, but a tiny bound makes the init the one outside.
                        let ok =
                            got == field || (field.ends_with(".bound") && got.ends_with(".init"));
                        assert!(ok, "{name}: {field} = {value}: `{got}`: {reason}");
                    }
                    Err(e) => panic!("{name}: {field} = {value}: {e}"),
                }
            }
        }
    }
}

#[test]
fn a_range_error_states_the_range() {
    let text = FILES[1].1;
    let bad = text.replace("kp = 400000.0", "kp = 1e12");
    let msg = ControllerConfig::from_toml_str(&bad, "c.toml")
        .unwrap_err()
        .to_string();
    assert_eq!(
        msg,
        "c.toml: field `pitch.kp`: must be from 0 to 1e9, got 1e12"
    );
    let bad = text.replace("am = -1.0e7", "am = -5e-324");
    let msg = ControllerConfig::from_toml_str(&bad, "c.toml")
        .unwrap_err()
        .to_string();
    assert_eq!(
        msg,
        "c.toml: field `adaptive.am`: must be from -1e9 to -1e-6, got -5e-324"
    );
}

#[test]
fn a_controller_file_is_read_with_a_size_limit() {
    let msg = ControllerConfig::from_file("/dev/zero")
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("/dev/zero: cannot read the controller file: ") && msg.contains("1 MiB"),
        "{msg}"
    );
}
