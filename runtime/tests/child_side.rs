//! The children's side without the binary: the real plant and controller loops
//! ([`plant_main`], [`controller_main`]) run on threads of this test, and the test speaks the
//! supervisor's side of the wire by hand. The plant runs exactly the steps it is granted (the
//! newest, widest window counts; a stop ends it; a grant of an unknown kind is refused); a child
//! refuses a resolved run it cannot decode and gives up when its supervisor goes; the controller
//! answers each measurement for its step and refuses an unknown kind; the handshake's hello
//! carries the child's role, version and pid.

mod common;

use common::{FakeSupervisor, HANG, child_options, node, prefix, scenario, spawn, until};
use runtime::channel::{Receiver, RecvError, Sender, Wait, WaitStrategy};
use runtime::child_side::{self, ChildError};
use runtime::controller_process::controller_main;
use runtime::handshake::{RunReceiver, RunSender, announce};
use runtime::liveness::Gone;
use runtime::plant_process::plant_main;
use runtime::services;
use runtime::wire::{CommandSample, Hello, Kind, MeasurementSample, Role, WIRE_VERSION};
use simulation::scenario::resolved;
use simulation::schedule::Schedule;
use std::time::Duration;

/// A real plant and controller on threads under a fresh prefix, and the test's supervisor.
struct Run {
    supervisor: FakeSupervisor,
    plant: common::Joined<Result<(), ChildError>>,
    controller: common::Joined<Result<(), ChildError>>,
    scenario: simulation::scenario::Scenario,
}

fn start(test: &str, steps: u64) -> Run {
    let p = prefix(test);
    let scenario = scenario(steps);
    let len = resolved::encode(&scenario).expect("encode").len();
    let supervisor = FakeSupervisor::open(&p, len);
    let (pp, cp) = (p.clone(), p);
    let plant = spawn(move || plant_main(&child_options(&pp)));
    let controller = spawn(move || controller_main(&child_options(&cp)));
    let initial = supervisor.start(&scenario);
    assert_eq!(initial.step, 0);
    Run {
        supervisor,
        plant,
        controller,
        scenario,
    }
}

impl Run {
    /// Records `from..to`, checking each is the step the schedule makes, in order.
    fn expect_steps(&self, from: u64, to: u64) {
        let mut schedule = Schedule::new(&self.scenario);
        for _ in 0..from {
            schedule.next_request();
        }
        for k in from..to {
            let r = self.supervisor.record();
            assert_eq!(Kind::from_wire(r.kind), Some(Kind::Step), "step {k}");
            assert_eq!(r.step, k);
            assert_eq!(r.request(), schedule.next_request(), "step {k}");
        }
    }

    /// Stops the run; both children end well, and the plant ran no step at or past `through`.
    fn stop_cleanly(self, through: u64) {
        self.supervisor.stop();
        self.plant.join().expect("the plant ends well at a stop");
        // The plant sends the controller a stop and leaves at once, and iceoryx2 drops what a
        // departed publisher sent but was not yet taken (liveness.rs,
        // a_departed_publisher_s_untaken_samples_are_lost): a controller that had not yet taken
        // the stop ends with "the plant process is gone" instead. Either ending is the plant's
        // doing today; anything else is not.
        match self.controller.join() {
            Ok(()) | Err(ChildError::PlantGone) => {}
            Err(e) => panic!("the controller failed at the plant's stop: {e}"),
        }
        // The plant has ended: every record it sent is in the queue now.
        let late: Vec<u64> = self.supervisor.drain().iter().map(|r| r.step).collect();
        assert!(
            late.iter().all(|&k| k < through),
            "ran past the window: {late:?}"
        );
    }
}

#[test]
fn the_plant_runs_exactly_the_granted_window() {
    let run = start("window", 100);
    run.supervisor.grant(5);
    run.expect_steps(0, 5);
    // A plant that ignored the window would run on; give it the time to (this sleep can only
    // let a wrong plant show itself, never fail a right one).
    std::thread::sleep(Duration::from_millis(100));
    assert!(run.supervisor.drain().is_empty(), "a step past the window");
    // The window extends from where it ended.
    run.supervisor.grant(12);
    run.expect_steps(5, 12);
    run.stop_cleanly(12);
}

#[test]
fn a_stale_narrower_grant_does_not_shrink_the_window() {
    let run = start("widest", 100);
    // Both may be taken in one look; the newer but narrower one must not win.
    run.supervisor.grant(30);
    run.supervisor.grant(3);
    run.expect_steps(0, 30);
    run.stop_cleanly(30);
}

