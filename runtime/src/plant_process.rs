//! The plant process: steps the vehicle model when the supervisor says so, through the one
//! plant-side step of the simulation core ([`PlantSide`]), reaching the controller process for a
//! command at every control period.

use crate::channel::{self, Receiver, Sender, Wait};
use crate::child_side::{ChildError, ChildOptions, FOREVER, connect, receive_run};
use crate::handshake::{RunReceiver, announce};
use crate::services;
use crate::wire::{CommandSample, Kind, MeasurementSample, Role, StepSample, TruthSample};
use controller::Telemetry;
use plant::{Effectiveness, PlantInput};
use simulation::plant_side::{PlantSide, PlantStepError};
use simulation::step::{Secrets, StepRequest};

/// The step request a step sample carries.
fn request(s: &StepSample) -> StepRequest {
    StepRequest {
        step: s.step,
        time: s.time,
        driver: s.driver,
        control: s.control == 1,
        secrets: Secrets {
            effectiveness: Effectiveness {
                steer: s.effectiveness[0],
                wheel_torque: s.effectiveness[1],
                suspension: s.effectiveness[2],
            },
            grip: s.grip,
        },
    }
}

/// Runs the plant process until the supervisor says stop, or a peer is gone.
pub fn plant_main(o: &ChildOptions) -> Result<(), ChildError> {
    let node = channel::node("vdyn-plant")?;
    let steps: Receiver<StepSample> = Receiver::open(&node, &o.prefix, services::STEP)?;
    let truth: Sender<TruthSample> = Sender::open(&node, &o.prefix, services::TRUTH)?;
    let measurement: Sender<MeasurementSample> =
        Sender::open(&node, &o.prefix, services::MEASUREMENT)?;
    let commands: Receiver<CommandSample> = Receiver::open(&node, &o.prefix, services::COMMAND)?;
    let hello = Sender::open(&node, &o.prefix, services::HELLO)?;
    let run = RunReceiver::open(&node, &o.prefix)?;
    connect("the supervisor and the controller", || {
        steps.publishers() >= 1
            && truth.subscribers() >= 1
            && measurement.subscribers() >= 1
            && commands.publishers() >= 1
            && hello.subscribers() >= 1
            && run.publishers() >= 1
    })?;
    let supervisor = steps
        .publisher(Role::Supervisor)
        .ok_or(ChildError::NodeGone(Role::Supervisor))?;
    let controller = commands
        .publisher(Role::Controller)
        .ok_or(ChildError::NodeGone(Role::Controller))?;
    announce(&hello, Role::Plant)?;
    let scenario = receive_run(&node, &run, supervisor)?;
    let mut plant = PlantSide::new(&scenario)?;
    truth.send(TruthSample {
        truth: plant.truth(),
        ..TruthSample::default()
    })?;

    let wait = Wait::uninterrupted(o.wait);
    let mut failed = false;
    loop {
        // The supervisor may pause for as long as the user likes: its liveness, not a timeout,
        // ends this wait.
        let s = steps.receive(&node, &wait, Role::Supervisor, &[supervisor], FOREVER)?;
        match Kind::from_wire(s.kind) {
            Some(Kind::Step) => {}
            Some(Kind::Stop) => {
                measurement.send(MeasurementSample {
                    step: s.step,
                    kind: Kind::Stop.to_wire(),
                    ..MeasurementSample::default()
                })?;
                return Ok(());
            }
            _ => {
                return Err(ChildError::Protocol(format!(
                    "a step sample of kind {}",
                    s.kind
                )));
            }
        }
        if failed {
            return Err(ChildError::Protocol(format!(
                "the supervisor asked for step {} after the plant failed",
                s.step
            )));
        }
        let stepped = plant.step(&request(&s), |m, driver| {
            measurement.send(MeasurementSample {
                step: s.step,
                kind: Kind::Step.to_wire(),
                reserved: 0,
                measurement: *m,
                driver: *driver,
            })?;
            let watch = [controller, supervisor];
            let c = commands.receive(&node, &wait, Role::Controller, &watch, o.timeout)?;
            if c.step != s.step {
                return Err(ChildError::Protocol(format!(
                    "command for step {} at step {}",
                    c.step, s.step
                )));
            }
            Ok::<(PlantInput, Telemetry), ChildError>((c.input, c.telemetry))
        });
        let mut out = TruthSample {
            step: s.step,
            telemetry: plant.telemetry(),
            ..TruthSample::default()
        };
        match stepped {
            Ok(()) => out.truth = plant.truth(),
            Err(PlantStepError::Plant(err)) => {
                failed = true;
                out.kind = Kind::Failed.to_wire();
                out.truth = plant.truth();
                out.set_message(&err.to_string());
            }
            Err(PlantStepError::Controller(e)) => return Err(e),
        }
        truth.send(out)?;
    }
}
