//! `trace.csv`: one row per recorded step, the truth of the plant ([`TruthState`]) followed by
//! the closed loop's values ([`LoopRow`]).
//!
//! Floats are written with `ryu` (the shortest text that reads back to the same bits), so the
//! same run gives the same bytes. A row is written field by field into the CSV writer's buffer,
//! without allocating.
//!
//! # Examples
//! ```
//! use simulation::record::trace::{TraceWriter, trace_columns};
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("trace.csv");
//! let mut trace = TraceWriter::create(&path).unwrap();
//! trace.write(&plant::TruthState::default()).unwrap();
//! trace.finish().unwrap();
//! let text = std::fs::read_to_string(&path).unwrap();
//! let header = text.lines().next().unwrap();
//! assert!(header.starts_with("t,step,x,y,yaw,vx,vy,yaw_rate,"));
//! assert_eq!(header.split(',').count(), trace_columns().len());
//! assert!(text.lines().nth(1).unwrap().starts_with("0.0,0,0.0,"));
//! ```

use super::RecordError;
use controller::{DriverRequest, Telemetry};
use plant::TruthState;
use plant::signals::{STATE_NAMES, WHEELS};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The per-wheel column groups of the trace, after the scalar columns, each `<name>_1`..`_4`.
pub const WHEEL_GROUPS: [&str; 9] = [
    "steer",
    "torque",
    "brake",
    "suspension_force",
    "fx",
    "fy",
    "fz",
    "slip_ratio",
    "slip_angle",
];

/// The derived scalar columns that follow the state columns.
pub const DERIVED_COLUMNS: [&str; 6] = [
    "side_slip",
    "ax",
    "ay",
    "yaw_acceleration",
    "roll_acceleration",
    "pitch_acceleration",
];

/// The closed-loop columns that end every row: the driver's request and reference, the
/// virtual control demanded and estimated as produced ([F_c, M_z, F_yc, M_y, M_x]), the
/// allocated actuators and ‖θ‖, the counts, and the driver's steering-wheel angle
/// (`driver_steering_wheel` = i_s δ_in: `driver_steer` is the road-wheel angle).
pub const LOOP_COLUMNS: [&str; 34] = [
    "driver_steer",
    "driver_drive_torque",
    "driver_brake_torque",
    "yaw_rate_ref",
    "yaw_ref",
    "x_ref",
    "y_ref",
    "lateral_deviation",
    "v_traction_force",
    "v_yaw_moment",
    "v_lateral_force",
    "v_pitch_moment",
    "v_roll_moment",
    "produced_traction_force",
    "produced_yaw_moment",
    "produced_lateral_force",
    "produced_pitch_moment",
    "produced_roll_moment",
    "alloc_steer_1",
    "alloc_steer_2",
    "alloc_steer_3",
    "alloc_steer_4",
    "alloc_torque_1",
    "alloc_torque_2",
    "alloc_torque_3",
    "alloc_torque_4",
    "alloc_suspension_1",
    "alloc_suspension_2",
    "alloc_suspension_3",
    "alloc_suspension_4",
    "theta_norm",
    "event_index",
    "controller_step",
    "driver_steering_wheel",
];

/// The closed-loop values of one trace row ([`LOOP_COLUMNS`]): what the driver asked, the
/// reference, what the controller demanded and allocated, and how far the run has got.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LoopRow {
    /// The driver's request over the step (δ_in \[rad\], drive and brake torque [N m]).
    pub driver: DriverRequest,
    /// r_ref (3.2) [rad/s].
    pub yaw_rate_ref: f64,
    /// ψ_ref \[rad\].
    pub yaw_ref: f64,
    /// X_ref \[m\].
    pub x_ref: f64,
    /// Y_ref \[m\].
    pub y_ref: f64,
    /// The car's offset from the reference position, across the reference heading \[m\].
    pub lateral_deviation: f64,
    /// The virtual control demanded, [F_c, M_z, F_yc, M_y, M_x] [N, N m, N, N m, N m].
    pub virtual_demand: [f64; 5],
    /// The virtual control estimated as produced by the actuators, same order.
    pub virtual_produced: [f64; 5],
    /// The allocated actuators: Δδ_1, Δδ_2, δ_3, δ_4 \[rad\], T_1..T_4 [N m], f_1..f_4 \[N\].
    pub actuators: [f64; 12],
    /// ‖θ‖_F (0 for controllers without θ).
    pub theta_norm: f64,
    /// Events applied so far.
    pub events_applied: u64,
    /// Control periods so far.
    pub controller_steps: u64,
    /// The driver's steering-wheel angle δ_SW = i_s δ_in \[rad\] (the vehicle's
    /// `steering.ratio` times the road-wheel request).
    pub steering_wheel: f64,
}

