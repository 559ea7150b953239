//! The wire contract between the supervisor, the plant process and the controller process:
//! fixed-size `#[repr(C)]` samples sent by loan over iceoryx2 publish-subscribe services, each
//! carrying the index of the step it belongs to.
//!
//! Services of a run, all under a per-run prefix (`vdyn/<pid>-<counter>-<nanos>`), so any number
//! of runs (and parallel tests) live side by side; their names and sample types are in one place,
//! [`crate::services`]:
//! - `hello`: each child announces its role, wire version and pid once it is connected.
//! - `run` (supervisor → both children, once): the resolved run, the whole scenario as bytes
//!   ([`simulation::scenario::resolved`]), sent after the versions matched; the children build
//!   their part from it, never from a file.
//! - `grant` (supervisor → plant): the step window: the plant may run every step below
//!   `through`; or stop. Pause, pacing, Ctrl-C and back-pressure all act through it.
//! - `measurement` (plant → controller): the sensor measurement before step k and the driver's
//!   request.
//! - `command` (controller → plant): the actuator command for step k and the controller's
//!   telemetry.
//! - `record` (plant → supervisor, lossless and bounded by the window): step k as it ran: the
//!   request the plant made from the resolved run, the truth after it, the telemetry that went
//!   with its command, the controller hand-off's wall time; or the plant's error.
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
use plant::{Effectiveness, PlantInput, SensorMeasurement, TruthState};
use simulation::realtime::MAX_ARRIVALS;
use simulation::record::schema::LOOP_LEN;
use simulation::step::{Secrets, StepRequest};

/// The wire contract's version: a child of another version is refused at the handshake.
/// 5: the monitor sample carries the obstacle and the run's wall-clock pace; 4: commands carry
/// their sequence number and records what timing decided (a real-time run); 3: the plant drives
/// its own steps in a granted window and streams records (2: the supervisor sent every step; 1:
/// the children read the scenario file).
pub const WIRE_VERSION: u32 = 5;

/// The three processes of a run, as they name each other in messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// The supervisor: launches the others, drives the steps, records.
    Supervisor,
    /// The plant process: the vehicle model, its delays, the plant side of the step.
    Plant,
    /// The controller process: virtual control and allocation.
    Controller,
    /// The echo process of `supervisor bench` (not a role of a run).
    BenchEcho,
}

impl Role {
    /// The role's number on the wire ([`Hello::role`]).
    pub const fn to_wire(self) -> u32 {
        match self {
            Role::Supervisor => 0,
            Role::Plant => 1,
            Role::Controller => 2,
            Role::BenchEcho => 3,
        }
    }

    /// The role of a number on the wire; `None` for a number no role has.
    pub const fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Role::Supervisor),
            1 => Some(Role::Plant),
            2 => Some(Role::Controller),
            3 => Some(Role::BenchEcho),
            _ => None,
        }
    }

    /// The role's name in messages ("the plant process died").
    pub const fn name(self) -> &'static str {
        match self {
            Role::Supervisor => "supervisor",
            Role::Plant => "plant",
            Role::Controller => "controller",
            Role::BenchEcho => "bench-echo",
        }
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a sample asks or reports (its `kind` field on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Run the step / a good result.
    Step,
    /// Stop the run (the supervisor's end or Ctrl-C); the plant passes it on.
    Stop,
    /// The plant's step failed; the message says why.
    Failed,
    /// The state before step 0 (the first record of a run).
    Initial,
    /// The plant process could not go on (its controller died, hung, or broke the lock-step);
    /// the message says why, naming the process at fault.
    Aborted,
}

impl Kind {
    /// The number on the wire.
    pub const fn to_wire(self) -> u32 {
        match self {
            Kind::Step => 0,
            Kind::Stop => 1,
            Kind::Failed => 2,
            Kind::Initial => 3,
            Kind::Aborted => 4,
        }
    }