#[test]
fn a_grant_past_the_last_step_runs_every_step_and_waits_for_the_stop() {
    let run = start("past-the-end", 25);
    run.supervisor.grant(1000);
    run.expect_steps(0, 25);
    run.stop_cleanly(25);
}

#[test]
fn a_stop_before_any_grant_runs_nothing() {
    let run = start("stop-first", 100);
    run.stop_cleanly(0);
}

#[test]
fn a_grant_of_an_unknown_kind_is_refused_and_the_controller_follows_the_plant_out() {
    let run = start("bad-grant", 100);
    run.supervisor.grant_kind(10, 7);
    match run.plant.join() {
        Err(e @ ChildError::Protocol(_)) => {
            assert_eq!(
                e.to_string(),
                "the wire protocol was broken: a grant of kind 7"
            );
        }
        other => panic!("expected a protocol error, got {other:?}"),
    }
    // The plant left without a stop: the controller sees its node go.
    assert!(matches!(run.controller.join(), Err(ChildError::PlantGone)));
}

#[test]
fn the_plant_gives_up_when_its_supervisor_goes() {
    let Run {
        supervisor,
        plant,
        controller,
        ..
    } = start("supervisor-goes", 100);
    supervisor.grant(3);
    for _ in 0..3 {
        supervisor.record();
    }
    drop(supervisor);
    match plant.join() {
        Err(ChildError::Recv(RecvError::PeerGone {
            peer: Role::Supervisor,
            how: Gone::Exited,
        })) => {}
        other => panic!("expected the supervisor gone, got {other:?}"),
    }
    assert!(matches!(controller.join(), Err(ChildError::PlantGone)));
}

#[test]
fn a_child_refuses_a_run_it_cannot_decode() {
    let p = prefix("garbage-run");
    let garbage = [0xFFu8; 64];
    let supervisor = FakeSupervisor::open(&p, garbage.len());
    let (pp, cp) = (p.clone(), p);
    let plant = spawn(move || plant_main(&child_options(&pp)));
    let controller = spawn(move || controller_main(&child_options(&cp)));
    supervisor.greet(2);
    supervisor.send_run(&garbage, 2);
    for (who, result) in [("plant", plant.join()), ("controller", controller.join())] {
        match result {
            Err(ChildError::Resolved(resolved::ResolvedError::Decode { len: 64, .. })) => {}
            other => panic!("{who}: expected a decode error, got {other:?}"),
        }
    }
}

#[test]
fn hellos_carry_role_version_and_pid() {
    let p = prefix("hello");
    let n = node("vdyn-test-child");
    let hello: Receiver<Hello> = Receiver::open(&n, &p, services::HELLO).expect("receiver");
    let sender: Sender<Hello> = Sender::open(&n, &p, services::HELLO).expect("sender");
    announce(&sender, Role::Controller).expect("announce");
    let h = hello.try_receive().expect("receive").expect("the hello");
    assert_eq!(Role::from_wire(h.role), Some(Role::Controller));
    // Without the test-knobs feature a child always announces its own version.
    assert_eq!(h.version, WIRE_VERSION);
    assert_eq!(runtime::handshake::announced_version(), WIRE_VERSION);
    assert_eq!(h.pid, std::process::id());
    assert_eq!(h.reserved, 0);
}

#[test]
fn the_resolved_run_arrives_whole_and_decodes_to_the_scenario() {
    let p = prefix("run-bytes");
    let s = scenario(40);
    let bytes = resolved::encode(&s).expect("encode");
    let sup = node("vdyn-test-supervisor");
    let child = node("vdyn-test-child");
    let sender = RunSender::open(&sup, &p, bytes.len()).expect("run sender");
    let receiver = RunReceiver::open(&child, &p).expect("run receiver");
    assert_eq!(sender.subscribers(), 1);
    assert_eq!(receiver.publishers(), 1);
    let peer = receiver.publisher(Role::Supervisor).expect("the publisher");
    assert_eq!(peer.node, *sup.id());
    assert!(receiver.try_receive().expect("receive").is_none());
    sender.send(&bytes).expect("send");
    let got = child_side::receive_run(&child, &receiver, peer).expect("the run");
    assert_eq!(got, s);
}

