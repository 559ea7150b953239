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
use simulation::schedule::Schedule;
use std::time::Instant;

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
            Err(err @ (PlantStepError::Plant(_) | PlantStepError::Command(_))) => {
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
