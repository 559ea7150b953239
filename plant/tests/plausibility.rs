//! Hostile vehicle files (issue 12): every number has a plausibility range and an impossible one
//! is refused by its own field; files are read with a size limit; the models do not panic on
//! non-finite bounds, and the stability check names the parameter and never suggests more
//! sub-steps than the plant accepts.

use files::{ErrorKind, FieldError};
use plant::params::{MAX_INPUT_FILE_BYTES, read_input_file};
use plant::{ModelKind, ParamsError, Plant, PlantConfig, PlantInput, VehicleParams};

const VEHICLES: [(&str, &str); 3] = [
    ("thesis.toml", include_str!("../../vehicles/thesis.toml")),
    (
        "c2_three_dof.toml",
        include_str!("../../vehicles/c2_three_dof.toml"),
    ),
    (
        "c3_fourteen_dof.toml",
        include_str!("../../vehicles/c3_fourteen_dof.toml"),
    ),
];
const THESIS: &str = VEHICLES[0].1;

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

/// `text` with line `n`'s value replaced by `value`.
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

/// The thesis file with `field` set to `value`.
fn thesis_with(field: &str, value: &str) -> String {
    let (_, n) = numeric_fields(THESIS)
        .into_iter()
        .find(|(f, _)| f == field)
        .unwrap_or_else(|| panic!("{field} is not in the thesis file"));
    with_line(THESIS, n, value)
}

fn invalid_field(text: &str) -> (String, String) {
    match VehicleParams::from_toml_str(text, "my_car.toml") {
        Err(
            e @ ParamsError {
                kind: ErrorKind::Invalid(_),
                ..
            },
        ) => {
            let msg = e.to_string();
            let ErrorKind::Invalid(FieldError { field, .. }) = e.kind else {
                unreachable!()
            };
            (field, msg)
        }
        other => panic!("expected an invalid field, got {other:?}"),
    }
}

#[test]
fn the_bundled_vehicles_are_plausible() {
    for (name, text) in VEHICLES {
        VehicleParams::from_toml_str(text, name).unwrap();
    }
    // The thesis file has every numeric field there is (the other two change values only).
    assert_eq!(numeric_fields(THESIS).len(), 57);
}

#[test]
fn every_number_of_a_vehicle_file_has_a_range_and_an_impossible_one_names_its_field() {
    for (name, text) in VEHICLES {
        for (field, n) in numeric_fields(text) {
            for value in ["1e308", "-1e308", "nan", "inf", "-inf"] {
                let bad = with_line(text, n, value);
                let (got, msg) = invalid_field(&bad);
                assert_eq!(got, field, "{name}: {field} = {value}: {msg}");
                assert!(
                    msg.starts_with(&format!("my_car.toml: field `{field}`: ")),
                    "{msg}"
                );
            }
            // Zero and the smallest subnormal are plausible for some fields (a drag coefficient,
            // a damper, a magic-formula coefficient); when they are not, the field is named
            // itself, or, for a coefficient of a derived quantity, the one the check names.
            for value in ["0.0", "-0.0", "5e-324"] {
                let bad = with_line(text, n, value);
                match VehicleParams::from_toml_str(&bad, "my_car.toml") {
                    Ok(_) => {}
                    Err(ParamsError {
                        kind:
                            ErrorKind::Invalid(FieldError {
                                field: got, reason, ..
                            }),
                        ..
                    }) => {
                        let derived = match field.as_str() {
                            // The peak (b1 Fz + b2) Fz is the check of b1.
                            "tire.longitudinal.b2" => "tire.longitudinal.b1",
                            _ => field.as_str(),
                        };
                        assert_eq!(got, derived, "{name}: {field} = {value}: {reason}");
                    }
                    Err(e) => panic!("{name}: {field} = {value}: {e}"),
                }
            }
        }
    }
}

