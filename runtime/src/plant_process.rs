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
use crate::wire::{CommandSample, GrantSample, Kind, MeasurementSample, RecordSample, Role};
use controller::Telemetry;
use iceoryx2::node::Node;
use plant::PlantInput;
use simulation::plant_side::{PlantSide, PlantStepError};
use simulation::realtime::{Arrivals, StepTiming};
use simulation::schedule::Schedule;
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
    let mut grants = Grants {
        receiver: grants,
        through: 0,
    };
    let stop_controller = || {
        measurement.send(MeasurementSample {
            kind: Kind::Stop.to_wire(),
            ..MeasurementSample::default()
        })
    };
    if let Some(rate) = o.realtime {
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
        return realtime(&ports, &mut grants, &scenario, &mut plant, rate);
    }
    let mut schedule = Schedule::new(&scenario);
    let mut record = RecordSample::default();
    loop {
        let k = schedule.next_step();
        // Past the last step, or at the window's end: wait for the supervisor (a stop, or a
        // window that reaches further). Within the window a grant is only looked at.
        let granted = if k >= scenario.steps {
            grants.wait_beyond(u64::MAX, &node, &wait, supervisor)?
        } else {
            match grants.poll()? {
                Granted::Through(t) if t > k => Granted::Through(t),
                Granted::Through(_) => grants.wait_beyond(k, &node, &wait, supervisor)?,
                Granted::Stop => Granted::Stop,
            }
        };
        if let Granted::Stop = granted {
            stop_controller()?;
            return Ok(());
        }
        let request = schedule.next_request();
        let mut handoff_ns = 0;
        let stepped = plant.step(&request, |m, driver| {
            let began = Instant::now();
            measurement.send(MeasurementSample {
                step: request.step,
                kind: Kind::Step.to_wire(),
                reserved: 0,
                measurement: *m,
                driver: *driver,
            })?;
            let watch = [controller, supervisor];
            let c = commands.receive(&node, &wait, Role::Controller, &watch, o.timeout)?;
            handoff_ns = (began.elapsed().as_nanos() as u64).saturating_sub(c.compute_ns);
            if c.step != request.step {
                return Err(ChildError::Protocol(format!(
                    "command for step {} at step {}",
                    c.step, request.step
                )));
            }
            Ok::<(PlantInput, Telemetry), ChildError>((c.input, c.telemetry))
        });
        record.set_request(&request);
        record.telemetry = plant.telemetry();
        record.handoff_ns = handoff_ns;
        // Replaying a real-time run's timing: what it decided at this step, as that run recorded.
        if let Some(t) = plant.timing() {
            record.set_timing(TIMED_BY_THE_LOG, &t, false);
        }
        record.truth = plant.truth();
        match stepped {
            Ok(()) => {
                record.kind = Kind::Step.to_wire();
                // The supervisor drains records in batches: wake it every few records, and
                // before the plant itself waits (the window's end, the last step), never per
                // record on the plant's path.
                let last_of_window = request.step + 1 >= grants.through.min(scenario.steps);
                if last_of_window || request.step.is_multiple_of(RECORDS_PER_WAKE) {
                    records.send(record)?;
                } else {
                    records.send_quietly(record)?;
                }
            }
            Err(
                err @ (PlantStepError::Plant(_)
                | PlantStepError::Command(_)
                | PlantStepError::Replayed(_)),
            ) => {
                // The supervisor records the failure and ends the run: wait for its stop.
                record.kind = Kind::Failed.to_wire();
                record.set_message(&err.to_string());
                records.send(record)?;
                grants.wait_beyond(u64::MAX, &node, &wait, supervisor)?;
                stop_controller()?;
                return Ok(());
            }
            Err(PlantStepError::Controller(e)) => {
                // The supervisor learns why from the record, naming the process at fault.
                record.kind = Kind::Aborted.to_wire();
                record.set_message(&e.to_string());
                let _ = records.send(record);
                return Err(e);
            }
        }
    }
}

/// The ports and peers of the plant's real-time loop.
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

/// Whether the record says the wall clock decided its step (a real-time run), or the replay of
/// a real-time run's log did.
const TIMED_BY_THE_CLOCK: u32 = 1;
/// See [`TIMED_BY_THE_CLOCK`].
const TIMED_BY_THE_LOG: u32 = 2;

