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

use crate::model::{
    Actuation, VehicleModel, regularised_sign, slip_angle, slip_ratio, wheel_velocity,
};
use crate::params::VehicleParams;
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

/// The 14-DOF model with its parameters.
#[derive(Debug, Clone)]
pub struct FourteenDof {
    p: VehicleParams,
    tire_model: TireModel,
    static_loads: [f64; WHEELS],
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
            static_loads: p.static_loads(),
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
        (self.static_loads[i] + self.p.suspension.tire_stiffness(i) * (zr - zu)).max(0.0)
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
        let p = &self.p;
        let geo = &p.geometry;
        let (yaw, vx, vy, r) = (x[idx::YAW], x[idx::VX], x[idx::VY], x[idx::R]);
        let (zd, theta, thetad, phi, phid) = (
            x[idx::ZD],
            x[idx::THETA],
            x[idx::THETAD],
            x[idx::PHI],
            x[idx::PHID],
        );
        let m = p.mass.sprung;
        let total = p.total_mass();
        let radius = geo.wheel_radius;
        let mf = MagicFormula::new(&p.tire);
        let low = &p.low_speed;

        let (sin_theta, cos_theta) = theta.sin_cos();
        let (sin_phi, cos_phi) = phi.sin_cos();

        let (mut sum_x, mut sum_y, mut moment) = (0.0, 0.0, 0.0);
        let mut wheel_accel = [0.0; WHEELS];
        let mut suspension = [0.0; WHEELS];
        for i in 0..WHEELS {
            let (xi, yi) = (geo.x(i), geo.y(i));
            let zu = x[idx::ZU + i];
            let zud = x[idx::ZUD + i];
            let omega = x[idx::OMEGA + i];

            let n = self.tire_load(i, zu, u.road_height[i]);
            let (c, s) = (u.cos_steer[i], u.sin_steer[i]);
            let (v_wx, v_wy) = wheel_velocity(vx, vy, r, xi, yi, c, s);
            let kappa = slip_ratio(omega * radius, v_wx, low.slip_speed);
            let alpha = slip_angle(v_wx, v_wy, low.slip_angle_speed);
            let (force, rolling) = match self.tire_model {
                TireModel::MagicFormula => (
                    mf.force(kappa, alpha, n),
                    n * p.rolling_resistance.coefficient(v_wx.abs()),
                ),
                TireModel::Linear => (
                    tire::linear_force(
                        p.tire.linear.longitudinal,
                        p.tire.linear.cornering(i),
                        kappa,
                        alpha,
                        n,
                    ),
                    n * p.rolling_resistance.linear,
                ),
            };
            let fx = force.longitudinal * self.grip[i][0];
            let fy = force.lateral * self.grip[i][1];

            let bx = fx * c - fy * s;
            let by = fx * s + fy * c;
            sum_x += bx;
            sum_y += by;
            moment += xi * by - yi * bx;

            let sign = regularised_sign(omega, low.wheel_speed);
            wheel_accel[i] = (u.wheel_torque[i]
                - u.brake_torque[i] * sign
                - radius * fx
                - radius * rolling * sign)
                / p.inertia.wheel;

            // Corner height and its rate above static equilibrium, and the suspension force.
            let zc = x[idx::Z] - xi * sin_theta + yi * sin_phi;
            let zcd = zd - xi * cos_theta * thetad + yi * cos_phi * phid;
            suspension[i] = p.suspension.spring(i) * (zu - zc)
                + p.suspension.damper(i) * (zud - zcd)
                + u.suspension_force[i];
            dx[idx::ZU + i] = zud;
            dx[idx::ZUD + i] = (-suspension[i] + (n - self.static_loads[i])) / p.mass.unsprung;
            dx[idx::OMEGA + i] = wheel_accel[i];

            tires.fx[i] = fx;
            tires.fy[i] = fy;
            tires.fz[i] = n;
            tires.slip_ratio[i] = kappa;
            tires.slip_angle[i] = alpha;
        }

        let drag = 0.5
            * p.environment.air_density
            * p.aero.drag_coefficient
            * p.aero.frontal_area
            * vx
            * vx.abs();
        let grade = total * p.environment.gravity * p.environment.road_slope.sin();
        let ax = (sum_x - drag - grade) / total;
        let ay = sum_y / total;

        let (sin_yaw, cos_yaw) = yaw.sin_cos();
        dx[idx::X] = vx * cos_yaw - vy * sin_yaw;
        dx[idx::Y] = vx * sin_yaw + vy * cos_yaw;
        dx[idx::YAW] = r;
        dx[idx::VX] = ax + vy * r;
        dx[idx::VY] = ay - vx * r;
        dx[idx::R] = moment / p.inertia.yaw;

        let h = geo.cg_height;
        let mut heave = 0.0;
        let mut pitch = 0.0;
        let mut roll = 0.0;
        for (i, f) in suspension.iter().enumerate() {
            heave += f;
            pitch -= geo.x(i) * f;
            roll += geo.y(i) * f;
        }
        dx[idx::Z] = zd;
        dx[idx::ZD] = heave / m;
        dx[idx::THETA] = thetad;
        dx[idx::THETAD] = (pitch - m * ax * h) / p.inertia.pitch;
        dx[idx::PHI] = phid;
        dx[idx::PHID] = (roll + m * ay * h) / p.inertia.roll;

        tires.ax = ax;
        tires.ay = ay;
        tires.yaw_acceleration = dx[idx::R];
        tires.roll_acceleration = dx[idx::PHID];
        tires.pitch_acceleration = dx[idx::THETAD];
    }
}