impl LoopRow {
    /// The row of a step: the driver's request (and its steering-wheel angle through
    /// `steering_ratio`, i_s), the tracker's reference, the telemetry of the command that acted,
    /// and the counts so far.
    pub fn new(
        driver: &DriverRequest,
        steering_ratio: f64,
        tracker: &crate::tracker::Tracker,
        telemetry: &Telemetry,
        events_applied: usize,
        controller_steps: u64,
    ) -> Self {
        Self {
            driver: *driver,
            yaw_rate_ref: tracker.yaw_rate_ref,
            yaw_ref: tracker.yaw_ref,
            x_ref: tracker.x_ref,
            y_ref: tracker.y_ref,
            lateral_deviation: tracker.lateral_deviation,
            virtual_demand: telemetry.virtual_demand,
            virtual_produced: telemetry.virtual_produced,
            actuators: telemetry.actuators,
            theta_norm: telemetry.theta_norm,
            events_applied: events_applied as u64,
            controller_steps,
            steering_wheel: steering_ratio * driver.front_steer,
        }
    }

    /// The values in the order of [`LOOP_COLUMNS`] (counts as floats, as the trace writes them).
    pub fn values(&self) -> [f64; LOOP_COLUMNS.len()] {
        let mut v = [0.0; LOOP_COLUMNS.len()];
        v[0] = self.driver.front_steer;
        v[1] = self.driver.drive_torque;
        v[2] = self.driver.brake_torque;
        v[3] = self.yaw_rate_ref;
        v[4] = self.yaw_ref;
        v[5] = self.x_ref;
        v[6] = self.y_ref;
        v[7] = self.lateral_deviation;
        v[8..13].copy_from_slice(&self.virtual_demand);
        v[13..18].copy_from_slice(&self.virtual_produced);
        v[18..30].copy_from_slice(&self.actuators);
        v[30] = self.theta_norm;
        v[31] = self.events_applied as f64;
        v[32] = self.controller_steps as f64;
        v[33] = self.steering_wheel;
        v
    }

    /// The first value that is not finite, with its column's name: a run stops before it would
    /// record one.
    pub fn first_non_finite(&self) -> Option<(&'static str, f64)> {
        let v = self.values();
        v.iter()
            .position(|x| !x.is_finite())
            .map(|i| (LOOP_COLUMNS[i], v[i]))
    }

    /// The row whose [`Self::values`] are `v` (a monitor's sample).
    pub fn from_values(v: &[f64; LOOP_COLUMNS.len()]) -> Self {
        Self {
            driver: DriverRequest {
                front_steer: v[0],
                drive_torque: v[1],
                brake_torque: v[2],
            },
            yaw_rate_ref: v[3],
            yaw_ref: v[4],
            x_ref: v[5],
            y_ref: v[6],
            lateral_deviation: v[7],
            virtual_demand: std::array::from_fn(|i| v[8 + i]),
            virtual_produced: std::array::from_fn(|i| v[13 + i]),
            actuators: std::array::from_fn(|i| v[18 + i]),
            theta_norm: v[30],
            events_applied: v[31] as u64,
            controller_steps: v[32] as u64,
            steering_wheel: v[33],
        }
    }
}

