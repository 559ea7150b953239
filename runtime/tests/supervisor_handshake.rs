//! The supervisor's side of the handshake ([`MultiProcess::launch`]) without the binary: the
//! "children" it starts are a shell script that writes down its command line and then waits,
//! exits or kills itself; where a child must speak, a thread of this test reads the run's
//! prefix from that command line and says hello on its behalf. Each refusal is checked: another
//! wire version, a role that is no child's, a child that exits or dies at its start, Ctrl-C.

mod common;

use common::{HANG, Release, node, scenario, spawn, until};
use runtime::channel::{Sender, WaitStrategy};
use runtime::handshake::RunReceiver;
use runtime::liveness::Gone;
use runtime::services;
use runtime::supervisor::{Layout, MultiOptions, MultiProcess, RuntimeError};
use runtime::wire::{Hello, Role, WIRE_VERSION};
use simulation::run::Controls;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A child that waits (at most 30 s, the hang guard) until the test is done.
const WAITS: &str =
    "i=0; while [ ! -e \"$d/done\" ] && [ $i -lt 1500 ]; do sleep 0.02; i=$((i+1)); done";

/// Writes the children's script into `dir`. It is written by a shell of its own, so that no
/// file descriptor of it is ever open for writing in this (multi-threaded, forking) process:
/// such a descriptor inherited by another test's child would make its exec fail (ETXTBSY).
fn script(dir: &Path, plant: &str, controller: &str) -> PathBuf {
    let path = dir.join("child");
    let body = format!(
        "#!/bin/sh\nexec 2>/dev/null\nd='{}'\necho \"$*\" > \"$d/$1.tmp\" && mv \"$d/$1.tmp\" \"$d/$1.args\"\n\
         case \"$1\" in\n  plant-process) {plant};;\n  *) {controller};;\nesac\n",
        dir.display()
    );
    let status = std::process::Command::new("/bin/sh")
        .args(["-c", "printf '%s' \"$0\" > \"$1\" && chmod +x \"$1\""])
        .arg(&body)
        .arg(&path)
        .status()
        .expect("sh");
    assert!(status.success());
    path
}

/// A child's stand-in: reads the prefix from the command line the script wrote, opens the
/// child's hello and run ports, says `hello` and holds its node until released.
fn speaker(dir: PathBuf, role: Role, hello: Hello, release: Release) -> common::Joined<()> {
    spawn(move || {
        let args = dir.join(format!("{}-process.args", role.name()));
        until("the child's command line", || args.exists());
        let line = std::fs::read_to_string(&args).expect("the command line");
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = words
            .iter()
            .position(|w| *w == "--prefix")
            .expect("--prefix");
        let prefix = words[at + 1];
        let n = node("vdyn-test-child");
        let sender: Sender<Hello> = Sender::open(&n, prefix, services::HELLO).expect("hello");
        let _run = RunReceiver::open(&n, prefix).expect("run");
        until("the supervisor's hello subscriber", || {
            sender.subscribers() >= 1
        });
        sender.send(hello).expect("send the hello");
        release.wait();
    })
}

fn hello(role: u32, version: u32) -> Hello {
    Hello {
        role,
        version,
        pid: std::process::id(),
        reserved: 0,
    }
}

/// Launches a run whose children are `program`; the error it refuses with.
fn launch(program: PathBuf, controls: &Controls) -> RuntimeError {
    let options = MultiOptions {
        wait: WaitStrategy::Block,
        timeout: HANG,
        program,
        layout: Layout::Free,
        realtime: None,
    };
    match MultiProcess::launch(&scenario(20), &options, controls) {
        Ok(_) => panic!("the launch was not refused"),
        Err(e) => e,
    }
}

fn done(dir: &Path) {
    std::fs::write(dir.join("done"), b"").expect("done");
}

#[test]
fn a_child_of_another_wire_version_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let release = Release::default();
    let p = speaker(
        dir.path().into(),
        Role::Plant,
        hello(Role::Plant.to_wire(), WIRE_VERSION + 1),
        release.clone(),
    );
    // The plant alone speaks: its hello is refused whatever the controller would say.
    let e = launch(script(dir.path(), WAITS, WAITS), &Controls::default());
    done(dir.path());
    release.set();
    match &e {
        RuntimeError::Version {
            role: Role::Plant,
            theirs,
            ours,
        } => {
            assert_eq!((*theirs, *ours), (WIRE_VERSION + 1, WIRE_VERSION));
            assert!(e.to_string().contains("rebuild them together"), "{e}");
        }
        other => panic!("expected a version refusal, got {other:?}"),
    }
    p.join();
}

#[test]
fn a_hello_from_a_role_that_is_no_child_is_refused() {
    for role in [Role::Supervisor.to_wire(), 9] {
        let dir = tempfile::tempdir().expect("tempdir");
        let release = Release::default();
        let p = speaker(
            dir.path().into(),
            Role::Plant,
            hello(role, WIRE_VERSION),
            release.clone(),
        );
        let e = launch(script(dir.path(), WAITS, WAITS), &Controls::default());
        done(dir.path());
        release.set();
        match e {
            RuntimeError::Protocol(m) => assert_eq!(m, format!("unknown role {role}")),
            other => panic!("expected a protocol error, got {other:?}"),
        }
        p.join();
    }
}

#[test]
fn a_child_that_exits_at_its_start_is_named_with_its_status() {
    let dir = tempfile::tempdir().expect("tempdir");
    let e = launch(script(dir.path(), "exit 3", WAITS), &Controls::default());
    done(dir.path());
    match &e {
        RuntimeError::EndedAtStart {
            role: Role::Plant,
            how: Gone::Exited,
            status,
        } => assert!(status.contains('3'), "{status}"),
        other => panic!("expected the plant ended at its start, got {other:?}"),
    }
}

#[test]
fn a_child_killed_at_its_start_is_named_as_died() {
    let dir = tempfile::tempdir().expect("tempdir");
    let e = launch(
        script(dir.path(), WAITS, "kill -KILL $$"),
        &Controls::default(),
    );
    done(dir.path());
    match &e {
        RuntimeError::EndedAtStart {
            role: Role::Controller,
            how: Gone::Died,
            ..
        } => assert!(
            e.to_string()
                .contains("controller process died during start-up")
        ),
        other => panic!("expected the controller died at its start, got {other:?}"),
    }
}

#[test]
fn ctrl_c_during_the_handshake_ends_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let controls = Controls::default();
    controls
        .stop
        .store(true, std::sync::atomic::Ordering::Relaxed);
    let start = std::time::Instant::now();
    let e = launch(script(dir.path(), WAITS, WAITS), &controls);
    done(dir.path());
    assert!(
        matches!(
            e,
            RuntimeError::Peer(runtime::channel::RecvError::Interrupted)
        ),
        "{e:?}"
    );
    // Not the connect timeout (20 s): the flag ended the wait (a hang guard, not a race).
    assert!(start.elapsed() < Duration::from_secs(20));
}
