//! Every service name of a run, with the sample type it carries, in one place: a channel is
//! opened with a [`Service`] constant, so the name and the type cannot disagree between the
//! supervisor, the plant and the controller.

use crate::wire::{CommandSample, Hello, MeasurementSample, StepSample, TruthSample};
use std::marker::PhantomData;

/// A pub-sub service of a run: its name under the run's prefix, typed by its sample.
#[derive(Debug)]
pub struct Service<T> {
    /// The name under the run's prefix (`<prefix>/<name>`).
    pub name: &'static str,
    sample: PhantomData<fn() -> T>,
}

impl<T> Clone for Service<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Service<T> {}

impl<T> Service<T> {
    /// The service `name` of samples `T`.
    pub const fn new(name: &'static str) -> Self {
        Self {
            name,
            sample: PhantomData,
        }
    }
}

/// Each child announces its role, wire version and pid (child → supervisor).
pub const HELLO: Service<Hello> = Service::new("hello");
/// One step to run, or stop (supervisor → plant).
pub const STEP: Service<StepSample> = Service::new("step");
/// The measurement before a control step (plant → controller).
pub const MEASUREMENT: Service<MeasurementSample> = Service::new("measurement");
/// The command for a control step (controller → plant).
pub const COMMAND: Service<CommandSample> = Service::new("command");
/// The truth after a step (plant → supervisor).
pub const TRUTH: Service<TruthSample> = Service::new("truth");
/// The resolved run as bytes, a slice service (supervisor → both children, once).
pub const RUN: &str = "run";

/// Prefix of the monitor services: `vdyn/monitor/<pid>-<counter>-<nanos>`, one per run. A
/// monitor finds the running simulations by listing the services under it.
pub const MONITOR_PREFIX: &str = "vdyn/monitor/";

static RUN_COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// A service prefix unique to this run: pid, a counter and the clock, so that runs and parallel
/// tests never share services.
pub fn run_prefix() -> String {
    let n = RUN_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!("vdyn/{}-{n}-{nanos}", std::process::id())
}
