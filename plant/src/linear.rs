//! Linear models around straight driving at V_0: the linear 3-DOF model (2.24-2.28) and the
//! linearized 14-DOF model (section 2.3.5, Appendix A), each a model of its own.
//!
//! Both are written out from the model equations with small angles, linear slips (2.45, 2.47),
//! linear tires (2.20, 2.46), linear drag (2.48) and linear rolling resistance (2.49):
//! ẋ = f_0 + A (x − x_0) + B (u − u_0), over the full state (pose included, so a trajectory can be
//! compared with the nonlinear model's) and the inputs
//! - 3-DOF: u = [δ_1..δ_4, T_1..T_4], the longitudinal forces as torques F_xi = T_i/R (2.26 is
//!   written in forces);
//! - 14-DOF: u = [δ_1..δ_4, T_1..T_4, f_1..f_4, z_r1..z_r4].
//!
//! Brake torque enters as negative drive torque (valid while the wheels roll forward).
//!
//! **Erratum** (SPEC section 3): (2.25) has sign slips and drops the −V_0 r term of V̇_y; the
//! matrices here are stable for an understeering car and equal the Jacobian of the nonlinear
//! model (for 14-DOF: with [`crate::TireModel::Linear`]) at (V_0, 0, 0), which the tests check.
//! The operating point need not be an equilibrium: drag decelerates the car there, and f_0 keeps
//! that.

use crate::model::{Actuation, VehicleModel};
use crate::params::VehicleParams;
use crate::signals::{STATE_LEN, STATE_NAMES, TireState, WHEELS, idx};
use crate::three_dof::{self, ThreeDof};
use nalgebra::{SMatrix, SVector};

/// Inputs of the linear 3-DOF model.
pub const INPUTS_3DOF: usize = 8;
/// Inputs of the linear 14-DOF model.
pub const INPUTS_14DOF: usize = 16;

/// A linear model ẋ = f_0 + A (x − x_0) + B (u − u_0) with N states and M inputs.
#[derive(Debug, Clone)]
pub struct LinearModel<const N: usize, const M: usize> {
    /// x_0: the operating point.
    pub x0: SVector<f64, N>,
    /// u_0: the input at the operating point (zero here).
    pub u0: SVector<f64, M>,
    /// f_0 = f(x_0, u_0).
    pub f0: SVector<f64, N>,
    /// A = ∂f/∂x.
    pub a: SMatrix<f64, N, N>,
    /// B = ∂f/∂u.
    pub b: SMatrix<f64, N, M>,
    /// Per-wheel (longitudinal, lateral) tire stiffnesses at the operating point \[N\], [N/rad],
    /// for reporting tire forces.
    stiffness: [[f64; 2]; WHEELS],
    /// Tire loads at the operating point \[N\].
    loads: [f64; WHEELS],
    /// Tire vertical stiffness per wheel (0 for the 3-DOF model) [N/m].
    tire_vertical: [f64; WHEELS],
    wheel_radius: f64,
    speed: f64,
    /// x_i: longitudinal positions of the contact points in the body frame \[m\].
    x_pos: [f64; WHEELS],
    /// y_i: lateral positions of the contact points in the body frame \[m\].
    y_pos: [f64; WHEELS],
}

/// The linear 3-DOF model: 6 states ([`three_dof::STATE_NAMES`]), 8 inputs.
pub type LinearThreeDof = LinearModel<6, INPUTS_3DOF>;
/// The linearized 14-DOF model: 24 states ([`STATE_NAMES`]), 16 inputs.
pub type LinearFourteenDof = LinearModel<STATE_LEN, INPUTS_14DOF>;

impl<const N: usize, const M: usize> LinearModel<N, M> {
    /// The model's input vector for an actuation.
    pub fn input_vector(&self, u: &Actuation) -> SVector<f64, M> {
        let mut v = SVector::<f64, M>::zeros();
        for i in 0..WHEELS {
            v[i] = u.steer[i];
            v[WHEELS + i] = u.wheel_torque[i] - u.brake_torque[i];
            if M >= 4 * WHEELS {
                v[2 * WHEELS + i] = u.suspension_force[i];
                v[3 * WHEELS + i] = u.road_height[i];
            }
        }
        v
    }
}

