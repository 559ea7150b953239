//! The ping and the pong of the transport rows: exactly the lock-step's measurement and command
//! samples in size, and the iceoryx2 services they go on.

use iceoryx2::prelude::ZeroCopySend;
use runtime::services::Service;
use runtime::wire::{CommandSample, MeasurementSample};

/// The ping service of the iceoryx2 rows.
pub(super) const PING: Service<Ping> = Service::new("bench-ping");
/// The pong service of the iceoryx2 rows.
pub(super) const PONG: Service<Pong> = Service::new("bench-pong");

/// Bytes of a ping (bench → echo): a lock-step measurement sample (plant → controller).
pub const PING_BYTES: usize = std::mem::size_of::<MeasurementSample>();
/// Bytes of a pong (echo → bench): a lock-step command sample (controller → plant).
pub const PONG_BYTES: usize = std::mem::size_of::<CommandSample>();

/// Bytes of the header of a ping and a pong: sequence number, kind, reserved.
pub(super) const HEADER: usize = 16;

/// Bytes a pong copies from its ping: the sequence number and as much payload as both have.
pub(super) const ECHOED: usize = if PING_BYTES < PONG_BYTES {
    PING_BYTES
} else {
    PONG_BYTES
};

/// What a ping asks.
pub mod kind {
    /// Answer with a pong of the same sequence number.
    pub const ROUND_TRIP: u32 = 0;
    /// Leave: the benchmark is done.
    pub const STOP: u32 = 1;
}

/// Bench → echo: [`PING_BYTES`], the size of a [`MeasurementSample`].
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::bench::Ping@2")]
pub struct Ping {
    /// Sequence number, echoed back.
    pub seq: u64,
    /// [`kind::ROUND_TRIP`] or [`kind::STOP`].
    pub kind: u32,
    /// Always 0: completes the 16-byte header before `payload`.
    pub reserved: u32,
    /// Filler to [`PING_BYTES`].
    pub payload: [u8; PING_BYTES - HEADER],
}

/// Echo → bench: [`PONG_BYTES`], the size of a [`CommandSample`].
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::bench::Pong@2")]
pub struct Pong {
    /// The ping's sequence number.
    pub seq: u64,
    /// Always [`kind::ROUND_TRIP`]: an echo answers only round trips.
    pub kind: u32,
    /// Always 0: completes the 16-byte header before `payload`.
    pub reserved: u32,
    /// Filler to [`PONG_BYTES`]: the ping's payload as far as it goes, then the sequence
    /// number's low byte.
    pub payload: [u8; PONG_BYTES - HEADER],
}

// The rows ping-pong the lock-step's own sample sizes, to the byte.
const _: () = assert!(PING_BYTES > HEADER && PONG_BYTES > HEADER);
const _: () = assert!(std::mem::size_of::<Ping>() == std::mem::size_of::<MeasurementSample>());
const _: () = assert!(std::mem::size_of::<Pong>() == std::mem::size_of::<CommandSample>());

impl Ping {
    pub(super) fn new(seq: u64, kind: u32) -> Self {
        Self {
            seq,
            kind,
            reserved: 0,
            payload: [seq as u8; PING_BYTES - HEADER],
        }
    }
}

impl Pong {
    pub(super) fn answer(p: &Ping) -> Self {
        let mut payload = [p.seq as u8; PONG_BYTES - HEADER];
        payload[..ECHOED - HEADER].copy_from_slice(&p.payload[..ECHOED - HEADER]);
        Self {
            seq: p.seq,
            kind: kind::ROUND_TRIP,
            reserved: 0,
            payload,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ping_and_the_pong_are_the_lock_steps_samples() {
        assert_eq!(size_of::<Ping>(), size_of::<MeasurementSample>());
        assert_eq!(size_of::<Pong>(), size_of::<CommandSample>());
        let p = Pong::answer(&Ping::new(0x1234, kind::ROUND_TRIP));
        assert_eq!((p.seq, p.kind), (0x1234, kind::ROUND_TRIP));
        assert!(p.payload.iter().all(|&b| b == 0x34));
    }
}
