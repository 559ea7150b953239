//! Typed one-way channels over iceoryx2: a publisher with a notifier on one side, a subscriber
//! with a listener on the other, both on services of the same name; a receive that waits by
//! spinning, blocking, or spinning then blocking, and that watches the peers' nodes
//! ([`crate::liveness`]) so that a dead peer is reported within [`LIVENESS_PERIOD`] instead of
//! hanging the run.

pub use crate::ipc::{ChannelError, Svc, node, service_error, service_name};
use crate::liveness::{self, LivenessError, Peer};
use crate::services::Service;
use crate::wire::Role;
use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::port::listener::ListenerWaitError;
use iceoryx2::port::{listener::Listener, notifier::Notifier};
use iceoryx2::port::{publisher::Publisher, subscriber::Subscriber};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use std::fmt::Debug;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How often a waiting receiver checks that its peers are alive.
pub const LIVENESS_PERIOD: Duration = Duration::from_millis(50);

/// How a receiver waits for the next sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WaitStrategy {
    /// Poll without pause: the lowest latency, but it burns a core and must not share one.
    Spin,
    /// Spin for this long, then block on the event: fast when the peer is on another core,
    /// without starving it when it is not.
    SpinThenBlock(Duration),
    /// Poll, yielding the core after each look (`sched_yield`), for this long, then block on
    /// the event: two processes that take turns on one core hand it to each other at the cost
    /// of a context switch, without the event's system calls and wake-ups.
    YieldThenBlock(Duration),
    /// Block on the event at once: the kindest to a shared core.
    #[default]
    Block,
}

impl WaitStrategy {
    /// Parses `spin`, `block` or `spin-then-block[:<µs>]` (20 µs by default).
    pub fn parse(text: &str) -> Option<Self> {
        let us = |t: &str, prefix: &str| {
            t.strip_prefix(prefix)
                .and_then(|us| us.parse::<u64>().ok())
                .map(Duration::from_micros)
        };
        match text {
            "spin" => Some(Self::Spin),
            "block" => Some(Self::Block),
            "spin-then-block" => Some(Self::SpinThenBlock(Duration::from_micros(20))),
            "yield-then-block" => Some(Self::YieldThenBlock(Duration::from_micros(200))),
            t => us(t, "spin-then-block:")
                .map(Self::SpinThenBlock)
                .or_else(|| us(t, "yield-then-block:").map(Self::YieldThenBlock)),
        }
    }

    /// The text [`Self::parse`] reads.
    pub fn name(&self) -> String {
        match self {
            Self::Spin => "spin".into(),
            Self::Block => "block".into(),
            Self::SpinThenBlock(d) => format!("spin-then-block:{}", d.as_micros()),
            Self::YieldThenBlock(d) => format!("yield-then-block:{}", d.as_micros()),
        }
    }
}

impl std::fmt::Display for WaitStrategy {
    /// [`Self::name`].
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// A `--wait` value that names no strategy (the command line names the option and the value).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{0:?} is not a wait strategy: block, spin, spin-then-block[:<microseconds>] or \
     yield-then-block[:<microseconds>]"
)]
pub struct UnknownWaitStrategy(pub String);

impl std::str::FromStr for WaitStrategy {
    type Err = UnknownWaitStrategy;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s).ok_or_else(|| UnknownWaitStrategy(s.to_string()))
    }
}

/// How a process waits: the strategy, and the flag that ends every wait (the supervisor's
/// Ctrl-C or `stop`; a child's flag is never set, its supervisor tells it to stop).
#[derive(Debug, Clone, Default)]
pub struct Wait {
    /// Spin, block, or spin then block.
    pub strategy: WaitStrategy,
    /// Set: every wait gives up with [`RecvError::Interrupted`].
    pub stop: Arc<AtomicBool>,
}

impl Wait {
    /// `strategy`, never interrupted (a child process's waits).
    pub fn uninterrupted(strategy: WaitStrategy) -> Self {
        Self {
            strategy,
            stop: Arc::default(),
        }
    }