/// The trace's columns in order: `t`, `step`, the plant's state ([`STATE_NAMES`]), the derived
/// scalars ([`DERIVED_COLUMNS`]), the per-wheel groups ([`WHEEL_GROUPS`]) and the closed loop
/// ([`LOOP_COLUMNS`]).
pub fn trace_columns() -> Vec<String> {
    let mut c: Vec<String> = vec!["t".into(), "step".into()];
    c.extend(STATE_NAMES.iter().map(|s| s.to_string()));
    c.extend(DERIVED_COLUMNS.iter().map(|s| s.to_string()));
    for g in WHEEL_GROUPS {
        c.extend((1..=WHEELS).map(|i| format!("{g}_{i}")));
    }
    c.extend(LOOP_COLUMNS.iter().map(|s| s.to_string()));
    c
}

/// The first value of `t`'s trace columns that is not finite, with the column's name (the state
/// itself the plant checks as it steps; this covers what is derived from it too).
pub fn first_non_finite_truth(t: &TruthState) -> Option<(String, f64)> {
    let tires = &t.tires;
    let scalars = [
        t.time,
        t.side_slip(),
        tires.ax,
        tires.ay,
        tires.yaw_acceleration,
        tires.roll_acceleration,
        tires.pitch_acceleration,
    ];
    let groups = [
        &t.steer,
        &t.wheel_torque,
        &t.brake_torque,
        &t.suspension_force,
        &tires.fx,
        &tires.fy,
        &tires.fz,
        &tires.slip_ratio,
        &tires.slip_angle,
    ];
    let all_finite = t.state.iter().all(|x| x.is_finite())
        && scalars.iter().all(|x| x.is_finite())
        && groups.iter().all(|g| g.iter().all(|x| x.is_finite()));
    if all_finite {
        return None;
    }
    // Rare: name it by the trace's own column order (t, step, the state, the derived scalars,
    // the wheel groups).
    let mut values = vec![t.time, t.step as f64];
    values.extend_from_slice(&t.state);
    values.extend_from_slice(&scalars[1..]);
    for g in groups {
        values.extend_from_slice(g);
    }
    let columns = trace_columns();
    values
        .iter()
        .position(|x| !x.is_finite())
        .map(|i| (columns[i].clone(), values[i]))
}

/// Writes `trace.csv`, one row per recorded step (or the same rows to any writer: a monitor's
/// standard output).
pub struct TraceWriter<W: Write = File> {
    csv: csv::Writer<W>,
    path: PathBuf,
    rows: u64,
    float: ryu::Buffer,
    command_delay: bool,
}

/// The column that ends the rows of a real-time run and of its replay: the command delay d of
/// the acting command, in plant steps (empty before the first command acted;
/// [`crate::realtime`]).
pub const COMMAND_DELAY_COLUMN: &str = "command_delay";

impl<W: Write> std::fmt::Debug for TraceWriter<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TraceWriter")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .finish()
    }
}

/// Formats an unsigned integer into `buf`, returning the digits.
fn format_u64(mut v: u64, buf: &mut [u8; 20]) -> &[u8] {
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            return &buf[i..];
        }
    }
}

impl TraceWriter<File> {
    /// The writer of a real-time run's trace: the header and every row end with
    /// [`COMMAND_DELAY_COLUMN`]. Call before any row.
    pub fn create_timed(path: &Path) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Create {
            path: path.display().to_string(),
            source,
        })?;
        let mut w = Self {
            csv: csv::Writer::from_writer(file),
            path: path.to_path_buf(),
            rows: 0,
            float: ryu::Buffer::new(),
            command_delay: true,
        };
        let mut header = trace_columns();
        header.push(COMMAND_DELAY_COLUMN.to_string());
        w.csv.write_record(&header).map_err(|e| w.error(e))?;
        Ok(w)
    }

    /// Creates (or truncates) the trace file and writes the header.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Create {
            path: path.display().to_string(),
            source,
        })?;
        Self::to_writer(file, path)
    }
}

impl<W: Write> TraceWriter<W> {
    /// Writes the header to `out`; `name` names it in errors.
    pub fn to_writer(out: W, name: &Path) -> Result<Self, RecordError> {
        let mut w = Self {
            csv: csv::Writer::from_writer(out),
            path: name.to_path_buf(),
            rows: 0,
            float: ryu::Buffer::new(),
            command_delay: false,
        };
        let header = trace_columns();
        w.csv.write_record(&header).map_err(|e| w.error(e))?;
        Ok(w)
    }

