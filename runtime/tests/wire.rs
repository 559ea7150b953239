//! The wire contract without a transport: every number a sample carries (roles, kinds) decodes
//! back to what was encoded and unknown numbers are refused; text fields round-trip and are cut
//! at a character boundary when too long; a record carries a step request and the timing of a
//! real-time run (or its replay) back unchanged; the samples have no padding (bytes that would
//! travel uninitialised through shared memory); the options a child is started with read back.

use proptest::prelude::*;
use runtime::channel::WaitStrategy;
use runtime::child_side::ChildOptions;
use runtime::supervisor::Layout;
use runtime::wire::{
    CommandSample, GrantSample, Hello, Kind, MESSAGE_LEN, MeasurementSample, MonitorSample,
    NO_COMMAND, RecordSample, Role, TimedBy, read_text, run_state, write_text,
};
use simulation::realtime::{Acting, Arrivals, MAX_ARRIVALS, StepTiming};
use simulation::step::{Secrets, StepRequest};
use std::mem::size_of;
use std::time::Duration;

const ROLES: [Role; 4] = [
    Role::Supervisor,
    Role::Plant,
    Role::Controller,
    Role::BenchEcho,
];
const KINDS: [Kind; 5] = [
    Kind::Step,
    Kind::Stop,
    Kind::Failed,
    Kind::Initial,
    Kind::Aborted,
];

#[test]
fn every_role_and_kind_round_trips_through_a_distinct_number() {
    let mut numbers: Vec<u32> = ROLES.iter().map(|r| r.to_wire()).collect();
    for r in ROLES {
        assert_eq!(Role::from_wire(r.to_wire()), Some(r));
    }
    numbers.sort_unstable();
    numbers.dedup();
    assert_eq!(numbers.len(), ROLES.len(), "two roles share a number");
    let mut numbers: Vec<u32> = KINDS.iter().map(|k| k.to_wire()).collect();
    for k in KINDS {
        assert_eq!(Kind::from_wire(k.to_wire()), Some(k));
    }
    numbers.sort_unstable();
    numbers.dedup();
    assert_eq!(numbers.len(), KINDS.len(), "two kinds share a number");
}

#[test]
fn role_names_are_what_messages_say() {
    let names: Vec<String> = ROLES.iter().map(|r| r.to_string()).collect();
    assert_eq!(names, ["supervisor", "plant", "controller", "bench-echo"]);
}

