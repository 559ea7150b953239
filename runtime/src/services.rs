//! Every service name of a run, with the sample type it carries, in one place: a channel is
//! opened with a [`Service`] constant, so the name and the type cannot disagree between the
//! supervisor, the plant and the controller.

use crate::wire::{CommandSample, GrantSample, Hello, MeasurementSample, RecordSample};
use std::marker::PhantomData;

/// A pub-sub service of a run: its name under the run's prefix, typed by its sample, and its
/// queue: how many samples a subscriber holds, and whether a full queue drops its oldest
/// (lossy) or refuses the newest (lossless: the protocol must never fill it).
#[derive(Debug)]
pub struct Service<T> {
    /// The name under the run's prefix (`<prefix>/<name>`).
    pub name: &'static str,
    /// Samples a subscriber's queue holds.
    pub queue: usize,
    /// A full queue refuses the newest sample (and the receiver sees a gap) instead of dropping
    /// its oldest.
    pub lossless: bool,
    sample: PhantomData<fn() -> T>,
}

impl<T> Clone for Service<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Service<T> {}

impl<T> Service<T> {
    /// The service `name` of samples `T`, with iceoryx2's default queue of 2, lossy.
    pub const fn new(name: &'static str) -> Self {
        Self {
            name,
            queue: 2,
            lossless: false,
            sample: PhantomData,
        }
    }

    /// A lossless service of a `queue`-long queue.
    pub const fn lossless(name: &'static str, queue: usize) -> Self {
        Self {
            name,
            queue,
            lossless: true,
            sample: PhantomData,
        }
    }
}

/// Each child announces its role, wire version and pid (child → supervisor).
pub const HELLO: Service<Hello> = Service::new("hello");
/// The step window, or stop (supervisor → plant).
pub const GRANT: Service<GrantSample> = Service::new("grant");
/// The measurement before a control step (plant → controller).
pub const MEASUREMENT: Service<MeasurementSample> = Service::new("measurement");
/// The command for a control step (controller → plant): lossless, because in a real-time run
/// the plant takes every command as it comes, and a lost one would be a computation the log could
/// not replay. The plant takes them all at every step, and a controller answers only measurements
/// newer than its last, so a step finds at most a few (one sent late, the answers to the newest
/// measurement and to the step's own): the queue holds [`simulation::realtime::MAX_ARRIVALS`].
pub const COMMAND: Service<CommandSample> =
    Service::lossless("command", simulation::realtime::MAX_ARRIVALS);
/// The longest step window the supervisor grants: the record queue's length. Long enough that
/// the supervisor drains it in batches, short enough (0.7 MB of shared memory) to stay in cache.
pub const RECORD_QUEUE: usize = 512;

/// Each step as it ran (plant → supervisor): lossless, as long as the window.
pub const RECORD: Service<RecordSample> = Service::lossless("record", RECORD_QUEUE);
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
