//! The trace's one schema: every column of `trace.csv` with its unit, its meaning, where its
//! value lives in the plant's truth ([`TruthState`]) or the closed loop ([`LoopRow`]), and
//! where it goes in an MCAP export. The CSV header, the writer, the reader's decoding, the
//! monitor's loop row ([`LoopRow::values`], [`LoopRow::from_values`]) and the MCAP schema are
//! all made from these two tables, so adding a column is one line here.
//!
//! A row is [`TRUTH`]'s columns, then [`LOOP`]'s; an entry marked per wheel stands for four
//! columns `<name>_1`..`<name>_4` (1 front left, 2 front right, 3 rear left, 4 rear right).
//! A real-time run's rows end with one more column, [`COMMAND_DELAY_COLUMN`].
//!
//! # Examples
//! ```
//! use simulation::record::schema::{LOOP, LOOP_LEN, TRUTH, column_names, LoopRow};
//! let names = column_names();
//! assert_eq!(&names[..4], ["t", "step", "x", "y"]);
//! assert!(names.iter().any(|n| n == "fz_4"));
//! // The loop row's values in column order, and back.
//! let mut row = LoopRow::default();
//! row.theta_norm = 0.5;
//! let v = row.values();
//! assert_eq!(v.len(), LOOP_LEN);
//! assert_eq!(LoopRow::from_values(&v), row);
//! // Every column says what it is.
//! let fz = TRUTH.iter().find(|c| c.name == "fz").unwrap();
//! assert_eq!((fz.unit, fz.per_wheel), ("N", true));
//! assert!(LOOP.iter().all(|c| !c.description.is_empty()));
//! ```

use controller::{DriverRequest, Telemetry};
use plant::TruthState;
use plant::signals::{WHEELS, idx};

/// The closed-loop values of one trace row ([`LOOP`]): what the driver asked, the reference,
/// what the controller demanded and allocated, and how far the run has got.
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

    /// The values in [`LOOP`]'s column order (counts as floats, as the trace writes them).
    pub fn values(&self) -> [f64; LOOP_LEN] {
        let mut v = [0.0; LOOP_LEN];
        let mut i = 0;
        for c in &LOOP {
            for w in 0..c.width() {
                v[i] = (c.get)(self, w);
                i += 1;
            }
        }
        v
    }

    /// The row whose [`Self::values`] are `v` (a monitor's sample).
    pub fn from_values(v: &[f64; LOOP_LEN]) -> Self {
        let mut row = Self::default();
        let mut i = 0;
        for c in &LOOP {
            for w in 0..c.width() {
                if let Some(set) = c.set {
                    set(&mut row, w, v[i]);
                }
                i += 1;
            }
        }
        row
    }

    /// The first value that is not finite, with its column's name: a run stops before it would
    /// record one.
    pub fn first_non_finite(&self) -> Option<(String, f64)> {
        let v = self.values();
        let i = v.iter().position(|x| !x.is_finite())?;
        Some((loop_column_names().swap_remove(i), v[i]))
    }
}

/// How a column's value of a row `S` is written.
#[derive(Debug, Clone, Copy)]
pub enum Format<S: 'static> {
    /// The shortest text that reads back to the same bits (`ryu`).
    Float,
    /// An unsigned integer, exact (the step index), from the row.
    Integer(fn(&S) -> u64),
}

/// An MCAP export's channel kind (`/trace/<kind>`, `/steps/<kind>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// `state`: position, velocities, attitude, accelerations, the tires.
    State,
    /// `actuators`: the driver's request, what was commanded, what acted.
    Actuators,
    /// `virtual_control`: r_ref and the virtual control demanded and produced.
    VirtualControl,
    /// `theta`: ‖θ‖_F.
    Theta,
}

impl Channel {
    /// The channel kind's name in a topic.
    pub fn name(self) -> &'static str {
        match self {
            Channel::State => "state",
            Channel::Actuators => "actuators",
            Channel::VirtualControl => "virtual_control",
            Channel::Theta => "theta",
        }
    }
}

/// Where a column goes in an MCAP export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mcap {
    /// Not exported.
    No,
    /// In every message, under this name (`t`, `step`).
    Every(&'static str),
    /// In one channel's messages: (the channel, the object inside the message it is a field of,
    /// if any, its field name). Only the `/trace` group has the `reference` object.
    Field(Channel, Option<&'static str>, &'static str),
}

