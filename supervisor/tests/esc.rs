//! `supervisor esc`: the slowly increasing steer finds the A the linear bicycle model predicts,
//! and the sine-with-dwell series gives the same bytes twice. (The criteria on synthetic traces
//! with known answers are the unit tests of `supervisor::tools::esc::criteria`.)

use clap::Parser;
use controller::ControllerKind;
use plant::{ModelKind, VehicleParams};
use std::path::{Path, PathBuf};
use supervisor::cli::{Cli, execute};
use supervisor::studies::runner::Runner;
use supervisor::tools::esc::characterisation::{STEER_RATE_DEG, characterise};
use supervisor::tools::esc::{Setup, TEST_SPEED};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The expected A of the linear 3-DOF model of `p` with steering ratio i_s, from the linear
/// bicycle model (the linear two-track model with both front wheels at δ and linear tires is
/// the bicycle model with axle stiffnesses C_f = 2 C_αf N_f, C_r = 2 C_αr N_r, N the 3-DOF
/// model's loads at its operating point: N_f = m (g b − h a_x0)/(2L), N_r = m (g a + h a_x0)/(2L)
/// with a_x0 = −drag/m, the coasting deceleration the linearization is taken at and keeps,
/// although the pedal holds the speed; it moves 16 N a wheel to the front and A by 0.18°).
///
/// States (V_y, r): m(V̇_y + V r) = F_yf + F_yr, I_z ṙ = a F_yf − b F_yr, with
/// F_yf = C_f (δ − (V_y + a r)/V), F_yr = −C_r (V_y − b r)/V, and a_y = V̇_y + V r. Its steady
/// state is a_y/δ = G_0 = V²/(L + K_us V²), K_us = (m/L)(b/C_f − a/C_r); to a ramp δ = ρ t the
/// output settles to G_0 ρ (t − τ) with τ = C A⁻² B / G_0 (ẋ = A x + B δ, a_y = C x + D δ), so
/// the regression of a_y on δ_SW gives A = i_s 0.3 g/G_0 + (13.5°/s) τ. Returns (A, A_ss, τ).
fn expected_a(p: &VehicleParams, v: f64) -> (f64, f64, f64) {
    let (m, iz, g) = (p.mass.sprung, p.inertia.yaw, p.environment.gravity);
    let (a, b, l) = (p.geometry.a(), p.b(), p.geometry.wheelbase);
    let h = p.geometry.cg_height;
    let drag =
        0.5 * p.environment.air_density * p.aero.drag_coefficient * p.aero.frontal_area * v * v;
    let ax0 = -drag / m;
    let cf = 2.0 * p.tire.linear.front_cornering * m * (g * b - h * ax0) / (2.0 * l);
    let cr = 2.0 * p.tire.linear.rear_cornering * m * (g * a + h * ax0) / (2.0 * l);
    let am = [
        [-(cf + cr) / (m * v), -(a * cf - b * cr) / (m * v) - v],
        [
            -(a * cf - b * cr) / (iz * v),
            -(a * a * cf + b * b * cr) / (iz * v),
        ],
    ];
    let bm = [cf / m, a * cf / iz];
    let cm = [am[0][0], am[0][1] + v];
    let dm = bm[0];
    let solve = |y: [f64; 2]| {
        let det = am[0][0] * am[1][1] - am[0][1] * am[1][0];
        [
            (am[1][1] * y[0] - am[0][1] * y[1]) / det,
            (-am[1][0] * y[0] + am[0][0] * y[1]) / det,
        ]
    };
    let x1 = solve(bm);
    let x2 = solve(x1);
    let g0 = -(cm[0] * x1[0] + cm[1] * x1[1]) + dm;
    let k_us = (m / l) * (b / cf - a / cr);
    // The closed form and the matrices agree (a check of the derivation itself).
    assert!((g0 / (v * v / (l + k_us * v * v)) - 1.0).abs() < 1e-12);
    let tau = (cm[0] * x2[0] + cm[1] * x2[1]) / g0;
    let a_ss = p.steering.ratio * (0.3 * g / g0).to_degrees();
    (a_ss + STEER_RATE_DEG * tau, a_ss, tau)
}

