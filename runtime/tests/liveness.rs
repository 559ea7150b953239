//! Liveness without the supervisor binary: [`poll_until`]'s four endings; a peer whose node
//! left (dropped) reads as exited and one whose process was SIGKILLed (a child of this test
//! binary, re-run as a helper) reads as dead; a receive that watches a peer ends when it goes,
//! times out when it is alive and silent, and stops at the stop flag; child processes are
//! reaped and killed.

mod common;

use common::{HANG, node, prefix, until};
use runtime::channel::{Receiver, RecvError, Sender, Wait, WaitStrategy};
use runtime::child::ChildProcess;
use runtime::liveness::{self, Gone, LivenessError, PollError, poll_until};
use runtime::services;
use runtime::wire::{Hello, Role};
use std::os::unix::process::ExitStatusExt;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[test]
fn poll_until_gives_the_first_value() {
    let mut calls = 0;
    let never = AtomicBool::new(false);
    let v = poll_until(HANG, Duration::from_millis(1), &never, || {
        calls += 1;
        Ok::<_, String>((calls == 3).then_some(calls * 10))
    });
    assert_eq!(v.expect("a value"), 30);
    assert_eq!(calls, 3, "it polls until the first value and no more");
}

#[test]
fn poll_until_passes_a_failure_on_at_once() {
    let mut calls = 0;
    let never = AtomicBool::new(false);
    let v: Result<(), _> = poll_until(HANG, Duration::from_millis(1), &never, || {
        calls += 1;
        Err("the plant process died")
    });
    assert!(matches!(
        v,
        Err(PollError::Failed("the plant process died"))
    ));
    assert_eq!(calls, 1);
}

#[test]
fn poll_until_stops_at_the_flag_but_takes_a_value_first() {
    let stop = AtomicBool::new(true);
    let mut calls = 0;
    let v: Result<(), PollError<()>> = poll_until(HANG, Duration::from_millis(1), &stop, || {
        calls += 1;
        Ok(None)
    });
    assert!(matches!(v, Err(PollError::Interrupted)));
    assert_eq!(calls, 1, "a set flag ends the loop after one look");
    // What has already arrived is taken even when the flag is set.
    let v = poll_until(HANG, Duration::from_millis(1), &stop, || {
        Ok::<_, ()>(Some(7))
    });
    assert_eq!(v.ok(), Some(7));
}

#[test]
fn poll_until_times_out_after_its_timeout() {
    let timeout = Duration::from_millis(30);
    let mut calls = 0;
    let never = AtomicBool::new(false);
    let start = Instant::now();
    let v: Result<(), PollError<()>> =
        poll_until(timeout, Duration::from_millis(1), &never, || {
            calls += 1;
            Ok(None)
        });
    let waited = start.elapsed();
    assert!(matches!(v, Err(PollError::Timeout(t)) if t == timeout));
    // Not before the timeout (a lower bound holds on any machine); the upper bound is a hang
    // guard only.
    assert!(waited >= timeout, "gave up after {waited:?}");
    assert!(waited < HANG);
    assert!(calls >= 2, "it polled again before giving up");
    assert_eq!(
        PollError::<std::io::Error>::Timeout(Duration::from_millis(1500)).to_string(),
        "nothing within 1.5 s"
    );
}

#[test]
fn a_live_peer_passes_and_a_dropped_one_has_exited() {
    let p = prefix("dropped");
    let me = node("vdyn-test-watcher");
    let hello: Receiver<Hello> = Receiver::open(&me, &p, services::HELLO).expect("receiver");
    let peer_node = node("vdyn-test-peer");
    let sender: Sender<Hello> = Sender::open(&peer_node, &p, services::HELLO).expect("sender");
    let peer = hello
        .publisher(Role::Controller)
        .expect("the peer's publisher");
    assert_eq!(peer.node, *peer_node.id());
    liveness::check(&me, &[peer]).expect("alive");
    liveness::check(&me, &[]).expect("nobody to watch");
    drop(sender);
    drop(peer_node);
    match liveness::check(&me, &[peer]) {
        Err(
            e @ LivenessError::Gone {
                peer: Role::Controller,
                how: Gone::Exited,
            },
        ) => {
            assert_eq!(e.to_string(), "the controller process exited");
        }
        other => panic!("expected the controller gone, got {other:?}"),
    }
}

