//! The supervisor's side of the multi-process run: it launches the plant and the controller
//! processes, checks their wire version at the handshake, sends them the resolved run, and then
//! records what the plant streams: the plant drives its own steps within a window the supervisor
//! grants ([`GrantSample`]), and the supervisor drains its records ([`RecordSample`]) in order,
//! granting further as it goes. The recording runs beside the plant, not between its steps; a
//! pause, a pace or a stop is simply a window not granted (docs/lockstep.md).
//!
//! Every record is checked against the request the supervisor's own [`simulation::schedule`]
//! makes for that step (the same code from the same resolved run), so a plant that stepped
//! something else is a protocol error, not a silent difference.
//!
//! A child that dies (SIGKILL, a crash) or exits is reported by name with the step within
//! [`crate::channel::LIVENESS_PERIOD`] and a little, named by its exit status (the one killed by
//! a signal is the cause, whichever the others noticed first); the other child is then stopped,
//! and what the dead nodes left in shared memory is cleaned up, so an immediate rerun works.

use crate::channel::{self, ChannelError, Receiver, RecvError, Sender, Svc, Wait, WaitStrategy};
use crate::child::{ChildProcess, SpawnError};
use crate::child_side::{CONNECT_TIMEOUT, ChildOptions};
use crate::handshake::RunSender;
use crate::liveness::{self, Gone, Peer, PollError, poll_until};
use crate::services::{self, run_prefix};
use crate::wire::{CommandSample, GrantSample, Hello, Kind, RecordSample, Role, WIRE_VERSION};
use controller::Telemetry;
use iceoryx2::node::Node;
use plant::TruthState;
use simulation::in_process::InProcess;
use simulation::record::latency::LatencyHistogram;
use simulation::run::{self, Controls, Observer, Outputs, RunError, RunReport};
use simulation::scenario::Scenario;
use simulation::scenario::resolved::{self, ResolvedError};
use simulation::step::{StepFailed, StepRequest, Stepper};
use std::os::unix::process::ExitStatusExt;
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
    /// Where the processes run.
    pub layout: Layout,
    /// `Some(rate)`: a real-time run (`--realtime`): the plant steps on the wall clock at this
    /// rate (simulated seconds per wall second) and never waits for the controller
    /// ([`simulation::realtime`]); `None`: the deterministic lock-step.
    pub realtime: Option<f64>,
}

impl Default for MultiOptions {
    /// The lock-step of this executable's children in the pair layout, waiting by
    /// [`DEFAULT_WAIT`] and calling a peer hung after [`DEFAULT_PEER_TIMEOUT`]: the one set of
    /// defaults every command starts from.
    fn default() -> Self {
        Self {
            wait: DEFAULT_WAIT,
            timeout: DEFAULT_PEER_TIMEOUT,
            // `current_exe` reads this link (Linux): should it be unreadable, starting the
            // children fails naming it, and says why.
            program: std::env::current_exe().unwrap_or_else(|_| PathBuf::from("/proc/self/exe")),
            layout: Layout::default(),
            realtime: None,
        }
    }
}

/// How the processes wait for each other unless told otherwise: the plant and the controller
/// hand the pair's core to each other by yielding it, and block after 200 µs without an answer
/// (a pause, a long step), so that nothing spins for long (docs/lockstep.md has the figures).
pub const DEFAULT_WAIT: WaitStrategy = WaitStrategy::YieldThenBlock(Duration::from_micros(200));

/// How long a live peer may take to answer before it is called hung, unless told otherwise: far
/// beyond any step or hand-off here, short enough that a hung run is reported while one waits.
pub const DEFAULT_PEER_TIMEOUT: Duration = Duration::from_secs(10);

/// Where the three processes of a run run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// Wherever the scheduler puts them (or where a pin of the whole run put them).
    Free,
    /// The plant and the controller share one core, the last this process may use: they never
    /// compute at the same time, so they take turns on it, handing it over at the cost of a
    /// context switch; the supervisor records on the other cores (and a monitor keeps off the
    /// pair's core too, [`crate::affinity::pin_off_the_pair_core`]). On one core, as `Free`.
    #[default]
    Pair,
}

