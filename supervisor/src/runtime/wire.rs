//! The wire contract between the supervisor, the plant process and the controller process:
//! fixed-size `#[repr(C)]` samples sent by loan over iceoryx2 publish-subscribe services, each
//! carrying the index of the step it belongs to, and the names of the services.
//!
//! Services of a run, all under a per-run prefix (`vdyn/<pid>-<counter>-<nanos>`), so any number
//! of runs (and parallel tests) live side by side:
//! - `hello`: each child announces its role, wire version and pid once it is connected.
//! - `step` (supervisor → plant): run step k with this driver request, these effectiveness and
//!   grip factors, and whether the controller computes at this step; or stop.
//! - `measurement` (plant → controller): the sensor measurement before step k and the driver's
//!   request.
//! - `command` (controller → plant): the actuator command for step k and the controller's
//!   telemetry.
//! - `truth` (plant → supervisor): the truth after step k, the telemetry that went with its
//!   command, or the plant's error.
//!
//! Each pub-sub service has an event service of the same name, through which a blocking
//! receiver is woken.
//!
//! Apart from the lock-step, every run (in-process or not) publishes its recorded rows on
//! `vdyn/monitor/<id>` ([`MonitorSample`]) for any monitor that attaches: a lossy service
//! without events, so a monitor costs the loop one loan and one send per recorded row and can
//! never slow it.

use controller::{DriverRequest, Telemetry};
use iceoryx2::prelude::ZeroCopySend;
use plant::{PlantInput, SensorMeasurement, TruthState};

/// The wire contract's version: a child of another version is refused at the handshake.
pub const WIRE_VERSION: u32 = 1;

/// Environment variable that makes a child announce another wire version (a test-only knob that
/// stands for "a binary built from another version of this contract").
pub const WIRE_VERSION_OVERRIDE_ENV: &str = "VDYN_TEST_WIRE_VERSION";

/// Role of a child process.
pub const ROLE_PLANT: u32 = 1;
/// Role of a child process.
pub const ROLE_CONTROLLER: u32 = 2;

/// What a sample asks or reports.
pub mod kind {
    /// Run the step / a good result.
    pub const STEP: u32 = 0;
    /// Stop the run (the supervisor's end or Ctrl-C); the plant passes it on.
    pub const STOP: u32 = 1;
    /// The plant's step failed; the message says why.
    pub const FAILED: u32 = 2;
}

/// A child's announcement.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("vdyn::wire::Hello@1")]
pub struct Hello {
    /// [`ROLE_PLANT`] or [`ROLE_CONTROLLER`].
    pub role: u32,
    /// The child's [`WIRE_VERSION`].
    pub version: u32,
    /// The child's process id.
    pub pid: u32,
    /// Zero.
    pub reserved: u32,
}

/// Supervisor → plant: one step.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("vdyn::wire::Step@1")]
pub struct StepSample {
    /// Step index k.
    pub step: u64,
    /// [`kind::STEP`] or [`kind::STOP`].
    pub kind: u32,
    /// 1 when the controller computes at this step (every control period), else 0.
    pub control: u32,
    /// t_k = k·step [s].
    pub time: f64,
    /// The driver's request at t_k.
    pub driver: DriverRequest,
    /// Effectiveness of steering, torque, suspension per wheel (the plant's secret).
    pub effectiveness: [[f64; 4]; 3],
    /// Grip (longitudinal, lateral) per wheel (the road's secret).
    pub grip: [[f64; 2]; 4],
}

/// Plant → controller: what the sensors measure before step k.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("vdyn::wire::Measurement@1")]
pub struct MeasurementSample {
    /// Step index k.
    pub step: u64,
    /// [`kind::STEP`] or [`kind::STOP`].
    pub kind: u32,
    /// Zero.
    pub reserved: u32,
    /// The measurement.
    pub measurement: SensorMeasurement,
    /// The driver's request.
    pub driver: DriverRequest,
}

/// Controller → plant: the command for step k.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("vdyn::wire::Command@1")]
pub struct CommandSample {
    /// Step index k.
    pub step: u64,
    /// [`kind::STEP`].
    pub kind: u32,
    /// Zero.
    pub reserved: u32,
    /// The actuator command.
    pub input: PlantInput,
    /// What the controller computed.
    pub telemetry: Telemetry,
}

/// Longest error message a truth sample carries [bytes].
pub const MESSAGE_LEN: usize = 480;