    fn error(&self, e: impl Into<std::io::Error>) -> RecordError {
        RecordError::Write {
            path: self.path.display().to_string(),
            source: e.into(),
        }
    }

    /// Where the trace is written (the path given to [`Self::create`]).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows written so far (without the header).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    fn float(&mut self, v: f64) -> csv::Result<()> {
        self.csv.write_field(self.float.format(v))
    }

    fn wheels(&mut self, v: &[f64; WHEELS]) -> csv::Result<()> {
        for x in v {
            self.float(*x)?;
        }
        Ok(())
    }

    fn row(&mut self, t: &TruthState, extra: &LoopRow, delay: Option<u64>) -> csv::Result<()> {
        self.float(t.time)?;
        let mut digits = [0u8; 20];
        self.csv.write_field(format_u64(t.step, &mut digits))?;
        for v in &t.state {
            self.float(*v)?;
        }
        self.float(t.side_slip())?;
        self.float(t.tires.ax)?;
        self.float(t.tires.ay)?;
        self.float(t.tires.yaw_acceleration)?;
        self.float(t.tires.roll_acceleration)?;
        self.float(t.tires.pitch_acceleration)?;
        // The order of WHEEL_GROUPS.
        self.wheels(&t.steer)?;
        self.wheels(&t.wheel_torque)?;
        self.wheels(&t.brake_torque)?;
        self.wheels(&t.suspension_force)?;
        self.wheels(&t.tires.fx)?;
        self.wheels(&t.tires.fy)?;
        self.wheels(&t.tires.fz)?;
        self.wheels(&t.tires.slip_ratio)?;
        self.wheels(&t.tires.slip_angle)?;
        for v in extra.values() {
            self.float(v)?;
        }
        if self.command_delay {
            match delay {
                Some(d) => self.csv.write_field(format_u64(d, &mut digits))?,
                None => self.csv.write_field([])?,
            }
        }
        self.csv.write_record(None::<&[u8]>)
    }

    /// Appends one row with the closed-loop values zero (an open-loop row).
    pub fn write(&mut self, t: &TruthState) -> Result<(), RecordError> {
        self.write_loop(t, &LoopRow::default())
    }

    /// Appends one row with its closed-loop values.
    pub fn write_loop(&mut self, t: &TruthState, extra: &LoopRow) -> Result<(), RecordError> {
        self.write_timed(t, extra, None)
    }

    /// Appends one row with its closed-loop values and, in a real-time trace, the acting
    /// command's delay.
    pub fn write_timed(
        &mut self,
        t: &TruthState,
        extra: &LoopRow,
        delay: Option<u64>,
    ) -> Result<(), RecordError> {
        self.row(t, extra, delay).map_err(|e| self.error(e))?;
        self.rows += 1;
        Ok(())
    }

    /// Flushes what is buffered to the file.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.csv.flush().map_err(|e| self.error(e))
    }

    /// Flushes and closes the trace; returns the number of rows.
    pub fn finish(mut self) -> Result<u64, RecordError> {
        self.flush()?;
        Ok(self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::signals::idx;

    #[test]
    fn integers_format_like_display() {
        let mut b = [0u8; 20];
        for v in [0, 7, 10, 12345, u64::MAX] {
            assert_eq!(format_u64(v, &mut b), v.to_string().as_bytes());
        }
    }

    #[test]
    fn columns_match_a_row() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let mut w = TraceWriter::create(&path).unwrap();
        let mut t = TruthState::default();
        t.state[idx::VX] = 15.0;
        t.tires.fz = [1.0, 2.0, 3.0, 4.5];
        w.write(&t).unwrap();
        assert_eq!(w.finish().unwrap(), 1);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), row.len());
        let at = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
        assert_eq!(at("vx"), "15.0");
        assert_eq!(at("fz_4"), "4.5");
        assert_eq!(at("fz_1"), "1.0");
    }
}
