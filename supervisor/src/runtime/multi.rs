//! The supervisor's side of the multi-process run: it launches the plant and the controller
//! processes, checks their wire version at the handshake, and drives them in lock-step, one
//! step sample out and one truth sample back per plant step.
//!
//! A child that dies (SIGKILL, a crash) or exits is reported by name with the step within
//! [`super::channel::LIVENESS_PERIOD`] and a little; the other child is then stopped, and what
//! the dead nodes left in shared memory is cleaned up, so an immediate rerun works.

use super::channel::{self, INTERRUPTED, Receiver, RecvError, Sender, Svc, WaitStrategy};
use super::wire::{
    CommandSample, Hello, ROLE_CONTROLLER, ROLE_PLANT, StepSample, TruthSample, WIRE_VERSION, kind,
};
use crate::run::{StepFailed, StepRequest, Stepper};
use crate::scenario::Scenario;
use controller::Telemetry;
use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::node::Node;
use plant::TruthState;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Options of a multi-process run.
#[derive(Debug, Clone)]
pub struct MultiOptions {
    /// How every process waits for its peer.
    pub wait: WaitStrategy,
    /// How long to wait for an answer from a live peer before calling it hung.
    pub timeout: Duration,
    /// The program to run as the plant and the controller (this executable by default).
    pub program: PathBuf,
    /// Real-time pacing: simulated seconds per wall second (`None`: as fast as possible).
    pub pace: Option<f64>,
}

/// Why the multi-process runtime failed.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// The transport could not be set up.
    #[error("cannot set up the run's services: {0}")]
    Setup(String),
    /// A child process could not be started.
    #[error("cannot start the {role} process ({program}): {source}")]
    Spawn {
        /// Which.
        role: &'static str,
        /// The program.
        program: String,
        /// Why.
        source: std::io::Error,
    },
    /// A child announced another version of the wire contract.
    #[error(
        "the {role} process speaks wire-contract version {theirs}, this supervisor version \
         {ours}: rebuild them together (cargo build --release -p supervisor)"
    )]
    Version {
        /// Which.
        role: &'static str,
        /// Its version.
        theirs: u32,
        /// Ours.
        ours: u32,
    },
    /// A child did not connect.
    #[error("the {role} process did not connect within {seconds} s{exit}")]
    Connect {
        /// Which.
        role: &'static str,
        /// The timeout.
        seconds: u64,
        /// How it ended, if it did.
        exit: String,
    },
    /// A wait failed: a peer died, exited or hung, or Ctrl-C.
    #[error("{0}")]
    Peer(#[from] RecvError),
    /// The lock-step was broken (a sample for another step).
    #[error("lock-step broken: {0}")]
    Protocol(String),
}

static RUN_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A service prefix unique to this run: pid, a counter and the clock, so that runs and parallel
/// tests never share services.
pub fn run_prefix() -> String {
    let n = RUN_COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!("vdyn/{}-{n}-{nanos}", std::process::id())
}

/// Plant and controller in their own processes.
pub struct MultiProcess {
    node: Node<Svc>,
    steps: Sender<StepSample>,
    truth: Receiver<TruthSample>,
    _commands: Receiver<CommandSample>,
    plant: Child,
    controller: Child,
    plant_node: Option<UniqueNodeId>,
    controller_node: Option<UniqueNodeId>,
    wait: WaitStrategy,
    timeout: Duration,
    initial: TruthState,
    stopped: bool,
}

fn spawn(
    o: &MultiOptions,
    role: &'static str,
    scenario: &Scenario,
    prefix: &str,
) -> Result<Child, RuntimeError> {
    let mut c = Command::new(&o.program);
    c.arg(format!("{role}-process"))
        .arg("--prefix")
        .arg(prefix)
        .arg("--scenario")
        .arg(&scenario.file)
        .arg("--controller")
        .arg(scenario.closed_loop.controller.name())
        .arg("--wait")
        .arg(o.wait.name())
        .arg("--timeout-ms")
        .arg(o.timeout.as_millis().to_string())
        .stdin(Stdio::null());
    c.spawn().map_err(|source| RuntimeError::Spawn {
        role,
        program: o.program.display().to_string(),
        source,
    })
}

fn exit_note(child: &mut Child) -> String {
    match child.try_wait() {
        Ok(Some(status)) => format!(" (it ended: {status})"),
        _ => String::new(),
    }
}