/// A node in an iceoryx2 world of its own (its own file prefix): other tests' nodes, which clean
/// up dead nodes when they are created, cannot remove a dead node this test is looking at (it
/// would then read as exited rather than dead).
fn isolated_node(name: &str, world: u32) -> iceoryx2::node::Node<runtime::channel::Svc> {
    use iceoryx2::prelude::*;
    let mut config = iceoryx2::config::Config::default();
    config.global.prefix =
        FileName::new(format!("vdyn_killed_{world}_").as_bytes()).expect("a prefix");
    NodeBuilder::new()
        .name(&NodeName::new(name).expect("a name"))
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<runtime::channel::Svc>()
        .expect("a node")
}

/// The helper process of [`a_sigkilled_peer_is_dead`]: run by it (not by the test runner) with
/// the prefix in `VDYN_RUNTIME_TEST_PREFIX`; it opens a publisher there and sleeps until killed.
#[test]
#[ignore = "a helper process that the liveness tests start themselves"]
fn helper_publisher_until_killed() {
    let Ok(p) = std::env::var("VDYN_RUNTIME_TEST_PREFIX") else {
        panic!("run by a_sigkilled_peer_is_dead only");
    };
    let Ok(pid) = std::env::var("VDYN_RUNTIME_TEST_PARENT") else {
        panic!("run by a_sigkilled_peer_is_dead only");
    };
    // The parent's isolated world.
    let n = isolated_node("vdyn-test-helper", pid.parse().expect("a pid"));
    let _sender: Sender<Hello> = Sender::open(&n, &p, services::HELLO).expect("sender");
    std::thread::sleep(HANG);
}

#[test]
fn a_sigkilled_peer_is_dead() {
    let p = prefix("killed");
    let me = isolated_node("vdyn-test-watcher", std::process::id());
    let hello: Receiver<Hello> = Receiver::open(&me, &p, services::HELLO).expect("receiver");
    let exe = std::env::current_exe().expect("this test binary");
    let mut child = std::process::Command::new(exe)
        .args([
            "--exact",
            "helper_publisher_until_killed",
            "--ignored",
            "--nocapture",
        ])
        .env("VDYN_RUNTIME_TEST_PREFIX", &p)
        .env("VDYN_RUNTIME_TEST_PARENT", std::process::id().to_string())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("the helper");
    until("the helper's publisher", || hello.publishers() >= 1);
    let peer = hello.publisher(Role::Plant).expect("the helper's node");
    liveness::check(&me, &[peer]).expect("alive");
    child.kill().expect("SIGKILL");
    let status = child.wait().expect("reaped");
    assert_eq!(status.signal(), Some(libc::SIGKILL));
    // The node's file lock is released with the process: dead at once, no timeout involved.
    match liveness::check(&me, &[peer]) {
        Err(LivenessError::Gone {
            peer: Role::Plant,
            how: Gone::Died,
        }) => {}
        other => panic!("expected the plant dead, got {other:?}"),
    }
    // A receive watching it says so too, instead of waiting for its timeout.
    let wait = Wait::uninterrupted(WaitStrategy::Block);
    match hello.receive(&me, &wait, Role::Plant, &[peer], HANG) {
        Err(
            e @ RecvError::PeerGone {
                peer: Role::Plant,
                how: Gone::Died,
            },
        ) => {
            assert_eq!(e.to_string(), "the plant process died");
        }
        other => panic!("expected the plant dead, got {other:?}"),
    }
    liveness::cleanup_dead_nodes(&me);
}