    /// The kind of a number on the wire; `None` for a number no kind has.
    pub const fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Kind::Step),
            1 => Some(Kind::Stop),
            2 => Some(Kind::Failed),
            3 => Some(Kind::Initial),
            4 => Some(Kind::Aborted),
            _ => None,
        }
    }
}

/// A child's announcement.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("vdyn::wire::Hello@1")]
pub struct Hello {
    /// [`Role::to_wire`] of the child.
    pub role: u32,
    /// The child's [`WIRE_VERSION`].
    pub version: u32,
    /// The child's process id.
    pub pid: u32,
    /// Always 0: rounds the sample up to 16 bytes.
    pub reserved: u32,
}

/// Supervisor → plant: the step window. The plant runs every step k < `through` without asking
/// and waits for a new grant at `through`; the supervisor grants ahead of what it has recorded
/// by at most the record queue's length, so the queue never overflows.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("vdyn::wire::Grant@1")]
pub struct GrantSample {
    /// The plant may run every step below this one.
    pub through: u64,
    /// [`Kind::Step`] (a window) or [`Kind::Stop`] (end the run now).
    pub kind: u32,
    /// Always 0: rounds the sample up to 16 bytes.
    pub reserved: u32,
}

/// Plant → controller: what the sensors measure before step k.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("vdyn::wire::Measurement@1")]
pub struct MeasurementSample {
    /// Step index k.
    pub step: u64,
    /// [`Kind::Step`] or [`Kind::Stop`].
    pub kind: u32,
    /// Always 0: fills the 4 bytes before the 8-byte-aligned `measurement` that would otherwise
    /// be padding.
    pub reserved: u32,
    /// What the sensors measure, as the sensor bus delivers it (all the controller sees).
    pub measurement: SensorMeasurement,
    /// The driver's request that came over the sensor bus with `measurement`.
    pub driver: DriverRequest,
}

/// Controller → plant: the command for step k.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("vdyn::wire::Command@3")]
pub struct CommandSample {
    /// Step index k.
    pub step: u64,
    /// Always [`Kind::Step`]: the controller answers only steps.
    pub kind: u32,
    /// Always 0: fills the 4 bytes before the 8-byte-aligned `input` that would otherwise be
    /// padding.
    pub reserved: u32,
    /// The actuator command for step k, held by the plant until the next control step.
    pub input: PlantInput,
    /// What the controller computed for this command, recorded with the truth.
    pub telemetry: Telemetry,
    /// Wall time the controller spent computing the command \[ns\]: the plant subtracts it
    /// from the round trip, so that the hand-off it records is the transport's and the waits'.
    pub compute_ns: u64,
    /// How many commands the controller sent before this one: in a real-time run, where the
    /// plant takes commands as they come, a gap would be a lost command (which the log could not
    /// replay), so the plant checks it.
    pub sequence: u64,
}

/// [`RecordSample::acting_measurement_step`] before the first command acted.
pub const NO_COMMAND: u64 = u64::MAX;

/// Longest error message a record carries \[bytes\].
pub const MESSAGE_LEN: usize = 480;

/// What decided when a record's command acted (its `timed` field on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimedBy {
    /// The lock-step: the command acts at its own control step; the record has no timing.
    LockStep,
    /// The wall clock of a real-time run: the lateness is the clock's.
    Clock,
    /// The log of a real-time run, replayed: the lateness is known only for the overruns.
    Log,
}

impl TimedBy {
    /// The number on the wire.
    pub const fn to_wire(self) -> u32 {
        match self {
            TimedBy::LockStep => 0,
            TimedBy::Clock => 1,
            TimedBy::Log => 2,
        }
    }

    /// The timing of a number on the wire; `None` for a number none has.
    pub const fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(TimedBy::LockStep),
            1 => Some(TimedBy::Clock),
            2 => Some(TimedBy::Log),
            _ => None,
        }
    }
}