/// One entry of the schema: a column (or four, per wheel) of the rows of `S`.
#[derive(Debug, Clone, Copy)]
pub struct Column<S: 'static> {
    /// The column's name (a per-wheel entry's columns are `<name>_1`..`<name>_4`).
    pub name: &'static str,
    /// Its unit as written in brackets ("" for a pure number or a count).
    pub unit: &'static str,
    /// What it is, with the thesis' symbol.
    pub description: &'static str,
    /// Four columns, one per wheel.
    pub per_wheel: bool,
    /// How it is written.
    pub format: Format<S>,
    /// Its value in a row (the wheel's index 0..4 for a per-wheel entry, else 0).
    pub get: fn(&S, usize) -> f64,
    /// Sets it from a value read back; `None` for a value derived from others (β).
    pub set: Option<fn(&mut S, usize, f64)>,
    /// Where an MCAP export puts it.
    pub mcap: Mcap,
}

impl<S> Column<S> {
    /// How many columns the entry stands for: 4 per wheel, else 1.
    pub const fn width(&self) -> usize {
        if self.per_wheel { WHEELS } else { 1 }
    }

    /// The name of its `w`-th column.
    pub fn column_name(&self, w: usize) -> String {
        if self.per_wheel {
            format!("{}_{}", self.name, w + 1)
        } else {
            self.name.to_string()
        }
    }

    /// Its description with the unit in brackets, as documents and MCAP schemas show it.
    pub fn described(&self) -> String {
        if self.unit.is_empty() {
            self.description.to_string()
        } else {
            format!("{} [{}]", self.description, self.unit)
        }
    }
}

/// A float column of the row type `S`, read and written back.
macro_rules! col {
    ($name:literal, $unit:literal, $desc:literal, |$s:ident| $get:expr, $mcap:expr) => {
        Column {
            name: $name,
            unit: $unit,
            description: $desc,
            per_wheel: false,
            format: Format::Float,
            get: |$s, _| $get,
            set: Some(|$s, _, v| $get = v),
            mcap: $mcap,
        }
    };
}

/// A per-wheel group of four float columns of the array `$s.$field`.
macro_rules! wheels {
    ($name:literal, $unit:literal, $desc:literal, |$s:ident, $w:ident| $get:expr, $mcap:expr) => {
        Column {
            name: $name,
            unit: $unit,
            description: $desc,
            per_wheel: true,
            format: Format::Float,
            get: |$s, $w| $get,
            set: Some(|$s, $w, v| $get = v),
            mcap: $mcap,
        }
    };
}

use Channel::{Actuators, State, Theta, VirtualControl};
use Mcap::Field;

