//! The plant process: drives its own steps from the resolved run (the requests come from the
//! simulation core's [`Schedule`], the same as in-process), through the one plant-side step
//! ([`PlantSide`]), within the step window the supervisor grants, reaching the controller process
//! for a command at every control period and streaming every step to the supervisor as a
//! record.
//!
//! Only causality waits: the controller's command at a control step, and a new window when the
//! granted one is used up (the supervisor has not recorded far enough, is paused, or paces the
//! run). The supervisor's recording runs beside the plant, not between its steps.

use crate::channel::{self, Receiver, Sender, Svc, Wait};
use crate::child_side::{ChildError, ChildOptions, FOREVER, connect, receive_run};
use crate::handshake::{RunReceiver, announce};
use crate::liveness::Peer;
use crate::services;
use crate::wire::{
    CommandSample, GrantSample, Kind, MeasurementSample, RecordSample, Role, TimedBy,
};
use controller::Telemetry;
use iceoryx2::node::Node;
use plant::PlantInput;
use simulation::plant_side::{PlantSide, PlantStepError};
use simulation::realtime::{Arrivals, StepTiming};
use simulation::schedule::Schedule;
use simulation::step::StepRequest;
use std::time::{Duration, Instant};

/// Records sent between two wake-ups of the supervisor: a batch of about 0.1 ms of stepping, so
/// the supervisor on its own core never waits long for what has been sent.
const RECORDS_PER_WAKE: u64 = 16;

/// What the supervisor's grants say now.
enum Granted {
    /// Steps below this one may run.
    Through(u64),
    /// The run ends.
    Stop,
}

/// The plant's end of the `grant` service.
struct Grants {
    receiver: Receiver<GrantSample>,
    through: u64,
}

impl Grants {
    /// Takes every grant that arrived (the newest window counts; a stop ends the run).
    fn poll(&mut self) -> Result<Granted, ChildError> {
        while let Some(g) = self.receiver.try_receive()? {
            if self.take(&g)? {
                return Ok(Granted::Stop);
            }
        }
        Ok(Granted::Through(self.through))
    }

    /// Waits for a grant beyond `step`, or a stop; only the supervisor's death ends the wait
    /// otherwise (a pause may last any time).
    fn wait_beyond(
        &mut self,
        step: u64,
        node: &Node<Svc>,
        wait: &Wait,
        supervisor: Peer,
    ) -> Result<Granted, ChildError> {
        loop {
            if let Granted::Stop = self.poll()? {
                return Ok(Granted::Stop);
            }
            if self.through > step {
                return Ok(Granted::Through(self.through));
            }
            let g = self
                .receiver
                .receive(node, wait, Role::Supervisor, &[supervisor], FOREVER)?;
            if self.take(&g)? {
                return Ok(Granted::Stop);
            }
        }
    }

    /// Applies a grant; true for a stop.
    fn take(&mut self, g: &GrantSample) -> Result<bool, ChildError> {
        match Kind::from_wire(g.kind) {
            Some(Kind::Stop) => Ok(true),
            Some(Kind::Step) => {
                self.through = self.through.max(g.through);
                Ok(false)
            }
            _ => Err(ChildError::Protocol(format!("a grant of kind {}", g.kind))),
        }
    }
}