proptest! {
    /// A number no role or kind has is refused, whatever it is; one that decodes encodes back.
    #[test]
    fn unknown_numbers_are_refused(v in any::<u32>()) {
        match Role::from_wire(v) {
            Some(r) => prop_assert_eq!(r.to_wire(), v),
            None => prop_assert!(ROLES.iter().all(|r| r.to_wire() != v)),
        }
        match Kind::from_wire(v) {
            Some(k) => prop_assert_eq!(k.to_wire(), v),
            None => prop_assert!(KINDS.iter().all(|k| k.to_wire() != v)),
        }
    }

    /// `write_text` keeps the longest prefix that fits and ends at a character boundary, zeroes
    /// the rest of the buffer, and `read_text` gives that prefix back.
    #[test]
    fn text_fits_at_a_character_boundary(text in "\\PC{0,40}", len in 0usize..64) {
        let mut buf = vec![0xAAu8; len];
        let used = write_text(&mut buf, &text) as usize;
        prop_assert!(used <= len);
        prop_assert!(text.is_char_boundary(used));
        let kept = &text[..used];
        // The longest: the next character would not have fitted.
        if let Some(next) = text[used..].chars().next() {
            prop_assert!(used + next.len_utf8() > len);
        }
        prop_assert!(buf[used..].iter().all(|&b| b == 0));
        prop_assert_eq!(read_text(&buf, used as u32), kept);
    }

    /// A request goes into a record and comes out equal (finite values: NaN is never equal).
    #[test]
    fn a_step_request_round_trips_through_a_record(
        step in any::<u64>(),
        time in -1e9f64..1e9,
        driver in prop::array::uniform3(-1e6f64..1e6),
        control in any::<bool>(),
        eff in prop::array::uniform12(0f64..=1.0),
        grip in prop::array::uniform8(0f64..2.0),
    ) {
        let mut secrets = Secrets::default();
        secrets.effectiveness.steer.copy_from_slice(&eff[0..4]);
        secrets.effectiveness.wheel_torque.copy_from_slice(&eff[4..8]);
        secrets.effectiveness.suspension.copy_from_slice(&eff[8..12]);
        for (w, g) in secrets.grip.iter_mut().enumerate() {
            *g = [grip[2 * w], grip[2 * w + 1]];
        }
        let request = StepRequest {
            step,
            time,
            driver: controller::DriverRequest {
                front_steer: driver[0],
                drive_torque: driver[1],
                brake_torque: driver[2],
            },
            control,
            secrets,
        };
        let mut record = RecordSample::default();
        record.set_request(&request);
        prop_assert_eq!(record.request(), request);
        prop_assert_eq!(record.control, u32::from(control));
    }

    /// What the wall clock decided at a step (a real-time run, `timed` 1) comes back out of the
    /// record as it went in.
    #[test]
    fn real_time_timing_round_trips(
        acting in prop::option::of((0u64..u64::MAX - 1, any::<u64>())),
        periods in prop::collection::vec(any::<u64>(), 0..=MAX_ARRIVALS),
        late in any::<u64>(),
    ) {
        let mut sorted = periods;
        sorted.sort_unstable();
        sorted.dedup();
        let mut arrived = Arrivals::NONE;
        for p in &sorted {
            prop_assert!(arrived.add(*p));
        }
        let timing = StepTiming {
            acting: acting.map(|(m, d)| Acting { measurement_step: m, delay: d }),
            arrived,
            late_ns: Some(late),
            overrun_ns: None,
        };
        let mut record = RecordSample::default();
        record.set_timing(TimedBy::Clock, &timing, false);
        prop_assert_eq!(record.timing(), Some(timing));
        // Started after its deadline: the lateness is also the overrun.
        record.set_timing(TimedBy::Clock, &timing, true);
        prop_assert_eq!(record.timing(), Some(StepTiming { overrun_ns: Some(late), ..timing }));
    }
}

#[test]
fn a_replayed_timing_knows_only_its_overruns() {
    let timing = StepTiming {
        acting: Some(Acting {
            measurement_step: 40,
            delay: 3,
        }),
        arrived: Arrivals::NONE,
        late_ns: None,
        overrun_ns: Some(1234),
    };
    let mut record = RecordSample::default();
    record.set_timing(TimedBy::Log, &timing, false);
    assert_eq!(record.timed, TimedBy::Log.to_wire());
    assert_eq!(record.overrun, 1);
    assert_eq!(record.timing(), Some(timing));
    // Without an overrun, a replayed step says nothing of its lateness.
    let calm = StepTiming {
        overrun_ns: None,
        ..timing
    };
    record.set_timing(TimedBy::Log, &calm, false);
    assert_eq!(record.timing(), Some(calm));
}

#[test]
fn an_untimed_record_has_no_timing_and_no_acting_command() {
    let record = RecordSample::default();
    assert_eq!(record.timing(), None);
    assert_eq!(record.acting_measurement_step, NO_COMMAND);
    assert_eq!(Kind::from_wire(record.kind), Some(Kind::Step));
    // Timed, but before the first command acted: `NO_COMMAND` decodes as no acting command.
    let mut record = RecordSample::default();
    record.set_timing(TimedBy::Clock, &StepTiming::default(), false);
    assert_eq!(record.acting_measurement_step, NO_COMMAND);
    assert_eq!(record.timing().map(|t| t.acting), Some(None));
}

#[test]
fn a_record_claiming_more_arrivals_than_it_holds_is_clamped() {
    let record = RecordSample {
        timed: TimedBy::Clock.to_wire(),
        arrived_count: u32::MAX,
        ..RecordSample::default()
    };
    let timing = record.timing().expect("timed");
    assert_eq!(timing.arrived.count, MAX_ARRIVALS as u32);
    assert_eq!(timing.arrived.periods().count(), MAX_ARRIVALS);
}

