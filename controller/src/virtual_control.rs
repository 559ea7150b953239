//! Virtual control input generation (sections 3.1 and 4.1, SPEC section 5): what the chassis
//! should produce, from the driver's request and the measurement.
//!
//! - Traction F_c = PI(F_in − F) (3.1, 4.1): F_in the driver's force request, F the force the
//!   motors achieve, estimated from the measured acceleration.
//! - Reference yaw rate r_ref = δ_in V/(L + K_us V²) (3.2) with K_us = W_f/C_f − W_r/C_r, the axle
//!   weights W and the axle cornering stiffnesses C (**erratum** of 3.2, SPEC section 5: an axle
//!   has two wheels). Optionally limited by friction, |r_ref| ≤ 0.85 μ g/V.
//! - Yaw moment M = PI(r_ref − r) (3.3), plus a PI on β in the 14-DOF chapter (4.2).
//! - Side-slip guard (3.4, 4.4): F_yc = −K_p β − K_d β̇ when |β| ≥ β_th and β β̇ > 0.
//! - Roll and pitch corrections M_x = −PI(φ), M_y = −PI(θ) (4.3).

use crate::config::ControllerConfig;
use crate::pi::Pi;
use crate::signals::VirtualControl;
use crate::{ControllerModel, DriverRequest};
use plant::SensorMeasurement;

/// The virtual control laws with their integrators.
#[derive(Debug, Clone)]
pub struct VirtualControlLaw {
    traction: Pi,
    yaw: Pi,
    side_slip: Pi,
    roll: Pi,
    pitch: Pi,
    guard_kp: f64,
    guard_kd: f64,
    guard_threshold: f64,
    friction_limit: Option<f64>,
    last_side_slip: Option<f64>,
    /// r_ref of the last update [rad/s].
    pub yaw_rate_ref: f64,
    /// F, the traction force estimated as achieved at the last update \[N\].
    pub achieved_force: f64,
}

impl VirtualControlLaw {
    /// The laws of a controller file.
    pub fn new(c: &ControllerConfig) -> Self {
        Self {
            traction: Pi::new(c.traction),
            yaw: Pi::new(c.yaw),
            side_slip: Pi::new(c.side_slip),
            roll: Pi::new(c.roll),
            pitch: Pi::new(c.pitch),
            guard_kp: c.side_slip_guard.kp,
            guard_kd: c.side_slip_guard.kd,
            guard_threshold: c.side_slip_guard.threshold(),
            friction_limit: c.reference.friction_limit.then_some(c.reference.friction),
            last_side_slip: None,
            yaw_rate_ref: 0.0,
            achieved_force: 0.0,
        }
    }

    /// r_ref = δ_in V/(L + K_us V²) (3.2), friction-limited if configured.
    pub fn reference_yaw_rate(&self, model: &ControllerModel, front_steer: f64, speed: f64) -> f64 {
        let l = model.params.geometry.wheelbase;
        let r = front_steer * speed / (l + model.understeer_gradient * speed * speed);
        match self.friction_limit {
            Some(mu) if speed.abs() > 1.0 => {
                let cap = 0.85 * mu * model.params.environment.gravity / speed.abs();
                r.clamp(-cap, cap)
            }
            _ => r,
        }
    }

    /// The virtual control for this period.
    pub fn update(
        &mut self,
        model: &ControllerModel,
        m: &SensorMeasurement,
        driver: &DriverRequest,
        dt: f64,
    ) -> VirtualControl {
        let radius = model.params.geometry.wheel_radius;
        let f_in = driver.drive_torque / radius;
        let f = model.achieved_traction(m, driver);
        self.achieved_force = f;
        let traction_force = self.traction.update(f_in - f, dt);

        let speed = m.vx;
        self.yaw_rate_ref = self.reference_yaw_rate(model, driver.front_steer, speed);
        let beta = m.side_slip;
        let yaw_moment =
            self.yaw.update(self.yaw_rate_ref - m.yaw_rate, dt) + self.side_slip.update(beta, dt);

        let beta_rate = self.last_side_slip.map_or(0.0, |b| (beta - b) / dt);
        self.last_side_slip = Some(beta);
        let lateral_force = if beta.abs() >= self.guard_threshold && beta * beta_rate > 0.0 {
            -self.guard_kp * beta - self.guard_kd * beta_rate
        } else {
            0.0
        };

        VirtualControl {
            traction_force,
            yaw_moment,
            lateral_force,
            pitch_moment: -self.pitch.update(m.pitch, dt),
            roll_moment: -self.roll.update(m.roll, dt),
        }
    }
}
