//! The closed loop over the eight thesis cases (SPEC section 6), through the supervisor's run,
//! as tests of what is physically true, not of the thesis' sentences (those are claims; the
//! docs/results-thesis.md records which reproduce).

use controller::ControllerKind;
use simulation::record::summary::Summary;
use simulation::run;
use simulation::scenario::Scenario;

use supervisor::studies::results::THESIS_CASES as CASES;

fn scenario(name: &str) -> Scenario {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml"));
    Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn run_with(name: &str, kind: ControllerKind) -> Summary {
    let s = scenario(name).with_controller(kind).unwrap();
    let out = tempfile::tempdir().unwrap();
    let report = run::run(&s, out.path()).unwrap_or_else(|e| panic!("{name} {}: {e}", kind.name()));
    assert!(report.summary.completed, "{name}");
    report.summary
}

#[test]
fn the_adaptive_allocation_never_spins_and_tracks_yaw_better_than_the_baseline() {
    for name in CASES {
        let adaptive = run_with(name, ControllerKind::Adaptive);
        let baseline = run_with(name, ControllerKind::Baseline);
        println!(
            "{name}: yaw RMS {:.4} vs {:.4} rad/s, path {:.2} vs {:.2} m, beta {:.1} vs {:.1} deg",
            adaptive.yaw_rate_rms_error,
            baseline.yaw_rate_rms_error,
            adaptive.max_lateral_deviation_m,
            baseline.max_lateral_deviation_m,
            adaptive.max_abs_side_slip_deg,
            baseline.max_abs_side_slip_deg
        );
        // Spinning is |β| > 15° or a heading 45° off the reference: far beyond the few degrees
        // of side slip a car has while it follows a lane change.
        assert!(!adaptive.spun, "{name}: the adaptive allocation spun");
        assert!(adaptive.max_abs_side_slip_deg < 15.0);
        // Better by at least a fifth: a margin that rounding, the step or a small change of a
        // gain cannot cross, where the two controllers differ in kind (the adaptive one steers
        // all four wheels and vectors torque on the yaw error; the baseline only steers the rear
        // in proportion to the driver).
        assert!(
            adaptive.yaw_rate_rms_error < 0.8 * baseline.yaw_rate_rms_error,
            "{name}: yaw RMS error adaptive {} vs baseline {}",
            adaptive.yaw_rate_rms_error,
            baseline.yaw_rate_rms_error
        );
    }
}

#[test]
fn at_20_ms_the_baseline_misses_the_drivers_path_by_clearly_more() {
    for name in ["3dof_20ms", "14dof_20ms"] {
        let adaptive = run_with(name, ControllerKind::Adaptive);
        let baseline = run_with(name, ControllerKind::Baseline);
        // "Clearly more": twice the adaptive allocation's deviation and more than a lane's half
        // width (1.5 m). The baseline's zero-side-slip rear steer is in phase at 20 m/s, so it
        // turns less than the driver asks, and the shortfall adds up along the path.
        assert!(
            baseline.max_lateral_deviation_m > 2.0 * adaptive.max_lateral_deviation_m
                && baseline.max_lateral_deviation_m > 1.5,
            "{name}: baseline {} m vs adaptive {} m",
            baseline.max_lateral_deviation_m,
            adaptive.max_lateral_deviation_m
        );
    }
}

#[test]
fn a_closed_loop_run_gives_the_same_bytes_twice() {
    let s = scenario("14dof_20ms_combined_fault");
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run::run(&s, a.path()).unwrap();
    run::run(&s, b.path()).unwrap();
    for f in ["trace.csv", "summary.json"] {
        let x = std::fs::read(a.path().join(f)).unwrap();
        let y = std::fs::read(b.path().join(f)).unwrap();
        assert!(x == y, "{f} differs between two runs");
    }
}

#[test]
fn the_driver_only_car_gets_the_drivers_steering_untouched() {
    let s = scenario("14dof_13ms")
        .with_controller(ControllerKind::None)
        .unwrap();
    let out = tempfile::tempdir().unwrap();
    run::run(&s, out.path()).unwrap();
    let text = std::fs::read_to_string(out.path().join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (steer1, steer3, driver, theta) = (
        col("steer_1"),
        col("steer_3"),
        col("driver_steer"),
        col("theta_norm"),
    );
    let mut steered = false;
    for line in lines.skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        // Row k holds the actuation of the step that ended there and the driver's request of
        // that step: with no controller they are the same numbers, bit for bit.
        assert_eq!(v[steer1], v[driver]);
        assert_eq!(v[steer3], 0.0);
        assert_eq!(v[theta], 0.0);
        steered |= v[driver] != 0.0;
    }
    assert!(steered, "the scenario steers");
}

#[test]
fn the_allocated_actuators_stay_within_their_limits() {
    // The controller files' limits: 5° of steering correction and rear steer, 1500 N m of motor
    // torque per wheel, 3 kN of suspension force. The allocator clips before it commands, so
    // the recorded allocation may touch a limit but never pass it (1e-12 is rounding).
    let (steer, torque, force) = (5f64.to_radians(), 1500.0, 3000.0);
    for name in CASES {
        for kind in [ControllerKind::Adaptive, ControllerKind::Wls] {
            let s = scenario(name).with_controller(kind).unwrap();
            let out = tempfile::tempdir().unwrap();
            run::run(&s, out.path()).unwrap();
            let text = std::fs::read_to_string(out.path().join("trace.csv")).unwrap();
            let mut lines = text.lines();
            let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
            let limit = |h: &str| {
                if h.starts_with("alloc_steer_") {
                    Some(steer)
                } else if h.starts_with("alloc_torque_") {
                    Some(torque)
                } else if h.starts_with("alloc_suspension_") {
                    Some(force)
                } else {
                    None
                }
            };
            let checks: Vec<(usize, f64)> = header
                .iter()
                .enumerate()
                .filter_map(|(i, h)| limit(h).map(|l| (i, l)))
                .collect();
            assert_eq!(checks.len(), 12);
            for line in lines {
                let v: Vec<&str> = line.split(',').collect();
                for &(i, l) in &checks {
                    let x: f64 = v[i].parse().unwrap();
                    assert!(
                        x.abs() <= l * (1.0 + 1e-12),
                        "{name} {}: {} = {x} beyond ±{l}",
                        kind.name(),
                        header[i]
                    );
                }
            }
        }
    }
}

/// The summary of `name` with `kind` and the given sensor and actuator delays [s].
fn run_delayed(name: &str, kind: ControllerKind, sensor: f64, actuator: f64) -> Summary {
    let s = scenario(name)
        .with_controller(kind)
        .unwrap()
        .with_delay(sensor, actuator)
        .unwrap();
    let out = tempfile::tempdir().unwrap();
    let report = run::run(&s, out.path()).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(report.summary.completed, "{name}");
    report.summary
}

#[test]
fn dead_time_in_the_loop_costs_the_adaptive_allocation_tracking_but_not_stability() {
    let name = "14dof_20ms_combined_fault";
    let none = run_delayed(name, ControllerKind::Adaptive, 0.0, 0.0);
    let sensor = run_delayed(name, ControllerKind::Adaptive, 0.02, 0.0);
    let actuator = run_delayed(name, ControllerKind::Adaptive, 0.0, 0.02);
    println!(
        "yaw RMS error: no delay {:.4}, 20 ms sensor {:.4}, 20 ms actuator {:.4} rad/s",
        none.yaw_rate_rms_error, sensor.yaw_rate_rms_error, actuator.yaw_rate_rms_error
    );
    assert_eq!(sensor.sensor_delay_s, 0.02);
    assert_eq!(actuator.actuator_delay_s, 0.02);
    for (what, s) in [("sensor", &sensor), ("actuator", &actuator)] {
        assert!(!s.spun, "a 20 ms {what} delay spun the car");
        // 20 ms is 20 control periods of dead time: the adaptive law pairs each allocation
        // error with a virtual control 20 periods too new and misadapts (the 3-DOF allocation
        // spins with 5, docs/results-dead-time.md), on top of the lag the loop itself gets. Measured: 2.0 and 1.9
        // times the undelayed error. 1.3 times is far above what a different step or rounding
        // could produce, and a delay that was not applied gives 1.0.
        assert!(
            s.yaw_rate_rms_error > 1.3 * none.yaw_rate_rms_error,
            "{what}: {} vs {} without delay",
            s.yaw_rate_rms_error,
            none.yaw_rate_rms_error
        );
    }
}

#[test]
fn appendix_b_the_adaptive_allocation_stays_stable_with_a_wrong_mass_or_noisy_parameters() {
    use supervisor::studies::runner::Runner;
    use supervisor::studies::sensitivity::{Studies, sensitivity};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let cases = [
        root.join("3dof_20ms_right_grip_loss.toml"),
        root.join("14dof_20ms_right_grip_loss.toml"),
    ];
    let out = tempfile::tempdir().unwrap();
    let studies = Studies {
        controllers: vec![ControllerKind::Adaptive],
        ..Studies::default()
    };
    let mut table = Vec::new();
    let rows = sensitivity(&cases, out.path(), &studies, &Runner::InProcess, &mut table).unwrap();
    println!("{}", String::from_utf8(table).unwrap());
    // Nominal, two masses, five noise samples, for each case.
    assert_eq!(rows.len(), 2 * (1 + 2 + 5));
    for r in &rows {
        // The thesis' claim "still stable": no spin, with the threshold of the other tests.
        assert!(!r.spun, "{} {}: spun", r.scenario, r.study);
    }
    // Every study changed the run (the perturbation reached the plant or the controller).
    for case in ["3dof_20ms_right_grip_loss", "14dof_20ms_right_grip_loss"] {
        let of = |study: &str| {
            rows.iter()
                .find(|r| r.scenario == case && r.study == study)
                .unwrap()
                .yaw_rate_rms_error
        };
        let nominal = of("nominal");
        for r in rows
            .iter()
            .filter(|r| r.scenario == case && r.study != "nominal")
        {
            assert!(
                r.yaw_rate_rms_error != nominal,
                "{case} {}: no effect",
                r.study
            );
        }
    }
}

#[test]
fn an_adaptive_law_told_the_loop_delay_recovers_what_the_delay_cost() {
    let name = "3dof_20ms_rear_right_traction_loss";
    let nominal = run_delayed(name, ControllerKind::Adaptive, 0.0, 0.0);
    let unaware = run_delayed(name, ControllerKind::Adaptive, 0.005, 0.0);
    let mut s = scenario(name)
        .with_controller(ControllerKind::Adaptive)
        .unwrap()
        .with_delay(0.005, 0.0)
        .unwrap();
    s.closed_loop
        .loaded
        .as_mut()
        .unwrap()
        .config
        .adaptive
        .loop_delay = 0.005;
    let out = tempfile::tempdir().unwrap();
    let aware = run::run(&s, out.path()).unwrap().summary;
    println!(
        "yaw RMS error: no delay {:.4}, 5 ms unaware {:.4}, 5 ms aware {:.4} rad/s",
        nominal.yaw_rate_rms_error, unaware.yaw_rate_rms_error, aware.yaw_rate_rms_error
    );
    // Five control periods of dead time mislead the thesis' law: it pairs the allocation error
    // with the newest v, not with the v of the command that caused it (measured: 6 times the
    // undelayed error, and a spin). θ frozen loses under 2 % to the same delay (docs/results-dead-time.md), so
    // what the dead time costs the loop itself is small: told the delay, the law must come
    // within 20 % of the undelayed error (measured 2 %), and it must not spin.
    assert!(
        unaware.yaw_rate_rms_error > 3.0 * nominal.yaw_rate_rms_error,
        "the unaware law was not hurt: {} vs {}",
        unaware.yaw_rate_rms_error,
        nominal.yaw_rate_rms_error
    );
    assert!(!aware.spun);
    assert!(
        aware.yaw_rate_rms_error < 1.2 * nominal.yaw_rate_rms_error,
        "aware {} vs undelayed {}",
        aware.yaw_rate_rms_error,
        nominal.yaw_rate_rms_error
    );
}