/// The plant's truth at the step: time, step, the state in the common layout
/// ([`plant::signals::STATE_NAMES`]), the derived scalars, and the per-wheel groups of what
/// acted and of the tires (the trace's first columns, in order).
#[rustfmt::skip]
pub const TRUTH: [Column<TruthState>; 32] = [
    col!("t", "s", "simulated time", |s| s.time, Mcap::Every("t")),
    Column {
        name: "step", unit: "", description: "step index k", per_wheel: false,
        format: Format::Integer(|s| s.step), get: |s, _| s.step as f64,
        set: Some(|s, _, v| s.step = v as u64), mcap: Mcap::Every("step"),
    },
    col!("x", "m", "X, position east", |s| s.state[idx::X], Field(State, None, "x")),
    col!("y", "m", "Y, position north", |s| s.state[idx::Y], Field(State, None, "y")),
    col!("yaw", "rad", "ψ, heading", |s| s.state[idx::YAW], Field(State, None, "yaw")),
    col!("vx", "m/s", "V_x, longitudinal speed in the body frame", |s| s.state[idx::VX], Field(State, None, "vx")),
    col!("vy", "m/s", "V_y, lateral speed in the body frame", |s| s.state[idx::VY], Field(State, None, "vy")),
    col!("yaw_rate", "rad/s", "r", |s| s.state[idx::R], Field(State, None, "yaw_rate")),
    col!("heave", "m", "z, body heave", |s| s.state[idx::Z], Field(State, None, "heave")),
    col!("heave_rate", "m/s", "ż", |s| s.state[idx::ZD], Field(State, None, "heave_rate")),
    col!("pitch", "rad", "θ, pitch, positive nose down", |s| s.state[idx::THETA], Field(State, None, "pitch")),
    col!("pitch_rate", "rad/s", "θ̇", |s| s.state[idx::THETAD], Field(State, None, "pitch_rate")),
    col!("roll", "rad", "φ, roll, positive lifting the left side", |s| s.state[idx::PHI], Field(State, None, "roll")),
    col!("roll_rate", "rad/s", "φ̇", |s| s.state[idx::PHID], Field(State, None, "roll_rate")),
    wheels!("omega", "rad/s", "ω_i, wheel spin speed", |s, w| s.state[idx::OMEGA + w], Field(State, None, "wheel_speed")),
    wheels!("zu", "m", "z_ui, unsprung mass displacement", |s, w| s.state[idx::ZU + w], Mcap::No),
    wheels!("zu_rate", "m/s", "ż_ui, unsprung mass velocity", |s, w| s.state[idx::ZUD + w], Mcap::No),
    Column {
        name: "side_slip", unit: "rad", description: "β = atan2(V_y, V_x)", per_wheel: false,
        format: Format::Float, get: |s, _| s.side_slip(), set: None,
        mcap: Field(State, None, "side_slip"),
    },
    col!("ax", "m/s²", "a_x = V̇_x − V_y r", |s| s.tires.ax, Field(State, None, "ax")),
    col!("ay", "m/s²", "a_y = V̇_y + V_x r", |s| s.tires.ay, Field(State, None, "ay")),
    col!("yaw_acceleration", "rad/s²", "ṙ", |s| s.tires.yaw_acceleration, Field(State, None, "yaw_acceleration")),
    col!("roll_acceleration", "rad/s²", "φ̈", |s| s.tires.roll_acceleration, Field(State, None, "roll_acceleration")),
    col!("pitch_acceleration", "rad/s²", "θ̈", |s| s.tires.pitch_acceleration, Field(State, None, "pitch_acceleration")),
    wheels!("steer", "rad", "road-wheel angle that acted", |s, w| s.steer[w], Field(Actuators, None, "steer")),
    wheels!("torque", "N m", "drive torque that acted", |s, w| s.wheel_torque[w], Field(Actuators, None, "wheel_torque")),
    wheels!("brake", "N m", "brake torque that acted", |s, w| s.brake_torque[w], Field(Actuators, None, "brake_torque")),
    wheels!("suspension_force", "N", "active suspension force that acted", |s, w| s.suspension_force[w], Field(Actuators, None, "suspension_force")),
    wheels!("fx", "N", "tire longitudinal force", |s, w| s.tires.fx[w], Field(State, None, "fx")),
    wheels!("fy", "N", "tire lateral force", |s, w| s.tires.fy[w], Field(State, None, "fy")),
    wheels!("fz", "N", "tire load", |s, w| s.tires.fz[w], Field(State, None, "fz")),
    wheels!("slip_ratio", "", "longitudinal slip ratio", |s, w| s.tires.slip_ratio[w], Field(State, None, "slip_ratio")),
    wheels!("slip_angle", "rad", "slip angle", |s, w| s.tires.slip_angle[w], Field(State, None, "slip_angle")),
];