/// Drag derivative ρ C_d A_f |V_0| and drag ½ ρ C_d A_f V_0|V_0| at V_0.
fn drag(p: &VehicleParams, v0: f64) -> (f64, f64) {
    let k = p.environment.air_density * p.aero.drag_coefficient * p.aero.frontal_area;
    (k * v0.abs(), 0.5 * k * v0 * v0.abs())
}

impl LinearThreeDof {
    /// The linear 3-DOF model of vehicle `p` around straight driving at `v0` [m/s] (> 0).
    pub fn three_dof(p: &VehicleParams, v0: f64) -> Self {
        let m = p.mass.sprung;
        let iz = p.inertia.yaw;
        let radius = p.geometry.wheel_radius;
        let (drag_slope, drag0) = drag(p, v0);
        let grade = p.environment.gravity * crate::math::sin(p.environment.road_slope);
        let ax0 = -drag0 / m - grade;
        let loads = ThreeDof::new(p).loads(ax0, 0.0);

        let mut a = SMatrix::<f64, 6, 6>::zeros();
        let mut b = SMatrix::<f64, 6, INPUTS_3DOF>::zeros();
        a[(0, 3)] = 1.0;
        a[(1, 2)] = v0;
        a[(1, 4)] = 1.0;
        a[(2, 5)] = 1.0;
        a[(3, 3)] = -drag_slope / m;
        a[(4, 5)] = -v0;
        let mut stiffness = [[0.0; 2]; WHEELS];
        for i in 0..WHEELS {
            let (xi, yi) = (p.geometry.x(i), p.geometry.y(i));
            let ky = p.tire.linear.cornering(i) * loads[i];
            stiffness[i] = [0.0, ky];
            // α_i = δ_i − (V_y + x_i r)/V_0 (2.47 with l_f cos θ_f = a).
            a[(4, 4)] -= ky / (m * v0);
            a[(4, 5)] -= ky * xi / (m * v0);
            a[(5, 4)] -= xi * ky / (iz * v0);
            a[(5, 5)] -= xi * xi * ky / (iz * v0);
            b[(4, i)] = ky / m;
            b[(5, i)] = xi * ky / iz;
            b[(3, WHEELS + i)] = 1.0 / (m * radius);
            b[(5, WHEELS + i)] = -yi / (iz * radius);
        }
        let mut x0 = SVector::<f64, 6>::zeros();
        x0[3] = v0;
        let mut f0 = SVector::<f64, 6>::zeros();
        f0[0] = v0;
        f0[3] = ax0;
        Self {
            x0,
            u0: SVector::zeros(),
            f0,
            a,
            b,
            stiffness,
            loads,
            tire_vertical: [0.0; WHEELS],
            wheel_radius: radius,
            speed: v0,
            x_pos: std::array::from_fn(|i| p.geometry.x(i)),
            y_pos: std::array::from_fn(|i| p.geometry.y(i)),
        }
    }
}

