//! The start of a run, before the lock-step: each child connects and announces its role, wire
//! version and pid ([`Hello`]); the supervisor checks the versions and then sends both children
//! the resolved run (the whole scenario, [`simulation::scenario::resolved`]) once, on a slice
//! service of its own. A child builds its part from those bytes, so a scenario changed in memory
//! (a study's mass, noise or delay) runs across processes exactly as it runs in one.

use crate::channel::{ChannelError, Sender, Svc, service_error, service_name};
use crate::services;
use crate::wire::{Hello, Role, WIRE_VERSION};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

/// The version a child announces: [`WIRE_VERSION`], or with the `test-knobs` feature the value
/// of [`crate::knobs::WIRE_VERSION_ENV`] (a test stands for a binary of another contract).
pub fn announced_version() -> u32 {
    crate::knobs::wire_version().unwrap_or(WIRE_VERSION)
}

/// Announces this child: its role, its wire version and its pid.
pub fn announce(hello: &Sender<Hello>, role: Role) -> Result<(), ChannelError> {
    hello.send(Hello {
        role: role.to_wire(),
        version: announced_version(),
        pid: std::process::id(),
        reserved: 0,
    })
}

/// The `run` service: a slice of bytes.
type RunService = PortFactory<Svc, [u8], ()>;

fn open_run_service(node: &Node<Svc>, prefix: &str) -> Result<(RunService, String), ChannelError> {
    let full = service_name(prefix, services::RUN);
    let name = ServiceName::new(&full).map_err(service_error(&full, "name the service"))?;
    let service = node
        .service_builder(&name)
        .publish_subscribe::<[u8]>()
        .max_publishers(1)
        .max_subscribers(2)
        .open_or_create()
        .map_err(service_error(&full, "open the service"))?;
    Ok((service, full))
}

/// The supervisor's end of the `run` service.
pub struct RunSender {
    name: String,
    service: RunService,
    publisher: Publisher<Svc, [u8], ()>,
}

impl RunSender {
    /// Creates the service and a publisher for a resolved run of `len` bytes.
    pub fn open(node: &Node<Svc>, prefix: &str, len: usize) -> Result<Self, ChannelError> {
        let (service, name) = open_run_service(node, prefix)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(len.max(1))
            .create()
            .map_err(service_error(&name, "create a publisher"))?;
        Ok(Self {
            name,
            service,
            publisher,
        })
    }

    /// Subscribers connected now (the children that will receive the run).
    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// Sends the resolved run to every connected child.
    pub fn send(&self, bytes: &[u8]) -> Result<(), ChannelError> {
        let sample = self
            .publisher
            .loan_slice_uninit(bytes.len())
            .map_err(service_error(&self.name, "loan a sample"))?;
        sample
            .write_from_slice(bytes)
            .send()
            .map_err(service_error(&self.name, "send"))?;
        Ok(())
    }
}

/// A child's end of the `run` service.
pub struct RunReceiver {
    name: String,
    service: RunService,
    subscriber: Subscriber<Svc, [u8], ()>,
}

impl RunReceiver {
    /// Opens the service and a subscriber on it.
    pub fn open(node: &Node<Svc>, prefix: &str) -> Result<Self, ChannelError> {
        let (service, name) = open_run_service(node, prefix)?;
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(service_error(&name, "create a subscriber"))?;
        Ok(Self {
            name,
            service,
            subscriber,
        })
    }

    /// Publishers connected now (the supervisor).
    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }

    /// The publisher (the supervisor) as a watched peer.
    pub fn publisher(&self, role: Role) -> Option<crate::liveness::Peer> {
        let mut id = None;
        self.service.dynamic_config().list_publishers(|p| {
            id = Some(p.node_id);
            CallbackProgression::Stop
        });
        id.map(|node| crate::liveness::Peer { role, node })
    }

    /// The resolved run's bytes, if they have arrived.
    pub fn try_receive(&self) -> Result<Option<Vec<u8>>, ChannelError> {
        let sample = self
            .subscriber
            .receive()
            .map_err(service_error(&self.name, "receive"))?;
        Ok(sample.map(|s| s.payload().to_vec()))
    }
}