/// Runs the plant process until the supervisor says stop, or a peer is gone.
pub fn plant_main(o: &ChildOptions) -> Result<(), ChildError> {
    let node = channel::node("vdyn-plant")?;
    let grants: Receiver<GrantSample> = Receiver::open(&node, &o.prefix, services::GRANT)?;
    let records: Sender<RecordSample> = Sender::open(&node, &o.prefix, services::RECORD)?;
    let measurement: Sender<MeasurementSample> =
        Sender::open(&node, &o.prefix, services::MEASUREMENT)?;
    let commands: Receiver<CommandSample> = Receiver::open(&node, &o.prefix, services::COMMAND)?;
    let hello = Sender::open(&node, &o.prefix, services::HELLO)?;
    let run = RunReceiver::open(&node, &o.prefix)?;
    connect("the supervisor and the controller", || {
        grants.publishers() >= 1
            && records.subscribers() >= 1
            && measurement.subscribers() >= 1
            && commands.publishers() >= 1
            && hello.subscribers() >= 1
            && run.publishers() >= 1
    })?;
    let supervisor = grants
        .publisher(Role::Supervisor)
        .ok_or(ChildError::NodeGone(Role::Supervisor))?;
    let controller = commands
        .publisher(Role::Controller)
        .ok_or(ChildError::NodeGone(Role::Controller))?;
    announce(&hello, Role::Plant)?;
    let scenario = receive_run(&node, &run, supervisor)?;
    let mut plant = PlantSide::new(&scenario)?;
    records.send(RecordSample {
        kind: Kind::Initial.to_wire(),
        truth: plant.truth(),
        ..RecordSample::default()
    })?;

    let wait = Wait::uninterrupted(o.wait);
    let ports = Ports {
        node: &node,
        records: &records,
        measurement: &measurement,
        commands: &commands,
        supervisor,
        controller,
        wait: &wait,
        timeout: o.timeout,
    };
    let mut grants = Grants {
        receiver: grants,
        through: 0,
    };
    let mut timing: Box<dyn CommandTiming> = match o.realtime {
        Some(rate) => Box::new(WallClock::new(&scenario, rate)),
        None => Box::new(LockStep),
    };
    run_steps(&ports, &mut grants, &scenario, &mut plant, timing.as_mut())
}

/// The ports and peers of the plant's loop.
struct Ports<'a> {
    node: &'a Node<Svc>,
    records: &'a Sender<RecordSample>,
    measurement: &'a Sender<MeasurementSample>,
    commands: &'a Receiver<CommandSample>,
    supervisor: Peer,
    controller: Peer,
    wait: &'a Wait,
    timeout: Duration,
}

impl Ports<'_> {
    /// Tells the controller the run is over.
    fn stop_controller(&self) -> Result<(), ChildError> {
        self.measurement.send(MeasurementSample {
            kind: Kind::Stop.to_wire(),
            ..MeasurementSample::default()
        })?;
        Ok(())
    }

    /// Sends step k's measurement to the controller.
    fn send_measurement(
        &self,
        step: u64,
        m: &plant::SensorMeasurement,
        driver: &controller::DriverRequest,
    ) -> Result<(), ChildError> {
        self.measurement.send(MeasurementSample {
            step,
            kind: Kind::Step.to_wire(),
            reserved: 0,
            measurement: *m,
            driver: *driver,
        })?;
        Ok(())
    }
}

/// How one step went, as the loop acts on it.
enum Stepped {
    /// The step ran.
    Ran,
    /// The plant's step failed, or the command was not finite, or the replayed run stopped
    /// here: the supervisor records it and ends the run.
    Failed(String),
    /// The controller could not be reached, or broke the protocol: the plant leaves, its last
    /// record naming the cause.
    Aborted(ChildError),
    /// The supervisor said stop while the step waited for the clock.
    Stop,
}

/// When commands act, and how the controller is reached for them: the lock-step (the plant
/// waits for the answer at each control step; a replayed real-time log decides inside
/// [`PlantSide`] which answer acts when) or the wall clock of a real-time run. The loop around
/// it (grants, records, failures) is [`run_steps`], the same for every mode.
trait CommandTiming {
    /// The supervisor's window was closed for `waited`: a clock stands still meanwhile.
    fn window_waited(&mut self, _waited: Duration) {}

    /// Runs `request` on `plant`; fills the record's hand-off and timing.
    fn step(
        &mut self,
        p: &Ports<'_>,
        grants: &mut Grants,
        plant: &mut PlantSide,
        request: &StepRequest,
        record: &mut RecordSample,
    ) -> Result<Stepped, ChildError>;
}

