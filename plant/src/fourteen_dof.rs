//! The 14-DOF nonlinear model (section 2.3, SPEC section 4).
//!
//! Degrees of freedom: X, Y, ψ, V_x, V_y (planar), heave z, pitch θ, roll φ, four wheel spins ω_i
//! and four unsprung heights z_ui: the 24 first-order states of
//! [`crate::signals::STATE_NAMES`]. The wheel angles of (A.8) are not kept (nothing needs them).
//!
//! - Planar: the whole car, M = m + 4 m_u, moves: M a_x = Σ F_x,body − ½ρC_dA_f V_x|V_x| −
//!   M g sin Q, M a_y = Σ F_y,body, with a_x = V̇_x − V_y r, a_y = V̇_y + V_x r; I_z ṙ =
//!   Σ (x_i F_yi,body − y_i F_xi,body).
//! - Tires: magic formula with combined slip and per-wheel grip factors ([`crate::tire`]), or
//!   the linear tire with linear rolling resistance (the model whose Jacobian is the linearized
//!   14-DOF model, [`TireModel::Linear`]).
//! - Slips: κ = (ωR − v_wx)/max(|ωR|, |v_wx|, v_min), α = −atan2(v_wy, max(|v_wx|, v_αmin)),
//!   from the contact point's velocity in the wheel frame (SPEC section 4).
//! - Wheels (2.36): I_w ω̇ = T − T_b s(ω) − R F_x − R F_r s(ω), s the regularised sign, F_r from
//!   (2.37) with v = |v_wx| (**erratum**: as printed (2.37) pushes a parked car backwards).
//! - Vertical (**erratum** of 2.38-2.44, whose heave spring and damper terms are not restoring):
//!   built from one corner force, F_si = k_s(z_ui − z_ci) + c_s(ż_ui − ż_ci) + f_i with
//!   z_ci = z − x_i sin θ + y_i sin φ; m z̈ = Σ F_si, I_y θ̈ = −Σ x_i F_si − m a_x h,
//!   I_x φ̈ = Σ y_i F_si + m a_y h; N_i = max(0, N_i,static + k_u(z_ri − z_ui)),
//!   m_u z̈_ui = −F_si + (N_i − N_i,static). Heights are measured from static equilibrium; the
//!   loads come from the states, so there is no algebraic loop.
//!
//! The lateral load transfer is split between the axles by the roll stiffness (equal springs
//! here), not by b/L and a/L as in the 3-DOF model.

use crate::math::{self, F4};
use crate::model::{Actuation, VehicleModel, regularised_sign, slip_ratio, wheel_velocity};
use crate::params::{RollingResistance, VehicleParams};
use crate::signals::{STATE_LEN, STATE_NAMES, TireState, WHEELS, idx};
use crate::tire::{self, MagicFormula};
use serde::{Deserialize, Serialize};

/// Which tire law the 14-DOF model uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TireModel {
    /// Magic formula with combined slip, and the rolling resistance of (2.37). The default.
    #[default]
    MagicFormula,
    /// Linear tires F_x = C_λ κ N, F_y = C_α α N (2.46, 2.20) without saturation, and linear
    /// rolling resistance C_r N (2.49).
    Linear,
}

/// What the derivative needs of one corner, looked up once: x_i, y_i, k_s, c_s, k_u, N_i,static
/// and C_α.
#[derive(Debug, Clone, Copy)]
struct Corner {
    x: f64,
    y: f64,
    spring: f64,
    damper: f64,
    tire_stiffness: f64,
    static_load: f64,
    cornering: f64,
}

/// The parameters' combinations the derivative uses, worked out when the model is built
/// instead of at every evaluation (the road slope's sine, the drag factor, the masses' and
/// inertias' reciprocals).
#[derive(Debug, Clone, Copy)]
struct Constants {
    corners: [Corner; WHEELS],
    mf: MagicFormula,
    rolling: [f64; 4],
    linear_longitudinal: f64,
    /// R \[m\].
    radius: f64,
    /// ½ ρ C_d A_f [kg/m].
    drag: f64,
    /// (m + 4 m_u) g sin Q \[N\].
    grade: f64,
    /// m h [kg m].
    sprung_height: f64,
    inv_total: f64,
    inv_sprung: f64,
    inv_unsprung: f64,
    inv_wheel: f64,
    inv_yaw: f64,
    inv_pitch: f64,
    inv_roll: f64,
    slip_speed: f64,
    slip_angle_speed: f64,
    wheel_speed: f64,
}