    /// Whether the stop flag is set.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// Why a receive gave up.
#[derive(Debug, thiserror::Error)]
pub enum RecvError {
    /// A watched peer's process is gone.
    #[error("the {peer} process {how}")]
    PeerGone {
        /// Which peer.
        peer: Role,
        /// Whether it died or exited.
        how: liveness::Gone,
    },
    /// Nothing arrived in time although every peer is alive.
    #[error("no answer from the {peer} within {timeout_s} s")]
    Timeout {
        /// Whose answer was awaited.
        peer: Role,
        /// How long the receive waited \[s\].
        timeout_s: f64,
    },
    /// Ctrl-C.
    #[error("interrupted")]
    Interrupted,
    /// The transport failed.
    #[error(transparent)]
    Channel(#[from] ChannelError),
}

/// The pub-sub service `<prefix>/<name>` of `T` and the event service of the same name.
type Services<T> = (
    publish_subscribe::PortFactory<Svc, T, ()>,
    event::PortFactory<Svc>,
);

fn open_services<T: Debug + ZeroCopySend + Copy + 'static>(
    node: &Node<Svc>,
    prefix: &str,
    spec: Service<T>,
) -> Result<(Services<T>, String), ChannelError> {
    let full = service_name(prefix, spec.name);
    let n = ServiceName::new(&full).map_err(service_error(&full, "name the service"))?;
    let service = node
        .service_builder(&n)
        .publish_subscribe::<T>()
        .max_publishers(2)
        .max_subscribers(8)
        .subscriber_max_buffer_size(spec.queue)
        .enable_safe_overflow(!spec.lossless)
        .open_or_create()
        .map_err(service_error(&full, "open the service"))?;
    let events = node
        .service_builder(&n)
        .event()
        .open_or_create()
        .map_err(service_error(&full, "open the event service"))?;
    Ok(((service, events), full))
}

/// The sending end of a channel.
pub struct Sender<T: Debug + ZeroCopySend + Copy + 'static> {
    name: String,
    service: publish_subscribe::PortFactory<Svc, T, ()>,
    publisher: Publisher<Svc, T, ()>,
    notifier: Notifier<Svc>,
}

impl From<LivenessError> for RecvError {
    fn from(e: LivenessError) -> Self {
        match e {
            LivenessError::Gone { peer, how } => RecvError::PeerGone { peer, how },
            LivenessError::State(e) => RecvError::Channel(e),
        }
    }
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Sender<T> {
    /// Opens (or creates) the run's service `spec` under `prefix` and a publisher on it.
    pub fn open(node: &Node<Svc>, prefix: &str, spec: Service<T>) -> Result<Self, ChannelError> {
        let ((service, events), name) = open_services::<T>(node, prefix, spec)?;
        Ok(Self {
            publisher: service
                .publisher_builder()
                .backpressure_strategy(BackpressureStrategy::DiscardData)
                .create()
                .map_err(service_error(&name, "create a publisher"))?,
            notifier: events
                .notifier_builder()
                .create()
                .map_err(service_error(&name, "create a notifier"))?,
            service,
            name,
        })
    }

    /// Sends `value` by loan (written once into shared memory) and wakes the receivers.
    pub fn send(&self, value: T) -> Result<(), ChannelError> {
        self.send_quietly(value)?;
        self.wake()
    }

    /// Sends `value` without waking the receivers: for a stream whose receiver takes batches,
    /// woken by a later [`Self::wake`] (an event is a system call; a sample is a copy).
    pub fn send_quietly(&self, value: T) -> Result<(), ChannelError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(service_error(&self.name, "loan a sample"))?;
        sample
            .write_payload(value)
            .send()
            .map_err(service_error(&self.name, "send"))?;
        Ok(())
    }