/// The plant's step loop for every mode: waits for the supervisor's window, runs the step the
/// mode's way, and streams its record (batched); a failure is recorded and the run ends at the
/// supervisor's stop, an abort leaves at once.
fn run_steps(
    p: &Ports<'_>,
    grants: &mut Grants,
    scenario: &simulation::scenario::Scenario,
    plant: &mut PlantSide,
    timing: &mut dyn CommandTiming,
) -> Result<(), ChildError> {
    let mut schedule = Schedule::new(scenario);
    let mut record = RecordSample::default();
    loop {
        let k = schedule.next_step();
        // Past the last step, or at the window's end: wait for the supervisor (a stop, or a
        // window that reaches further). Within the window a grant is only looked at.
        let granted = if k >= scenario.steps {
            grants.wait_beyond(u64::MAX, p.node, p.wait, p.supervisor)?
        } else {
            match grants.poll()? {
                Granted::Through(t) if t > k => Granted::Through(t),
                Granted::Through(_) => {
                    let asked = Instant::now();
                    let g = grants.wait_beyond(k, p.node, p.wait, p.supervisor)?;
                    timing.window_waited(asked.elapsed());
                    g
                }
                Granted::Stop => Granted::Stop,
            }
        };
        if let Granted::Stop = granted {
            return p.stop_controller();
        }
        let request = schedule.next_request();
        record.set_request(&request);
        let stepped = timing.step(p, grants, plant, &request, &mut record)?;
        record.telemetry = plant.telemetry();
        record.truth = plant.truth();
        match stepped {
            Stepped::Ran => {
                record.kind = Kind::Step.to_wire();
                // The supervisor drains records in batches: wake it every few records, and
                // before the plant itself waits (the window's end, the last step), never per
                // record on the plant's path.
                let last_of_window = request.step + 1 >= grants.through.min(scenario.steps);
                if last_of_window || request.step.is_multiple_of(RECORDS_PER_WAKE) {
                    p.records.send(record)?;
                } else {
                    p.records.send_quietly(record)?;
                }
            }
            Stepped::Failed(message) => {
                // The supervisor records the failure and ends the run: wait for its stop.
                record.kind = Kind::Failed.to_wire();
                record.set_message(&message);
                p.records.send(record)?;
                grants.wait_beyond(u64::MAX, p.node, p.wait, p.supervisor)?;
                return p.stop_controller();
            }
            Stepped::Aborted(e) => {
                // The supervisor learns why from the record, naming the process at fault.
                record.kind = Kind::Aborted.to_wire();
                record.set_message(&e.to_string());
                let _ = p.records.send(record);
                return Err(e);
            }
            Stepped::Stop => return p.stop_controller(),
        }
    }
}

/// The lock-step: at a control step the measurement goes out and the plant waits for the
/// command (the supervisor's pace and pause reach it through the window). A replayed real-time
/// run's log, carried by the scenario, decides inside [`PlantSide::step`] when each answer
/// acts.
struct LockStep;

impl CommandTiming for LockStep {
    fn step(
        &mut self,
        p: &Ports<'_>,
        _grants: &mut Grants,
        plant: &mut PlantSide,
        request: &StepRequest,
        record: &mut RecordSample,
    ) -> Result<Stepped, ChildError> {
        let mut handoff_ns = 0;
        let stepped = plant.step(request, |m, driver| {
            let began = Instant::now();
            p.send_measurement(request.step, m, driver)?;
            let watch = [p.controller, p.supervisor];
            let c = p
                .commands
                .receive(p.node, p.wait, Role::Controller, &watch, p.timeout)?;
            handoff_ns = (began.elapsed().as_nanos() as u64).saturating_sub(c.compute_ns);
            if c.step != request.step {
                return Err(ChildError::Protocol(format!(
                    "command for step {} at step {}",
                    c.step, request.step
                )));
            }
            Ok::<(PlantInput, Telemetry), ChildError>((c.input, c.telemetry))
        });
        record.handoff_ns = handoff_ns;
        // Replaying a real-time run's timing: what it decided at this step, as that run recorded.
        if let Some(t) = plant.timing() {
            record.set_timing(TimedBy::Log, &t, false);
        }
        Ok(match stepped {
            Ok(()) => Stepped::Ran,
            Err(PlantStepError::Controller(e)) => Stepped::Aborted(e),
            Err(err) => Stepped::Failed(err.to_string()),
        })
    }
}

