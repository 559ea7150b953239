//! The plant's inputs and outputs as plain fixed-size data (`#[repr(C)]`, `Copy`), ready to be
//! sent as zero-copy samples between processes.
//!
//! The outputs are split: [`SensorMeasurement`] is what a car's sensors give and all a
//! controller may see; [`TruthState`] is the full state with tire forces, for recording only.
//! Wheel arrays are in the thesis' order: 1 front left, 2 front right, 3 rear left, 4 rear right.
//!
//! With the `iceoryx2` feature (the process runtime turns it on) each type derives iceoryx2's
//! `ZeroCopySend` (from its small traits crate) with an explicit, versioned type name: two
//! programs that see the type under different paths still agree on it. Without it the models
//! build with none of iceoryx2.

#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Number of wheels: the length of every per-wheel array (1 FL, 2 FR, 3 RL, 4 RR).
pub const WHEELS: usize = 4;

/// What the plant is commanded at one step: driver and actuator inputs and the road.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("vdyn::plant::PlantInput@1")
)]
pub struct PlantInput {
    /// δ_i: road-wheel steering angles, positive to the left \[rad\].
    pub steer: [f64; WHEELS],
    /// T_i: per-wheel drive torque (in-wheel motors), positive forward [N m].
    pub wheel_torque: [f64; WHEELS],
    /// T_m: central motor torque, split over the wheels by the powertrain (2.33-2.35); with
    /// in-wheel motors it is shared evenly by the four motors [N m].
    pub central_torque: f64,
    /// T_bi: brake torque per wheel, opposing the wheel's rotation, ≥ 0 [N m].
    pub brake_torque: [f64; WHEELS],
    /// f_i: active suspension forces, pushing the body up and the wheel down \[N\].
    pub suspension_force: [f64; WHEELS],
    /// z_ri: road height under each wheel, from the static level, positive up \[m\].
    pub road_height: [f64; WHEELS],
}

/// What the car's sensors measure (SPEC section 5). The controller sees this and nothing else.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("vdyn::plant::SensorMeasurement@1")
)]
pub struct SensorMeasurement {
    /// Step index the measurement belongs to.
    pub step: u64,
    /// Simulated time \[s\].
    pub time: f64,
    /// V_x: longitudinal speed in the body frame [m/s].
    pub vx: f64,
    /// V_y: lateral speed in the body frame [m/s].
    pub vy: f64,
    /// a_x = V̇_x − V_y r: longitudinal acceleration of the centre of gravity [m/s²].
    pub ax: f64,
    /// a_y = V̇_y + V_x r: lateral acceleration of the centre of gravity [m/s²].
    pub ay: f64,
    /// r: yaw rate [rad/s].
    pub yaw_rate: f64,
    /// ṙ: yaw acceleration (a differentiated gyro signal) [rad/s²].
    pub yaw_acceleration: f64,
    /// φ̈: roll acceleration (a differentiated gyro signal) [rad/s²].
    pub roll_acceleration: f64,
    /// θ̈: pitch acceleration (a differentiated gyro signal) [rad/s²].
    pub pitch_acceleration: f64,
    /// β = atan2(V_y, V_x): side slip \[rad\].
    pub side_slip: f64,
    /// φ: roll angle, positive lifting the left side \[rad\].
    pub roll: f64,
    /// φ̇ [rad/s].
    pub roll_rate: f64,
    /// θ: pitch angle, positive nose down \[rad\].
    pub pitch: f64,
    /// θ̇ [rad/s].
    pub pitch_rate: f64,
    /// ω_i: wheel spin speeds [rad/s].
    pub wheel_speed: [f64; WHEELS],
    /// N_i: tire loads (load-sensing hubs or an estimator) \[N\].
    pub tire_load: [f64; WHEELS],
}

/// Number of states of the common state layout (the 14-DOF model's 24 first-order states).
pub const STATE_LEN: usize = 24;

/// Names of the common state layout, as they appear in errors and trace headers.
pub const STATE_NAMES: [&str; STATE_LEN] = [
    "x",
    "y",
    "yaw",
    "vx",
    "vy",
    "yaw_rate",
    "heave",
    "heave_rate",
    "pitch",
    "pitch_rate",
    "roll",
    "roll_rate",
    "omega_1",
    "omega_2",
    "omega_3",
    "omega_4",
    "zu_1",
    "zu_2",
    "zu_3",
    "zu_4",
    "zu_rate_1",
    "zu_rate_2",
    "zu_rate_3",
    "zu_rate_4",
];

/// Indices into the common state layout.
#[allow(missing_docs)]
pub mod idx {
    pub const X: usize = 0;
    pub const Y: usize = 1;
    pub const YAW: usize = 2;
    pub const VX: usize = 3;
    pub const VY: usize = 4;
    pub const R: usize = 5;
    pub const Z: usize = 6;
    pub const ZD: usize = 7;
    pub const THETA: usize = 8;
    pub const THETAD: usize = 9;
    pub const PHI: usize = 10;
    pub const PHID: usize = 11;
    pub const OMEGA: usize = 12;
    pub const ZU: usize = 16;
    pub const ZUD: usize = 20;
}

/// Forces, slips and accelerations that go with a state: what the model computed on its way to
/// the derivative.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("vdyn::plant::TireState@1")
)]
pub struct TireState {
    /// F_xi: longitudinal tire force in the wheel frame \[N\].
    pub fx: [f64; WHEELS],
    /// F_yi: lateral tire force in the wheel frame \[N\].
    pub fy: [f64; WHEELS],
    /// N_i = F_zi: tire load \[N\].
    pub fz: [f64; WHEELS],
    /// κ_i: longitudinal slip ratio [-] (0 in the 3-DOF model, which has no wheel spin).
    pub slip_ratio: [f64; WHEELS],
    /// α_i: slip angle \[rad\].
    pub slip_angle: [f64; WHEELS],
    /// a_x = V̇_x − V_y r [m/s²].
    pub ax: f64,
    /// a_y = V̇_y + V_x r [m/s²].
    pub ay: f64,
    /// ṙ [rad/s²].
    pub yaw_acceleration: f64,
    /// φ̈ [rad/s²] (0 in the 3-DOF models).
    pub roll_acceleration: f64,
    /// θ̈ [rad/s²] (0 in the 3-DOF models).
    pub pitch_acceleration: f64,
}

/// The full truth of one step, for recording: the state, the tire forces, and the actuator
/// values that actually acted (after the plant's secret effectiveness factors).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("vdyn::plant::TruthState@1")
)]
pub struct TruthState {
    /// Step index k: the steps taken so far, as in [`SensorMeasurement::step`].
    pub step: u64,
    /// Simulated time \[s\].
    pub time: f64,
    /// The state in the common layout ([`STATE_NAMES`]); states a model does not have are 0.
    pub state: [f64; STATE_LEN],
    /// Tire forces, loads, slips and accelerations.
    pub tires: TireState,
    /// Steering angles that acted \[rad\].
    pub steer: [f64; WHEELS],
    /// Drive torque that acted on each wheel [N m].
    pub wheel_torque: [f64; WHEELS],
    /// Brake torque that acted on each wheel (after clipping) [N m].
    pub brake_torque: [f64; WHEELS],
    /// Active suspension force that acted \[N\].
    pub suspension_force: [f64; WHEELS],
}

impl TruthState {
    /// β = atan2(V_y, V_x) \[rad\].
    pub fn side_slip(&self) -> f64 {
        self.state[idx::VY].atan2(self.state[idx::VX])
    }
}