/// The closed loop's columns that end every row: the driver's request and reference, the
/// virtual control demanded and estimated as produced ([F_c, M_z, F_yc, M_y, M_x]), the
/// allocated actuators and ‖θ‖, the counts, and the driver's steering-wheel angle
/// (`driver_steering_wheel` = i_s δ_in: `driver_steer` is the road-wheel angle).
#[rustfmt::skip]
pub const LOOP: [Column<LoopRow>; 25] = [
    col!("driver_steer", "rad", "δ_in, the driver's front road-wheel angle", |s| s.driver.front_steer, Field(Actuators, None, "driver_steer")),
    col!("driver_drive_torque", "N m", "the pedal's total drive torque", |s| s.driver.drive_torque, Field(Actuators, None, "driver_drive_torque")),
    col!("driver_brake_torque", "N m", "the pedal's total brake torque", |s| s.driver.brake_torque, Field(Actuators, None, "driver_brake_torque")),
    col!("yaw_rate_ref", "rad/s", "r_ref", |s| s.yaw_rate_ref, Field(VirtualControl, None, "yaw_rate_ref")),
    col!("yaw_ref", "rad", "ψ_ref", |s| s.yaw_ref, Field(State, Some("reference"), "yaw_ref")),
    col!("x_ref", "m", "X_ref", |s| s.x_ref, Field(State, Some("reference"), "x_ref")),
    col!("y_ref", "m", "Y_ref", |s| s.y_ref, Field(State, Some("reference"), "y_ref")),
    col!("lateral_deviation", "m", "the car's offset from the reference position, across the reference heading", |s| s.lateral_deviation, Field(State, Some("reference"), "lateral_deviation")),
    col!("v_traction_force", "N", "F_c demanded", |s| s.virtual_demand[0], Field(VirtualControl, Some("demanded"), "traction_force")),
    col!("v_yaw_moment", "N m", "M_z demanded", |s| s.virtual_demand[1], Field(VirtualControl, Some("demanded"), "yaw_moment")),
    col!("v_lateral_force", "N", "F_yc demanded", |s| s.virtual_demand[2], Field(VirtualControl, Some("demanded"), "lateral_force")),
    col!("v_pitch_moment", "N m", "M_y demanded", |s| s.virtual_demand[3], Field(VirtualControl, Some("demanded"), "pitch_moment")),
    col!("v_roll_moment", "N m", "M_x demanded", |s| s.virtual_demand[4], Field(VirtualControl, Some("demanded"), "roll_moment")),
    col!("produced_traction_force", "N", "F_c estimated as produced", |s| s.virtual_produced[0], Field(VirtualControl, Some("produced"), "traction_force")),
    col!("produced_yaw_moment", "N m", "M_z estimated as produced", |s| s.virtual_produced[1], Field(VirtualControl, Some("produced"), "yaw_moment")),
    col!("produced_lateral_force", "N", "F_yc estimated as produced", |s| s.virtual_produced[2], Field(VirtualControl, Some("produced"), "lateral_force")),
    col!("produced_pitch_moment", "N m", "M_y estimated as produced", |s| s.virtual_produced[3], Field(VirtualControl, Some("produced"), "pitch_moment")),
    col!("produced_roll_moment", "N m", "M_x estimated as produced", |s| s.virtual_produced[4], Field(VirtualControl, Some("produced"), "roll_moment")),
    wheels!("alloc_steer", "rad", "commanded steering: Δδ_1, Δδ_2 (front corrections), δ_3, δ_4", |s, w| s.actuators[w], Field(Actuators, None, "alloc_steer")),
    wheels!("alloc_torque", "N m", "commanded drive torque T_i", |s, w| s.actuators[4 + w], Field(Actuators, None, "alloc_torque")),
    wheels!("alloc_suspension", "N", "commanded active suspension force f_i", |s, w| s.actuators[8 + w], Field(Actuators, None, "alloc_suspension")),
    col!("theta_norm", "", "‖θ‖_F of the adaptive allocation (0 for controllers without θ)", |s| s.theta_norm, Field(Theta, None, "theta_norm")),
    Column {
        name: "event_index", unit: "", description: "events of the scenario applied so far",
        per_wheel: false, format: Format::Float, get: |s, _| s.events_applied as f64,
        set: Some(|s, _, v| s.events_applied = v as u64), mcap: Mcap::No,
    },
    Column {
        name: "controller_step", unit: "", description: "control periods so far",
        per_wheel: false, format: Format::Float, get: |s, _| s.controller_steps as f64,
        set: Some(|s, _, v| s.controller_steps = v as u64), mcap: Mcap::No,
    },
    col!("driver_steering_wheel", "rad", "δ_SW = i_s δ_in, the driver's steering-wheel angle", |s| s.steering_wheel, Mcap::No),
];

/// The number of columns an entry list stands for.
const fn width<S: 'static>(columns: &[Column<S>]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < columns.len() {
        n += columns[i].width();
        i += 1;
    }
    n
}

/// The number of closed-loop columns (the length of [`LoopRow::values`]).
pub const LOOP_LEN: usize = width(&LOOP);
/// The number of the truth's columns (the first of every row).
pub const TRUTH_LEN: usize = width(&TRUTH);

/// The column that ends the rows of a real-time run and of its replay: the command delay d of
/// the acting command, in plant steps (empty before the first command acted;
/// [`crate::realtime`]).
pub const COMMAND_DELAY_COLUMN: &str = "command_delay";

/// Every entry of the truth, in row order.
pub fn truth_columns() -> impl Iterator<Item = &'static Column<TruthState>> {
    TRUTH.iter()
}

fn expand<S: 'static>(columns: impl Iterator<Item = &'static Column<S>>) -> Vec<String> {
    columns
        .flat_map(|c| (0..c.width()).map(move |w| c.column_name(w)))
        .collect()
}

/// The names of the closed-loop columns, in order.
pub fn loop_column_names() -> Vec<String> {
    expand(LOOP.iter())
}

