//! The supervisor's side of the multi-process run: it launches the plant and the controller
//! processes, checks their wire version at the handshake, sends them the resolved run, and
//! drives them in lock-step, one step sample out and one truth sample back per plant step.
//!
//! A child that dies (SIGKILL, a crash) or exits is reported by name with the step within
//! [`crate::channel::LIVENESS_PERIOD`] and a little; the other child is then stopped, and what
//! the dead nodes left in shared memory is cleaned up, so an immediate rerun works.

use crate::channel::{self, ChannelError, Receiver, RecvError, Sender, Svc, Wait, WaitStrategy};
use crate::child::{ChildProcess, SpawnError};
use crate::child_side::{CONNECT_TIMEOUT, ChildOptions};
use crate::handshake::RunSender;
use crate::liveness::{self, Peer, PollError, poll_until};
use crate::services::{self, run_prefix};
use crate::wire::{CommandSample, Hello, Kind, Role, StepSample, TruthSample, WIRE_VERSION};
use controller::Telemetry;
use iceoryx2::node::Node;
use plant::TruthState;
use simulation::in_process::InProcess;
use simulation::run::{self, Controls, Observer, Outputs, RunError, RunReport};
use simulation::scenario::Scenario;
use simulation::scenario::resolved::{self, ResolvedError};
use simulation::step::{StepFailed, StepRequest, Stepper};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::Duration;

/// Options of a multi-process run.
#[derive(Debug, Clone)]
pub struct MultiOptions {
    /// How every process waits for its peer.
    pub wait: WaitStrategy,
    /// How long to wait for an answer from a live peer before calling it hung.
    pub timeout: Duration,
    /// The program to run as the plant and the controller (this executable by default).
    pub program: PathBuf,
}

/// Why the multi-process runtime failed.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// The scenario could not be encoded for the children.
    #[error(transparent)]
    Resolved(#[from] ResolvedError),
    /// The transport could not be set up.
    #[error("cannot set up the run's services: {0}")]
    Setup(#[from] ChannelError),
    /// A child process could not be started.
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    /// A child announced another version of the wire contract.
    #[error(
        "the {role} process speaks wire-contract version {theirs}, this supervisor version \
         {ours}: rebuild them together (cargo build --release -p supervisor)"
    )]
    Version {
        /// Which child.
        role: Role,
        /// The version the child announced in its [`Hello`].
        theirs: u32,
        /// This supervisor's [`WIRE_VERSION`].
        ours: u32,
    },
    /// A child did not connect.
    #[error("the {role} process did not connect within {seconds} s{exit}")]
    Connect {
        /// Which child.
        role: Role,
        /// How long it was waited for: [`CONNECT_TIMEOUT`] in whole seconds.
        seconds: u64,
        /// How it ended, if it did.
        exit: String,
    },
    /// A wait failed: a peer died, exited or hung, or Ctrl-C.
    #[error("{0}")]
    Peer(#[from] RecvError),
    /// The lock-step was broken (a sample for another step, an unknown role or kind).
    #[error("lock-step broken: {0}")]
    Protocol(String),
}

/// Runs `scenario` with the plant and the controller in their own processes, in lock-step over
/// iceoryx2, and writes the same outputs as [`simulation::run::run`], to the byte. The
/// scenario is sent to the children as it is in memory (its changes included).
pub fn run_multi(
    scenario: &Scenario,
    out_dir: &Path,
    options: &MultiOptions,
    controls: &Controls,
    observer: &mut dyn Observer,
    outputs: Outputs,
) -> Result<RunReport, RunError> {
    // Refuse what the plant or the controller would refuse before any process starts.
    let _ = InProcess::new(scenario)?;
    let mut stepper = MultiProcess::launch(scenario, options, controls)
        .map_err(|e| RunError::Runtime(Box::new(e)))?;
    run::run_stepper(scenario, out_dir, &mut stepper, controls, observer, outputs)
}

/// Plant and controller in their own processes.
pub struct MultiProcess {
    node: Node<Svc>,
    steps: Sender<StepSample>,
    truth: Receiver<TruthSample>,
    commands: Receiver<CommandSample>,
    plant: ChildProcess,
    controller: ChildProcess,
    peers: Vec<Peer>,
    wait: Wait,
    timeout: Duration,
    initial: TruthState,
    stopped: bool,
}

impl MultiProcess {
    /// Sets up the run's services, launches both children, sends them the resolved run and
    /// completes the handshake.
    pub fn launch(
        scenario: &Scenario,
        o: &MultiOptions,
        controls: &Controls,
    ) -> Result<Self, RuntimeError> {
        let bytes = resolved::encode(scenario)?;
        let prefix = run_prefix();
        let node = channel::node("vdyn-supervisor")?;
        let steps: Sender<StepSample> = Sender::open(&node, &prefix, services::STEP)?;
        let truth: Receiver<TruthSample> = Receiver::open(&node, &prefix, services::TRUTH)?;
        let hello: Receiver<Hello> = Receiver::open(&node, &prefix, services::HELLO)?;
        let commands: Receiver<CommandSample> = Receiver::open(&node, &prefix, services::COMMAND)?;
        let run = RunSender::open(&node, &prefix, bytes.len())?;
        let child = ChildOptions {
            prefix,
            wait: o.wait,
            timeout: o.timeout,
        };
        let spawn = |role: Role| {
            ChildProcess::spawn(role.name(), &o.program, &child.args(role), Stdio::inherit())
        };
        let plant = spawn(Role::Plant)?;
        let controller = spawn(Role::Controller)?;
        let mut me = Self {
            node,
            steps,
            truth,
            commands,
            plant,
            controller,
            peers: Vec::new(),
            wait: Wait {
                strategy: o.wait,
                stop: controls.stop.clone(),
            },
            timeout: o.timeout,
            initial: TruthState::default(),
            stopped: false,
        };
        if let Err(e) = me.handshake(&hello, &run, &bytes) {
            me.kill();
            return Err(e);
        }
        Ok(me)
    }

