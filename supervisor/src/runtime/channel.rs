//! Typed one-way channels over iceoryx2: a publisher with a notifier on one side, a subscriber
//! with a listener on the other, both on services of the same name; a receive that waits by
//! spinning, blocking, or spinning then blocking, and that watches the peers' nodes so that a
//! dead peer is reported within [`LIVENESS_PERIOD`] instead of hanging the run.

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::port::{listener::Listener, notifier::Notifier};
use iceoryx2::port::{publisher::Publisher, subscriber::Subscriber};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use std::fmt::Debug;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The iceoryx2 service flavour: between processes.
pub type Svc = ipc::Service;

/// How often a waiting receiver checks that its peers are alive.
pub const LIVENESS_PERIOD: Duration = Duration::from_millis(50);

/// Set by the Ctrl-C handler (or a `stop` typed on the supervisor's stdin): every wait gives up
/// with [`RecvError::Interrupted`].
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Set while the user has paused the run (`pause` on the supervisor's stdin, `resume` clears it):
/// the run loop holds before its next step; the children wait on the supervisor's liveness, not
/// on a timeout, so a pause of any length is safe.
pub static PAUSED: AtomicBool = AtomicBool::new(false);

/// How a receiver waits for the next sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WaitStrategy {
    /// Poll without pause: the lowest latency, but it burns a core and must not share one.
    Spin,
    /// Spin for this long, then block on the event: fast when the peer is on another core,
    /// without starving it when it is not.
    SpinThenBlock(Duration),
    /// Block on the event at once: the kindest to a shared core.
    #[default]
    Block,
}

impl WaitStrategy {
    /// Parses `spin`, `block` or `spin-then-block[:<µs>]` (20 µs by default).
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "spin" => Some(Self::Spin),
            "block" => Some(Self::Block),
            "spin-then-block" => Some(Self::SpinThenBlock(Duration::from_micros(20))),
            t => t
                .strip_prefix("spin-then-block:")
                .and_then(|us| us.parse::<u64>().ok())
                .map(|us| Self::SpinThenBlock(Duration::from_micros(us))),
        }
    }

    /// The text [`Self::parse`] reads.
    pub fn name(&self) -> String {
        match self {
            Self::Spin => "spin".into(),
            Self::Block => "block".into(),
            Self::SpinThenBlock(d) => format!("spin-then-block:{}", d.as_micros()),
        }
    }
}

/// Why a transport operation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChannelError {
    /// iceoryx2 refused an operation.
    #[error("iceoryx2: {0}")]
    Ipc(String),
}

/// Wraps an iceoryx2 error.
pub fn ipc<E: Debug>(e: E) -> ChannelError {
    ChannelError::Ipc(format!("{e:?}"))
}

/// Why a receive gave up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecvError {
    /// A watched peer's process is gone.
    #[error("the {peer} process {how}")]
    PeerGone {
        /// Which peer.
        peer: &'static str,
        /// "died" (killed or crashed: its node is dead) or "exited".
        how: &'static str,
    },
    /// Nothing arrived in time although every peer is alive.
    #[error("no answer from the {peer} within {timeout_s} s")]
    Timeout {
        /// Whose answer was awaited.
        peer: &'static str,
        /// The timeout [s].
        timeout_s: f64,
    },
    /// Ctrl-C.
    #[error("interrupted")]
    Interrupted,
    /// The transport failed.
    #[error(transparent)]
    Channel(#[from] ChannelError),
}

/// The node of this process.
pub fn node(name: &str) -> Result<Node<Svc>, ChannelError> {
    set_log_level_from_env_or(LogLevel::Fatal);
    NodeBuilder::new()
        .name(&NodeName::new(name).map_err(ipc)?)
        .config(&Config::default())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(ipc)
}

/// The pub-sub service `<prefix>/<name>` of `T` and the event service of the same name.
type Services<T> = (
    publish_subscribe::PortFactory<Svc, T, ()>,
    event::PortFactory<Svc>,
);

fn open_services<T: Debug + ZeroCopySend + Copy + 'static>(
    node: &Node<Svc>,
    prefix: &str,
    name: &str,
) -> Result<Services<T>, ChannelError> {
    let n = ServiceName::new(&format!("{prefix}/{name}")).map_err(ipc)?;
    let service = node
        .service_builder(&n)
        .publish_subscribe::<T>()
        .max_publishers(2)
        .max_subscribers(8)
        .open_or_create()
        .map_err(ipc)?;
    let events = node
        .service_builder(&n)
        .event()
        .open_or_create()
        .map_err(ipc)?;
    Ok((service, events))
}