#[test]
fn an_oversized_message_is_cut_to_fit_at_a_character_boundary() {
    let mut record = RecordSample::default();
    record.set_message("the plant process died");
    assert_eq!(record.message(), "the plant process died");
    // 'é' is two bytes: 300 of them do not fit in MESSAGE_LEN (480), and 480 is a boundary.
    let long = "é".repeat(300);
    record.set_message(&long);
    assert_eq!(record.message_len as usize, MESSAGE_LEN);
    assert_eq!(record.message(), "é".repeat(MESSAGE_LEN / 2));
    // One byte first: the boundary is at 479, and the last byte is zeroed.
    let odd = format!("x{long}");
    record.set_message(&odd);
    assert_eq!(record.message_len as usize, MESSAGE_LEN - 1);
    assert_eq!(record.message[MESSAGE_LEN - 1], 0);
    assert!(odd.starts_with(&record.message()));
}

#[test]
fn a_malformed_message_reads_without_panicking() {
    let mut record = RecordSample::default();
    // A length past the buffer is clamped; bytes that are not UTF-8 are replaced.
    record.message[..3].copy_from_slice(&[b'o', 0xFF, b'k']);
    record.message_len = u32::MAX;
    let text = record.message();
    assert_eq!(text.chars().count(), MESSAGE_LEN);
    assert!(text.starts_with("o\u{FFFD}k"));
}

/// Every byte of a sample is a field: padding would travel uninitialised through shared
/// memory, and its `reserved` fields say they exist to fill it.
#[test]
fn samples_have_no_padding() {
    use controller::{DriverRequest, Telemetry};
    use plant::{PlantInput, SensorMeasurement, TruthState};
    assert_eq!(size_of::<Hello>(), 16);
    assert_eq!(size_of::<GrantSample>(), 16);
    assert_eq!(
        size_of::<MeasurementSample>(),
        16 + size_of::<SensorMeasurement>() + size_of::<DriverRequest>()
    );
    assert_eq!(
        size_of::<CommandSample>(),
        16 + size_of::<PlantInput>() + size_of::<Telemetry>() + 16
    );
    let record = 8
        + 4 * 4
        + 8
        + size_of::<DriverRequest>()
        + 12 * 8
        + 8 * 8
        + size_of::<TruthState>()
        + size_of::<Telemetry>()
        + 8
        + 2 * 4
        + 2 * 8
        + 2 * 4
        + MAX_ARRIVALS * 8
        + 8
        + MESSAGE_LEN;
    assert_eq!(size_of::<RecordSample>(), record);
}

#[test]
fn a_monitor_sample_starts_running_and_empty() {
    let s = MonitorSample::default();
    assert_eq!(s.state, run_state::RUNNING);
    assert_eq!(read_text(&s.scenario, s.scenario_len), "");
    assert_ne!(run_state::COMPLETED, run_state::STOPPED);
    assert_ne!(run_state::RUNNING, run_state::STOPPED);
}

#[test]
fn a_monitor_template_carries_the_run_s_names_obstacle_and_directory() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/3dof_20ms.toml");
    let scenario = simulation::scenario::Scenario::from_file(&file).expect("scenario");
    let out = std::env::temp_dir().join("a-run");
    let t = runtime::monitor::sample_template(&scenario, &out);
    assert_eq!(read_text(&t.scenario, t.scenario_len), scenario.name);
    assert_eq!(
        read_text(&t.controller, t.controller_len),
        scenario.closed_loop.controller.name()
    );
    assert_eq!(read_text(&t.out_dir, t.out_dir_len), out.to_string_lossy());
    assert_eq!(t.steps, scenario.steps);
    assert_eq!(t.pid, std::process::id());
    // 3dof_20ms has the box x 80..84, y -1..1.
    assert_eq!(t.has_obstacle, 1);
    assert_eq!(t.obstacle, [80.0, 84.0, -1.0, 1.0]);
}

