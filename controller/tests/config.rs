//! The controller files load, and bad ones give errors that name the file and the field.

use controller::ControllerConfig;
use files::ErrorKind;

fn dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../controllers")
}

#[test]
fn the_bundled_controller_files_load_with_their_vehicle_models() {
    for name in ["three_dof.toml", "fourteen_dof.toml"] {
        let loaded = ControllerConfig::from_file(dir().join(name)).unwrap();
        assert_eq!(loaded.config.adaptive.am, -1e7);
        assert!(loaded.model.mass.sprung > 0.0);
    }
}

#[test]
fn bad_controller_files_name_the_file_and_field() {
    let text = std::fs::read_to_string(dir().join("three_dof.toml")).unwrap();
    let bad = text.replace("am = -1.0e7", "am = 1.0e7");
    let err = ControllerConfig::from_toml_str(&bad, "c.toml").unwrap_err();
    assert!(matches!(err.kind, ErrorKind::Invalid(_)));
    assert!(
        err.to_string().starts_with("c.toml: field `adaptive.am`"),
        "{err}"
    );

    let bad = text.replacen("init = 0.25", "init = 0.75", 1);
    let err = ControllerConfig::from_toml_str(&bad, "c.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("adaptive.groups.traction_per_force.init"),
        "{err}"
    );

    let bad = text.replace("period = 0.001", "perod = 0.001");
    let err = ControllerConfig::from_toml_str(&bad, "c.toml")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("c.toml:") && err.contains("perod"), "{err}");

    let bad = text.replace("../vehicles/c2_three_dof.toml", "../vehicles/nope.toml");
    let path = std::env::temp_dir().join(format!(
        "controller-config-test-{}.toml",
        std::process::id()
    ));
    std::fs::write(&path, bad).unwrap();
    let err = ControllerConfig::from_file(&path).unwrap_err().to_string();
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("field `vehicle`") && err.contains("nope.toml"),
        "{err}"
    );
}

#[test]
fn the_loop_delay_is_a_whole_number_of_control_periods() {
    let text = std::fs::read_to_string(dir().join("three_dof.toml")).unwrap();
    // Absent: 0, the thesis' law.
    let c = ControllerConfig::from_toml_str(&text, "c.toml").unwrap();
    assert_eq!((c.adaptive.loop_delay, c.loop_delay_periods()), (0.0, 0));
    let with = |v: &str| text.replace("[adaptive]\n", &format!("[adaptive]\nloop_delay = {v}\n"));
    let c = ControllerConfig::from_toml_str(&with("0.005"), "c.toml").unwrap();
    assert_eq!(c.loop_delay_periods(), 5);
    for bad in ["0.0015", "-0.001", "2.5"] {
        let err = ControllerConfig::from_toml_str(&with(bad), "c.toml")
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("c.toml: field `adaptive.loop_delay`") && err.contains(bad),
            "{bad}: {err}"
        );
    }
}