    /// A child that ended before it connected, or the one that did not connect in time.
    fn connect_error(&mut self, role: Role) -> RuntimeError {
        let child = match role {
            Role::Controller => &mut self.controller,
            _ => &mut self.plant,
        };
        RuntimeError::Connect {
            role,
            seconds: CONNECT_TIMEOUT.as_secs(),
            exit: child.exit_note(),
        }
    }

    fn handshake(
        &mut self,
        hello: &Receiver<Hello>,
        run: &RunSender,
        bytes: &[u8],
    ) -> Result<(), RuntimeError> {
        let (mut plant, mut controller) = (false, false);
        let stop = self.wait.stop.clone();
        let greeted = poll_until(CONNECT_TIMEOUT, Duration::from_millis(1), &stop, || {
            while let Some(h) = hello.try_receive()? {
                let role = Role::from_wire(h.role)
                    .filter(|r| matches!(r, Role::Plant | Role::Controller))
                    .ok_or_else(|| RuntimeError::Protocol(format!("unknown role {}", h.role)))?;
                if h.version != WIRE_VERSION {
                    return Err(RuntimeError::Version {
                        role,
                        theirs: h.version,
                        ours: WIRE_VERSION,
                    });
                }
                plant |= role == Role::Plant;
                controller |= role == Role::Controller;
            }
            for (role, done) in [(Role::Plant, plant), (Role::Controller, controller)] {
                let child = match role {
                    Role::Plant => &mut self.plant,
                    _ => &mut self.controller,
                };
                if !done && child.exited().is_some() {
                    return Err(self.connect_error(role));
                }
            }
            Ok((plant && controller).then_some(()))
        });
        match greeted {
            Ok(()) => {}
            Err(PollError::Failed(e)) => return Err(e),
            Err(PollError::Interrupted) => return Err(RecvError::Interrupted.into()),
            Err(PollError::Timeout(_)) => {
                let late = if plant { Role::Controller } else { Role::Plant };
                return Err(self.connect_error(late));
            }
        }
        let (Some(p), Some(c)) = (
            self.truth.publisher(Role::Plant),
            self.commands.publisher(Role::Controller),
        ) else {
            return Err(RuntimeError::Protocol(
                "the children's nodes are not known".into(),
            ));
        };
        self.peers = vec![p, c];
        // Both children opened their `run` subscriber before they said hello.
        if run.subscribers() < 2 {
            return Err(RuntimeError::Protocol(format!(
                "{} of 2 children listen for the run",
                run.subscribers()
            )));
        }
        run.send(bytes)?;
        let first = self.receive_truth()?;
        self.initial = first.truth;
        Ok(())
    }

    fn receive_truth(&mut self) -> Result<TruthSample, RuntimeError> {
        Ok(self.truth.receive(
            &self.node,
            &self.wait,
            Role::Plant,
            &self.peers,
            self.timeout,
        )?)
    }

    /// Kills both children (if still running) and reaps them.
    fn kill(&mut self) {
        self.plant.kill();
        self.controller.kill();
        self.stopped = true;
        liveness::cleanup_dead_nodes(&self.node);
    }
}

impl Stepper for MultiProcess {
    fn initial(&mut self) -> TruthState {
        self.initial
    }

    fn step(&mut self, r: &StepRequest) -> Result<(TruthState, Telemetry), StepFailed> {
        let fail = |e: RuntimeError| StepFailed::Runtime(Box::new(e));
        let e = &r.secrets.effectiveness;
        let sample = StepSample {
            step: r.step,
            kind: Kind::Step.to_wire(),
            control: u32::from(r.control),
            time: r.time,
            driver: r.driver,
            effectiveness: [e.steer, e.wheel_torque, e.suspension],
            grip: r.secrets.grip,
        };
        self.steps.send(sample).map_err(|x| fail(x.into()))?;
        let t = self.receive_truth().map_err(fail)?;
        if t.step != r.step {
            return Err(fail(RuntimeError::Protocol(format!(
                "truth of step {} at step {}",
                t.step, r.step
            ))));
        }
        if t.kind == Kind::Failed.to_wire() {
            return Err(StepFailed::Plant(t.message()));
        }
        Ok((t.truth, t.telemetry))
    }

    fn finish(&mut self) {
        if self.stopped {
            return;
        }
        let stop = StepSample {
            kind: Kind::Stop.to_wire(),
            ..StepSample::default()
        };
        let _ = self.steps.send(stop);
        // Give the children a moment to leave cleanly, then make sure they are gone.
        let grace = Duration::from_secs(2);
        self.plant.stop(grace);
        self.controller.stop(grace);
        self.kill();
    }
}

impl Drop for MultiProcess {
    fn drop(&mut self) {
        self.finish();
    }
}