/// Plant → supervisor: the truth after step k.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::wire::Truth@1")]
pub struct TruthSample {
    /// Step index k (the step just run).
    pub step: u64,
    /// [`kind::STEP`] or [`kind::FAILED`].
    pub kind: u32,
    /// Bytes of `message` in use.
    pub message_len: u32,
    /// The truth after the step (before it, when the step failed).
    pub truth: TruthState,
    /// The telemetry of the command that acted.
    pub telemetry: Telemetry,
    /// The plant's error, UTF-8, when `kind` is [`kind::FAILED`].
    pub message: [u8; MESSAGE_LEN],
}

impl Default for TruthSample {
    fn default() -> Self {
        Self {
            step: 0,
            kind: kind::STEP,
            message_len: 0,
            truth: TruthState::default(),
            telemetry: Telemetry::default(),
            message: [0; MESSAGE_LEN],
        }
    }
}

impl TruthSample {
    /// Sets the error message (truncated at a character boundary to fit).
    pub fn set_message(&mut self, text: &str) {
        self.message_len = write_text(&mut self.message, text);
    }

    /// The error message.
    pub fn message(&self) -> String {
        read_text(&self.message, self.message_len)
    }
}

/// Writes `text` into `buf`, truncated at a character boundary to fit; returns the bytes used.
pub fn write_text(buf: &mut [u8], text: &str) -> u32 {
    let mut end = text.len().min(buf.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    buf[..end].copy_from_slice(&text.as_bytes()[..end]);
    buf[end..].fill(0);
    end as u32
}

/// The text of the first `len` bytes of `buf` (invalid UTF-8 replaced).
pub fn read_text(buf: &[u8], len: u32) -> String {
    let n = (len as usize).min(buf.len());
    String::from_utf8_lossy(&buf[..n]).into_owned()
}

/// Prefix of the monitor services: `vdyn/monitor/<pid>-<counter>-<nanos>`, one per run. A
/// monitor finds the running simulations by listing the services under it.
pub const MONITOR_PREFIX: &str = "vdyn/monitor/";

/// What a monitor sample says of the run.
pub mod run_state {
    /// The run goes on.
    pub const RUNNING: u32 = 0;
    /// The run ended with every step done and every output written.
    pub const COMPLETED: u32 = 1;
    /// The run stopped early (a failed step, a dead process, Ctrl-C, a write error).
    pub const STOPPED: u32 = 2;
}

/// Longest scenario name in a monitor sample [bytes].
pub const NAME_LEN: usize = 64;
/// Longest output directory in a monitor sample [bytes].
pub const PATH_LEN: usize = 512;

/// Supervisor → monitors: one recorded trace row, published as it is written to `trace.csv`,
/// on a lossy service (safe overflow): a slow, stopped or killed monitor never holds the run.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::wire::Monitor@1")]
pub struct MonitorSample {
    /// [`run_state::RUNNING`], [`run_state::COMPLETED`] or [`run_state::STOPPED`].
    pub state: u32,
    /// Bytes of `scenario` in use.
    pub scenario_len: u32,
    /// Steps of the run.
    pub steps: u64,
    /// Process id of the supervisor.
    pub pid: u32,
    /// Bytes of `controller` in use.
    pub controller_len: u32,
    /// Bytes of `out_dir` in use.
    pub out_dir_len: u32,
    /// Zero.
    pub reserved: u32,
    /// The truth of the row.
    pub truth: TruthState,
    /// The closed-loop columns of the row (`record::LOOP_COLUMNS`).
    pub row: [f64; crate::record::LOOP_COLUMNS.len()],
    /// The scenario's name, UTF-8.
    pub scenario: [u8; NAME_LEN],
    /// The controller's name, UTF-8.
    pub controller: [u8; NAME_LEN],
    /// The run's output directory (absolute), UTF-8.
    pub out_dir: [u8; PATH_LEN],
}

impl Default for MonitorSample {
    fn default() -> Self {
        Self {
            state: run_state::RUNNING,
            scenario_len: 0,
            steps: 0,
            pid: 0,
            controller_len: 0,
            out_dir_len: 0,
            reserved: 0,
            truth: TruthState::default(),
            row: [0.0; crate::record::LOOP_COLUMNS.len()],
            scenario: [0; NAME_LEN],
            controller: [0; NAME_LEN],
            out_dir: [0; PATH_LEN],
        }
    }
}