/// The sending end of a channel.
pub struct Sender<T: Debug + ZeroCopySend + Copy + 'static> {
    service: publish_subscribe::PortFactory<Svc, T, ()>,
    publisher: Publisher<Svc, T, ()>,
    notifier: Notifier<Svc>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Sender<T> {
    /// Opens (or creates) the service `<prefix>/<name>` and a publisher on it.
    pub fn open(node: &Node<Svc>, prefix: &str, name: &str) -> Result<Self, ChannelError> {
        let (service, events) = open_services::<T>(node, prefix, name)?;
        Ok(Self {
            publisher: service.publisher_builder().create().map_err(ipc)?,
            notifier: events.notifier_builder().create().map_err(ipc)?,
            service,
        })
    }

    /// Sends `value` by loan (written once into shared memory) and wakes the receivers.
    pub fn send(&self, value: T) -> Result<(), ChannelError> {
        let sample = self.publisher.loan_uninit().map_err(ipc)?;
        sample.write_payload(value).send().map_err(ipc)?;
        self.notifier.notify().map_err(ipc)?;
        Ok(())
    }

    /// Subscribers connected now.
    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }
}

/// The receiving end of a channel.
pub struct Receiver<T: Debug + ZeroCopySend + Copy + 'static> {
    service: publish_subscribe::PortFactory<Svc, T, ()>,
    subscriber: Subscriber<Svc, T, ()>,
    listener: Listener<Svc>,
    _events: event::PortFactory<Svc>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Receiver<T> {
    /// Opens (or creates) the service `<prefix>/<name>` and a subscriber on it.
    pub fn open(node: &Node<Svc>, prefix: &str, name: &str) -> Result<Self, ChannelError> {
        let (service, events) = open_services::<T>(node, prefix, name)?;
        Ok(Self {
            subscriber: service.subscriber_builder().create().map_err(ipc)?,
            listener: events.listener_builder().create().map_err(ipc)?,
            service,
            _events: events,
        })
    }

    /// Publishers connected now.
    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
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
            .map_err(ipc)?
            .map(|s: Sample<Svc, T, ()>| *s))
    }

    /// Waits for the next sample: `from` names the awaited peer in a timeout; `watch` lists the
    /// peers whose death ends the wait.
    pub fn receive(
        &self,
        node: &Node<Svc>,
        wait: WaitStrategy,
        from: &'static str,
        watch: &[(&'static str, UniqueNodeId)],
        timeout: Duration,
    ) -> Result<T, RecvError> {
        let start = Instant::now();
        let mut next_check = start + LIVENESS_PERIOD;
        loop {
            if let Some(v) = self.try_receive()? {
                return Ok(v);
            }
            let block = match wait {
                WaitStrategy::Spin => false,
                WaitStrategy::Block => true,
                WaitStrategy::SpinThenBlock(d) => start.elapsed() >= d,
            };
            if block {
                // Wakes on a notification (perhaps a stale, coalesced one) or at the period.
                if let Err(e) = self.listener.timed_wait(|_| {}, LIVENESS_PERIOD) {
                    // A signal (Ctrl-C) interrupts the wait: the flag check below decides.
                    if !format!("{e:?}").contains("Interrupt") {
                        return Err(ipc(e).into());
                    }
                }
            } else {
                std::hint::spin_loop();
            }
            if INTERRUPTED.load(Ordering::Relaxed) {
                return Err(RecvError::Interrupted);
            }
            let now = Instant::now();
            if now >= next_check {
                next_check = now + LIVENESS_PERIOD;
                for &(peer, id) in watch {
                    match Node::<Svc>::state_of(node.config(), id).map_err(ipc)? {
                        Some(NodeState::Dead(_)) => {
                            return Err(RecvError::PeerGone { peer, how: "died" });
                        }
                        None => {
                            return Err(RecvError::PeerGone {
                                peer,
                                how: "exited",
                            });
                        }
                        Some(_) => {}
                    }
                }
                if now - start > timeout {
                    return Err(RecvError::Timeout {
                        peer: from,
                        timeout_s: timeout.as_secs_f64(),
                    });
                }
            }
        }
    }
}

/// Removes what dead nodes (SIGKILLed processes) left in shared memory and the file system.
pub fn cleanup_dead_nodes(node: &Node<Svc>) {
    let _ = node.try_cleanup_dead_nodes();
}
