//! The process runtime: the plant and the controller run as separate processes and exchange
//! zero-copy samples with the supervisor over iceoryx2 in a deterministic lock-step handshake
//! (docs/lockstep.md has the sequence diagram). It implements the simulation core's
//! [`simulation::step::Stepper`] across processes and calls its plant-side step in the plant
//! process; it knows nothing of the tools built on top.
//!
//! - [`wire`]: the contract: fixed-size `#[repr(C)]` samples, the version, roles and kinds as
//!   enums decoded at the boundary; [`services`]: every service name with its sample type.
//! - [`ipc`]: the iceoryx2 basics (node, service flavour, errors); [`liveness`]: peers and the
//!   one wait-for-something loop; [`channel`]: typed one-way channels, wait strategies,
//!   receives that watch their peers.
//! - [`handshake`]: hello, version check, the resolved run sent to the children.
//! - [`child`]: starting, stopping and reaping child processes.
//! - [`supervisor`], [`plant_process`], [`controller_process`] (with [`child_side`]): the
//!   three roles' sides of the lock-step.
//! - [`monitor`]: the read-only side channel every run publishes and monitors attach to.
//! - [`affinity`]: pinning a run to one core; [`knobs`]: test-only misbehaviour.
#![warn(missing_docs)]

pub mod affinity;
pub mod channel;
pub mod child;
pub mod child_side;
pub mod controller_process;
pub mod handshake;
pub mod ipc;
pub mod knobs;
pub mod liveness;
pub mod monitor;
pub mod plant_process;
pub mod services;
pub mod supervisor;
pub mod wire;