impl LinearFourteenDof {
    /// The linearized 14-DOF model of vehicle `p` around straight driving at `v0` [m/s] (> 0),
    /// free-rolling wheels ω_0 = V_0/R, at rest vertically.
    pub fn fourteen_dof(p: &VehicleParams, v0: f64) -> Self {
        let c = Coefficients::new(p, v0);
        let loads = p.static_loads();

        let mut a = SMatrix::<f64, STATE_LEN, STATE_LEN>::zeros();
        let mut b = SMatrix::<f64, STATE_LEN, INPUTS_14DOF>::zeros();
        let mut acc = Accelerations::new(&c);
        let mut stiffness = [[0.0; 2]; WHEELS];
        for i in 0..WHEELS {
            let corner = Corner::new(p, &loads, i);
            stiffness[i] = [corner.kx, corner.ky];
            let (kappa, alpha) = slip_rows(&corner, &c);
            tire_rows(&mut a, &mut b, &mut acc, &corner, &c, &kappa, &alpha);
            wheel_rows(&mut a, &mut b, &corner, &c, &kappa);
            suspension_rows(&mut a, &mut b, &corner, &c);
        }
        pose_rows(&mut a, v0);
        acceleration_rows(&mut a, &mut b, &acc, &c);
        let (x0, f0) = operating_point(&c, &loads);
        Self {
            x0,
            u0: SVector::zeros(),
            f0,
            a,
            b,
            stiffness,
            loads,
            tire_vertical: std::array::from_fn(|i| p.suspension.tire_stiffness(i)),
            wheel_radius: c.radius,
            speed: v0,
            x_pos: std::array::from_fn(|i| p.geometry.x(i)),
            y_pos: std::array::from_fn(|i| p.geometry.y(i)),
        }
    }
}

/// The vehicle's constants the linearized 14-DOF model's rows are made of, and the operating
/// point's speed V_0, drag and grade.
struct Coefficients {
    /// m: the sprung mass \[kg\].
    m: f64,
    /// M = m + 4 m_u \[kg\].
    total: f64,
    /// I_z, I_y, I_x, I_w [kg m²].
    iz: f64,
    iy: f64,
    ix: f64,
    iw: f64,
    /// R \[m\].
    radius: f64,
    /// h: the centre of gravity's height \[m\].
    h: f64,
    /// m_u \[kg\].
    mu_mass: f64,
    /// C_r: the linear rolling resistance coefficient (2.49).
    cr: f64,
    /// V_0 [m/s].
    v0: f64,
    /// ρ C_d A_f |V_0| and ½ ρ C_d A_f V_0|V_0| (2.48).
    drag_slope: f64,
    drag0: f64,
    /// g sin Q [m/s²].
    grade: f64,
}

impl Coefficients {
    fn new(p: &VehicleParams, v0: f64) -> Self {
        let (drag_slope, drag0) = drag(p, v0);
        Self {
            m: p.mass.sprung,
            total: p.total_mass(),
            iz: p.inertia.yaw,
            iy: p.inertia.pitch,
            ix: p.inertia.roll,
            iw: p.inertia.wheel,
            radius: p.geometry.wheel_radius,
            h: p.geometry.cg_height,
            mu_mass: p.mass.unsprung,
            cr: p.rolling_resistance.linear,
            v0,
            drag_slope,
            drag0,
            grade: p.environment.gravity * crate::math::sin(p.environment.road_slope),
        }
    }
}

/// One corner i of the linearized 14-DOF model: its contact point (x_i, y_i), its tire's
/// stiffnesses at the static load (longitudinal C_λ N_i, lateral C_α N_i, vertical k_u) and its
/// suspension's spring k_s and damper c_s.
struct Corner {
    i: usize,
    xi: f64,
    yi: f64,
    kx: f64,
    ky: f64,
    ku: f64,
    ks: f64,
    cs: f64,
}

impl Corner {
    fn new(p: &VehicleParams, loads: &[f64; WHEELS], i: usize) -> Self {
        Self {
            i,
            xi: p.geometry.x(i),
            yi: p.geometry.y(i),
            kx: p.tire.linear.longitudinal * loads[i],
            ky: p.tire.linear.cornering(i) * loads[i],
            ku: p.suspension.tire_stiffness(i),
            ks: p.suspension.spring(i),
            cs: p.suspension.damper(i),
        }
    }
}

/// Rows of the linearized a_x and a_y (a_x = Σ F_x,body/M − drag/M − g sin Q,
/// a_y = Σ F_y,body/M), as functions of the state and the input; summed over the corners.
struct Accelerations {
    ax_x: SVector<f64, STATE_LEN>,
    ay_x: SVector<f64, STATE_LEN>,
    ay_u: SVector<f64, INPUTS_14DOF>,
}