impl MultiProcess {
    /// Sets up the run's services, launches both children and completes the handshake.
    pub fn launch(scenario: &Scenario, o: &MultiOptions) -> Result<Self, RuntimeError> {
        let setup = |e: channel::ChannelError| RuntimeError::Setup(e.to_string());
        let prefix = run_prefix();
        let node = channel::node("vdyn-supervisor").map_err(setup)?;
        let steps: Sender<StepSample> = Sender::open(&node, &prefix, "step").map_err(setup)?;
        let truth: Receiver<TruthSample> =
            Receiver::open(&node, &prefix, "truth").map_err(setup)?;
        let hello: Receiver<Hello> = Receiver::open(&node, &prefix, "hello").map_err(setup)?;
        let commands: Receiver<CommandSample> =
            Receiver::open(&node, &prefix, "command").map_err(setup)?;
        let mut plant = spawn(o, "plant", scenario, &prefix)?;
        let controller = match spawn(o, "controller", scenario, &prefix) {
            Ok(c) => c,
            Err(e) => {
                let _ = plant.kill();
                let _ = plant.wait();
                return Err(e);
            }
        };
        let mut me = Self {
            node,
            steps,
            truth,
            _commands: commands,
            plant_node: None,
            controller_node: None,
            plant,
            controller,
            wait: o.wait,
            timeout: o.timeout,
            initial: TruthState::default(),
            stopped: false,
        };
        if let Err(e) = me.handshake(&hello) {
            me.kill();
            return Err(e);
        }
        Ok(me)
    }

    fn handshake(&mut self, hello: &Receiver<Hello>) -> Result<(), RuntimeError> {
        let limit = super::processes::CONNECT_TIMEOUT;
        let start = Instant::now();
        let (mut plant, mut controller) = (false, false);
        while !(plant && controller) {
            if let Some(h) = hello
                .try_receive()
                .map_err(|e| RuntimeError::Setup(e.to_string()))?
            {
                let role = match h.role {
                    ROLE_PLANT => "plant",
                    ROLE_CONTROLLER => "controller",
                    _ => return Err(RuntimeError::Protocol(format!("unknown role {}", h.role))),
                };
                if h.version != WIRE_VERSION {
                    return Err(RuntimeError::Version {
                        role,
                        theirs: h.version,
                        ours: WIRE_VERSION,
                    });
                }
                plant |= h.role == ROLE_PLANT;
                controller |= h.role == ROLE_CONTROLLER;
                continue;
            }
            for (role, child, done) in [
                ("plant", &mut self.plant, plant),
                ("controller", &mut self.controller, controller),
            ] {
                let ended = !done && matches!(child.try_wait(), Ok(Some(_)));
                if ended || start.elapsed() > limit {
                    return Err(RuntimeError::Connect {
                        role,
                        seconds: limit.as_secs(),
                        exit: exit_note(child),
                    });
                }
            }
            if INTERRUPTED.load(Ordering::Relaxed) {
                return Err(RuntimeError::Peer(RecvError::Interrupted));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        self.plant_node = self.truth.publisher_node();
        self.controller_node = self._commands.publisher_node();
        let first = self.receive_truth()?;
        self.initial = first.truth;
        Ok(())
    }

    fn receive_truth(&mut self) -> Result<TruthSample, RuntimeError> {
        let (Some(p), Some(c)) = (self.plant_node, self.controller_node) else {
            return Err(RuntimeError::Protocol(
                "the children's nodes are not known".into(),
            ));
        };
        let watch = [("plant", p), ("controller", c)];
        Ok(self
            .truth
            .receive(&self.node, self.wait, "plant", &watch, self.timeout)?)
    }

    /// Kills both children (if still running) and reaps them.
    fn kill(&mut self) {
        for c in [&mut self.plant, &mut self.controller] {
            if matches!(c.try_wait(), Ok(None)) {
                let _ = c.kill();
            }
            let _ = c.wait();
        }
        self.stopped = true;
        channel::cleanup_dead_nodes(&self.node);
    }
}

impl Stepper for MultiProcess {
    fn initial(&mut self) -> TruthState {
        self.initial
    }

    fn step(&mut self, r: &StepRequest) -> Result<(TruthState, Telemetry), StepFailed> {
        let fail =
            |e: RuntimeError| StepFailed::Runtime(crate::run::RunError::Runtime(Box::new(e)));
        let e = &r.secrets.effectiveness;
        let sample = StepSample {
            step: r.step,
            kind: kind::STEP,
            control: u32::from(r.control),
            time: r.time,
            driver: r.driver,
            effectiveness: [e.steer, e.wheel_torque, e.suspension],
            grip: r.secrets.grip,
        };
        self.steps
            .send(sample)
            .map_err(|x| fail(RuntimeError::Setup(x.to_string())))?;
        let t = self.receive_truth().map_err(fail)?;
        if t.step != r.step {
            return Err(fail(RuntimeError::Protocol(format!(
                "truth of step {} at step {}",
                t.step, r.step
            ))));
        }
        if t.kind == kind::FAILED {
            return Err(StepFailed::Plant(t.message()));
        }
        Ok((t.truth, t.telemetry))
    }

    fn finish(&mut self) {
        if self.stopped {
            return;
        }
        let stop = StepSample {
            kind: kind::STOP,
            ..StepSample::default()
        };
        let _ = self.steps.send(stop);
        // Give the children a moment to leave cleanly, then make sure they are gone.
        let deadline = Instant::now() + Duration::from_secs(2);
        for c in [&mut self.plant, &mut self.controller] {
            while matches!(c.try_wait(), Ok(None)) && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        self.kill();
    }
}

impl Drop for MultiProcess {
    fn drop(&mut self) {
        self.finish();
    }
}