#[test]
fn a_child_gives_up_on_a_run_when_the_supervisor_goes() {
    let p = prefix("no-run-gone");
    let sup = node("vdyn-test-supervisor");
    let child = node("vdyn-test-child");
    let sender = RunSender::open(&sup, &p, 16).expect("run sender");
    let receiver = RunReceiver::open(&child, &p).expect("run receiver");
    let peer = receiver.publisher(Role::Supervisor).expect("the publisher");
    drop(sender);
    drop(sup);
    match child_side::receive_run(&child, &receiver, peer) {
        Err(ChildError::Recv(RecvError::PeerGone {
            peer: Role::Supervisor,
            how: Gone::Exited,
        })) => {}
        other => panic!("expected the supervisor gone, got {other:?}"),
    }
}

/// The one slow test (CONNECT_TIMEOUT, 20 s): a live supervisor that never sends the run.
#[test]
fn a_child_gives_up_on_a_run_that_never_comes() {
    let p = prefix("no-run");
    let sup = node("vdyn-test-supervisor");
    let child = node("vdyn-test-child");
    let _sender = RunSender::open(&sup, &p, 16).expect("run sender");
    let receiver = RunReceiver::open(&child, &p).expect("run receiver");
    let peer = receiver.publisher(Role::Supervisor).expect("the publisher");
    let start = std::time::Instant::now();
    match child_side::receive_run(&child, &receiver, peer) {
        Err(e @ ChildError::NoRun) => {
            assert_eq!(e.to_string(), "the supervisor sent no run within 20 s");
        }
        other => panic!("expected no run, got {other:?}"),
    }
    assert!(start.elapsed() >= child_side::CONNECT_TIMEOUT);
}

#[test]
fn connect_waits_until_the_peers_are_there() {
    let looks = std::cell::Cell::new(0);
    let got = child_side::connect("the plant", || {
        looks.set(looks.get() + 1);
        looks.get() >= 3
    });
    assert!(got.is_ok());
    assert_eq!(looks.get(), 3);
    assert_eq!(child_side::exit_code(Role::Plant, Ok(())), 0);
    assert_eq!(
        child_side::exit_code(Role::Plant, Err(ChildError::NoRun)),
        runtime::child::CHILD_FAILED
    );
}

/// The controller alone, with the test as its plant and supervisor.
#[test]
fn the_controller_answers_each_measurement_and_refuses_an_unknown_kind() {
    let p = prefix("controller");
    let s = scenario(40);
    let bytes = resolved::encode(&s).expect("encode");
    let n = node("vdyn-test-plant");
    let measurements: Sender<MeasurementSample> =
        Sender::open(&n, &p, services::MEASUREMENT).expect("measurement");
    let commands: Receiver<CommandSample> =
        Receiver::open(&n, &p, services::COMMAND).expect("command");
    let hello: Receiver<Hello> = Receiver::open(&n, &p, services::HELLO).expect("hello");
    let run = RunSender::open(&n, &p, bytes.len()).expect("run");
    let cp = p.clone();
    let controller = spawn(move || controller_main(&child_options(&cp)));
    until("the controller's hello", || {
        hello.try_receive().expect("receive").is_some()
    });
    until("the controller's run subscriber", || run.subscribers() >= 1);
    run.send(&bytes).expect("send the run");
    // Its answer comes from the same controller, built from the same run, as in-process.
    let mut local = simulation::build::controller(&s).expect("controller");
    let mut schedule = Schedule::new(&s);
    let mut plant = simulation::plant_side::PlantSide::new(&s).expect("plant");
    let request = schedule.next_request();
    let wait = Wait::uninterrupted(WaitStrategy::Block);
    let mut answered = 0;
    let _ = plant.step(&request, |m, driver| {
        measurements
            .send(MeasurementSample {
                step: request.step,
                kind: Kind::Step.to_wire(),
                reserved: 0,
                measurement: *m,
                driver: *driver,
            })
            .expect("send a measurement");
        let c = commands
            .receive(&n, &wait, Role::Controller, &[], HANG)
            .expect("a command");
        assert_eq!(c.step, request.step);
        assert_eq!(c.sequence, answered);
        assert_eq!(Kind::from_wire(c.kind), Some(Kind::Step));
        assert_eq!(c.input, local.control(m, driver));
        assert_eq!(c.telemetry, local.telemetry());
        answered += 1;
        Ok::<_, std::convert::Infallible>((c.input, c.telemetry))
    });
    assert_eq!(answered, 1, "step 0 is a control step");
    measurements
        .send(MeasurementSample {
            kind: 9,
            ..MeasurementSample::default()
        })
        .expect("send");
    match controller.join() {
        Err(e @ ChildError::Protocol(_)) => {
            assert_eq!(
                e.to_string(),
                "the wire protocol was broken: a measurement of kind 9"
            );
        }
        other => panic!("expected a protocol error, got {other:?}"),
    }
}
