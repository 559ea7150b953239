//! Pinning a run to one CPU core: the supervisor pins itself before it starts the plant and
//! the controller, which inherit the pin.
//!
//! Why: the lock-step hands the turn from process to process, never computing in two at once.
//! On a virtual machine waking a sleeping vCPU is slow (about 30 µs here, `supervisor bench`),
//! while handing the core to the next process on the same core is a few µs; three blocking
//! processes on one core then step 2.7 times faster than spread over two (docs/performance.md, Benchmarks),
//! and the other core stays free for a monitor or anything else. On bare metal with cheap
//! wake-ups, spinning on separate cores may be faster: measure with `supervisor bench`.
//!
//! [`Pin`] restores the previous set of cores when dropped.

/// Why a pin failed.
#[derive(Debug, thiserror::Error)]
pub enum PinError {
    /// Not a core this process may run on.
    #[error("--pin {cpu}: not a core this process may run on (it may use {allowed})")]
    NoSuchCore {
        /// The core asked for.
        cpu: usize,
        /// The cores it may use, e.g. "0, 1".
        allowed: String,
    },
    /// The operating system refused.
    #[error("--pin {cpu}: cannot pin to it: {source}")]
    Refused {
        /// The core asked for.
        cpu: usize,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// The process pinned to one core until dropped.
pub struct Pin {
    previous: libc::cpu_set_t,
}

impl std::fmt::Debug for Pin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pin").finish_non_exhaustive()
    }
}

/// The cores this thread may run on now.
pub fn allowed_cores() -> Vec<usize> {
    let size = std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: cpu_set_t is plain data; zeroed is the empty set, filled by the kernel for this
    // thread (pid 0) and read with indices below its size.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, size, &mut set) != 0 {
            return Vec::new();
        }
        (0..8 * size)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

/// Pins this thread (and the children it starts from now on) to the set `cpus`, each one of
/// the cores it may run on now (checked by the kernel: a core not allowed is refused).
pub fn pin_to_cores(cpus: &[usize]) -> Result<Pin, PinError> {
    let size = std::mem::size_of::<libc::cpu_set_t>();
    let first = cpus.first().copied().unwrap_or(0);
    let refused = |cpu| PinError::Refused {
        cpu,
        source: std::io::Error::last_os_error(),
    };
    // SAFETY: cpu_set_t is plain data; zeroed is the empty set. The calls read and write only
    // the sets passed with their own size, for this thread (pid 0); CPU_SET is given indices
    // below the set's size.
    unsafe {
        let mut previous: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, size, &mut previous) != 0 {
            return Err(refused(first));
        }
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in cpus {
            if c >= 8 * size {
                return Err(PinError::NoSuchCore {
                    cpu: c,
                    allowed: allowed_cores()
                        .iter()
                        .map(|c| c.to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
            libc::CPU_SET(c, &mut set);
        }
        if libc::sched_setaffinity(0, size, &set) != 0 {
            return Err(refused(first));
        }
        Ok(Pin { previous })
    }
}

/// Pins this process (and the children it starts from now on) to `cpu`, one of the cores it
/// may run on now.
pub fn pin_to(cpu: usize) -> Result<Pin, PinError> {
    let allowed = allowed_cores();
    if !allowed.contains(&cpu) {
        return Err(PinError::NoSuchCore {
            cpu,
            allowed: allowed
                .iter()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    pin_to_cores(&[cpu])
}

impl Drop for Pin {
    fn drop(&mut self) {
        // SAFETY: as in `pin_to_cores`; restoring a set the kernel gave us.
        unsafe {
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &self.previous);
        }
    }
}

/// Pins this thread off the core the pair layout gives the plant and the controller (the last
/// one this thread may use), onto the others: what a monitor does, so that it never takes the
/// pair's core from them. `None` (no pin) on one core, or if the system refuses.
pub fn pin_off_the_pair_core() -> Option<Pin> {
    let cores = allowed_cores();
    match cores.split_last() {
        Some((_, rest)) if !rest.is_empty() => pin_to_cores(rest).ok(),
        _ => None,
    }
}
