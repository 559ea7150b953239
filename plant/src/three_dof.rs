//! The 3-DOF nonlinear two-track handling model (section 2.2, SPEC section 3).
//!
//! States [X, Y, ψ, V_x, V_y, r]. Inputs: the four steering angles and, since the model has no
//! wheel dynamics, the longitudinal tire forces F_xi = T_i/R (drive torque over the wheel radius)
//! minus the brake force (T_bi/R) sat(v_wx/(R ω_ε)).
//!
//! - Body forces: the wheel-frame forces rotated by δ_i (2.11), summed (2.9-2.10).
//! - m(V̇_x − V_y r) = f_x − ½ρC_dA_f V_x|V_x| − m g sin Q, m(V̇_y + V_x r) = f_y (2.12-2.15).
//! - I_z ṙ = Σ (x_i F_yi,body − y_i F_xi,body) over the contact points; (2.17) for δ = 0.
//! - α_i from the contact point's velocity (**erratum** of 2.18-2.19, SPEC section 3).
//! - F_yi = C_α α_i N_i saturated at μ N_i (section 2.4.1).
//! - Load transfer **erratum** of (2.21): N_1,2 = m(g b − h a_x)/(2L) ∓ m h a_y b/(w L),
//!   N_3,4 = m(g a + h a_x)/(2L) ∓ m h a_y a/(w L), clipped at zero. The loads depend on the
//!   accelerations they produce; the model solves this algebraic loop by a fixed number of
//!   fixed-point iterations from a = 0 (the loop gain is the small left-right difference of the
//!   slip angles times h/w, so three iterations converge far below the integration error), which
//!   keeps the derivative a pure function of state and input.
//!
//! - Grip factors: the lateral factor scales the lateral force curve (slope and saturation); the
//!   longitudinal one scales the friction limit μ N that caps the commanded F_xi (the model has
//!   no longitudinal slip, so a force demand beyond friction is simply not transmitted).
//!
//! The thesis' 3-DOF model has no rolling resistance, and neither has this one.

use crate::model::{Actuation, VehicleModel, regularised_sign, wheel_velocity};
use crate::params::VehicleParams;
use crate::signals::{TireState, WHEELS};

/// Fixed-point iterations of the load-transfer loop.
const LOAD_ITERATIONS: usize = 3;

/// `v` clipped to [−cap, cap]: `v.clamp(-cap, cap)` for a cap ≥ 0, bit for bit, but a NaN cap
/// (an infinite friction times a zero grip) gives NaN instead of a panic, so the integrator
/// reports the state that turns non-finite.
#[inline]
fn saturate(v: f64, cap: f64) -> f64 {
    if cap.is_nan() {
        return f64::NAN;
    }
    // The comparisons of `f64::clamp`, in its order, without its assertion that min ≤ max.
    let mut x = v;
    if x < -cap {
        x = -cap;
    }
    if x > cap {
        x = cap;
    }
    x
}

/// Names of the 3-DOF states.
pub const STATE_NAMES: [&str; 6] = ["x", "y", "yaw", "vx", "vy", "yaw_rate"];

/// The 3-DOF model with its parameters.
#[derive(Debug, Clone)]
pub struct ThreeDof {
    p: VehicleParams,
    /// m g sin Q, worked out once \[N\].
    grade: f64,
    /// Per-wheel grip factors (longitudinal, lateral): the road's secret, 1 = nominal.
    pub grip: [[f64; 2]; WHEELS],
}

impl ThreeDof {
    /// A model of the given vehicle on a nominal road.
    pub fn new(p: &VehicleParams) -> Self {
        Self {
            p: p.clone(),
            grade: p.mass.sprung
                * p.environment.gravity
                * crate::math::sin(p.environment.road_slope),
            grip: [[1.0; 2]; WHEELS],
        }
    }

    /// The vehicle parameters the model was built with.
    pub fn params(&self) -> &VehicleParams {
        &self.p
    }

    /// Corner loads for body-frame accelerations (a_x, a_y) (SPEC section 3's load transfer) \[N\].
    pub fn loads(&self, ax: f64, ay: f64) -> [f64; WHEELS] {
        let p = &self.p;
        let (m, g, h) = (p.mass.sprung, p.environment.gravity, p.geometry.cg_height);
        let (a, b, l, w) = (
            p.geometry.a(),
            p.b(),
            p.geometry.wheelbase,
            p.geometry.track,
        );
        let front = m * (g * b - h * ax) / (2.0 * l);
        let rear = m * (g * a + h * ax) / (2.0 * l);
        let lat_f = m * h * ay * b / (w * l);
        let lat_r = m * h * ay * a / (w * l);
        [
            (front - lat_f).max(0.0),
            (front + lat_f).max(0.0),
            (rear - lat_r).max(0.0),
            (rear + lat_r).max(0.0),
        ]
    }
}