#[test]
fn a_range_error_states_the_range_and_the_unit() {
    let (_, msg) = invalid_field(&thesis_with("geometry.wheel_radius", "5e-324"));
    assert_eq!(
        msg,
        "my_car.toml: field `geometry.wheel_radius`: must be from 0.05 to 2 m, got 5e-324"
    );
    let (_, msg) = invalid_field(&thesis_with("aero.drag_coefficient", "1e308"));
    assert_eq!(
        msg,
        "my_car.toml: field `aero.drag_coefficient`: must be from 0 to 5, got 1e308"
    );
    let (_, msg) = invalid_field(&thesis_with("inertia.pitch", "5e-324"));
    assert_eq!(
        msg,
        "my_car.toml: field `inertia.pitch`: must be from 0.001 to 1e7 kg m^2, got 5e-324"
    );
}

/// Issue 12: values that were accepted and made the run stop blaming state `x`, or that were
/// blamed on another field.
#[test]
fn the_issue_s_impossible_vehicles_are_refused_by_their_own_field() {
    for (field, value) in [
        ("geometry.wheel_radius", "5e-324"),
        ("aero.drag_coefficient", "1e308"),
        ("inertia.pitch", "5e-324"),
        ("tire.linear.friction", "1e308"),
        // Was blamed on `tire.longitudinal.b1` (the tire at the loads such a gravity gives).
        ("environment.gravity", "1e308"),
        ("inertia.wheel", "5e-324"),
        ("inertia.yaw", "5e-324"),
    ] {
        let (got, msg) = invalid_field(&thesis_with(field, value));
        assert_eq!(got, field, "{msg}");
    }
}

#[test]
fn a_tire_that_makes_no_sense_at_the_static_loads_names_its_coefficient() {
    // No slip stiffness: (b3 Fz² + b4 Fz) e^(−b5 Fz) is negative without b4.
    let (field, msg) = invalid_field(&thesis_with("tire.longitudinal.b4", "0.0"));
    assert_eq!(field, "tire.longitudinal.b4", "{msg}");
    // A peak longitudinal friction of 12.
    let (field, msg) = invalid_field(&thesis_with("tire.longitudinal.b2", "12250.0"));
    assert_eq!(field, "tire.longitudinal.b2", "{msg}");
    assert!(msg.contains("above 5"), "{msg}");
    // A peak lateral friction of 10.
    let (field, msg) = invalid_field(&thesis_with("tire.lateral.pdy1", "10.0"));
    assert_eq!(field, "tire.lateral.pdy1", "{msg}");
}

fn unstable_message(p: &VehicleParams, model: ModelKind) -> String {
    let cfg = PlantConfig {
        model,
        initial_speed: 15.0,
        ..PlantConfig::default()
    };
    let err = Plant::new(p, &cfg).unwrap_err();
    assert!(
        matches!(err, plant::PlantBuildError::Unstable { .. }),
        "{err:?}"
    );
    err.to_string()
}

/// Issue 12: a tiny inertia was "use at least 4294967295 sub-steps" when the plant takes at
/// most 1000. Within the ranges the stability check still refuses it, and says which
/// parameter makes the mode that stiff.
#[test]
fn a_mode_too_stiff_for_any_sub_steps_is_refused_naming_the_parameter() {
    const NONE: &str = "no number of sub-steps up to the limit of 1000";
    let cases: [(&str, f64, ModelKind, &str, &str); 5] = [
        (
            "inertia.wheel",
            1e-5,
            ModelKind::FourteenDof,
            "wheel slip and brake",
            NONE,
        ),
        (
            "inertia.wheel",
            1e-5,
            ModelKind::LinearFourteenDof,
            "linear wheel slip",
            NONE,
        ),
        (
            "inertia.yaw",
            1e-3,
            ModelKind::ThreeDof,
            "lateral tire",
            NONE,
        ),
        (
            "inertia.pitch",
            1e-3,
            ModelKind::FourteenDof,
            "body pitch",
            NONE,
        ),
        // Damped by the suspension's dampers: 739 sub-steps would do.
        (
            "inertia.roll",
            1e-3,
            ModelKind::FourteenDof,
            "body roll",
            "use at least 739 sub-steps",
        ),
    ];
    for (field, value, model, mode, advice) in cases {
        let mut p = VehicleParams::thesis();
        match field {
            "inertia.wheel" => p.inertia.wheel = value,
            "inertia.yaw" => p.inertia.yaw = value,
            "inertia.pitch" => p.inertia.pitch = value,
            "inertia.roll" => p.inertia.roll = value,
            _ => unreachable!(),
        }
        p.validate().unwrap();
        let msg = unstable_message(&p, model);
        assert!(msg.contains(mode), "{field}: {msg}");
        assert!(msg.contains(&format!("{field} = ")), "{field}: {msg}");
        assert!(msg.contains(advice), "{field}: {msg}");
        assert!(!msg.contains("4294967295"), "{msg}");
    }
    // When sub-steps would do, the message says how many.
    let cfg = PlantConfig {
        step: 0.002,
        ..PlantConfig::default()
    };
    let msg = Plant::new(&VehicleParams::thesis(), &cfg)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("use at least 4 sub-steps") && msg.contains("inertia.wheel = 2.7"),
        "{msg}"
    );
    // A rate that is not a number (parameters set in memory, past the file's checks) is
    // refused, not waved through.
    let mut p = VehicleParams::thesis();
    p.inertia.wheel = f64::NAN;
    let msg = unstable_message(&p, ModelKind::FourteenDof);
    assert!(msg.contains("no number of sub-steps"), "{msg}");
}

