//! The controller's own model of the car: the nominal parameters it was designed with (they may
//! differ from the plant's truth), and the linear-model quantities the laws need.
//!
//! It also estimates, from the measurement alone, the virtual control the actuators actually
//! produced (SPEC section 5: B Λ u = B_v⁺(ẋ_meas − A x − B_u Δu)): the measured forces and
//! moments minus what the linear model attributes to the state and the driver's steering. The
//! plant's fault factors, grip and true parameters are never read.

use crate::{DriverRequest, VirtualControl};
use plant::SensorMeasurement;
use plant::VehicleParams;
use plant::tire::MagicFormula;

/// Which chapter's controller structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chapter {
    /// Chapter 3: the 3-DOF model, v = [F_c, F_yc, M].
    ThreeDof,
    /// Chapter 4: the 14-DOF model, v = [F_c, M_z, F_yc, M_y, M_x].
    FourteenDof,
}

/// Below this speed the linear slip-angle model divides by this instead [m/s].
const MIN_MODEL_SPEED: f64 = 2.0;

/// The controller's model of the car.
#[derive(Debug, Clone)]
pub struct ControllerModel {
    /// Nominal parameters.
    pub params: VehicleParams,
    /// Which chapter's structure the model serves (3-DOF or 14-DOF).
    pub chapter: Chapter,
    /// Mass the planar equations move: m (3-DOF) or m + 4 m_u (14-DOF) \[kg\].
    pub mass: f64,
    /// Static corner loads \[N\].
    pub static_loads: [f64; 4],
    /// Lateral tire stiffness per unit load C_α,i [1/rad]: the linear tire's for the 3-DOF
    /// chapter; the magic formula's slope at zero slip and static load for the 14-DOF chapter
    /// (SPEC section 5: the stiffness of the model in use).
    pub cornering: [f64; 4],
    /// K_us = W_f/C_f − W_r/C_r [rad s²/m].
    pub understeer_gradient: f64,
}

impl ControllerModel {
    /// The model of `params` for a chapter.
    pub fn new(params: &VehicleParams, chapter: Chapter) -> Self {
        let (mass, static_loads, cornering) = match chapter {
            Chapter::ThreeDof => {
                let c = &params.tire.linear;
                (
                    params.mass.sprung,
                    params.static_loads_three_dof(),
                    [
                        c.front_cornering,
                        c.front_cornering,
                        c.rear_cornering,
                        c.rear_cornering,
                    ],
                )
            }
            Chapter::FourteenDof => {
                let n = params.static_loads();
                let mf = MagicFormula::new(&params.tire);
                let c: [f64; 4] = std::array::from_fn(|i| mf.lateral_curve(n[i]).slope() / n[i]);
                (params.total_mass(), n, c)
            }
        };
        let g = params.environment.gravity;
        let axle_f = 2.0 * cornering[0] * static_loads[0];
        let axle_r = 2.0 * cornering[2] * static_loads[2];
        let understeer_gradient =
            (2.0 * static_loads[0] / g) / axle_f - (2.0 * static_loads[2] / g) / axle_r;
        Self {
            params: params.clone(),
            chapter,
            mass,
            static_loads,
            cornering,
            understeer_gradient,
        }
    }

    /// Axle cornering stiffnesses C_f, C_r at static load [N/rad].
    pub fn axle_stiffness(&self) -> (f64, f64) {
        (
            2.0 * self.cornering[0] * self.static_loads[0],
            2.0 * self.cornering[2] * self.static_loads[2],
        )
    }

    /// Aerodynamic drag at the measured speed \[N\].
    pub fn drag(&self, vx: f64) -> f64 {
        let p = &self.params;
        0.5 * p.environment.air_density
            * p.aero.drag_coefficient
            * p.aero.frontal_area
            * vx
            * vx.abs()
    }

