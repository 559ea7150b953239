//! `supervisor export <out dir> --mcap <file>`: a run's recording as MCAP, the log format that
//! Foxglove and the ROS 2 tools open, so the run can be browsed, plotted and scrubbed there.
//!
//! Every channel carries JSON messages (message encoding `json`) described by a JSON Schema
//! (schema encoding `jsonschema`), Foxglove's convention for JSON. Two groups of five channels:
//!
//! - `/trace/...`: every row of `trace.csv` (one every `record_every` steps);
//! - `/steps/...`: every step of `trace.bin`, where the run kept one (the request the
//!   supervisor sent, the truth and the telemetry that came back), unless left out.
//!
//! Each group has `state` (time, position, velocities, attitude, accelerations and the tires'
//! forces and slips; in `/trace` also the reference path and the deviation from it),
//! `actuators` (the driver's request, what the allocation commanded and what acted per wheel),
//! `virtual_control` (r_ref and the virtual control demanded and produced, [F_c, M_z, F_yc,
//! M_y, M_x] by name), `theta` (‖θ‖_F: the recording keeps the norm, not the matrix) and
//! `events` (in `/trace`: each event applied, by the trace's event count, at the first row that
//! counts it, up to `record_every` steps after the event's time; in `/steps`: each
//! change of the plant's actuator effectiveness or road grip, with the new values, and the
//! run's end with its error if it stopped early).
//!
//! A message's log and publish times are its simulated time in nanoseconds (from t = 0), so a
//! viewer's timeline is the run's time. The file is written beside its destination and renamed
//! when complete: a failed export leaves no half file. An existing regular file is replaced; a
//! device, FIFO, directory, a symlink out of its folder or the run's own recording is refused
//! ([`crate::tools::destination`]).
//!
//! # Examples
//! ```
//! use supervisor::tools::export::{ExportOptions, export};
//! let dir = tempfile::tempdir().unwrap();
//! let mut s = simulation::scenario::Scenario::from_file(std::path::Path::new(
//!     "../scenarios/3dof_16ms.toml")).unwrap();
//! s.steps = 40;
//! simulation::run::run(&s, dir.path()).unwrap();
//! let out = dir.path().join("run.mcap");
//! let report = export(dir.path(), &out, &ExportOptions::default()).unwrap();
//! assert_eq!(report.steps, Some(40));
//! let bytes = std::fs::read(&out).unwrap();
//! let n = mcap::MessageStream::new(&bytes).unwrap().count() as u64;
//! assert_eq!(n, report.messages.values().sum::<u64>());
//! ```

use crate::tools::destination::{Destination, DestinationError};
use mcap::records::MessageHeader;
use mcap::{WriteOptions, Writer};
use plant::signals::{WHEELS, idx};
use plant::{Effectiveness, TruthState};
use serde::Serialize;
use serde_json::{Value, json};
use simulation::record::binary::{BINARY_FILE, BinaryError, BinaryReader, Record};
use simulation::record::reader::{TraceError, TraceReader};
use simulation::record::schema::{self, Channel, Mcap};
use simulation::step::Secrets;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// File name of the trace in a run's output directory.
pub const TRACE_FILE: &str = "trace.csv";

