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
        let angles = BodyAngles::new(x);
        let f = self.tire_forces(x, u);
        self.wheel_spins(x, u, &f, dx);
        let (heave, pitch, roll) = self.suspension(x, u, &angles, &f.load, dx);
        let (ax, ay) = self.planar(x, self.body_forces(u, &f), &angles, dx);
        self.body_vertical(x, (heave, pitch, roll), (ax, ay), dx);
        f.record(tires);
        tires.ax = ax;
        tires.ay = ay;
        tires.yaw_acceleration = dx[idx::R];
        tires.roll_acceleration = dx[idx::PHID];
        tires.pitch_acceleration = dx[idx::THETAD];
    }
}

/// The sines and cosines of the body's pitch θ, roll φ and yaw ψ.
#[derive(Debug, Clone, Copy)]
struct BodyAngles {
    sin_theta: f64,
    sin_phi: f64,
    sin_yaw: f64,
    cos_theta: f64,
    cos_phi: f64,
    cos_yaw: f64,
}

impl BodyAngles {
    /// The angles of state `x`: pitch, roll and yaw in one four-lane evaluation.
    #[inline]
    fn new(x: &[f64; STATE_LEN]) -> Self {
        let (F4([sin_theta, sin_phi, sin_yaw, _]), F4([cos_theta, cos_phi, cos_yaw, _])) =
            math::sin_cos4(F4([x[idx::THETA], x[idx::PHI], x[idx::YAW], 0.0]));
        Self {
            sin_theta,
            sin_phi,
            sin_yaw,
            cos_theta,
            cos_phi,
            cos_yaw,
        }
    }
}

/// The four tires at one state: their loads, slips and forces.
#[derive(Debug, Clone, Copy)]
struct TireForces {
    /// N_i \[N\].
    load: [f64; WHEELS],
    /// v_wx,i: the contact point's velocity along the wheel [m/s].
    v_wx: [f64; WHEELS],
    /// κ_i.
    kappa: [f64; WHEELS],
    /// α_i \[rad\].
    alpha: [f64; WHEELS],
    /// F_xi in the wheel's frame, times the road's longitudinal grip factor \[N\].
    fx: [f64; WHEELS],
    /// F_yi in the wheel's frame, times the road's lateral grip factor \[N\].
    fy: [f64; WHEELS],
}

impl TireForces {
    /// Writes the tires' forces, loads and slips into `tires`.
    #[inline]
    fn record(&self, tires: &mut TireState) {
        for i in 0..WHEELS {
            tires.fx[i] = self.fx[i];
            tires.fy[i] = self.fy[i];
            tires.fz[i] = self.load[i];
            tires.slip_ratio[i] = self.kappa[i];
            tires.slip_angle[i] = self.alpha[i];
        }
    }
}