impl Accelerations {
    /// The rows before any corner's tire force: the drag's −ρ C_d A_f |V_0|/M on V_x.
    fn new(c: &Coefficients) -> Self {
        let mut ax_x = SVector::<f64, STATE_LEN>::zeros();
        let ay_x = SVector::<f64, STATE_LEN>::zeros();
        let ay_u = SVector::<f64, INPUTS_14DOF>::zeros();
        ax_x[idx::VX] = -c.drag_slope / c.total;
        Self { ax_x, ay_x, ay_u }
    }
}

/// The linear slips of a corner as rows over the state: κ_i = (ω_i R − V_x + y_i r)/V_0 (2.45)
/// and α_i = δ_i − (V_y + x_i r)/V_0 (2.47, δ_i being an input).
fn slip_rows(
    corner: &Corner,
    c: &Coefficients,
) -> (SVector<f64, STATE_LEN>, SVector<f64, STATE_LEN>) {
    let (i, xi, yi, v0) = (corner.i, corner.xi, corner.yi, c.v0);
    let mut kappa = SVector::<f64, STATE_LEN>::zeros();
    kappa[idx::VX] = -1.0 / v0;
    kappa[idx::R] = yi / v0;
    kappa[idx::OMEGA + i] = c.radius / v0;
    let mut alpha = SVector::<f64, STATE_LEN>::zeros();
    alpha[idx::VY] = -1.0 / v0;
    alpha[idx::R] = -xi / v0;
    (kappa, alpha)
}

/// A corner's linear tire forces F_x = C_λ κ N, F_y = C_α α N (2.46, 2.20) in the planar
/// motion: added to the rows of a_x and a_y, and to the yaw rate's row of A and B,
/// I_z ṙ = Σ (x_i F_yi − y_i F_xi).
fn tire_rows(
    a: &mut SMatrix<f64, STATE_LEN, STATE_LEN>,
    b: &mut SMatrix<f64, STATE_LEN, INPUTS_14DOF>,
    acc: &mut Accelerations,
    corner: &Corner,
    c: &Coefficients,
    kappa: &SVector<f64, STATE_LEN>,
    alpha: &SVector<f64, STATE_LEN>,
) {
    let Corner {
        i, xi, yi, kx, ky, ..
    } = *corner;
    let (total, iz) = (c.total, c.iz);
    acc.ax_x += kappa * (kx / total);
    acc.ay_x += alpha * (ky / total);
    acc.ay_u[i] = ky / total;
    let yaw_row = alpha * (xi * ky / iz) - kappa * (yi * kx / iz);
    for j in 0..STATE_LEN {
        a[(idx::R, j)] += yaw_row[j];
    }
    b[(idx::R, i)] = xi * ky / iz;
}

/// A corner's wheel (2.60): I_w ω̇ = T − R C_λ κ N − R C_r N, N = N_static + k_u (z_r − z_u);
/// its rows of A and B.
fn wheel_rows(
    a: &mut SMatrix<f64, STATE_LEN, STATE_LEN>,
    b: &mut SMatrix<f64, STATE_LEN, INPUTS_14DOF>,
    corner: &Corner,
    c: &Coefficients,
    kappa: &SVector<f64, STATE_LEN>,
) {
    let Corner { i, kx, ku, .. } = *corner;
    let (radius, cr, iw) = (c.radius, c.cr, c.iw);
    let w = idx::OMEGA + i;
    for j in 0..STATE_LEN {
        a[(w, j)] = -radius * kx * kappa[j] / iw;
    }
    a[(w, idx::ZU + i)] += radius * cr * ku / iw;
    b[(w, WHEELS + i)] = 1.0 / iw;
    b[(w, 3 * WHEELS + i)] = -radius * cr * ku / iw;
}