/// What goes into the file.
#[derive(Debug, Clone, Default)]
pub struct ExportOptions {
    /// Leave out `trace.bin`'s every step (the `/steps` channels), keeping the trace's rows.
    pub rows_only: bool,
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportReport {
    /// The MCAP file.
    pub path: PathBuf,
    /// Rows of `trace.csv` exported.
    pub rows: u64,
    /// Steps of `trace.bin` exported (`None`: none was there, or it was left out).
    pub steps: Option<u64>,
    /// Messages per topic.
    pub messages: BTreeMap<String, u64>,
}

/// Why a run could not be exported: each message names the file and, for bad content, the
/// line or record and the field.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The directory has no trace.
    #[error("{dir} has no {TRACE_FILE} (is it a run's output directory?)")]
    NoTrace {
        /// The directory given.
        dir: String,
    },
    /// A file could not be read or written.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What failed: "open it", "read it", ...
        action: &'static str,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// The trace is not a trace's, or a row of it is damaged (its message names the file, the
    /// line and the column).
    #[error(transparent)]
    Trace(#[from] TraceError),
    /// The binary trace is damaged (its message names the file and the record).
    #[error(transparent)]
    Binary(#[from] BinaryError),
    /// The destination is refused, or the finished file could not be put in place.
    #[error(transparent)]
    Destination(#[from] DestinationError),
    /// The MCAP writer failed.
    #[error("{path}: cannot write the MCAP file: {source}")]
    Mcap {
        /// The MCAP file.
        path: String,
        /// The writer's error.
        #[source]
        source: mcap::McapError,
    },
}

/// The five kinds of channel of a group.
const KINDS: [&str; 5] = ["state", "actuators", "virtual_control", "theta", "events"];

/// One field of a schema: its name, JSON type and description.
enum Field {
    /// A number, with its unit and meaning.
    Number(&'static str, String),
    /// A non-negative integer.
    Integer(&'static str, String),
    /// Four numbers, one per wheel (1 FL, 2 FR, 3 RL, 4 RR).
    Wheels(&'static str, String),
    /// Text.
    Text(&'static str, &'static str),
    /// True or false.
    Flag(&'static str, &'static str),
    /// An object of these fields.
    Object(&'static str, &'static str, Vec<Field>),
}

impl Field {
    fn name(&self) -> &'static str {
        match self {
            Field::Number(n, _)
            | Field::Integer(n, _)
            | Field::Wheels(n, _)
            | Field::Text(n, _)
            | Field::Flag(n, _)
            | Field::Object(n, _, _) => n,
        }
    }

    fn schema(&self) -> Value {
        match self {
            Field::Number(_, d) => json!({"type": "number", "description": d}),
            Field::Integer(_, d) => json!({"type": "integer", "minimum": 0, "description": d}),
            Field::Wheels(_, d) => json!({
                "type": "array", "items": {"type": "number"}, "minItems": WHEELS,
                "maxItems": WHEELS, "description": format!("{d}, wheels 1 FL, 2 FR, 3 RL, 4 RR"),
            }),
            Field::Text(_, d) => json!({"type": "string", "description": d}),
            Field::Flag(_, d) => json!({"type": "boolean", "description": d}),
            Field::Object(_, d, fields) => {
                let mut o = object_schema(fields);
                o["description"] = json!(d);
                o
            }
        }
    }
}

/// The schema of an object whose fields are all required.
fn object_schema(fields: &[Field]) -> Value {
    let properties: serde_json::Map<String, Value> = fields
        .iter()
        .map(|f| (f.name().to_string(), f.schema()))
        .collect();
    let required: Vec<&str> = fields.iter().map(Field::name).collect();
    json!({"type": "object", "properties": properties, "required": required})
}

/// What an object inside a message is.
fn object_description(object: &str) -> &'static str {
    match object {
        "reference" => "the driver's reference (the tracker)",
        "demanded" => "the virtual control demanded",
        "produced" => "the virtual control estimated as produced by the actuators",
        _ => "",
    }
}

/// The fields of a channel's messages, from the trace's schema: the fields every message has
/// (t, step), then the channel's own in the schema's order, each object with its fields where
/// its first field is (`with_reference`: the `/trace` state's reference path).
fn table_fields(channel: Channel, with_reference: bool) -> Vec<Field> {
    let entries = schema::truth_columns()
        .map(|c| (c.mcap, c.per_wheel, c.described()))
        .chain(
            schema::LOOP
                .iter()
                .map(|c| (c.mcap, c.per_wheel, c.described())),
        );
    let (mut every, mut fields) = (Vec::new(), Vec::<Field>::new());
    for (mcap, per_wheel, described) in entries {
        match mcap {
            Mcap::Every("step") => every.push(Field::Integer("step", described)),
            Mcap::Every(name) => every.push(Field::Number(name, described)),
            Mcap::Field(c, object, name) if c == channel => {
                let field = if per_wheel {
                    Field::Wheels(name, described)
                } else {
                    Field::Number(name, described)
                };
                let Some(object) = object else {
                    fields.push(field);
                    continue;
                };
                if object == "reference" && !with_reference {
                    continue;
                }
                match fields.iter_mut().find(|f| f.name() == object) {
                    Some(Field::Object(_, _, inner)) => inner.push(field),
                    _ => fields.push(Field::Object(
                        object,
                        object_description(object),
                        vec![field],
                    )),
                }
            }
            _ => {}
        }
    }
    every.extend(fields);
    every
}

/// The JSON Schema of a channel kind (`with_reference`: the `/trace` state, which has the
/// reference path). The fields of the state, actuators, virtual control and θ come from the
/// trace's schema ([`simulation::record::schema`]).
pub fn schema(kind: &str, with_reference: bool) -> Value {
    use Field::*;
    let channel = match kind {
        "state" => Some(Channel::State),
        "actuators" => Some(Channel::Actuators),
        "virtual_control" => Some(Channel::VirtualControl),
        "theta" => Some(Channel::Theta),
        _ => None,
    };
    let fields = match channel {
        Some(c) => table_fields(c, with_reference),
        None => {
            let mut fields = table_fields(Channel::Theta, false);
            fields.truncate(2); // t and step
            fields.extend([
                Text(
                    "kind",
                    "`event` (an event applied) or `end` (the run's end)",
                ),
                Text("description", "what happened"),
            ]);
            fields
        }
    };
    let mut s = object_schema(&fields);
    s["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
    s["title"] = json!(format!("vdyn.{kind}"));
    if kind == "events" {
        // The event's details differ by kind: optional, not required.
        let props = &mut s["properties"];
        props["events_applied"] = Integer(
            "events_applied",
            "events of the scenario applied so far".into(),
        )
        .schema();
        props["completed"] = Flag("completed", "the run completed every step").schema();
        props["effectiveness"] = Object(
            "effectiveness",
            "the plant's actuator effectiveness from this step on (1 healthy)",
            vec![
                Wheels("steer", "steering".into()),
                Wheels("wheel_torque", "drive torque".into()),
                Wheels("suspension", "active suspension".into()),
            ],
        )
        .schema();
        props["grip"] = json!({
            "type": "array", "minItems": WHEELS, "maxItems": WHEELS,
            "description": "road grip (longitudinal, lateral) per wheel from this step on, 1 nominal",
            "items": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        });
    }
    s
}

/// The driver's reference in a `/trace` state message.
#[derive(Serialize)]
struct Reference {
    x_ref: f64,
    y_ref: f64,
    yaw_ref: f64,
    lateral_deviation: f64,
}

#[derive(Serialize)]
struct StateMessage {
    t: f64,
    step: u64,
    x: f64,
    y: f64,
    yaw: f64,
    vx: f64,
    vy: f64,
    yaw_rate: f64,
    side_slip: f64,
    heave: f64,
    heave_rate: f64,
    pitch: f64,
    pitch_rate: f64,
    roll: f64,
    roll_rate: f64,
    ax: f64,
    ay: f64,
    yaw_acceleration: f64,
    roll_acceleration: f64,
    pitch_acceleration: f64,
    wheel_speed: [f64; WHEELS],
    fx: [f64; WHEELS],
    fy: [f64; WHEELS],
    fz: [f64; WHEELS],
    slip_ratio: [f64; WHEELS],
    slip_angle: [f64; WHEELS],
    #[serde(skip_serializing_if = "Option::is_none")]
    reference: Option<Reference>,
}

impl StateMessage {
    fn of(t: &TruthState, reference: Option<Reference>) -> Self {
        let s = &t.state;
        Self {
            t: t.time,
            step: t.step,
            x: s[idx::X],
            y: s[idx::Y],
            yaw: s[idx::YAW],
            vx: s[idx::VX],
            vy: s[idx::VY],
            yaw_rate: s[idx::R],
            side_slip: t.side_slip(),
            heave: s[idx::Z],
            heave_rate: s[idx::ZD],
            pitch: s[idx::THETA],
            pitch_rate: s[idx::THETAD],
            roll: s[idx::PHI],
            roll_rate: s[idx::PHID],
            ax: t.tires.ax,
            ay: t.tires.ay,
            yaw_acceleration: t.tires.yaw_acceleration,
            roll_acceleration: t.tires.roll_acceleration,
            pitch_acceleration: t.tires.pitch_acceleration,
            wheel_speed: std::array::from_fn(|i| s[idx::OMEGA + i]),
            fx: t.tires.fx,
            fy: t.tires.fy,
            fz: t.tires.fz,
            slip_ratio: t.tires.slip_ratio,
            slip_angle: t.tires.slip_angle,
            reference,
        }
    }
}

#[derive(Serialize)]
struct ActuatorsMessage {
    t: f64,
    step: u64,
    driver_steer: f64,
    driver_drive_torque: f64,
    driver_brake_torque: f64,
    alloc_steer: [f64; WHEELS],
    alloc_torque: [f64; WHEELS],
    alloc_suspension: [f64; WHEELS],
    steer: [f64; WHEELS],
    wheel_torque: [f64; WHEELS],
    brake_torque: [f64; WHEELS],
    suspension_force: [f64; WHEELS],
}

#[derive(Serialize)]
struct Virtual {
    traction_force: f64,
    yaw_moment: f64,
    lateral_force: f64,
    pitch_moment: f64,
    roll_moment: f64,
}

impl Virtual {
    fn of(v: &[f64; 5]) -> Self {
        Self {
            traction_force: v[0],
            yaw_moment: v[1],
            lateral_force: v[2],
            pitch_moment: v[3],
            roll_moment: v[4],
        }
    }
}

#[derive(Serialize)]
struct VirtualMessage {
    t: f64,
    step: u64,
    yaw_rate_ref: f64,
    demanded: Virtual,
    produced: Virtual,
}

#[derive(Serialize)]
struct ThetaMessage {
    t: f64,
    step: u64,
    theta_norm: f64,
}

#[derive(Serialize)]
struct EventMessage {
    t: f64,
    step: u64,
    kind: &'static str,
    description: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    events_applied: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    completed: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    effectiveness: Option<Effectiveness>,
    #[serde(skip_serializing_if = "Option::is_none")]
    grip: Option<[[f64; 2]; 4]>,
}

/// The closed-loop values of a step, as a row or a step record gives them.
struct Loop {
    driver: [f64; 3],
    yaw_rate_ref: f64,
    virtual_demand: [f64; 5],
    virtual_produced: [f64; 5],
    actuators: [f64; 12],
    theta_norm: f64,
}

/// The MCAP file being written: its channels, and a sequence and a count per channel.
struct Out {
    path: String,
    writer: Writer<BufWriter<File>>,
    /// Per topic: its channel's id and the next sequence number.
    channels: BTreeMap<String, (u16, u32)>,
    messages: BTreeMap<String, u64>,
    buf: Vec<u8>,
}

impl Out {
    fn create(path: &Path, file: File) -> Result<Self, ExportError> {
        let shown = path.display().to_string();
        let writer = WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("vdyn supervisor ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|source| ExportError::Mcap {
                path: shown.clone(),
                source,
            })?;
        Ok(Self {
            path: shown,
            writer,
            channels: BTreeMap::new(),
            messages: BTreeMap::new(),
            buf: Vec::with_capacity(4096),
        })
    }

    fn mcap_error(&self) -> impl Fn(mcap::McapError) -> ExportError + '_ {
        |source| ExportError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    /// Adds the five channels of `group` (`trace` or `steps`).
    fn add_group(&mut self, group: &str) -> Result<(), ExportError> {
        for kind in KINDS {
            let schema = serde_json::to_vec(&schema(kind, group == "trace"))
                .unwrap_or_else(|_| unreachable!("a JSON value serialises"));
            let name = format!("vdyn.{group}.{kind}");
            let schema_id = self
                .writer
                .add_schema(&name, "jsonschema", &schema)
                .map_err(self.mcap_error())?;
            let topic = format!("/{group}/{kind}");
            let id = self
                .writer
                .add_channel(schema_id, &topic, "json", &BTreeMap::new())
                .map_err(self.mcap_error())?;
            self.channels.insert(topic.clone(), (id, 0));
            self.messages.insert(topic, 0);
        }
        Ok(())
    }

    fn write(
        &mut self,
        topic: &str,
        time: f64,
        message: &impl Serialize,
    ) -> Result<(), ExportError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, message)
            .unwrap_or_else(|_| unreachable!("the messages serialise"));
        let Some((id, sequence)) = self.channels.get_mut(topic) else {
            unreachable!("every topic written is added first")
        };
        // Simulated time from t = 0, in nanoseconds (finite and ≥ 0 in a run's recording).
        let ns = (time.max(0.0) * 1e9).round() as u64;
        let header = MessageHeader {
            channel_id: *id,
            sequence: *sequence,
            log_time: ns,
            publish_time: ns,
        };
        *sequence = sequence.wrapping_add(1);
        let path = self.path.clone();
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(|source| ExportError::Mcap { path, source })?;
        *self.messages.entry(topic.to_string()).or_default() += 1;
        Ok(())
    }

    /// The four channels every step has: state, actuators, virtual control, θ.
    fn write_step(
        &mut self,
        group: &str,
        truth: &TruthState,
        l: &Loop,
        reference: Option<Reference>,
    ) -> Result<(), ExportError> {
        let (t, step) = (truth.time, truth.step);
        self.write(
            &format!("/{group}/state"),
            t,
            &StateMessage::of(truth, reference),
        )?;
        let a = &l.actuators;
        self.write(
            &format!("/{group}/actuators"),
            t,
            &ActuatorsMessage {
                t,
                step,
                driver_steer: l.driver[0],
                driver_drive_torque: l.driver[1],
                driver_brake_torque: l.driver[2],
                alloc_steer: [a[0], a[1], a[2], a[3]],
                alloc_torque: [a[4], a[5], a[6], a[7]],
                alloc_suspension: [a[8], a[9], a[10], a[11]],
                steer: truth.steer,
                wheel_torque: truth.wheel_torque,
                brake_torque: truth.brake_torque,
                suspension_force: truth.suspension_force,
            },
        )?;
        self.write(
            &format!("/{group}/virtual_control"),
            t,
            &VirtualMessage {
                t,
                step,
                yaw_rate_ref: l.yaw_rate_ref,
                demanded: Virtual::of(&l.virtual_demand),
                produced: Virtual::of(&l.virtual_produced),
            },
        )?;
        self.write(
            &format!("/{group}/theta"),
            t,
            &ThetaMessage {
                t,
                step,
                theta_norm: l.theta_norm,
            },
        )
    }

    fn finish(mut self) -> Result<BTreeMap<String, u64>, ExportError> {
        self.writer.finish().map_err(self.mcap_error())?;
        let path = self.path.clone();
        let mut w = self.writer.into_inner();
        w.flush()
            .and_then(|()| w.get_ref().sync_all())
            .map_err(|source| ExportError::Io {
                path,
                action: "write it",
                source,
            })?;
        Ok(self.messages)
    }
}

/// Exports the trace's rows into the `/trace` channels; returns the rows.
fn export_rows(trace: &Path, out: &mut Out) -> Result<u64, ExportError> {
    let columns = schema::column_names();
    let mut reader = TraceReader::open(trace)?.select(&columns)?;
    let mut values = vec![0.0; columns.len()];
    let mut rows = 0;
    let mut events = 0u64;
    while reader.next_row(&mut values)? {
        let (truth, row) = schema::decode(&values);
        let l = Loop {
            driver: [
                row.driver.front_steer,
                row.driver.drive_torque,
                row.driver.brake_torque,
            ],
            yaw_rate_ref: row.yaw_rate_ref,
            virtual_demand: row.virtual_demand,
            virtual_produced: row.virtual_produced,
            actuators: row.actuators,
            theta_norm: row.theta_norm,
        };
        let reference = Reference {
            x_ref: row.x_ref,
            y_ref: row.y_ref,
            yaw_ref: row.yaw_ref,
            lateral_deviation: row.lateral_deviation,
        };
        out.write_step("trace", &truth, &l, Some(reference))?;
        if row.events_applied > events {
            for n in events + 1..=row.events_applied {
                out.write(
                    "/trace/events",
                    truth.time,
                    &EventMessage {
                        t: truth.time,
                        step: truth.step,
                        kind: "event",
                        description: format!("event {n} of the scenario applied"),
                        events_applied: Some(n),
                        completed: None,
                        effectiveness: None,
                        grip: None,
                    },
                )?;
            }
            events = row.events_applied;
        }
        rows += 1;
    }
    Ok(rows)
}

/// Exports every step of the binary trace into the `/steps` channels; returns the steps.
fn export_steps(bin: &Path, out: &mut Out) -> Result<u64, ExportError> {
    let mut reader = BinaryReader::open(bin)?;
    let mut steps = 0;
    let mut secrets = Secrets::default();
    let mut last = TruthState::default();
    while let Some(record) = reader.next_record()? {
        match record {
            // A real-time run's log digests: nothing a viewer plots.
            Record::Timing { .. } => {}
            Record::Initial(truth) => {
                let l = Loop {
                    driver: [0.0; 3],
                    yaw_rate_ref: 0.0,
                    virtual_demand: [0.0; 5],
                    virtual_produced: [0.0; 5],
                    actuators: [0.0; 12],
                    theta_norm: 0.0,
                };
                out.write_step("steps", &truth, &l, None)?;
                last = truth;
            }
            Record::Step {
                request,
                truth,
                telemetry,
            } => {
                // Healthy actuators on a nominal road until an event changes them.
                if request.secrets != secrets {
                    out.write(
                        "/steps/events",
                        request.time,
                        &EventMessage {
                            t: request.time,
                            step: request.step,
                            kind: "event",
                            description: "the plant's actuator effectiveness or road grip changed"
                                .into(),
                            events_applied: None,
                            completed: None,
                            effectiveness: Some(request.secrets.effectiveness),
                            grip: Some(request.secrets.grip),
                        },
                    )?;
                }
                secrets = request.secrets;
                let d = request.driver;
                let l = Loop {
                    driver: [d.front_steer, d.drive_torque, d.brake_torque],
                    yaw_rate_ref: telemetry.yaw_rate_ref,
                    virtual_demand: telemetry.virtual_demand,
                    virtual_produced: telemetry.virtual_produced,
                    actuators: telemetry.actuators,
                    theta_norm: telemetry.theta_norm,
                };
                out.write_step("steps", &truth, &l, None)?;
                last = truth;
                steps += 1;
            }
            Record::End { completed, error } => {
                let description = match error {
                    None if completed => "the run completed".to_string(),
                    None => "the run stopped early".to_string(),
                    Some(e) => format!("the run stopped early: {e}"),
                };
                out.write(
                    "/steps/events",
                    last.time,
                    &EventMessage {
                        t: last.time,
                        step: last.step,
                        kind: "end",
                        description,
                        events_applied: None,
                        completed: Some(completed),
                        effectiveness: None,
                        grip: None,
                    },
                )?;
            }
        }
    }
    Ok(steps)
}

/// Writes the recording in `out_dir` (its `trace.csv`, and its `trace.bin` if there and not
/// left out) as the MCAP file `mcap`.
pub fn export(
    out_dir: &Path,
    mcap: &Path,
    options: &ExportOptions,
) -> Result<ExportReport, ExportError> {
    let trace = out_dir.join(TRACE_FILE);
    if !trace.is_file() {
        return Err(ExportError::NoTrace {
            dir: out_dir.display().to_string(),
        });
    }
    let bin = out_dir.join(BINARY_FILE);
    let with_steps = !options.rows_only && bin.is_file();
    let destination = Destination::check(mcap, &[&trace, &bin])?;
    let (file, partial) = destination.partial()?.into_parts();
    let (rows, steps, messages) = {
        let mut out = Out::create(mcap, file)?;
        out.add_group("trace")?;
        if with_steps {
            out.add_group("steps")?;
        }
        let rows = export_rows(&trace, &mut out)?;
        let steps = if with_steps {
            Some(export_steps(&bin, &mut out)?)
        } else {
            None
        };
        let messages = out.finish()?;
        (rows, steps, messages)
    };
    // On an error above, `partial` is dropped and its file removed.
    destination.commit(partial)?;
    Ok(ExportReport {
        path: mcap.to_path_buf(),
        rows,
        steps,
        messages,
    })
}