/// Plant → supervisor: step k as the plant ran it.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::wire::Record@2")]
pub struct RecordSample {
    /// Step index k (the step just run; 0 for the initial state).
    pub step: u64,
    /// [`Kind::Initial`], [`Kind::Step`], [`Kind::Failed`] or [`Kind::Aborted`].
    pub kind: u32,
    /// Bytes of `message` in use.
    pub message_len: u32,
    /// 1 when the controller computed at this step, else 0.
    pub control: u32,
    /// Always 0: fills the 4 bytes before the 8-byte-aligned `time`.
    pub reserved: u32,
    /// t_k = k·h \[s\].
    pub time: f64,
    /// The driver's request at t_k.
    pub driver: DriverRequest,
    /// Effectiveness of steering, torque, suspension per wheel over the step (the plant's
    /// secret, recorded for replay).
    pub effectiveness: [[f64; 4]; 3],
    /// Grip (longitudinal, lateral) per wheel over the step (the road's secret).
    pub grip: [[f64; 2]; 4],
    /// The truth after the step (before it, when the step failed; the initial state).
    pub truth: TruthState,
    /// The telemetry of the command that acted.
    pub telemetry: Telemetry,
    /// Wall time of the hand-off to the controller at this step, measurement out to command
    /// back as the plant measured it, less the controller's own computing time \[ns\]; 0 when the
    /// controller did not compute.
    pub handoff_ns: u64,
    /// What decided this step's command ([`TimedBy`] on the wire: 0 the lock-step, 1 the wall
    /// clock of a real-time run, 2 the replay of one); the fields to `late_ns` hold what it
    /// decided.
    pub timed: u32,
    /// 1 when the step started after its own deadline (an overrun), else 0.
    pub overrun: u32,
    /// The step of the measurement the acting command was computed on ([`NO_COMMAND`] before
    /// the first command acted).
    pub acting_measurement_step: u64,
    /// The acting command's delay d = a − m \[steps\].
    pub acting_delay: u64,
    /// How many commands arrived at this step (at most [`MAX_ARRIVALS`]).
    pub arrived_count: u32,
    /// Always 0: fills the 4 bytes before the 8-byte-aligned `arrived`.
    pub reserved_timing: u32,
    /// The control periods of the commands that arrived at this step, oldest first, in
    /// `arrived[..arrived_count]`.
    pub arrived: [u64; MAX_ARRIVALS],
    /// How late the step started against its schedule on the wall clock \[ns\].
    pub late_ns: u64,
    /// The error, UTF-8, when `kind` is [`Kind::Failed`] or [`Kind::Aborted`].
    pub message: [u8; MESSAGE_LEN],
}

impl Default for RecordSample {
    fn default() -> Self {
        Self {
            step: 0,
            kind: Kind::Step.to_wire(),
            message_len: 0,
            control: 0,
            reserved: 0,
            time: 0.0,
            driver: DriverRequest::default(),
            effectiveness: [[0.0; 4]; 3],
            grip: [[0.0; 2]; 4],
            truth: TruthState::default(),
            telemetry: Telemetry::default(),
            handoff_ns: 0,
            timed: 0,
            overrun: 0,
            acting_measurement_step: NO_COMMAND,
            acting_delay: 0,
            arrived_count: 0,
            reserved_timing: 0,
            arrived: [0; MAX_ARRIVALS],
            late_ns: 0,
            message: [0; MESSAGE_LEN],
        }
    }
}

impl RecordSample {
    /// Sets the error message (truncated at a character boundary to fit).
    pub fn set_message(&mut self, text: &str) {
        self.message_len = write_text(&mut self.message, text);
    }

    /// The error message.
    pub fn message(&self) -> String {
        read_text(&self.message, self.message_len)
    }

    /// Records what timing decided, and by what: the wall clock of a real-time run (the
    /// lateness is the clock's) or the replay of one (the lateness unknown but for the overruns).
    pub fn set_timing(&mut self, by: TimedBy, t: &simulation::realtime::StepTiming, overrun: bool) {
        self.timed = by.to_wire();
        let acting = t.acting.unwrap_or_default();
        self.acting_measurement_step = t.acting.map_or(NO_COMMAND, |a| a.measurement_step);
        self.acting_delay = acting.delay;
        self.arrived_count = t.arrived.count;
        self.arrived = t.arrived.periods;
        let overran = overrun || t.overrun_ns.is_some();
        self.overrun = u32::from(overran);
        self.late_ns = t.late_ns.or(t.overrun_ns).unwrap_or(0);
    }

