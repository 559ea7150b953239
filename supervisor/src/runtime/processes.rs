//! The plant process and the controller process: each connects to the run's services, announces
//! itself, and answers in lock-step until told to stop or until a peer is gone.
//!
//! Both read the same scenario file as the supervisor and build their part of it exactly as the
//! in-process run does, so the numbers are the same bits whichever process computes them.

use super::channel::{self, INTERRUPTED, Receiver, RecvError, Sender, WaitStrategy};
use super::wire::{
    CommandSample, Hello, MeasurementSample, ROLE_CONTROLLER, ROLE_PLANT, StepSample, TruthSample,
    WIRE_VERSION, WIRE_VERSION_OVERRIDE_ENV, kind,
};
use crate::run::{build_controller, build_plant};
use crate::scenario::Scenario;
use controller::{ControllerKind, Telemetry};
use plant::{Effectiveness, PlantInput};
use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// Environment variable that makes the controller process sleep a pseudo-random 0-2 ms before
/// some of its answers (a test-only knob: timing must not change any result). Its value seeds
/// the choice.
pub const JITTER_ENV: &str = "VDYN_TEST_CONTROLLER_JITTER";

/// How long a child waits for its peers' ports before giving up.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(20);

/// What a child process was told on its command line.
#[derive(Debug, Clone)]
pub struct ChildOptions {
    /// The run's service prefix.
    pub prefix: String,
    /// The scenario file.
    pub scenario: std::path::PathBuf,
    /// The controller (overriding the scenario's).
    pub controller: Option<String>,
    /// How to wait.
    pub wait: WaitStrategy,
    /// How long to wait for a peer's answer.
    pub timeout: Duration,
}

fn load(o: &ChildOptions) -> Result<Scenario, String> {
    let s = Scenario::from_file(&o.scenario).map_err(|e| e.to_string())?;
    match &o.controller {
        None => Ok(s),
        Some(name) => {
            let kind = ControllerKind::from_name(name)
                .ok_or_else(|| format!("unknown controller {name}"))?;
            s.with_controller(kind).map_err(|e| e.to_string())
        }
    }
}

fn version() -> u32 {
    std::env::var(WIRE_VERSION_OVERRIDE_ENV)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(WIRE_VERSION)
}