#[test]
fn wait_strategies_read_back_and_unknown_ones_are_refused() {
    for w in [
        WaitStrategy::Spin,
        WaitStrategy::Block,
        WaitStrategy::SpinThenBlock(Duration::from_micros(35)),
        WaitStrategy::YieldThenBlock(Duration::from_micros(0)),
    ] {
        assert_eq!(WaitStrategy::parse(&w.name()), Some(w), "{}", w.name());
    }
    assert_eq!(
        "spin-then-block".parse(),
        Ok(WaitStrategy::SpinThenBlock(Duration::from_micros(20)))
    );
    assert_eq!(
        "yield-then-block".parse(),
        Ok(WaitStrategy::YieldThenBlock(Duration::from_micros(200)))
    );
    for bad in [
        "",
        "Spin",
        "spin-then-block:",
        "spin-then-block:-3",
        "yield-then-block:x",
    ] {
        let e = bad.parse::<WaitStrategy>().expect_err(bad);
        assert_eq!(e.0, bad);
        assert!(e.to_string().contains(&format!("\"{bad}\"")));
    }
}

#[test]
fn layouts_read_back_and_unknown_ones_are_refused() {
    for l in [Layout::Free, Layout::Pair] {
        assert_eq!(Layout::parse(l.name()), Some(l));
    }
    assert_eq!(Layout::parse("Pair"), None);
    assert_eq!(Layout::default(), Layout::Pair);
}

proptest! {
    /// A child's command line carries its options: the prefix, the wait, the timeout, and a
    /// real-time rate that reads back to the same `f64` (the child runs at exactly that rate).
    #[test]
    fn a_child_s_command_line_carries_its_options(
        rate in prop::option::of(1e-6f64..1e6),
        ms in 0u64..10_000_000,
        us in 0u64..100_000,
    ) {
        let o = ChildOptions {
            prefix: "vdyn/1-2-3".into(),
            wait: WaitStrategy::SpinThenBlock(Duration::from_micros(us)),
            timeout: Duration::from_millis(ms),
            realtime: rate,
        };
        let args = o.args(Role::Controller);
        prop_assert_eq!(&args[0], "controller-process");
        let value = |flag: &str| {
            args.iter().position(|a| a == flag).map(|i| args[i + 1].clone())
        };
        prop_assert_eq!(value("--prefix"), Some("vdyn/1-2-3".to_string()));
        prop_assert_eq!(value("--wait").and_then(|w| WaitStrategy::parse(&w)), Some(o.wait));
        prop_assert_eq!(value("--timeout-ms"), Some(ms.to_string()));
        let read = value("--realtime").map(|r| r.parse::<f64>().expect("a number"));
        prop_assert_eq!(read.map(f64::to_bits), rate.map(f64::to_bits));
    }
}

#[test]
fn run_prefixes_are_unique() {
    let a = runtime::services::run_prefix();
    let b = runtime::services::run_prefix();
    assert_ne!(a, b);
    assert!(a.starts_with(&format!("vdyn/{}-", std::process::id())));
}

#[test]
fn the_streams_that_must_not_lose_samples_are_lossless() {
    use runtime::services::{COMMAND, GRANT, HELLO, MEASUREMENT, RECORD, RECORD_QUEUE};
    assert_eq!((RECORD.lossless, RECORD.queue), (true, RECORD_QUEUE));
    assert_eq!((COMMAND.lossless, COMMAND.queue), (true, MAX_ARRIVALS));
    let lossy = [GRANT.lossless, HELLO.lossless, MEASUREMENT.lossless];
    assert_eq!(lossy, [false; 3]);
    let mut names = [
        RECORD.name,
        COMMAND.name,
        GRANT.name,
        HELLO.name,
        MEASUREMENT.name,
    ];
    names.sort_unstable();
    assert!(
        names.windows(2).all(|w| w[0] != w[1]),
        "two services share a name"
    );
}