/// Waits until `t` on the wall clock: sleeps while more than 300 µs are left (the kernel's
/// timer slack is about 50 µs), in naps of at most [`crate::channel::LIVENESS_PERIOD`] with
/// `between` called after each (a stop, a dead peer: a slow rate must not make them wait a whole
/// step), then yields the core (to the controller, on the pair's core) until it is time.
/// Returns true if `between` said to stop.
fn wait_until(
    t: Instant,
    between: &mut impl FnMut() -> Result<bool, ChildError>,
) -> Result<bool, ChildError> {
    loop {
        let now = Instant::now();
        if now >= t {
            return Ok(false);
        }
        let left = t - now;
        if left > Duration::from_micros(300) {
            let nap = (left - Duration::from_micros(200)).min(crate::channel::LIVENESS_PERIOD);
            std::thread::sleep(nap);
            if nap == crate::channel::LIVENESS_PERIOD && between()? {
                return Ok(true);
            }
        } else {
            std::thread::yield_now();
        }
    }
}

/// The wall clock of a real-time run (`--realtime <rate>`, [`simulation::realtime`]): step k's
/// wall budget is [w_k, w_k+1), w_k = t_k / rate after the start; the plant sends the
/// measurement at w_k, takes the newest command that has arrived at w_k+1 and steps with it; it
/// never waits for the controller. A step that starts after its own deadline is an overrun (the
/// plant then runs behind the clock, every step, until it has caught up). Waiting for the
/// supervisor's window (a pause, a recording that fell behind) stops the clock: the schedule
/// moves by the wait.
struct WallClock {
    step: f64,
    rate: f64,
    ratio: u64,
    origin: Option<Instant>,
    /// The sequence number the next command must carry.
    sequence: u64,
    next_check: Instant,
    /// When the oldest measurement still unanswered was sent: a live controller silent for
    /// longer than the timeout (on the run's clock: a pause does not count) is hung.
    unanswered_since: Option<Instant>,
}

impl WallClock {
    fn new(scenario: &simulation::scenario::Scenario, rate: f64) -> Self {
        Self {
            step: scenario.step,
            rate,
            ratio: scenario.control_ratio().max(1),
            origin: None,
            sequence: 0,
            next_check: Instant::now() + crate::channel::LIVENESS_PERIOD,
            unanswered_since: None,
        }
    }

    fn wall(&self, k: u64) -> Duration {
        Duration::from_secs_f64(k as f64 * self.step / self.rate)
    }

    /// Every command that has arrived, in order (the newest acts), checked against the
    /// controller's sequence and the control periods.
    fn arrivals(
        &mut self,
        p: &Ports<'_>,
        k: u64,
    ) -> Result<(Arrivals, Option<CommandSample>), ChildError> {
        let ratio = self.ratio;
        let mut arrived = Arrivals::NONE;
        let mut newest = None;
        while let Some(c) = p.commands.try_receive()? {
            let broken = if c.sequence != self.sequence {
                Some(format!(
                    "command {} of the controller arrived after command {}: one was lost",
                    c.sequence,
                    self.sequence.wrapping_sub(1)
                ))
            } else if c.step > k || !c.step.is_multiple_of(ratio) || !arrived.add(c.step / ratio) {
                Some(format!(
                    "a command for the measurement of step {} at step {k} (control ratio                      {ratio}, {} commands already arrived at this step)",
                    c.step, arrived.count
                ))
            } else {
                None
            };
            if let Some(why) = broken {
                return Err(ChildError::Protocol(why));
            }
            self.sequence += 1;
            newest = Some(c);
        }
        if newest.is_some() {
            // Answered: a new measurement starts the wait for the next answer.
            self.unanswered_since = None;
        }
        Ok((arrived, newest))
    }