/// Issue 12: an infinite friction and a zero longitudinal grip made `clamp` panic with NaN
/// bounds in the 3-DOF model. The file's range refuses such a friction; the model itself, given
/// one in memory, reports the state that turns non-finite instead of panicking.
#[test]
fn non_finite_friction_caps_do_not_panic_the_three_dof_model() {
    let (field, _) = invalid_field(&thesis_with("tire.linear.friction", "1e308"));
    assert_eq!(field, "tire.linear.friction");

    let mut p = VehicleParams::thesis();
    p.tire.linear.friction = f64::INFINITY;
    let cfg = PlantConfig {
        model: ModelKind::ThreeDof,
        initial_speed: 20.0,
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(&p, &cfg).unwrap();
    let mut grip = plant.grip();
    grip[0][0] = 0.0;
    plant.set_grip(grip);
    let input = PlantInput {
        wheel_torque: [100.0; 4],
        ..PlantInput::default()
    };
    let err = plant.step(&input).unwrap_err();
    assert!(
        matches!(err.source, plant::StepFailure::NonFinite(_)),
        "{err}"
    );
}

#[test]
fn input_files_are_read_with_a_size_limit() {
    let dir = tempfile_dir();
    let big = dir.join("big.toml");
    std::fs::write(&big, vec![b'#'; MAX_INPUT_FILE_BYTES as usize + 1]).unwrap();
    let err = read_input_file(&big).unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::FileTooLarge);
    let exact = dir.join("exact.toml");
    std::fs::write(&exact, vec![b'#'; MAX_INPUT_FILE_BYTES as usize]).unwrap();
    assert_eq!(
        read_input_file(&exact).unwrap().len(),
        MAX_INPUT_FILE_BYTES as usize
    );

    // A character device reports no length and never ends.
    let msg = VehicleParams::from_file("/dev/zero")
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("/dev/zero: cannot read the vehicle file: ")
            && msg.contains("1048576 bytes")
            && msg.contains("1 MiB"),
        "{msg}"
    );

    // A FIFO fed without end.
    let fifo = dir.join("fifo.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    if made {
        let path = fifo.clone();
        let writer = std::thread::spawn(move || {
            use std::io::Write;
            let mut f = std::fs::OpenOptions::new().write(true).open(path).unwrap();
            let chunk = [b'#'; 65536];
            // Until the reader closes its end (a broken pipe).
            while f.write_all(&chunk).is_ok() {}
        });
        let msg = VehicleParams::from_file(&fifo).unwrap_err().to_string();
        assert!(msg.contains("1 MiB"), "{msg}");
        writer.join().unwrap();
    }

    let not_text = dir.join("binary.toml");
    std::fs::write(&not_text, [0xff, 0xfe, 0x00]).unwrap();
    let msg = VehicleParams::from_file(&not_text).unwrap_err().to_string();
    assert!(msg.contains("not UTF-8"), "{msg}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A fresh directory under the system's temporary directory (the plant has no tempfile).
fn tempfile_dir() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "plant-plausibility-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