/// Waits until `ready` holds, or fails after [`CONNECT_TIMEOUT`] or on Ctrl-C.
fn connect(what: &str, ready: impl Fn() -> bool) -> Result<(), String> {
    let start = Instant::now();
    while !ready() {
        if start.elapsed() > CONNECT_TIMEOUT {
            return Err(format!(
                "{what} did not connect within {} s",
                CONNECT_TIMEOUT.as_secs()
            ));
        }
        if INTERRUPTED.load(Ordering::Relaxed) {
            return Err("interrupted".into());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(())
}

/// The plant process: steps the vehicle model when the supervisor says so, asking the controller
/// for a command at every control period. Returns an error message on failure.
pub fn plant_main(o: &ChildOptions) -> Result<(), String> {
    let e = |x: channel::ChannelError| x.to_string();
    let scenario = load(o)?;
    let mut plant = build_plant(&scenario).map_err(|x| x.to_string())?;
    let node = channel::node("vdyn-plant").map_err(e)?;
    let steps: Receiver<StepSample> = Receiver::open(&node, &o.prefix, "step").map_err(e)?;
    let truth: Sender<TruthSample> = Sender::open(&node, &o.prefix, "truth").map_err(e)?;
    let measurement: Sender<MeasurementSample> =
        Sender::open(&node, &o.prefix, "measurement").map_err(e)?;
    let commands: Receiver<CommandSample> =
        Receiver::open(&node, &o.prefix, "command").map_err(e)?;
    let hello: Sender<Hello> = Sender::open(&node, &o.prefix, "hello").map_err(e)?;
    connect("the supervisor and the controller", || {
        steps.publishers() >= 1
            && truth.subscribers() >= 1
            && measurement.subscribers() >= 1
            && commands.publishers() >= 1
            && hello.subscribers() >= 1
    })?;
    let supervisor = steps
        .publisher_node()
        .ok_or("the supervisor's node is gone")?;
    let controller = commands
        .publisher_node()
        .ok_or("the controller's node is gone")?;
    hello
        .send(Hello {
            role: ROLE_PLANT,
            version: version(),
            pid: std::process::id(),
            reserved: 0,
        })
        .map_err(e)?;
    let initial = TruthSample {
        truth: plant.truth(),
        kind: kind::STEP,
        ..TruthSample::default()
    };
    truth.send(initial).map_err(e)?;

    let mut command = PlantInput::default();
    let mut link = crate::delay::Link::new(&scenario.closed_loop.delay);
    let mut telemetry = Telemetry::default();
    let mut failed = false;
    loop {
        // The supervisor may pause for as long as the user likes: its liveness, not a timeout,
        // ends this wait.
        let s = steps
            .receive(
                &node,
                o.wait,
                "supervisor",
                &[("supervisor", supervisor)],
                Duration::MAX / 4,
            )
            .map_err(|x| x.to_string())?;
        if s.kind == kind::STOP {
            let stop = MeasurementSample {
                step: s.step,
                kind: kind::STOP,
                ..MeasurementSample::default()
            };
            measurement.send(stop).map_err(e)?;
            return Ok(());
        }
        if failed {
            return Err(format!(
                "the supervisor asked for step {} after the plant failed",
                s.step
            ));
        }
        plant.set_effectiveness(Effectiveness {
            steer: s.effectiveness[0],
            wheel_torque: s.effectiveness[1],
            suspension: s.effectiveness[2],
        });
        plant.set_grip(s.grip);
        let sensed = link.sense(s.control == 1, || (plant.measurement(), s.driver));
        if let Some((measurement_now, driver)) = sensed {
            let m = MeasurementSample {
                step: s.step,
                kind: kind::STEP,
                reserved: 0,
                measurement: measurement_now,
                driver,
            };
            measurement.send(m).map_err(e)?;
            let watch = [("controller", controller), ("supervisor", supervisor)];
            let c = commands
                .receive(&node, o.wait, "controller", &watch, o.timeout)
                .map_err(|x| x.to_string())?;
            if c.step != s.step {
                return Err(format!(
                    "lock-step broken: command for step {} at step {}",
                    c.step, s.step
                ));
            }
            command = c.input;
            telemetry = c.telemetry;
        }
        let input = link.actuate(command);
        let mut out = TruthSample {
            step: s.step,
            telemetry,
            ..TruthSample::default()
        };
        match plant.step(&input) {
            Ok(()) => out.truth = plant.truth(),
            Err(err) => {
                failed = true;
                out.kind = kind::FAILED;
                out.truth = plant.truth();
                out.set_message(&err.to_string());
            }
        }
        truth.send(out).map_err(e)?;
    }
}

/// The controller process: answers each measurement with a command for the same step.
pub fn controller_main(o: &ChildOptions) -> Result<(), String> {
    let e = |x: channel::ChannelError| x.to_string();
    let scenario = load(o)?;
    let mut control = build_controller(&scenario).map_err(|x| x.to_string())?;
    let node = channel::node("vdyn-controller").map_err(e)?;
    let measurements: Receiver<MeasurementSample> =
        Receiver::open(&node, &o.prefix, "measurement").map_err(e)?;
    let commands: Sender<CommandSample> = Sender::open(&node, &o.prefix, "command").map_err(e)?;
    let hello: Sender<Hello> = Sender::open(&node, &o.prefix, "hello").map_err(e)?;
    connect("the plant", || {
        measurements.publishers() >= 1 && commands.subscribers() >= 1 && hello.subscribers() >= 1
    })?;
    let plant = measurements
        .publisher_node()
        .ok_or("the plant's node is gone")?;
    hello
        .send(Hello {
            role: ROLE_CONTROLLER,
            version: version(),
            pid: std::process::id(),
            reserved: 0,
        })
        .map_err(e)?;
    let mut jitter = std::env::var(JITTER_ENV)
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .map(crate::rng::XorShift::new);
    loop {
        // The controller waits as long as the run lasts: the plant's liveness, not a timeout,
        // ends its wait (a long simulation step or a paused run is not a fault).
        let m = match measurements.receive(
            &node,
            o.wait,
            "plant",
            &[("plant", plant)],
            Duration::MAX / 4,
        ) {
            Ok(m) => m,
            Err(RecvError::PeerGone { .. }) => return Err("the plant process is gone".into()),
            Err(x) => return Err(x.to_string()),
        };
        if m.kind == kind::STOP {
            return Ok(());
        }
        let input = control.control(&m.measurement, &m.driver);
        if let Some(j) = jitter.as_mut() {
            let r = j.next_u64();
            if r % 4 == 0 {
                std::thread::sleep(Duration::from_micros((r >> 8) % 2000));
            }
        }
        let c = CommandSample {
            step: m.step,
            kind: kind::STEP,
            reserved: 0,
            input,
            telemetry: control.telemetry(),
        };
        commands.send(c).map_err(e)?;
    }
}

/// Exit code of a child that failed.
pub const CHILD_FAILED: i32 = 3;

/// Runs a child role and turns its result into an exit code, with the message on stderr.
pub fn child_exit(role: &str, result: Result<(), String>) -> i32 {
    match result {
        Ok(()) => 0,
        Err(m) => {
            eprintln!("{role} process: {m}");
            CHILD_FAILED
        }
    }
}

/// The scenario path as a child receives it.
pub fn scenario_arg(p: &Path) -> String {
    p.display().to_string()
}