/// A corner's suspension force F_si = k_s(z_ui − z + x_i θ − y_i φ) + c_s(ż_ui − ż + x_i θ̇ −
/// y_i φ̇) + f_i (small angles) on the body's heave, pitch and roll and on the unsprung mass,
/// with the tire's load change k_u (z_r − z_u) on the unsprung mass; their rows of A and B.
fn suspension_rows(
    a: &mut SMatrix<f64, STATE_LEN, STATE_LEN>,
    b: &mut SMatrix<f64, STATE_LEN, INPUTS_14DOF>,
    corner: &Corner,
    c: &Coefficients,
) {
    let Corner {
        i,
        xi,
        yi,
        ku,
        ks,
        cs,
        ..
    } = *corner;
    let (m, iy, ix, mu_mass) = (c.m, c.iy, c.ix, c.mu_mass);
    let mut fs = SVector::<f64, STATE_LEN>::zeros();
    fs[idx::Z] = -ks;
    fs[idx::ZD] = -cs;
    fs[idx::THETA] = ks * xi;
    fs[idx::THETAD] = cs * xi;
    fs[idx::PHI] = -ks * yi;
    fs[idx::PHID] = -cs * yi;
    fs[idx::ZU + i] = ks;
    fs[idx::ZUD + i] = cs;
    for j in 0..STATE_LEN {
        a[(idx::ZD, j)] += fs[j] / m;
        a[(idx::THETAD, j)] -= xi * fs[j] / iy;
        a[(idx::PHID, j)] += yi * fs[j] / ix;
        a[(idx::ZUD + i, j)] = -fs[j] / mu_mass;
    }
    let f = 2 * WHEELS + i;
    b[(idx::ZD, f)] = 1.0 / m;
    b[(idx::THETAD, f)] = -xi / iy;
    b[(idx::PHID, f)] = yi / ix;
    b[(idx::ZUD + i, f)] = -1.0 / mu_mass;
    // Tire load change k_u (z_r − z_u) on the unsprung mass.
    a[(idx::ZUD + i, idx::ZU + i)] -= ku / mu_mass;
    b[(idx::ZUD + i, 3 * WHEELS + i)] = ku / mu_mass;
    a[(idx::ZU + i, idx::ZUD + i)] = 1.0;
}

/// The kinematic rows of A: the pose's rates (Ẏ = V_0 ψ + V_y with small angles), ψ̇ = r, and
/// the heave's, pitch's and roll's rates.
fn pose_rows(a: &mut SMatrix<f64, STATE_LEN, STATE_LEN>, v0: f64) {
    a[(idx::X, idx::VX)] = 1.0;
    a[(idx::Y, idx::YAW)] = v0;
    a[(idx::Y, idx::VY)] = 1.0;
    a[(idx::YAW, idx::R)] = 1.0;
    a[(idx::Z, idx::ZD)] = 1.0;
    a[(idx::THETA, idx::THETAD)] = 1.0;
    a[(idx::PHI, idx::PHID)] = 1.0;
}

/// The accelerations' rows of A and B: V̇_x = a_x + V_y r, V̇_y = a_y − V_x r; pitch and roll
/// feel −m a_x h and +m a_y h.
fn acceleration_rows(
    a: &mut SMatrix<f64, STATE_LEN, STATE_LEN>,
    b: &mut SMatrix<f64, STATE_LEN, INPUTS_14DOF>,
    acc: &Accelerations,
    c: &Coefficients,
) {
    let (m, h, iy, ix, v0) = (c.m, c.h, c.iy, c.ix, c.v0);
    let Accelerations { ax_x, ay_x, ay_u } = acc;
    for j in 0..STATE_LEN {
        a[(idx::VX, j)] = ax_x[j];
        a[(idx::VY, j)] = ay_x[j];
        a[(idx::THETAD, j)] -= m * h * ax_x[j] / iy;
        a[(idx::PHID, j)] += m * h * ay_x[j] / ix;
    }
    a[(idx::VY, idx::R)] -= v0;
    for k in 0..INPUTS_14DOF {
        b[(idx::VY, k)] = ay_u[k];
        b[(idx::PHID, k)] += m * h * ay_u[k] / ix;
    }
}