impl Constants {
    fn new(p: &VehicleParams) -> Self {
        let geo = &p.geometry;
        let loads = p.static_loads();
        let RollingResistance { f0, f1, f2, linear } = p.rolling_resistance;
        let total = p.total_mass();
        Self {
            corners: std::array::from_fn(|i| Corner {
                x: geo.x(i),
                y: geo.y(i),
                spring: p.suspension.spring(i),
                damper: p.suspension.damper(i),
                tire_stiffness: p.suspension.tire_stiffness(i),
                static_load: loads[i],
                cornering: p.tire.linear.cornering(i),
            }),
            mf: MagicFormula::new(&p.tire),
            rolling: [f0, f1, f2, linear],
            linear_longitudinal: p.tire.linear.longitudinal,
            radius: geo.wheel_radius,
            drag: 0.5 * p.environment.air_density * p.aero.drag_coefficient * p.aero.frontal_area,
            grade: total * p.environment.gravity * math::sin(p.environment.road_slope),
            sprung_height: p.mass.sprung * geo.cg_height,
            inv_total: 1.0 / total,
            inv_sprung: 1.0 / p.mass.sprung,
            inv_unsprung: 1.0 / p.mass.unsprung,
            inv_wheel: 1.0 / p.inertia.wheel,
            inv_yaw: 1.0 / p.inertia.yaw,
            inv_pitch: 1.0 / p.inertia.pitch,
            inv_roll: 1.0 / p.inertia.roll,
            slip_speed: p.low_speed.slip_speed,
            slip_angle_speed: p.low_speed.slip_angle_speed,
            wheel_speed: p.low_speed.wheel_speed,
        }
    }

    /// The rolling resistance coefficient of (2.37) at wheel speed `v` [m/s].
    #[inline]
    fn rolling_coefficient(&self, v: f64) -> f64 {
        let [f0, f1, f2, _] = self.rolling;
        let s = v * (1.0 / 30.0);
        let s2 = s * s;
        f0 + f1 * s + f2 * s2 * s2
    }
}

/// The 14-DOF model with its parameters.
#[derive(Debug, Clone)]
pub struct FourteenDof {
    p: VehicleParams,
    tire_model: TireModel,
    k: Constants,
    /// Per-wheel grip factors (longitudinal, lateral) that scale the tire force curves: the
    /// road's secret, 1 = nominal.
    pub grip: [[f64; 2]; WHEELS],
}

impl FourteenDof {
    /// A model of the given vehicle on a nominal road.
    pub fn new(p: &VehicleParams, tire_model: TireModel) -> Self {
        Self {
            p: p.clone(),
            tire_model,
            k: Constants::new(p),
            grip: [[1.0; 2]; WHEELS],
        }
    }

    /// The vehicle parameters the model was built with.
    pub fn params(&self) -> &VehicleParams {
        &self.p
    }

    /// The tire law in use.
    pub fn tire_model(&self) -> TireModel {
        self.tire_model
    }

    /// The state of a car rolling straight at `speed` with free-rolling wheels, at rest
    /// vertically.
    pub fn rolling_state(&self, speed: f64) -> [f64; STATE_LEN] {
        let mut x = [0.0; STATE_LEN];
        x[idx::VX] = speed;
        for i in 0..WHEELS {
            x[idx::OMEGA + i] = speed / self.p.geometry.wheel_radius;
        }
        x
    }

    /// Tire load N_i of corner i for unsprung height `zu` and road height `zr` \[N\].
    #[inline]
    pub fn tire_load(&self, i: usize, zu: f64, zr: f64) -> f64 {
        let c = &self.k.corners[i];
        (c.static_load + c.tire_stiffness * (zr - zu)).max(0.0)
    }
}

