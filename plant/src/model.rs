//! What every vehicle model offers the integrator: a state derivative for an actuation.

use crate::signals::{TireState, WHEELS};

/// Actuator values as they act on the vehicle: after the plant's effectiveness factors, the
/// powertrain's torque split and the brake's limit. Held constant over a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Actuation {
    /// δ_i \[rad\].
    pub steer: [f64; WHEELS],
    /// cos δ_i, computed once per step.
    pub cos_steer: [f64; WHEELS],
    /// sin δ_i, computed once per step.
    pub sin_steer: [f64; WHEELS],
    /// Drive torque on each wheel [N m].
    pub wheel_torque: [f64; WHEELS],
    /// Brake torque on each wheel, ≥ 0 [N m].
    pub brake_torque: [f64; WHEELS],
    /// Active suspension force \[N\].
    pub suspension_force: [f64; WHEELS],
    /// Road height under each wheel \[m\].
    pub road_height: [f64; WHEELS],
}

impl Actuation {
    /// Sets the steering angles and their sine and cosine.
    pub fn set_steer(&mut self, steer: [f64; WHEELS]) {
        self.steer = steer;
        let (s, c) = crate::math::sin_cos4(crate::math::F4(steer));
        self.sin_steer = s.0;
        self.cos_steer = c.0;
    }
}

/// A vehicle model with `N` first-order states.
pub trait VehicleModel<const N: usize> {
    /// Names of the states, for errors and traces.
    const STATE_NAMES: [&'static str; N];

    /// Writes ẋ = f(x, u) into `dx` and the tire forces and accelerations into `tires`.
    fn derivative(&self, x: &[f64; N], u: &Actuation, dx: &mut [f64; N], tires: &mut TireState);
}

/// The regularised sign sat(v/ε) of SPEC section 4: brake torque and rolling resistance oppose
/// the motion and fade linearly to zero at rest, so a parked car does not move and RK4 does not
/// chatter around zero.
#[inline]
pub fn regularised_sign(v: f64, eps: f64) -> f64 {
    (v / eps).clamp(-1.0, 1.0)
}

/// Velocity of contact point (x_i, y_i) of a body moving at (V_x, V_y) with yaw rate r, in the
/// frame of a wheel steered by δ (given as cos δ, sin δ): (v_wx along the wheel, v_wy across).
#[inline]
pub fn wheel_velocity(vx: f64, vy: f64, r: f64, xi: f64, yi: f64, c: f64, s: f64) -> (f64, f64) {
    let bx = vx - yi * r;
    let by = vy + xi * r;
    (c * bx + s * by, -s * bx + c * by)
}

/// Slip angle α = −atan2(v_wy, max(|v_wx|, v_αmin)) (SPEC sections 3-4, with the low-speed floor;
/// equal to δ − atan2(V_y + x r, V_x − y r) when rolling forward).
///
/// The floored speed is positive, so atan2 is the arc tangent of the ratio: one division and
/// an `atan` instead of `atan2`'s quadrant logic (a zero floor falls back to atan2).
#[inline]
pub fn slip_angle(v_wx: f64, v_wy: f64, v_alpha_min: f64) -> f64 {
    let along = v_wx.abs().max(v_alpha_min);
    if along > 0.0 {
        -crate::math::atan(v_wy / along)
    } else {
        -libm::atan2(v_wy, along)
    }
}

/// Longitudinal slip κ = (ωR − v_wx)/max(|ωR|, |v_wx|, v_min) (2.29, generalised, SPEC section 4).
#[inline]
pub fn slip_ratio(omega_r: f64, v_wx: f64, v_min: f64) -> f64 {
    (omega_r - v_wx) / omega_r.abs().max(v_wx.abs()).max(v_min)
}