/// The operating point x_0 (V_0, free-rolling wheels ω_0 = V_0/R, at rest vertically) and
/// f_0 = f(x_0, u_0): drag and grade decelerate the car, which pitches it, and the rolling
/// resistance C_r N_i,static brakes the wheels.
fn operating_point(
    c: &Coefficients,
    loads: &[f64; WHEELS],
) -> (SVector<f64, STATE_LEN>, SVector<f64, STATE_LEN>) {
    let (m, h, iy, iw, radius, cr, v0) = (c.m, c.h, c.iy, c.iw, c.radius, c.cr, c.v0);
    let mut x0 = SVector::<f64, STATE_LEN>::zeros();
    x0[idx::VX] = v0;
    let mut f0 = SVector::<f64, STATE_LEN>::zeros();
    let ax0 = -c.drag0 / c.total - c.grade;
    f0[idx::X] = v0;
    f0[idx::VX] = ax0;
    f0[idx::THETAD] = -m * h * ax0 / iy;
    for i in 0..WHEELS {
        x0[idx::OMEGA + i] = v0 / radius;
        f0[idx::OMEGA + i] = -radius * cr * loads[i] / iw;
    }
    (x0, f0)
}

impl<const N: usize, const M: usize> LinearModel<N, M> {
    /// ẋ and the linear tire quantities for state `x` and input vector `u`.
    fn evaluate(
        &self,
        x: &[f64; N],
        u: &SVector<f64, M>,
        dx: &mut [f64; N],
        tires: &mut TireState,
    ) {
        let xv = SVector::<f64, N>::from_column_slice(x);
        let d = self.f0 + self.a * (xv - self.x0) + self.b * (u - self.u0);
        dx.copy_from_slice(d.as_slice());

        // Linear tire quantities, for recording.
        let (vx, vy, r) = (x[idx::VX], x[idx::VY], x[idx::R]);
        let v0 = self.speed;
        let full = N == STATE_LEN;
        for i in 0..WHEELS {
            let alpha = u[i] - (vy + self.x_pos[i] * r) / v0;
            let kappa = if full {
                (x[idx::OMEGA + i] * self.wheel_radius - vx + self.y_pos[i] * r) / v0
            } else {
                0.0
            };
            let load = if full {
                self.loads[i] + self.tire_vertical[i] * (u[3 * WHEELS + i] - x[idx::ZU + i])
            } else {
                self.loads[i]
            };
            tires.slip_angle[i] = alpha;
            tires.slip_ratio[i] = kappa;
            tires.fz[i] = load;
            tires.fy[i] = self.stiffness[i][1] * alpha;
            tires.fx[i] = if full {
                self.stiffness[i][0] * kappa
            } else {
                u[WHEELS + i] / self.wheel_radius
            };
        }
        tires.ax = d[idx::VX] - vy * r;
        tires.ay = d[idx::VY] + vx * r;
        tires.yaw_acceleration = d[idx::R];
        if full {
            tires.roll_acceleration = d[idx::PHID];
            tires.pitch_acceleration = d[idx::THETAD];
        }
    }
}

impl VehicleModel<6> for LinearThreeDof {
    const STATE_NAMES: [&'static str; 6] = three_dof::STATE_NAMES;
    fn derivative(&self, x: &[f64; 6], u: &Actuation, dx: &mut [f64; 6], tires: &mut TireState) {
        let uv = self.input_vector(u);
        self.evaluate(x, &uv, dx, tires);
    }
}

impl VehicleModel<STATE_LEN> for LinearFourteenDof {
    const STATE_NAMES: [&'static str; STATE_LEN] = STATE_NAMES;
    fn derivative(
        &self,
        x: &[f64; STATE_LEN],
        u: &Actuation,
        dx: &mut [f64; STATE_LEN],
        tires: &mut TireState,
    ) {
        let uv = self.input_vector(u);
        self.evaluate(x, &uv, dx, tires);
    }
}