/// A receive with every wait strategy ends with the watched peer's departure, well before its
/// timeout ([`HANG`]): liveness, not the timeout, ends it.
#[test]
fn a_receive_ends_when_its_peer_goes() {
    for strategy in [
        WaitStrategy::Block,
        WaitStrategy::Spin,
        WaitStrategy::SpinThenBlock(Duration::from_micros(20)),
        WaitStrategy::YieldThenBlock(Duration::from_micros(200)),
    ] {
        let p = prefix("peer-goes");
        let me = node("vdyn-test-watcher");
        let hello: Receiver<Hello> = Receiver::open(&me, &p, services::HELLO).expect("receiver");
        let (ready, gone) = (common::Release::default(), common::Release::default());
        let (r, g) = (ready.clone(), gone.clone());
        let p2 = p.clone();
        let peer_thread = common::spawn(move || {
            let n = node("vdyn-test-peer");
            let _s: Sender<Hello> = Sender::open(&n, &p2, services::HELLO).expect("sender");
            r.set();
            g.wait();
        });
        ready.wait();
        let peer = hello.publisher(Role::Supervisor).expect("the peer");
        gone.set();
        let start = Instant::now();
        let got = hello.receive(
            &me,
            &Wait::uninterrupted(strategy),
            Role::Supervisor,
            &[peer],
            HANG,
        );
        assert!(
            matches!(
                got,
                Err(RecvError::PeerGone {
                    peer: Role::Supervisor,
                    how: Gone::Exited
                })
            ),
            "{strategy:?}: {got:?}"
        );
        assert!(
            start.elapsed() < HANG,
            "{strategy:?}: it waited for the timeout"
        );
        peer_thread.join();
    }
}

#[test]
fn a_sample_sent_before_the_peer_left_is_still_received() {
    let p = prefix("last-words");
    let me = node("vdyn-test-watcher");
    let hello: Receiver<Hello> = Receiver::open(&me, &p, services::HELLO).expect("receiver");
    let n = node("vdyn-test-peer");
    let s: Sender<Hello> = Sender::open(&n, &p, services::HELLO).expect("sender");
    let peer = hello.publisher(Role::Plant).expect("the peer");
    s.send(Hello {
        role: Role::Plant.to_wire(),
        version: 99,
        pid: 7,
        reserved: 0,
    })
    .expect("send");
    let wait = Wait::uninterrupted(WaitStrategy::Block);
    let h = hello
        .receive(&me, &wait, Role::Plant, &[peer], HANG)
        .expect("the sample that was there");
    assert_eq!((h.role, h.version, h.pid), (Role::Plant.to_wire(), 99, 7));
    drop(s);
    drop(n);
    assert!(matches!(
        hello.receive(&me, &wait, Role::Plant, &[peer], HANG),
        Err(RecvError::PeerGone { .. })
    ));
}

