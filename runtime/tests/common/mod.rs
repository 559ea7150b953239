//! Helpers shared by the runtime's integration tests: unique service prefixes, nodes, a short
//! scenario, threads joined with a hang guard, and a stand-in supervisor that speaks the
//! supervisor's side of the wire to a real plant and controller run in threads.

// Each test file uses a part of these helpers; the rest would warn as dead code there.
#![allow(dead_code)]

use iceoryx2::node::Node;
use runtime::channel::{Receiver, Sender, Svc, Wait, WaitStrategy};
use runtime::handshake::RunSender;
use runtime::services;
use runtime::wire::{GrantSample, Hello, Kind, RecordSample, Role};
use simulation::scenario::Scenario;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// A bound that only guards against a hang: every wait it bounds takes milliseconds on a quiet
/// machine; a loaded 2-core CI VM can stall a thread for a few scheduler ticks (tens of ms),
/// and a whole run of these tests for seconds, never for half a minute.
pub const HANG: Duration = Duration::from_secs(30);

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A service prefix no other test (in this process or another) uses: pid, test, counter.
pub fn prefix(test: &str) -> String {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("vdyn/test-{}-{test}-{n}", std::process::id())
}

/// A node of this process (the runtime's own constructor: explicit config, no signal handling).
pub fn node(name: &str) -> Node<Svc> {
    runtime::ipc::node(name).expect("an iceoryx2 node")
}

/// The 3-DOF thesis case cut to `steps` steps (its controller computes every 10th step).
pub fn scenario(steps: u64) -> Scenario {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/3dof_20ms.toml");
    let mut s = Scenario::from_file(&file).expect("the scenario");
    s.steps = steps;
    s.duration = steps as f64 * s.step;
    s
}

/// A thread whose result is awaited with a hang guard.
pub struct Joined<T>(mpsc::Receiver<T>);

/// Runs `f` on a thread of its own (the iceoryx2 ports it opens stay on it: they are not
/// `Send`).
pub fn spawn<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Joined<T> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    Joined(rx)
}

impl<T> Joined<T> {
    /// The thread's result; panics if it has not ended within [`HANG`].
    pub fn join(self) -> T {
        self.0.recv_timeout(HANG).expect("the thread ended in time")
    }
}

/// A flag a test sets to let the threads it started go (they hold their nodes until then).
#[derive(Clone, Default)]
pub struct Release(std::sync::Arc<AtomicBool>);

impl Release {
    /// Lets them go.
    pub fn set(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Waits (at most [`HANG`]) until set.
    pub fn wait(&self) {
        let start = std::time::Instant::now();
        while !self.0.load(Ordering::Relaxed) && start.elapsed() < HANG {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

/// Polls `ready` every millisecond until it holds; panics after [`HANG`].
pub fn until(what: &str, mut ready: impl FnMut() -> bool) {
    let start = std::time::Instant::now();
    while !ready() {
        assert!(start.elapsed() < HANG, "{what}: not within {HANG:?}");
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// The options a child runs with under `prefix`: blocking waits, the hang guard as timeout.
pub fn child_options(prefix: &str) -> runtime::child_side::ChildOptions {
    runtime::child_side::ChildOptions {
        prefix: prefix.to_string(),
        wait: WaitStrategy::Block,
        timeout: HANG,
        realtime: None,
    }
}

/// The supervisor's side of the wire, driven by hand: a test grants, stops and reads records.
pub struct FakeSupervisor {
    pub node: Node<Svc>,
    pub grants: Sender<GrantSample>,
    pub records: Receiver<RecordSample>,
    pub hello: Receiver<Hello>,
    pub run: RunSender,
}

impl FakeSupervisor {
    /// Opens the supervisor's ports under `prefix`, for a resolved run of `len` bytes.
    pub fn open(prefix: &str, len: usize) -> Self {
        let node = node("vdyn-test-supervisor");
        Self {
            grants: Sender::open(&node, prefix, services::GRANT).expect("grant"),
            records: Receiver::open(&node, prefix, services::RECORD).expect("record"),
            hello: Receiver::open(&node, prefix, services::HELLO).expect("hello"),
            run: RunSender::open(&node, prefix, len).expect("run"),
            node,
        }
    }

    /// Waits for `n` hellos and gives them in their order of arrival.
    pub fn greet(&self, n: usize) -> Vec<Hello> {
        let mut hellos = Vec::new();
        until("the hellos", || {
            while let Some(h) = self.hello.try_receive().expect("receive a hello") {
                hellos.push(h);
            }
            hellos.len() >= n
        });
        hellos
    }

    /// Sends the resolved run once `children` listen for it.
    pub fn send_run(&self, bytes: &[u8], children: usize) {
        until("the run's subscribers", || {
            self.run.subscribers() >= children
        });
        self.run.send(bytes).expect("send the run");
    }

    /// Greets a plant and a controller and sends them `scenario`; returns the initial record.
    pub fn start(&self, scenario: &Scenario) -> RecordSample {
        self.greet(2);
        let bytes = simulation::scenario::resolved::encode(scenario).expect("encode");
        self.send_run(&bytes, 2);
        let initial = self.record();
        assert_eq!(Kind::from_wire(initial.kind), Some(Kind::Initial));
        initial
    }

    /// The next record (panics after [`HANG`]).
    pub fn record(&self) -> RecordSample {
        self.records
            .receive(
                &self.node,
                &Wait::uninterrupted(WaitStrategy::Block),
                Role::Plant,
                &[],
                HANG,
            )
            .expect("a record")
    }

    /// Every record waiting now.
    pub fn drain(&self) -> Vec<RecordSample> {
        let mut out = Vec::new();
        while let Some(r) = self.records.try_receive().expect("receive a record") {
            out.push(r);
        }
        out
    }

    /// Grants every step below `through`.
    pub fn grant(&self, through: u64) {
        self.grant_kind(through, Kind::Step.to_wire());
    }

    /// Sends a grant of any kind number.
    pub fn grant_kind(&self, through: u64, kind: u32) {
        self.grants
            .send(GrantSample {
                through,
                kind,
                reserved: 0,
            })
            .expect("send a grant");
    }

    /// Ends the run.
    pub fn stop(&self) {
        self.grant_kind(0, Kind::Stop.to_wire());
    }
}