impl VehicleModel<6> for ThreeDof {
    const STATE_NAMES: [&'static str; 6] = STATE_NAMES;

    fn derivative(&self, x: &[f64; 6], u: &Actuation, dx: &mut [f64; 6], tires: &mut TireState) {
        let p = &self.p;
        let (yaw, vx, vy, r) = (x[2], x[3], x[4], x[5]);
        let m = p.mass.sprung;
        let radius = p.geometry.wheel_radius;
        let mu = p.tire.linear.friction;
        let drag = 0.5
            * p.environment.air_density
            * p.aero.drag_coefficient
            * p.aero.frontal_area
            * vx
            * vx.abs();
        let grade = self.grade;

        // Contact-point velocities, slip angles and longitudinal forces do not depend on loads.
        let mut lateral_ratio = [0.0; WHEELS];
        let mut fx_cmd = [0.0; WHEELS];
        for i in 0..WHEELS {
            let (v_wx, v_wy) = wheel_velocity(
                vx,
                vy,
                r,
                p.geometry.x(i),
                p.geometry.y(i),
                u.cos_steer[i],
                u.sin_steer[i],
            );
            // α = −atan(v_wy / max(|v_wx|, v_αmin)): `slip_angle`, whose floor is positive; the
            // four wheels' arc tangents are evaluated together below.
            lateral_ratio[i] = v_wy / v_wx.abs().max(p.low_speed.slip_angle_speed);
            let brake = u.brake_torque[i] / radius
                * regularised_sign(v_wx, radius * p.low_speed.wheel_speed);
            fx_cmd[i] = u.wheel_torque[i] / radius - brake;
        }
        let alpha = (-crate::math::atan4(crate::math::F4(lateral_ratio))).0;

        let (mut ax, mut ay) = (0.0, 0.0);
        let mut n = [0.0; WHEELS];
        let mut fx = [0.0; WHEELS];
        let mut fy = [0.0; WHEELS];
        let mut moment = 0.0;
        for _ in 0..LOAD_ITERATIONS {
            n = self.loads(ax, ay);
            let (mut sum_x, mut sum_y) = (0.0, 0.0);
            moment = 0.0;
            for i in 0..WHEELS {
                let cap = mu * n[i];
                let cap_x = cap * self.grip[i][0];
                fx[i] = saturate(fx_cmd[i], cap_x);
                fy[i] =
                    saturate(p.tire.linear.cornering(i) * alpha[i] * n[i], cap) * self.grip[i][1];
                let (c, s) = (u.cos_steer[i], u.sin_steer[i]);
                let bx = fx[i] * c - fy[i] * s;
                let by = fx[i] * s + fy[i] * c;
                sum_x += bx;
                sum_y += by;
                moment += p.geometry.x(i) * by - p.geometry.y(i) * bx;
            }
            ax = (sum_x - drag - grade) / m;
            ay = sum_y / m;
        }

        let (sin_yaw, cos_yaw) = crate::math::sin_cos(yaw);
        dx[0] = vx * cos_yaw - vy * sin_yaw;
        dx[1] = vx * sin_yaw + vy * cos_yaw;
        dx[2] = r;
        dx[3] = ax + vy * r;
        dx[4] = ay - vx * r;
        dx[5] = moment / p.inertia.yaw;

        tires.fx = fx;
        tires.fy = fy;
        tires.fz = n;
        tires.slip_ratio = [0.0; WHEELS];
        tires.slip_angle = alpha;
        tires.ax = ax;
        tires.ay = ay;
        tires.yaw_acceleration = dx[5];
    }
}

#[cfg(test)]
mod tests {
    use super::saturate;

    #[test]
    fn saturate_is_clamp_bit_for_bit_and_tolerates_a_nan_cap() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            2.5,
            -2.5,
            1e-300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for cap in [0.0, -0.0, 1.0, 2.5, 1e300, f64::INFINITY] {
            for v in values {
                assert_eq!(
                    saturate(v, cap).to_bits(),
                    v.clamp(-cap, cap).to_bits(),
                    "{v} within ±{cap}"
                );
            }
        }
        for v in values {
            assert!(saturate(v, f64::NAN).is_nan());
        }
    }
}