impl VehicleModel<STATE_LEN> for FourteenDof {
    const STATE_NAMES: [&'static str; STATE_LEN] = STATE_NAMES;

    fn derivative(
        &self,
        x: &[f64; STATE_LEN],
        u: &Actuation,
        dx: &mut [f64; STATE_LEN],
        tires: &mut TireState,
    ) {
        let k = &self.k;
        let (yaw, vx, vy, r) = (x[idx::YAW], x[idx::VX], x[idx::VY], x[idx::R]);
        let (zd, theta, thetad, phi, phid) = (
            x[idx::ZD],
            x[idx::THETA],
            x[idx::THETAD],
            x[idx::PHI],
            x[idx::PHID],
        );
        let radius = k.radius;

        // Body angles: pitch, roll and yaw in one four-lane evaluation.
        let (F4([sin_theta, sin_phi, sin_yaw, _]), F4([cos_theta, cos_phi, cos_yaw, _])) =
            math::sin_cos4(F4([theta, phi, yaw, 0.0]));

        // Loads, contact-point velocities and slips of the four wheels; then their tire forces
        // together (the transcendental functions run four lanes at a time).
        let mut n = [0.0; WHEELS];
        let mut v_wx = [0.0; WHEELS];
        let mut kappa = [0.0; WHEELS];
        let mut lateral_ratio = [0.0; WHEELS];
        for i in 0..WHEELS {
            let corner = &k.corners[i];
            n[i] = (corner.static_load
                + corner.tire_stiffness * (u.road_height[i] - x[idx::ZU + i]))
                .max(0.0);
            let (vx_i, vy_i) = wheel_velocity(
                vx,
                vy,
                r,
                corner.x,
                corner.y,
                u.cos_steer[i],
                u.sin_steer[i],
            );
            v_wx[i] = vx_i;
            kappa[i] = slip_ratio(x[idx::OMEGA + i] * radius, vx_i, k.slip_speed);
            // α = −atan(v_wy / max(|v_wx|, v_αmin)): `slip_angle`, whose floor is positive.
            lateral_ratio[i] = vy_i / vx_i.abs().max(k.slip_angle_speed);
        }
        let alpha = -math::atan4(F4(lateral_ratio));
        let (F4(force_x), F4(force_y)) = match self.tire_model {
            TireModel::MagicFormula => k.mf.force4(F4(kappa), alpha, F4(n)),
            TireModel::Linear => {
                let mut f = ([0.0; WHEELS], [0.0; WHEELS]);
                for i in 0..WHEELS {
                    let t = tire::linear_force(
                        k.linear_longitudinal,
                        k.corners[i].cornering,
                        kappa[i],
                        alpha.0[i],
                        n[i],
                    );
                    (f.0[i], f.1[i]) = (t.longitudinal, t.lateral);
                }
                (F4(f.0), F4(f.1))
            }
        };

        let (mut sum_x, mut sum_y, mut moment) = (0.0, 0.0, 0.0);
        let (mut heave, mut pitch, mut roll) = (0.0, 0.0, 0.0);
        for i in 0..WHEELS {
            let corner = &k.corners[i];
            let (xi, yi) = (corner.x, corner.y);
            let zu = x[idx::ZU + i];
            let zud = x[idx::ZUD + i];
            let omega = x[idx::OMEGA + i];
            let rolling = match self.tire_model {
                TireModel::MagicFormula => n[i] * k.rolling_coefficient(v_wx[i].abs()),
                TireModel::Linear => n[i] * k.rolling[3],
            };
            let fx = force_x[i] * self.grip[i][0];
            let fy = force_y[i] * self.grip[i][1];

            let (c, s) = (u.cos_steer[i], u.sin_steer[i]);
            let bx = fx * c - fy * s;
            let by = fx * s + fy * c;
            sum_x += bx;
            sum_y += by;
            moment += xi * by - yi * bx;

            let sign = regularised_sign(omega, k.wheel_speed);
            dx[idx::OMEGA + i] = (u.wheel_torque[i]
                - u.brake_torque[i] * sign
                - radius * fx
                - radius * rolling * sign)
                * k.inv_wheel;

            // Corner height and its rate above static equilibrium, and the suspension force.
            let zc = x[idx::Z] - xi * sin_theta + yi * sin_phi;
            let zcd = zd - xi * cos_theta * thetad + yi * cos_phi * phid;
            let suspension =
                corner.spring * (zu - zc) + corner.damper * (zud - zcd) + u.suspension_force[i];
            heave += suspension;
            pitch -= xi * suspension;
            roll += yi * suspension;
            dx[idx::ZU + i] = zud;
            dx[idx::ZUD + i] = (-suspension + (n[i] - corner.static_load)) * k.inv_unsprung;

            tires.fx[i] = fx;
            tires.fy[i] = fy;
            tires.fz[i] = n[i];
            tires.slip_ratio[i] = kappa[i];
            tires.slip_angle[i] = alpha.0[i];
        }

        let drag = k.drag * vx * vx.abs();
        let ax = (sum_x - drag - k.grade) * k.inv_total;
        let ay = sum_y * k.inv_total;

        dx[idx::X] = vx * cos_yaw - vy * sin_yaw;
        dx[idx::Y] = vx * sin_yaw + vy * cos_yaw;
        dx[idx::YAW] = r;
        dx[idx::VX] = ax + vy * r;
        dx[idx::VY] = ay - vx * r;
        dx[idx::R] = moment * k.inv_yaw;

        dx[idx::Z] = zd;
        dx[idx::ZD] = heave * k.inv_sprung;
        dx[idx::THETA] = thetad;
        dx[idx::THETAD] = (pitch - k.sprung_height * ax) * k.inv_pitch;
        dx[idx::PHI] = phid;
        dx[idx::PHID] = (roll + k.sprung_height * ay) * k.inv_roll;

        tires.ax = ax;
        tires.ay = ay;
        tires.yaw_acceleration = dx[idx::R];
        tires.roll_acceleration = dx[idx::PHID];
        tires.pitch_acceleration = dx[idx::THETAD];
    }
}
