//! The multi-process runtime: the plant and the controller run as separate processes and
//! exchange zero-copy samples with the supervisor over iceoryx2 in a deterministic lock-step
//! handshake (docs/lockstep.md has the sequence diagram).

pub mod affinity;
pub mod channel;
pub mod monitor;
pub mod multi;
pub mod processes;
pub mod wire;