#[test]
fn the_slowly_increasing_steer_finds_the_linear_bicycle_s_a() {
    let vehicle = root().join("vehicles/thesis.toml");
    let setup = Setup::new(
        &vehicle,
        ModelKind::LinearThreeDof,
        ControllerKind::None,
        &root().join("controllers/three_dof.toml"),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let c = characterise(&setup, &Runner::InProcess, dir.path()).unwrap();
    let (expect, a_ss, tau) = expected_a(&setup.vehicle, TEST_SPEED);
    // The thesis' car: A_ss = 15.9°, τ = 0.205 s, A = 18.7°.
    assert!(
        (a_ss - 15.94).abs() < 0.01 && (tau - 0.205).abs() < 0.001,
        "{a_ss} {tau}"
    );
    // Tolerance 0.02° on each direction's A (measured: 0.001°): the fit starts 0.6 s into the
    // ramp, where the lateral modes' transient (slowest time constant about 0.1 s) is below
    // e^-5 of its start, 0.7 % of the lag's 2.8°: 0.02°; the drag is balanced by the pedal, so
    // V stays at V_0. The rounded mean within 0.05° (S7.6.1's rounding to 0.1°) + 0.02°. A wrong
    // ratio, a wrong rate, a fit over the wrong signal or a lag left out would be off by 0.2° or
    // more (the load transfer alone of the operating point is 0.18°).
    for f in &c.fits {
        assert!(
            (f.a_deg - expect).abs() < 0.02,
            "{:?}: A = {} against {expect}",
            f.direction,
            f.a_deg
        );
        assert!(f.samples > 100, "{f:?}");
    }
    assert!(
        (c.a_deg - expect).abs() < 0.07,
        "{} against {expect}",
        c.a_deg
    );
    assert_eq!((c.a_deg * 10.0).round() / 10.0, c.a_deg);
}

fn esc(out: &Path, extra: &[&str]) -> String {
    let vehicle = root().join("vehicles/c3_fourteen_dof.toml");
    let mut args: Vec<String> = [
        "supervisor",
        "esc",
        "--vehicle",
        vehicle.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend(extra.iter().map(|s| s.to_string()));
    let cli = Cli::try_parse_from(args).unwrap();
    let mut stdout = Vec::new();
    execute(cli, &mut stdout).unwrap();
    String::from_utf8(stdout).unwrap()
}

#[test]
fn the_series_is_deterministic_and_reports_every_criterion() {
    // A reduced series (CI): the adaptive allocation and the driver alone, the regulation's case
    // and the fault, both directions, 1.5A and 5A (where S5.2.3 applies). The full series is
    // `supervisor esc` without --k (docs/results-esc.md).
    let extra = [
        "--controller",
        "adaptive,none",
        "--cases",
        "regulation,fault",
        "--k",
        "1.5,5",
    ];
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let printed = esc(a.path(), &extra);
    // The same verdicts printed, then the report's path (which differs).
    let verdicts = |s: &str| {
        s.lines()
            .filter(|l| l.starts_with('|'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let again = esc(b.path(), &extra);
    assert_eq!(verdicts(&printed), verdicts(&again));
    assert!(printed.ends_with(&format!("{}\n", a.path().join("esc.md").display())));
    for file in ["esc.md", "esc.csv", "characterisation.csv"] {
        let x = std::fs::read(a.path().join(file)).unwrap();
        assert_eq!(x, std::fs::read(b.path().join(file)).unwrap(), "{file}");
    }
    for controller in ["adaptive", "none"] {
        for case in ["regulation", "fault"] {
            // The general figure and the criteria's one (every run of this reduced series gives
            // criteria, so each worst run has its marked figure).
            for name in ["yaw_rate.svg", "sine_with_dwell.svg"] {
                let fig = |d: &Path| {
                    std::fs::read(d.join("figures").join(controller).join(case).join(name)).unwrap()
                };
                assert_eq!(fig(a.path()), fig(b.path()), "{controller} {case} {name}");
            }
        }
    }
    // Two controllers × two cases × two directions × two amplitudes.
    let csv = std::fs::read_to_string(a.path().join("esc.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 16, "{csv}");
    for row in &rows {
        let f: Vec<&str> = row.split(',').collect();
        let k: f64 = f[col("k")].parse().unwrap();
        // S7.11.5: 1.5A of this car (A = 16.7°, 25°) turns the wheel above 75°/s for less than
        // 200 ms of its first half-cycle (acos(75/110)/(2π 0.7) = 0.19 s), 5A for 0.33 s.
        assert_eq!(
            f[col("zeroing_onset")],
            if k < 2.0 { "first" } else { "held" },
            "{row}"
        );
        // The offset from the line driven at BOS, by position, against S5.2.3's double
        // integral of the body's a_y: they part as the heading turns, by about 1 − cos ψ; these
        // runs turn less than 25° by BOS + 1.07 s (measured: 3° at 1.5A, 10-15° at 5A), so
        // within 1 − cos 25° = 9.4 % (measured: under 3 %). A swapped axis or a wrong sign
        // would be off by far more.
        let (integral, offset): (f64, f64) = (
            f[col("displacement_m")].parse().unwrap(),
            f[col("path_offset_m")].parse().unwrap(),
        );
        assert!(
            integral > 1.0 && (offset / integral - 1.0).abs() < 0.094,
            "{row}"
        );
        assert!(f[col("error")].is_empty(), "a run failed: {row}");
        // S5.2.3 applies from 5A on only.
        assert_eq!(f[col("s5_2_3")] == "n/a", k < 5.0, "{row}");
        // Every number finite, a first peak of the reversal's sign (right of a left steer).
        let peak: f64 = f[col("first_peak_yaw_rate_deg_s")].parse().unwrap();
        let left = f[col("direction")] == "left";
        assert!(peak.is_finite() && (peak < 0.0) == left, "{row}");
        for name in ["ratio_1_00", "ratio_1_75", "displacement_m"] {
            assert!(f[col(name)].parse::<f64>().unwrap().is_finite(), "{row}");
        }
        // The amplitude is k A at the steering wheel.
        let (a_deg, amplitude): (f64, f64) = (
            f[col("a_deg")].parse().unwrap(),
            f[col("amplitude_deg")].parse().unwrap(),
        );
        assert!((amplitude - k * a_deg).abs() < 1e-9, "{row}");
    }
    // The verdict table names every controller and case.
    for needle in ["| adaptive | regulation |", "| none | fault |"] {
        assert!(printed.contains(needle), "{printed}");
    }
    // Only the worst run of each series keeps its trace.
    let traces = walk(&a.path().join("runs"))
        .into_iter()
        .filter(|p| p.ends_with("trace.csv") && !p.to_string_lossy().contains("/sis/"))
        .count();
    assert_eq!(traces, 4);
}

/// The linear 3-DOF model's series (a run takes some 20 ms): the regulation's case to the left
/// at 1.5A and 5A, unless `extra` says otherwise.
const LINEAR: [&str; 8] = [
    "--model",
    "linear_three_dof",
    "--cases",
    "regulation",
    "--directions",
    "left",
    "--k",
    "1.5,5",
];

#[test]
fn with_a_loop_delay_the_delay_aware_law_differs_from_the_adaptive_one_and_both_repeat() {
    let mut extra = vec![
        "--controller",
        "adaptive,adaptive_delay_aware",
        "--loop-delay",
        "0.01",
    ];
    extra.extend(LINEAR);
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    esc(a.path(), &extra);
    esc(b.path(), &extra);
    for file in ["esc.md", "esc.csv", "characterisation.csv"] {
        let x = std::fs::read(a.path().join(file)).unwrap();
        assert_eq!(x, std::fs::read(b.path().join(file)).unwrap(), "{file}");
    }
    let md = std::fs::read_to_string(a.path().join("esc.md")).unwrap();
    assert!(md.contains("Loop delay 0.01 s"), "{md}");
    // Every run has the dead time, the adaptive law's as much as the delay-aware one's.
    for controller in ["adaptive", "adaptive_delay_aware"] {
        let scenario = std::fs::read_to_string(
            a.path()
                .join("runs")
                .join(controller)
                .join("regulation/left/k05.00/scenario.toml"),
        )
        .unwrap();
        assert!(
            scenario.contains("\n[delay]") && scenario.contains("\nactuator = 0.01\n"),
            "{scenario}"
        );
    }
    // The same k of each, told the delay or not: every number of the run differs (the two laws
    // share the plant, the dead time and the driver; only θ's adaptation sees the delay).
    let csv = std::fs::read_to_string(a.path().join("esc.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|r| r.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 4, "{csv}");
    let (adaptive, aware): (Vec<_>, Vec<_>) = rows.iter().partition(|r| r[0] == "adaptive");
    for (x, y) in adaptive.iter().zip(&aware) {
        assert_eq!((y[0], x[4]), ("adaptive_delay_aware", y[4]));
        for i in 6..=9 {
            assert_ne!(x[i], y[i], "column {i}: {x:?} {y:?}");
        }
    }
}

#[test]
fn the_series_is_the_same_bytes_whatever_the_jobs() {
    // Three controllers, one told a delay, both directions, two cases: 24 runs of 20 ms, which
    // three workers finish out of order. Every file the same (timing.json, the wall time, apart),
    // so also the traces kept: each series' worst run's, whichever finished first.
    let mut extra = vec![
        "--controller",
        "adaptive,adaptive_delay_aware,none",
        "--loop-delay",
        "0.01",
    ];
    extra.extend(["--model", "linear_three_dof", "--k", "1.5,5"]);
    extra.extend(["--cases", "regulation,fault"]);
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let one = esc(a.path(), &[extra.as_slice(), &["--jobs", "1"]].concat());
    let three = esc(b.path(), &[extra.as_slice(), &["--jobs", "3"]].concat());
    let table = |s: &str| {
        s.lines()
            .filter(|l| l.starts_with('|'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(table(&one), table(&three));
    let files = |d: &Path| {
        let mut f: Vec<PathBuf> = walk(d)
            .into_iter()
            .map(|p| p.strip_prefix(d).unwrap().to_path_buf())
            .filter(|p| !p.ends_with("timing.json"))
            .collect();
        f.sort();
        f
    };
    let (fa, fb) = (files(a.path()), files(b.path()));
    assert_eq!(fa, fb);
    for f in &fa {
        let x = std::fs::read(a.path().join(f)).unwrap();
        assert!(
            x == std::fs::read(b.path().join(f)).unwrap(),
            "{}",
            f.display()
        );
    }
    // The traces of three controllers' two directions of the steer, and of six series' worst.
    let traces = fa.iter().filter(|p| p.ends_with("trace.csv")).count();
    assert_eq!(traces, 3 * 2 + 6, "{fa:?}");
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn bad_options_name_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let vehicle = root().join("vehicles/c3_fourteen_dof.toml");
    // A value that names nothing is clap's to refuse, naming the option and the value.
    for (extra, needle) in [
        (
            vec!["--controller", "adaptive", "--cases", "wet"],
            "invalid value 'wet' for '--cases <CASES>'",
        ),
        (
            vec!["--controller", "adaptive", "--directions", "up"],
            "invalid value 'up' for '--directions <DIRECTIONS>'",
        ),
        (
            vec!["--controller", "adaptive", "--model", "bicycle"],
            "invalid value 'bicycle' for '--model <MODEL>'",
        ),
        (
            vec!["--controller", "fuzzy"],
            "invalid value 'fuzzy' for '--controller <CONTROLLER>'",
        ),
    ] {
        let mut args = vec![
            "supervisor",
            "esc",
            "--vehicle",
            vehicle.to_str().unwrap(),
            "--out",
            dir.path().to_str().unwrap(),
        ];
        args.extend(extra);
        let err = Cli::try_parse_from(args).unwrap_err();
        assert!(err.to_string().contains(needle), "{err}");
    }
    for (extra, needle) in [
        (vec!["--controller", "adaptive", "--k=-1"], "--k"),
        // Runs at once must not share a folder.
        (vec!["--controller", "adaptive,none,adaptive"], "twice"),
        (
            vec!["--controller", "none", "--cases", "fault,fault"],
            "--cases",
        ),
        (
            vec!["--controller", "none", "--directions", "left,right,left"],
            "--directions",
        ),
        (vec!["--controller", "none", "--k", "1.5,1.501"], "--k"),
        // The delay-aware law without a delay would be the adaptive law under another name.
        (vec!["--controller", "adaptive_delay_aware"], "--loop-delay"),
        (
            vec!["--controller", "adaptive_delay_aware", "--loop-delay=0"],
            "--loop-delay",
        ),
        (
            vec!["--controller", "none", "--loop-delay", "nan"],
            "--loop-delay",
        ),
        // The scenario's own check: not a whole number of 0.5 ms steps; beyond its 1 s.
        (
            [
                &["--controller", "none", "--loop-delay", "0.0003"],
                &LINEAR[..],
            ]
            .concat(),
            "delay.actuator",
        ),
        (
            [&["--controller", "none", "--loop-delay", "2"], &LINEAR[..]].concat(),
            "delay.actuator",
        ),
        // Whole steps, but not whole control periods of 1 ms, which the delay-aware law needs.
        (
            [
                &[
                    "--controller",
                    "adaptive_delay_aware",
                    "--loop-delay",
                    "0.0015",
                ],
                &LINEAR[..],
            ]
            .concat(),
            "adaptive.loop_delay",
        ),
    ] {
        let mut args = vec![
            "supervisor",
            "esc",
            "--vehicle",
            vehicle.to_str().unwrap(),
            "--out",
            dir.path().to_str().unwrap(),
        ];
        args.extend(extra);
        let err = execute(Cli::try_parse_from(args).unwrap(), &mut Vec::new()).unwrap_err();
        assert!(err.to_string().contains(needle), "{err}");
    }
    let missing = dir.path().join("nope.toml");
    let args = [
        "supervisor",
        "esc",
        "--vehicle",
        missing.to_str().unwrap(),
        "--controller",
        "none",
        "--out",
        dir.path().to_str().unwrap(),
    ];
    let err = execute(Cli::try_parse_from(args).unwrap(), &mut Vec::new()).unwrap_err();
    assert!(err.to_string().contains("nope.toml"), "{err}");
}
