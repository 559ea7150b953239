//! The controller process: answers each measurement with a command for the same step.

use crate::channel::{self, Receiver, RecvError, Sender, Wait};
use crate::child_side::{ChildError, ChildOptions, FOREVER, connect, receive_run};
use crate::handshake::{RunReceiver, announce};
use crate::knobs::ControllerJitter;
use crate::services;
use crate::wire::{CommandSample, Kind, MeasurementSample, Role};
use std::time::Instant;

/// Runs the controller process until the plant says stop, or the plant is gone.
pub fn controller_main(o: &ChildOptions) -> Result<(), ChildError> {
    crate::knobs::abort_at_start_if_asked();
    let node = channel::node("vdyn-controller")?;
    let measurements: Receiver<MeasurementSample> =
        Receiver::open(&node, &o.prefix, services::MEASUREMENT)?;
    let commands: Sender<CommandSample> = Sender::open(&node, &o.prefix, services::COMMAND)?;
    let hello = Sender::open(&node, &o.prefix, services::HELLO)?;
    let run = RunReceiver::open(&node, &o.prefix)?;
    connect("the plant", || {
        measurements.publishers() >= 1
            && commands.subscribers() >= 1
            && hello.subscribers() >= 1
            && run.publishers() >= 1
    })?;
    let plant = measurements
        .publisher(Role::Plant)
        .ok_or(ChildError::NodeGone(Role::Plant))?;
    let supervisor = run
        .publisher(Role::Supervisor)
        .ok_or(ChildError::NodeGone(Role::Supervisor))?;
    announce(&hello, Role::Controller)?;
    let scenario = receive_run(&node, &run, supervisor)?;
    let mut control = simulation::build::controller(&scenario)?;
    let mut jitter = ControllerJitter::from_env();
    let wait = Wait::uninterrupted(o.wait);
    let mut sequence = 0u64;
    loop {
        // The controller waits as long as the run lasts: the plant's liveness, not a timeout,
        // ends its wait (a long simulation step or a paused run is not a fault).
        let mut m = match measurements.receive(&node, &wait, Role::Plant, &[plant], FOREVER) {
            Ok(m) => m,
            Err(RecvError::PeerGone { .. }) => return Err(ChildError::PlantGone),
            Err(e) => return Err(e.into()),
        };
        // In real time the controller computes on the newest measurement it has: older ones
        // are stale (the plant has stepped on), and a stop is the newest of all.
        if o.realtime.is_some() {
            while let Some(newer) = measurements.try_receive()? {
                m = newer;
            }
        }
        match Kind::from_wire(m.kind) {
            Some(Kind::Step) => {}
            Some(Kind::Stop) => return Ok(()),
            _ => {
                return Err(ChildError::Protocol(format!(
                    "a measurement of kind {}",
                    m.kind
                )));
            }
        }
        let began = Instant::now();
        let input = control.control(&m.measurement, &m.driver);
        let telemetry = control.telemetry();
        let compute_ns = began.elapsed().as_nanos() as u64;
        jitter.before_answer();
        commands.send(CommandSample {
            step: m.step,
            kind: Kind::Step.to_wire(),
            reserved: 0,
            input,
            telemetry,
            compute_ns,
            sequence,
        })?;
        sequence += 1;
    }
}