/// The trace's columns in order: the truth's ([`TRUTH`]), then the closed
/// loop's ([`LOOP`]); a real-time trace adds [`COMMAND_DELAY_COLUMN`].
pub fn column_names() -> Vec<String> {
    let mut names = expand(truth_columns());
    names.extend(loop_column_names());
    names
}

/// The truth and the closed loop a whole row of values (in [`column_names`]' order) was
/// written from (β, derived, is not read back: it follows from V_x and V_y).
pub fn decode(values: &[f64]) -> (TruthState, LoopRow) {
    let mut truth = TruthState::default();
    let mut row = LoopRow::default();
    let mut i = 0;
    for c in truth_columns() {
        for w in 0..c.width() {
            if let Some(set) = c.set {
                set(&mut truth, w, values[i]);
            }
            i += 1;
        }
    }
    for c in &LOOP {
        for w in 0..c.width() {
            if let Some(set) = c.set {
                set(&mut row, w, values[i]);
            }
            i += 1;
        }
    }
    (truth, row)
}

/// The first value of `t`'s trace columns that is not finite, with the column's name (the
/// state itself the plant checks as it steps; this covers what is derived from it too).
pub fn first_non_finite_truth(t: &TruthState) -> Option<(String, f64)> {
    // The common case without a call per column: every array and scalar finite.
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
    if t.state.iter().all(|x| x.is_finite())
        && scalars.iter().all(|x| x.is_finite())
        && groups.iter().all(|g| g.iter().all(|x| x.is_finite()))
    {
        return None;
    }
    // Rare: name it by the schema.
    truth_columns().find_map(|c| {
        (0..c.width()).find_map(|w| {
            let v = (c.get)(t, w);
            (!v.is_finite()).then(|| (c.column_name(w), v))
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::signals::STATE_NAMES;

    // The state's columns are the plant's state layout, by name and position.
    #[test]
    fn the_state_columns_are_the_plants_layout() {
        let names = column_names();
        assert_eq!(&names[2..2 + STATE_NAMES.len()], STATE_NAMES);
        assert_eq!(names.len(), TRUTH_LEN + LOOP_LEN);
        let mut unique = names.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "a column name twice");
    }

    // Every column reads back what was written into it, to the bit: a column's get and set
    // that point at different fields (or a wheel index off by one) fail here.
    #[test]
    fn every_column_round_trips_through_its_accessors() {
        let mut values: Vec<f64> = (0..TRUTH_LEN + LOOP_LEN).map(|i| 1.0 + i as f64).collect();
        // β is derived; the step and the counts are integers.
        let names = column_names();
        let beta = names.iter().position(|n| n == "side_slip").unwrap();
        let (truth, row) = decode(&values);
        values[beta] = truth.side_slip();
        let mut again = Vec::new();
        for c in truth_columns() {
            for w in 0..c.width() {
                again.push((c.get)(&truth, w));
            }
        }
        again.extend(row.values());
        assert_eq!(again, values);
        assert_eq!(LoopRow::from_values(&row.values()), row);
    }

    #[test]
    fn a_non_finite_value_is_named_by_its_column() {
        let mut t = TruthState::default();
        t.tires.fz[3] = f64::NAN;
        let (name, v) = first_non_finite_truth(&t).unwrap();
        assert_eq!(name, "fz_4");
        assert!(v.is_nan());
        let row = LoopRow {
            actuators: [
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                f64::INFINITY,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
            ..LoopRow::default()
        };
        assert_eq!(row.first_non_finite().unwrap().0, "alloc_torque_2");
        assert!(first_non_finite_truth(&TruthState::default()).is_none());
    }

    // The file formats' page documents every column: an entry added here without a line there
    // fails (a per-wheel group is named by its first column, `<name>_1`).
    #[test]
    fn every_column_is_documented() {
        let doc = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/file-formats.md"),
        )
        .unwrap();
        let names = truth_columns()
            .map(|c| (c.name, c.per_wheel))
            .chain(LOOP.iter().map(|c| (c.name, c.per_wheel)))
            .chain([(COMMAND_DELAY_COLUMN, false)]);
        for (name, per_wheel) in names {
            let shown = if per_wheel {
                format!("`{name}_1`")
            } else {
                format!("`{name}`")
            };
            assert!(
                doc.contains(&shown),
                "docs/file-formats.md does not name {shown}"
            );
        }
    }
}