impl Layout {
    /// Parses `free` or `pair`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "free" => Some(Self::Free),
            "pair" => Some(Self::Pair),
            _ => None,
        }
    }

    /// The text [`Self::parse`] reads.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Free => "free",
            Self::Pair => "pair",
        }
    }
}

impl std::fmt::Display for Layout {
    /// [`Self::name`].
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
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
    /// A child ended before it had connected (a crash, a kill, a refusal of its own).
    #[error("the {role} process {how} during start-up ({status})")]
    EndedAtStart {
        /// Which child.
        role: Role,
        /// "died" (killed by a signal) or "exited".
        how: Gone,
        /// Its exit status, as the operating system gave it.
        status: String,
    },
    /// The processes could not be placed on their cores.
    #[error("cannot place the processes on their cores: {0}")]
    Layout(#[from] crate::affinity::PinError),
    /// A wait failed: a peer died, exited or hung, or Ctrl-C.
    #[error("{0}")]
    Peer(#[from] RecvError),
    /// The lock-step was broken (a sample for another step, an unknown role or kind).
    #[error("the wire protocol was broken: {0}")]
    Protocol(String),
    /// The plant process could not go on and said why (its controller died or hung).
    #[error("{0}")]
    Plant(String),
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
    let initial = InProcess::new(scenario)?.initial();
    match MultiProcess::launch(scenario, options, controls) {
        Ok(mut stepper) => {
            run::run_stepper(scenario, out_dir, &mut stepper, controls, observer, outputs)
        }
        // A run that could not start still leaves its outputs: the initial state, and a
        // summary that says why it did not complete.
        Err(e) => run::run_stepper(
            scenario,
            out_dir,
            &mut NotStarted {
                initial,
                error: Some(e),
            },
            controls,
            observer,
            outputs,
        ),
    }
}

/// The stepper of a run whose processes could not be started: its first step fails with why.
struct NotStarted {
    initial: TruthState,
    error: Option<RuntimeError>,
}

impl Stepper for NotStarted {
    fn initial(&mut self) -> TruthState {
        self.initial
    }

    fn step(&mut self, _: &StepRequest) -> Result<(TruthState, Telemetry), StepFailed> {
        let e = self
            .error
            .take()
            .unwrap_or(RuntimeError::Protocol("the run did not start".into()));
        Err(StepFailed::Runtime(Box::new(e)))
    }
}

/// Plant and controller in their own processes.
pub struct MultiProcess {
    node: Node<Svc>,
    grants: Sender<GrantSample>,
    records: Receiver<RecordSample>,
    commands: Receiver<CommandSample>,
    plant: ChildProcess,
    controller: ChildProcess,
    peers: Vec<Peer>,
    wait: Wait,
    timeout: Duration,
    initial: TruthState,
    /// The plant may run every step below this one.
    granted: u64,
    /// How far ahead of the recording a grant reaches.
    window: u64,
    /// The hand-off to the controller, as the plant measured it, of every control step.
    handoff: LatencyHistogram,
    stopped: bool,
    /// The rate of a real-time run.
    realtime: Option<f64>,
    /// Whether timing decides when commands act (real time, or the replay of a log).
    timed: bool,
    /// What timing decided at the last step, as the plant recorded it.
    timing: Option<simulation::realtime::StepTiming>,
    /// The supervisor's pin to the cores the pair does not use, undone with the run.
    _recording: Option<crate::affinity::Pin>,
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
        let grants: Sender<GrantSample> = Sender::open(&node, &prefix, services::GRANT)?;
        let records: Receiver<RecordSample> = Receiver::open(&node, &prefix, services::RECORD)?;
        let hello: Receiver<Hello> = Receiver::open(&node, &prefix, services::HELLO)?;
        let commands: Receiver<CommandSample> = Receiver::open(&node, &prefix, services::COMMAND)?;
        let run = RunSender::open(&node, &prefix, bytes.len())?;
        let child = ChildOptions {
            prefix,
            wait: o.wait,
            timeout: o.timeout,
            realtime: o.realtime,
        };
        let spawn = |role: Role| {
            ChildProcess::spawn(role.name(), &o.program, &child.args(role), Stdio::inherit())
        };
        // The children inherit the supervisor's cores at their start: pin it to the pair's
        // core while it starts them, then to the others for the run.
        let cores = crate::affinity::allowed_cores();
        let pair = match (o.layout, cores.split_last()) {
            (Layout::Pair, Some((&last, rest))) if !rest.is_empty() => Some((last, rest.to_vec())),
            _ => None,
        };
        let starting = match &pair {
            Some((core, _)) => Some(crate::affinity::pin_to(*core)?),
            None => None,
        };
        let plant = spawn(Role::Plant)?;
        let controller = spawn(Role::Controller)?;
        drop(starting);
        let recording = match &pair {
            Some((_, rest)) => Some(crate::affinity::pin_to_cores(rest)?),
            None => None,
        };
        // A paced run grants one step at a time, so that the plant steps when the pace says;
        // otherwise the window is the record queue's length.
        let window = if controls.pace.is_some() {
            1
        } else {
            services::RECORD_QUEUE as u64
        };
        let mut me = Self {
            node,
            grants,
            records,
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
            granted: 0,
            window,
            handoff: LatencyHistogram::new(),
            stopped: false,
            realtime: o.realtime,
            timed: o.realtime.is_some() || scenario.replayed_timing.is_some(),
            timing: None,
            _recording: recording,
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
        match child.exited() {
            Some(status) => RuntimeError::EndedAtStart {
                role,
                how: if status.signal().is_some() {
                    Gone::Died
                } else {
                    Gone::Exited
                },
                status: status.to_string(),
            },
            None => RuntimeError::Connect {
                role,
                seconds: CONNECT_TIMEOUT.as_secs(),
                exit: String::new(),
            },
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
            self.records.publisher(Role::Plant),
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
        let first = self.receive_record()?;
        if Kind::from_wire(first.kind) != Some(Kind::Initial) {
            return Err(RuntimeError::Protocol(format!(
                "the first record is of kind {}, not the initial state",
                first.kind
            )));
        }
        self.initial = first.truth;
        Ok(())
    }

    /// The next record. The plant's own waits for its controller are bounded by the timeout, so
    /// the supervisor waits longer for the plant: a hung controller is then named by the plant
    /// (its record says so) rather than mistaken for a hung plant.
    fn receive_record(&mut self) -> Result<RecordSample, RuntimeError> {
        let patience = self.timeout.saturating_mul(2) + Duration::from_secs(1);
        let received =
            self.records
                .receive(&self.node, &self.wait, Role::Plant, &self.peers, patience);
        match received {
            Ok(r) => Ok(r),
            Err(RecvError::PeerGone { .. }) => {
                // What a child sent before it went is still to be read: its record says why.
                if let Ok(Some(r)) = self.records.try_receive() {
                    return Ok(r);
                }
                Err(self.diagnose())
            }
            Err(e) => Err(e.into()),
        }
    }

    /// A child is gone: which one, and how, from the exit statuses (the operating system's word,
    /// not what a peer inferred). A child killed by a signal is the cause; the other may only
    /// have followed it out.
    fn diagnose(&mut self) -> RuntimeError {
        if let Some(e) = self.killed() {
            return e;
        }
        let gone = |peer: Role| {
            RuntimeError::Peer(RecvError::PeerGone {
                peer,
                how: Gone::Exited,
            })
        };
        match (self.plant.exited(), self.controller.exited()) {
            (None, Some(_)) => gone(Role::Controller),
            // The plant's exit ends the records; neither having exited, liveness said the plant.
            (Some(_), _) => gone(Role::Plant),
            (None, None) => RuntimeError::Peer(RecvError::PeerGone {
                peer: Role::Plant,
                how: Gone::Died,
            }),
        }
    }

    /// The child killed by a signal, if one was, waiting a moment for the exit statuses (the
    /// second child may be following the first out).
    fn killed(&mut self) -> Option<RuntimeError> {
        let never = std::sync::atomic::AtomicBool::new(false);
        let signalled = |c: &mut ChildProcess| c.exited().is_some_and(|s| s.signal().is_some());
        let (plant, controller) = (&mut self.plant, &mut self.controller);
        let _ = poll_until(
            Duration::from_millis(300),
            Duration::from_millis(2),
            &never,
            || {
                let both = plant.exited().is_some() && controller.exited().is_some();
                let any = signalled(plant) || signalled(controller);
                Ok::<_, std::convert::Infallible>((both || any).then_some(()))
            },
        );
        let died = |peer| {
            RuntimeError::Peer(RecvError::PeerGone {
                peer,
                how: Gone::Died,
            })
        };
        if signalled(&mut self.plant) {
            Some(died(Role::Plant))
        } else if signalled(&mut self.controller) {
            Some(died(Role::Controller))
        } else {
            None
        }
    }

    /// Grants the plant a window that reaches `window` steps past `step`, once half of the last
    /// one is used (a grant costs a sample and a wake-up: not one per step).
    fn grant_from(&mut self, step: u64) -> Result<(), RuntimeError> {
        if self.granted > step + self.window / 2 {
            return Ok(());
        }
        self.granted = step + self.window;
        self.grants.send(GrantSample {
            through: self.granted,
            kind: Kind::Step.to_wire(),
            reserved: 0,
        })?;
        Ok(())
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
        self.grant_from(r.step).map_err(fail)?;
        let rec = self.receive_record().map_err(fail)?;
        match Kind::from_wire(rec.kind) {
            Some(Kind::Step) => {}
            Some(Kind::Failed) if rec.step == r.step => {
                return Err(StepFailed::Plant(rec.message()));
            }
            Some(Kind::Aborted) => {
                // The plant says why it stopped; a child killed by a signal says it better.
                let e = self
                    .killed()
                    .unwrap_or_else(|| RuntimeError::Plant(rec.message()));
                return Err(fail(e));
            }
            _ => {
                return Err(fail(RuntimeError::Protocol(format!(
                    "a record of kind {} for step {} at step {}",
                    rec.kind, rec.step, r.step
                ))));
            }
        }
        if rec.step != r.step {
            return Err(fail(RuntimeError::Protocol(format!(
                "the record of step {} at step {}",
                rec.step, r.step
            ))));
        }
        if rec.request() != *r {
            return Err(fail(RuntimeError::Protocol(format!(
                "the plant ran step {} with another request than the supervisor's schedule",
                r.step
            ))));
        }
        if rec.control == 1 && self.realtime.is_none() {
            self.handoff.record(Duration::from_nanos(rec.handoff_ns));
        }
        self.timing = rec.timing();
        if self.timed && self.timing.is_none() {
            return Err(fail(RuntimeError::Protocol(format!(
                "the record of step {} says nothing of its timing in a timed run",
                r.step
            ))));
        }
        Ok((rec.truth, rec.telemetry))
    }

    fn check(&mut self) -> Result<(), StepFailed> {
        if liveness::check(&self.node, &self.peers).is_err() {
            return Err(StepFailed::Runtime(Box::new(self.diagnose())));
        }
        Ok(())
    }

    fn handoff(&self) -> Option<simulation::record::latency::Latency> {
        // A real-time run hands nothing off: its commands' delays are in the command log.
        self.realtime.is_none().then(|| self.handoff.summary())
    }

    fn timed(&self) -> bool {
        self.timed
    }

    fn timing(&self) -> Option<simulation::realtime::StepTiming> {
        self.timing
    }

    fn realtime_rate(&self) -> Option<f64> {
        self.realtime
    }

    fn finish(&mut self) {
        if self.stopped {
            return;
        }
        let _ = self.grants.send(GrantSample {
            kind: Kind::Stop.to_wire(),
            ..GrantSample::default()
        });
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