impl FourteenDof {
    /// The four tires' loads N_i = max(0, N_i,static + k_u(z_ri − z_ui)), their contact points'
    /// velocities in the wheel frames, their slips κ and α (SPEC section 4) and their forces by
    /// the model's tire law, times the road's grip factors.
    #[inline]
    fn tire_forces(&self, x: &[f64; STATE_LEN], u: &Actuation) -> TireForces {
        let k = &self.k;
        let (vx, vy, r) = (x[idx::VX], x[idx::VY], x[idx::R]);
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
            kappa[i] = slip_ratio(x[idx::OMEGA + i] * k.radius, vx_i, k.slip_speed);
            // α = −atan(v_wy / max(|v_wx|, v_αmin)): `slip_angle`, whose floor is positive.
            lateral_ratio[i] = vy_i / vx_i.abs().max(k.slip_angle_speed);
        }
        let alpha = -math::atan4(F4(lateral_ratio));
        let (F4(force_x), F4(force_y)) = self.tire_law(kappa, alpha, n);
        TireForces {
            load: n,
            v_wx,
            kappa,
            alpha: alpha.0,
            fx: std::array::from_fn(|i| force_x[i] * self.grip[i][0]),
            fy: std::array::from_fn(|i| force_y[i] * self.grip[i][1]),
        }
    }

    /// The four tires' forces (F_x, F_y) in their wheel frames at slips κ, α and loads N, by the
    /// magic formula with combined slip or by the linear tire (2.46, 2.20).
    #[inline]
    fn tire_law(&self, kappa: [f64; WHEELS], alpha: F4, n: [f64; WHEELS]) -> (F4, F4) {
        let k = &self.k;
        match self.tire_model {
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
        }
    }

    /// The wheels (2.36): I_w ω̇ = T − T_b s(ω) − R F_x − R F_r s(ω), s the regularised sign,
    /// F_r the rolling resistance of (2.37) at v = |v_wx| (or C_r N for the linear tire); into
    /// `dx`'s ω̇_i.
    #[inline]
    fn wheel_spins(
        &self,
        x: &[f64; STATE_LEN],
        u: &Actuation,
        f: &TireForces,
        dx: &mut [f64; STATE_LEN],
    ) {
        let k = &self.k;
        let radius = k.radius;
        for i in 0..WHEELS {
            let omega = x[idx::OMEGA + i];
            let n = f.load[i];
            let rolling = match self.tire_model {
                TireModel::MagicFormula => n * k.rolling_coefficient(f.v_wx[i].abs()),
                TireModel::Linear => n * k.rolling[3],
            };
            let sign = regularised_sign(omega, k.wheel_speed);
            dx[idx::OMEGA + i] = (u.wheel_torque[i]
                - u.brake_torque[i] * sign
                - radius * f.fx[i]
                - radius * rolling * sign)
                * k.inv_wheel;
        }
    }

    /// The suspension: each corner's force F_si = k_s(z_ui − z_ci) + c_s(ż_ui − ż_ci) + f_i with
    /// z_ci = z − x_i sin θ + y_i sin φ, and the unsprung masses m_u z̈_ui = −F_si +
    /// (N_i − N_i,static) into `dx`'s ż_ui, z̈_ui. Returns the forces on the body: (Σ F_si,
    /// −Σ x_i F_si, Σ y_i F_si).
    #[inline]
    fn suspension(
        &self,
        x: &[f64; STATE_LEN],
        u: &Actuation,
        angles: &BodyAngles,
        n: &[f64; WHEELS],
        dx: &mut [f64; STATE_LEN],
    ) -> (f64, f64, f64) {
        let k = &self.k;
        let (zd, thetad, phid) = (x[idx::ZD], x[idx::THETAD], x[idx::PHID]);
        let (mut heave, mut pitch, mut roll) = (0.0, 0.0, 0.0);
        for i in 0..WHEELS {
            let corner = &k.corners[i];
            let (xi, yi) = (corner.x, corner.y);
            let zu = x[idx::ZU + i];
            let zud = x[idx::ZUD + i];
            // Corner height and its rate above static equilibrium, and the suspension force.
            let zc = x[idx::Z] - xi * angles.sin_theta + yi * angles.sin_phi;
            let zcd = zd - xi * angles.cos_theta * thetad + yi * angles.cos_phi * phid;
            let suspension =
                corner.spring * (zu - zc) + corner.damper * (zud - zcd) + u.suspension_force[i];
            heave += suspension;
            pitch -= xi * suspension;
            roll += yi * suspension;
            dx[idx::ZU + i] = zud;
            dx[idx::ZUD + i] = (-suspension + (n[i] - corner.static_load)) * k.inv_unsprung;
        }
        (heave, pitch, roll)
    }

    /// The tire forces in the body frame, summed: (Σ F_x,body, Σ F_y,body,
    /// Σ (x_i F_yi,body − y_i F_xi,body)), each wheel's force turned by its steering angle.
    #[inline]
    fn body_forces(&self, u: &Actuation, f: &TireForces) -> (f64, f64, f64) {
        let (mut sum_x, mut sum_y, mut moment) = (0.0, 0.0, 0.0);
        for i in 0..WHEELS {
            let corner = &self.k.corners[i];
            let (xi, yi) = (corner.x, corner.y);
            let (fx, fy) = (f.fx[i], f.fy[i]);
            let (c, s) = (u.cos_steer[i], u.sin_steer[i]);
            let bx = fx * c - fy * s;
            let by = fx * s + fy * c;
            sum_x += bx;
            sum_y += by;
            moment += xi * by - yi * bx;
        }
        (sum_x, sum_y, moment)
    }

    /// The planar motion of the whole car, M = m + 4 m_u: M a_x = Σ F_x,body − ½ρC_dA_f V_x|V_x|
    /// − M g sin Q, M a_y = Σ F_y,body, V̇_x = a_x + V_y r, V̇_y = a_y − V_x r,
    /// I_z ṙ = Σ (x_i F_yi,body − y_i F_xi,body), and the pose's rates; into `dx`. Returns
    /// (a_x, a_y).
    #[inline]
    fn planar(
        &self,
        x: &[f64; STATE_LEN],
        (sum_x, sum_y, moment): (f64, f64, f64),
        angles: &BodyAngles,
        dx: &mut [f64; STATE_LEN],
    ) -> (f64, f64) {
        let k = &self.k;
        let (vx, vy, r) = (x[idx::VX], x[idx::VY], x[idx::R]);
        let drag = k.drag * vx * vx.abs();
        let ax = (sum_x - drag - k.grade) * k.inv_total;
        let ay = sum_y * k.inv_total;

        dx[idx::X] = vx * angles.cos_yaw - vy * angles.sin_yaw;
        dx[idx::Y] = vx * angles.sin_yaw + vy * angles.cos_yaw;
        dx[idx::YAW] = r;
        dx[idx::VX] = ax + vy * r;
        dx[idx::VY] = ay - vx * r;
        dx[idx::R] = moment * k.inv_yaw;
        (ax, ay)
    }

    /// The sprung body's heave, pitch and roll on the suspension forces (`heave`, `pitch`,
    /// `roll` from [`Self::suspension`]) and the accelerations (a_x, a_y): m z̈ = Σ F_si,
    /// I_y θ̈ = −Σ x_i F_si − m a_x h, I_x φ̈ = Σ y_i F_si + m a_y h; into `dx`.
    #[inline]
    fn body_vertical(
        &self,
        x: &[f64; STATE_LEN],
        (heave, pitch, roll): (f64, f64, f64),
        (ax, ay): (f64, f64),
        dx: &mut [f64; STATE_LEN],
    ) {
        let k = &self.k;
        dx[idx::Z] = x[idx::ZD];
        dx[idx::ZD] = heave * k.inv_sprung;
        dx[idx::THETA] = x[idx::THETAD];
        dx[idx::THETAD] = (pitch - k.sprung_height * ax) * k.inv_pitch;
        dx[idx::PHI] = x[idx::PHID];
        dx[idx::PHID] = (roll + k.sprung_height * ay) * k.inv_roll;
    }
}