    /// No wait is on the controller, so its liveness (and the supervisor's) is checked here,
    /// every [`crate::channel::LIVENESS_PERIOD`]; a controller that leaves a measurement
    /// unanswered past the timeout is hung.
    fn check_peers(&mut self, p: &Ports<'_>) -> Result<(), ChildError> {
        let now = Instant::now();
        if now < self.next_check {
            return Ok(());
        }
        self.next_check = now + crate::channel::LIVENESS_PERIOD;
        let hung = self.unanswered_since.is_some_and(|t| now - t > p.timeout);
        match crate::liveness::check(p.node, &[p.controller, p.supervisor]) {
            Err(crate::liveness::LivenessError::Gone { peer, how }) => {
                Err(ChildError::Recv(crate::channel::RecvError::PeerGone {
                    peer,
                    how,
                }))
            }
            Err(crate::liveness::LivenessError::State(e)) => Err(ChildError::Channel(e)),
            Ok(()) if hung => Err(ChildError::Recv(crate::channel::RecvError::Timeout {
                peer: Role::Controller,
                timeout_s: p.timeout.as_secs_f64(),
            })),
            Ok(()) => Ok(()),
        }
    }
}

impl CommandTiming for WallClock {
    fn window_waited(&mut self, waited: Duration) {
        if let Some(o) = self.origin.as_mut() {
            *o += waited;
        }
        if let Some(u) = self.unanswered_since.as_mut() {
            *u += waited;
        }
    }

    fn step(
        &mut self,
        p: &Ports<'_>,
        grants: &mut Grants,
        plant: &mut PlantSide,
        request: &StepRequest,
        record: &mut RecordSample,
    ) -> Result<Stepped, ChildError> {
        let k = request.step;
        let mut stop_asked = || Ok(matches!(grants.poll()?, Granted::Stop));
        let origin = *self.origin.get_or_insert_with(Instant::now);
        let start = origin + self.wall(k);
        let deadline = origin + self.wall(k + 1);
        if wait_until(start, &mut stop_asked)? {
            return Ok(Stepped::Stop);
        }
        let began = Instant::now();
        let late = began - start;
        if let Some((m, driver)) = plant.sense(request) {
            if let Err(e) = p.send_measurement(k, &m, &driver) {
                return Ok(Stepped::Aborted(e));
            }
            self.unanswered_since.get_or_insert(began);
        }
        if wait_until(deadline, &mut stop_asked)? {
            return Ok(Stepped::Stop);
        }
        let (arrived, newest) = match self.arrivals(p, k).and_then(|a| {
            self.check_peers(p)?;
            Ok(a)
        }) {
            Ok(a) => a,
            Err(e) => return Ok(Stepped::Aborted(e)),
        };
        let held = match newest {
            Some(c) => plant.hold::<ChildError>(request, c.step, c.input, c.telemetry),
            None => Ok(()),
        };
        let stepped = held.and_then(|()| plant.actuate::<ChildError>());
        record.handoff_ns = 0;
        let timing = StepTiming {
            acting: plant.acting(),
            arrived,
            late_ns: Some(late.as_nanos() as u64),
            overrun_ns: None,
        };
        record.set_timing(TimedBy::Clock, &timing, began > deadline);
        Ok(match stepped {
            Ok(()) => Stepped::Ran,
            Err(err) => Stepped::Failed(err.to_string()),
        })
    }
}