    /// F: the traction force the motors achieved, from the measured acceleration: the force that
    /// accelerates the car, plus what drag, rolling resistance, wheel inertia and the driver's
    /// brakes took \[N\].
    pub fn achieved_traction(&self, m: &SensorMeasurement, driver: &DriverRequest) -> f64 {
        let p = &self.params;
        let radius = p.geometry.wheel_radius;
        let moving = (m.vx / 0.5).clamp(-1.0, 1.0);
        let brake = driver.brake_torque.max(0.0) / radius * moving;
        let (inertia, rolling) = match self.chapter {
            Chapter::ThreeDof => (0.0, 0.0),
            Chapter::FourteenDof => (
                4.0 * p.inertia.wheel / (radius * radius),
                m.tire_load.iter().sum::<f64>()
                    * p.rolling_resistance.coefficient(m.vx.abs())
                    * moving,
            ),
        };
        (self.mass + inertia) * m.ax + self.drag(m.vx) + rolling + brake
    }

    /// Lateral force and yaw moment the linear model attributes to the state and the driver's
    /// front steering δ_in, with the measured loads: Σ C_α,i N_i (δ_in,i − (V_y + x_i r)/V_x)
    /// and the same weighted by x_i \[N\], [N m].
    pub fn state_and_driver_forces(&self, m: &SensorMeasurement, front_steer: f64) -> (f64, f64) {
        let g = &self.params.geometry;
        let vx = m.vx.abs().max(MIN_MODEL_SPEED);
        let (mut fy, mut mz) = (0.0, 0.0);
        for i in 0..4 {
            let delta = if i < 2 { front_steer } else { 0.0 };
            let alpha = delta - (m.vy + g.x(i) * m.yaw_rate) / vx;
            let f = self.cornering[i] * m.tire_load[i] * alpha;
            fy += f;
            mz += g.x(i) * f;
        }
        (fy, mz)
    }

    /// The virtual control the allocated actuators produced, estimated from the measurement
    /// (M_y = M_x = 0 in the 3-DOF chapter).
    pub fn produced(&self, m: &SensorMeasurement, driver: &DriverRequest) -> VirtualControl {
        let p = &self.params;
        let f = self.achieved_traction(m, driver);
        let (fy_sd, mz_sd) = self.state_and_driver_forces(m, driver.front_steer);
        let fy = self.mass * m.ay - fy_sd;
        let mz = p.inertia.yaw * m.yaw_acceleration - mz_sd;
        let (my, mx) = match self.chapter {
            Chapter::ThreeDof => (0.0, 0.0),
            Chapter::FourteenDof => {
                let g = &p.geometry;
                let s = &p.suspension;
                let (mut kt, mut ct, mut kp, mut cp) = (0.0, 0.0, 0.0, 0.0);
                for i in 0..4 {
                    kt += g.x(i) * g.x(i) * s.spring(i);
                    ct += g.x(i) * g.x(i) * s.damper(i);
                    kp += g.y(i) * g.y(i) * s.spring(i);
                    cp += g.y(i) * g.y(i) * s.damper(i);
                }
                let (ms, h) = (p.mass.sprung, g.cg_height);
                // I_y θ̈ = −K_θ θ − C_θ θ̇ − m a_x h + M_y and I_x φ̈ = −K_φ φ − C_φ φ̇ + m a_y h
                // + M_x: the passive suspension as springs and dampers on the body angles
                // (tire compliance and heave coupling neglected).
                (
                    p.inertia.pitch * m.pitch_acceleration
                        + kt * m.pitch
                        + ct * m.pitch_rate
                        + ms * m.ax * h,
                    p.inertia.roll * m.roll_acceleration + kp * m.roll + cp * m.roll_rate
                        - ms * m.ay * h,
                )
            }
        };
        VirtualControl {
            traction_force: f,
            yaw_moment: mz,
            lateral_force: fy,
            pitch_moment: my,
            roll_moment: mx,
        }
    }
}
