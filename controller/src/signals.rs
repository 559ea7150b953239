//! What crosses the controller's boundary as plain fixed-size data: the driver's request in,
//! the telemetry out (the actuator command is the plant's [`plant::PlantInput`]).

#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// What the driver asks for at one step.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("vdyn::controller::DriverRequest@1")
)]
pub struct DriverRequest {
    /// δ_in: road-wheel angle of the front wheels the driver steers \[rad\].
    pub front_steer: f64,
    /// Total drive torque at the wheels the pedal asks for [N m]; F_in = this / R.
    pub drive_torque: f64,
    /// Total brake torque the pedal asks for, shared evenly by the four wheels [N m]. The
    /// friction brakes act directly; the allocator does not command them.
    pub brake_torque: f64,
}

/// What a controller reports about its last step, for recording (fixed-size).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("vdyn::controller::Telemetry@1")
)]
pub struct Telemetry {
    /// r_ref [rad/s].
    pub yaw_rate_ref: f64,
    /// The virtual control demanded, in [`VirtualControl::to_array`]'s order [F_c, M_z, F_yc,
    /// M_y, M_x] [N, N m, N, N m, N m].
    pub virtual_demand: [f64; 5],
    /// The virtual control estimated as produced by the actuators, same order.
    pub virtual_produced: [f64; 5],
    /// ‖θ‖_F (0 for controllers without θ).
    pub theta_norm: f64,
    /// The allocated actuators: steering corrections Δδ_1, Δδ_2 and rear angles δ_3, δ_4 \[rad\],
    /// wheel torques T_1..T_4 [N m], suspension forces f_1..f_4 \[N\].
    pub actuators: [f64; 12],
}

/// The virtual control, by name: what the chassis should produce (demanded) or is estimated to
/// have produced. Named fields, so that no positional vector is ever read in the wrong order;
/// the allocation structures take it in their own order ([`Self::chapter_three`],
/// [`Self::chapter_four`]) and telemetry and traces in the one order of [`Self::to_array`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VirtualControl {
    /// F_c: traction force \[N\].
    pub traction_force: f64,
    /// M_z: yaw moment correction [N m].
    pub yaw_moment: f64,
    /// F_yc: lateral force correction \[N\].
    pub lateral_force: f64,
    /// M_y: pitch moment correction [N m].
    pub pitch_moment: f64,
    /// M_x: roll moment correction [N m].
    pub roll_moment: f64,
}

impl VirtualControl {
    /// v of the 3-DOF allocation (chapter 3): [F_c, F_yc, M_z].
    pub fn chapter_three(&self) -> SVector<f64, 3> {
        SVector::<f64, 3>::new(self.traction_force, self.lateral_force, self.yaw_moment)
    }

    /// The virtual control of a chapter-3 vector [F_c, F_yc, M_z] (M_y = M_x = 0).
    pub fn from_chapter_three(v: &SVector<f64, 3>) -> Self {
        Self {
            traction_force: v[0],
            lateral_force: v[1],
            yaw_moment: v[2],
            ..Self::default()
        }
    }

    /// v of the 14-DOF allocation (4.8): [F_c, M_z, F_yc, M_y, M_x].
    pub fn chapter_four(&self) -> SVector<f64, 5> {
        SVector::<f64, 5>::from(self.to_array())
    }

    /// The one order of telemetry and traces, the 14-DOF v's: [F_c, M_z, F_yc, M_y, M_x].
    pub fn to_array(&self) -> [f64; 5] {
        [
            self.traction_force,
            self.yaw_moment,
            self.lateral_force,
            self.pitch_moment,
            self.roll_moment,
        ]
    }
}