    /// What timing decided at this step, if the wall clock did (a real-time run) or a replay
    /// of one.
    pub fn timing(&self) -> Option<simulation::realtime::StepTiming> {
        use simulation::realtime::{Acting, Arrivals, StepTiming};
        let by = TimedBy::from_wire(self.timed)?;
        (by != TimedBy::LockStep).then(|| StepTiming {
            acting: (self.acting_measurement_step != NO_COMMAND).then_some(Acting {
                measurement_step: self.acting_measurement_step,
                delay: self.acting_delay,
            }),
            arrived: Arrivals {
                count: self.arrived_count.min(MAX_ARRIVALS as u32),
                periods: self.arrived,
            },
            late_ns: (by == TimedBy::Clock).then_some(self.late_ns),
            overrun_ns: (self.overrun == 1).then_some(self.late_ns),
        })
    }

    /// Puts `r` into the sample.
    pub fn set_request(&mut self, r: &StepRequest) {
        let e = &r.secrets.effectiveness;
        self.step = r.step;
        self.time = r.time;
        self.driver = r.driver;
        self.control = u32::from(r.control);
        self.effectiveness = [e.steer, e.wheel_torque, e.suspension];
        self.grip = r.secrets.grip;
    }

    /// The request the sample carries.
    pub fn request(&self) -> StepRequest {
        StepRequest {
            step: self.step,
            time: self.time,
            driver: self.driver,
            control: self.control == 1,
            secrets: Secrets {
                effectiveness: Effectiveness {
                    steer: self.effectiveness[0],
                    wheel_torque: self.effectiveness[1],
                    suspension: self.effectiveness[2],
                },
                grip: self.grip,
            },
        }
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

/// What a monitor sample says of the run.
pub mod run_state {
    /// The run goes on.
    pub const RUNNING: u32 = 0;
    /// The run ended with every step done and every output written.
    pub const COMPLETED: u32 = 1;
    /// The run stopped early (a failed step, a dead process, Ctrl-C, a write error).
    pub const STOPPED: u32 = 2;
}

/// Longest scenario name in a monitor sample \[bytes\].
pub const NAME_LEN: usize = 64;
/// Longest output directory in a monitor sample \[bytes\].
pub const PATH_LEN: usize = 512;

/// Supervisor → monitors: one recorded trace row, published as it is written to `trace.csv`,
/// on a lossy service (safe overflow): a slow, stopped or killed monitor never holds the run.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vdyn::wire::Monitor@2")]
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
    /// 1: the scenario has an obstacle ([`Self::obstacle`]); 0: none. It also fills the 4 bytes
    /// before the 8-byte-aligned `truth` that would otherwise be padding.
    pub has_obstacle: u32,
    /// The truth of the row.
    pub truth: TruthState,
    /// The closed-loop values of the row ([`simulation::record::trace::LoopRow::values`]).
    pub row: [f64; LOOP_LEN],
    /// The obstacle's box, `[x_min, x_max, y_min, y_max]` \[m\] (zeros without one).
    pub obstacle: [f64; 4],
    /// Wall-clock seconds from the monitor service's creation to this row's publication (never
    /// in the trace: wall time is not deterministic).
    pub wall_time: f64,
    /// Wall-clock seconds per step between the previous row's publication and this one's: the
    /// run's step latency as a monitor can see it (0 for the first row).
    pub step_wall_time: f64,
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
            has_obstacle: 0,
            truth: TruthState::default(),
            row: [0.0; LOOP_LEN],
            obstacle: [0.0; 4],
            wall_time: 0.0,
            step_wall_time: 0.0,
            scenario: [0; NAME_LEN],
            controller: [0; NAME_LEN],
            out_dir: [0; PATH_LEN],
        }
    }
}