    /// Wakes the receivers blocked on this channel.
    pub fn wake(&self) -> Result<(), ChannelError> {
        self.notifier
            .notify()
            .map_err(service_error(&self.name, "notify"))?;
        Ok(())
    }

    /// Subscribers connected now.
    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }
}

/// The receiving end of a channel.
pub struct Receiver<T: Debug + ZeroCopySend + Copy + 'static> {
    name: String,
    service: publish_subscribe::PortFactory<Svc, T, ()>,
    subscriber: Subscriber<Svc, T, ()>,
    listener: Listener<Svc>,
    _events: event::PortFactory<Svc>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Receiver<T> {
    /// Opens (or creates) the run's service `spec` under `prefix` and a subscriber on it.
    pub fn open(node: &Node<Svc>, prefix: &str, spec: Service<T>) -> Result<Self, ChannelError> {
        let ((service, events), name) = open_services::<T>(node, prefix, spec)?;
        Ok(Self {
            subscriber: service
                .subscriber_builder()
                .buffer_size(spec.queue)
                .create()
                .map_err(service_error(&name, "create a subscriber"))?,
            listener: events
                .listener_builder()
                .create()
                .map_err(service_error(&name, "create a listener"))?,
            service,
            _events: events,
            name,
        })
    }

    /// Publishers connected now.
    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }

    /// The first publisher on this service (the peer that sends here) as a watched [`Peer`].
    pub fn publisher(&self, role: Role) -> Option<Peer> {
        self.publisher_node().map(|node| Peer { role, node })
    }

    /// The node id of the first publisher on this service (the peer that sends here).
    pub fn publisher_node(&self) -> Option<UniqueNodeId> {
        let mut id = None;
        self.service.dynamic_config().list_publishers(|p| {
            id = Some(p.node_id);
            CallbackProgression::Stop
        });
        id
    }

    /// Takes a sample if one is there.
    pub fn try_receive(&self) -> Result<Option<T>, ChannelError> {
        Ok(self
            .subscriber
            .receive()
            .map_err(service_error(&self.name, "receive"))?
            .map(|s: Sample<Svc, T, ()>| *s))
    }

    /// Waits for the next sample: `from` names the awaited peer in a timeout; `watch` lists the
    /// peers whose death ends the wait; `wait.stop` ends it too.
    pub fn receive(
        &self,
        node: &Node<Svc>,
        wait: &Wait,
        from: Role,
        watch: &[Peer],
        timeout: Duration,
    ) -> Result<T, RecvError> {
        let start = Instant::now();
        let mut next_check = start + LIVENESS_PERIOD;
        loop {
            if let Some(v) = self.try_receive()? {
                return Ok(v);
            }
            let (block, yielding) = match wait.strategy {
                WaitStrategy::Spin => (false, false),
                WaitStrategy::Block => (true, false),
                WaitStrategy::SpinThenBlock(d) => (start.elapsed() >= d, false),
                WaitStrategy::YieldThenBlock(d) => (start.elapsed() >= d, true),
            };
            if block {
                // Wakes on a notification (perhaps a stale, coalesced one) or at the period; a
                // signal (Ctrl-C) interrupts the wait, and the stop flag below decides.
                match self.listener.timed_wait(|_| {}, LIVENESS_PERIOD) {
                    Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                    Err(e) => return Err(service_error(&self.name, "wait")(e).into()),
                }
            } else if yielding {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
            if wait.stopped() {
                return Err(RecvError::Interrupted);
            }
            let now = Instant::now();
            if now >= next_check {
                next_check = now + LIVENESS_PERIOD;
                liveness::check(node, watch)?;
                // A process that was itself stopped (Ctrl-Z) finds its peers' samples waiting
                // when it resumes: look once more before calling them hung.
                if now - start > timeout {
                    if let Some(v) = self.try_receive()? {
                        return Ok(v);
                    }
                    return Err(RecvError::Timeout {
                        peer: from,
                        timeout_s: timeout.as_secs_f64(),
                    });
                }
            }
        }
    }
}