#[test]
fn a_receive_from_a_live_silent_peer_times_out() {
    let p = prefix("silent");
    let me = node("vdyn-test-watcher");
    let hello: Receiver<Hello> = Receiver::open(&me, &p, services::HELLO).expect("receiver");
    let n = node("vdyn-test-peer");
    let _s: Sender<Hello> = Sender::open(&n, &p, services::HELLO).expect("sender");
    let peer = hello.publisher(Role::Controller).expect("the peer");
    // Short enough for a test, longer than one liveness period (50 ms), so that the peer is
    // checked (and found alive) before the timeout is called.
    let timeout = Duration::from_millis(120);
    let start = Instant::now();
    let got = hello.receive(
        &me,
        &Wait::uninterrupted(WaitStrategy::Block),
        Role::Controller,
        &[peer],
        timeout,
    );
    match got {
        Err(
            e @ RecvError::Timeout {
                peer: Role::Controller,
                ..
            },
        ) => {
            assert_eq!(e.to_string(), "no answer from the controller within 0.12 s");
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    assert!(
        start.elapsed() >= timeout,
        "timed out early: {:?}",
        start.elapsed()
    );
}

#[test]
fn a_receive_stops_at_the_stop_flag() {
    let p = prefix("stopped");
    let me = node("vdyn-test-watcher");
    let hello: Receiver<Hello> = Receiver::open(&me, &p, services::HELLO).expect("receiver");
    let wait = Wait {
        strategy: WaitStrategy::Block,
        stop: Arc::new(AtomicBool::new(false)),
    };
    assert!(!wait.stopped());
    let stop = wait.stop.clone();
    let setter = common::spawn(move || {
        std::thread::sleep(Duration::from_millis(20));
        stop.store(true, Ordering::Relaxed);
    });
    let got = hello.receive(&me, &wait, Role::Plant, &[], HANG);
    assert!(matches!(got, Err(RecvError::Interrupted)), "{got:?}");
    assert!(wait.stopped());
    setter.join();
}

fn sh(script: &str) -> ChildProcess {
    ChildProcess::spawn(
        "plant",
        std::path::Path::new("/bin/sh"),
        &["-c".to_string(), script.to_string()],
        std::process::Stdio::null(),
    )
    .expect("sh")
}

#[test]
fn a_child_that_leaves_by_itself_is_reaped_with_its_status() {
    let mut c = sh("exit 4");
    assert_eq!(c.what(), "plant");
    // `stop` waits up to its grace for the exit; the grace is a hang guard here.
    c.stop(HANG);
    let status = c.exited().expect("ended");
    assert_eq!(status.code(), Some(4));
    assert!(c.exit_note().contains('4'), "{}", c.exit_note());
}

#[test]
fn a_child_that_stays_is_killed() {
    let mut c = sh("sleep 30");
    assert_eq!(c.exited(), None);
    assert_eq!(c.exit_note(), "");
    c.stop(Duration::from_millis(10));
    assert_eq!(c.exited().and_then(|s| s.signal()), Some(libc::SIGKILL));
}

#[test]
fn a_dropped_child_is_killed_and_reaped() {
    let c = sh("sleep 30");
    let pid = c.id() as libc::pid_t;
    drop(c);
    // Reaped: the pid names no process (not even a zombie). Pids are handed out in sequence,
    // so its reuse within these microseconds is not a concern.
    // SAFETY: kill with signal 0 only checks that the process exists.
    let r = unsafe { libc::kill(pid, 0) };
    assert_eq!(r, -1);
    assert_eq!(
        std::io::Error::last_os_error().raw_os_error(),
        Some(libc::ESRCH)
    );
}

#[test]
fn a_program_that_cannot_start_is_named() {
    let e = ChildProcess::spawn(
        "controller",
        std::path::Path::new("/nonexistent/vdyn"),
        &[],
        std::process::Stdio::null(),
    )
    .expect_err("no such program");
    assert_eq!(e.what, "controller");
    assert_eq!(e.source.kind(), std::io::ErrorKind::NotFound);
    assert!(e.to_string().contains("/nonexistent/vdyn"));
}

/// A fact of iceoryx2 0.10 the runtime must reckon with: what a publisher sent and a subscriber
/// had not yet taken is gone once the publisher is dropped (a clean exit drops it). So a
/// peer's last sample (the plant's stop to its controller, an `Aborted` record) is not certain
/// to be read after the peer left; should iceoryx2 keep them one day, this test says so.
#[test]
fn a_departed_publisher_s_untaken_samples_are_lost() {
    let p = prefix("lost");
    let me = node("vdyn-test-watcher");
    let hello: Receiver<Hello> = Receiver::open(&me, &p, services::HELLO).expect("receiver");
    let n = node("vdyn-test-peer");
    let s: Sender<Hello> = Sender::open(&n, &p, services::HELLO).expect("sender");
    s.send(Hello::default()).expect("send");
    drop(s);
    assert!(hello.try_receive().expect("receive").is_none());
}