/// The real-time loop (`--realtime <rate>`, [`simulation::realtime`]): step k's wall budget is
/// [w_k, w_k+1), w_k = t_k / rate after the start; the plant sends the measurement at w_k, takes
/// the newest command that has arrived at w_k+1 and steps with it; it never waits for the
/// controller. A step that starts after its own deadline is an overrun (the plant then runs
/// behind the clock, every step, until it has caught up). Waiting for the supervisor's window
/// (a pause, a recording that fell behind) stops the clock: the schedule moves by the wait.
fn realtime(
    p: &Ports<'_>,
    grants: &mut Grants,
    scenario: &simulation::scenario::Scenario,
    plant: &mut PlantSide,
    rate: f64,
) -> Result<(), ChildError> {
    let stop_controller = || {
        p.measurement.send(MeasurementSample {
            kind: Kind::Stop.to_wire(),
            ..MeasurementSample::default()
        })
    };
    let ratio = scenario.control_ratio().max(1);
    let wall = |k: u64| Duration::from_secs_f64(k as f64 * scenario.step / rate);
    let mut schedule = Schedule::new(scenario);
    let mut record = RecordSample::default();
    let mut origin: Option<Instant> = None;
    let mut sequence = 0u64;
    let mut next_check = Instant::now() + crate::channel::LIVENESS_PERIOD;
    // When the oldest measurement still unanswered was sent: a live controller silent for
    // longer than the timeout (on the run's clock: a pause does not count) is hung.
    let mut unanswered_since: Option<Instant> = None;
    // A failure that the supervisor learns from the plant's last record, naming its cause.
    let abort = |record: &mut RecordSample, e: ChildError| {
        record.kind = Kind::Aborted.to_wire();
        record.set_message(&e.to_string());
        let _ = p.records.send(*record);
        e
    };
    loop {
        let k = schedule.next_step();
        let asked = Instant::now();
        let granted = if k >= scenario.steps {
            grants.wait_beyond(u64::MAX, p.node, p.wait, p.supervisor)?
        } else {
            match grants.poll()? {
                Granted::Through(t) if t > k => Granted::Through(t),
                Granted::Through(_) => {
                    let g = grants.wait_beyond(k, p.node, p.wait, p.supervisor)?;
                    // The clock stood still while the window was closed.
                    let waited = asked.elapsed();
                    if let Some(o) = origin.as_mut() {
                        *o += waited;
                    }
                    if let Some(u) = unanswered_since.as_mut() {
                        *u += waited;
                    }
                    g
                }
                Granted::Stop => Granted::Stop,
            }
        };
        if let Granted::Stop = granted {
            stop_controller()?;
            return Ok(());
        }
        let mut stop_asked = || Ok(matches!(grants.poll()?, Granted::Stop));
        let origin = *origin.get_or_insert_with(Instant::now);
        let start = origin + wall(k);
        let deadline = origin + wall(k + 1);
        if wait_until(start, &mut stop_asked)? {
            stop_controller()?;
            return Ok(());
        }
        let began = Instant::now();
        let late = began - start;
        let request = schedule.next_request();
        record.set_request(&request);
        if let Some((m, driver)) = plant.sense(&request) {
            p.measurement.send(MeasurementSample {
                step: request.step,
                kind: Kind::Step.to_wire(),
                reserved: 0,
                measurement: m,
                driver,
            })?;
            unanswered_since.get_or_insert(began);
        }
        if wait_until(deadline, &mut stop_asked)? {
            stop_controller()?;
            return Ok(());
        }
        // Every command that has arrived, in order; the newest acts.
        let mut arrived = Arrivals::NONE;
        let mut newest = None;
        while let Some(c) = p.commands.try_receive()? {
            let broken = if c.sequence != sequence {
                Some(format!(
                    "command {} of the controller arrived after command {}: one was lost",
                    c.sequence,
                    sequence.wrapping_sub(1)
                ))
            } else if c.step > request.step
                || !c.step.is_multiple_of(ratio)
                || !arrived.add(c.step / ratio)
            {
                Some(format!(
                    "a command for the measurement of step {} at step {} (control ratio \
                     {ratio}, {} commands already arrived at this step)",
                    c.step, request.step, arrived.count
                ))
            } else {
                None
            };
            if let Some(why) = broken {
                return Err(abort(&mut record, ChildError::Protocol(why)));
            }
            sequence += 1;
            newest = Some(c);
        }
        let now = Instant::now();
        if newest.is_some() {
            // Answered: a new measurement starts the wait for the next answer.
            unanswered_since = None;
        }
        // No wait is on the controller, so its liveness is checked here, every 50 ms.
        if now >= next_check {
            next_check = now + crate::channel::LIVENESS_PERIOD;
            let alive = crate::liveness::check(p.node, &[p.controller, p.supervisor]);
            let hung = unanswered_since.is_some_and(|t| now - t > p.timeout);
            let failed = match alive {
                Err(crate::liveness::LivenessError::Gone { peer, how }) => {
                    Some(ChildError::Recv(crate::channel::RecvError::PeerGone {
                        peer,
                        how,
                    }))
                }
                Err(crate::liveness::LivenessError::State(e)) => Some(ChildError::Channel(e)),
                Ok(()) if hung => Some(ChildError::Recv(crate::channel::RecvError::Timeout {
                    peer: Role::Controller,
                    timeout_s: p.timeout.as_secs_f64(),
                })),
                Ok(()) => None,
            };
            if let Some(e) = failed {
                return Err(abort(&mut record, e));
            }
        }
        let held = match newest {
            Some(c) => plant.hold::<ChildError>(&request, c.step, c.input, c.telemetry),
            None => Ok(()),
        };
        let stepped = held.and_then(|()| plant.actuate::<ChildError>());
        record.telemetry = plant.telemetry();
        record.handoff_ns = 0;
        let timing = StepTiming {
            acting: plant.acting(),
            arrived,
            late_ns: Some(late.as_nanos() as u64),
            overrun_ns: None,
        };
        record.set_timing(TIMED_BY_THE_CLOCK, &timing, began > deadline);
        record.truth = plant.truth();
        match stepped {
            Ok(()) => {
                record.kind = Kind::Step.to_wire();
                let last_of_window = request.step + 1 >= grants.through.min(scenario.steps);
                if last_of_window || request.step.is_multiple_of(RECORDS_PER_WAKE) {
                    p.records.send(record)?;
                } else {
                    p.records.send_quietly(record)?;
                }
            }
            Err(err) => {
                record.kind = Kind::Failed.to_wire();
                record.set_message(&err.to_string());
                p.records.send(record)?;
                grants.wait_beyond(u64::MAX, p.node, p.wait, p.supervisor)?;
                stop_controller()?;
                return Ok(());
            }
        }
    }
}
