//! The driver's reference and the measures of how well the car followed it.
//!
//! The driver's intention is the reference yaw rate of (3.2), r_ref = δ_in V_x/(L + K_us V_x²),
//! with K_us of the controller file's vehicle model (or, without a controller file, of the
//! scenario's vehicle), never friction-limited here, so that every controller is measured
//! against the same request. The *reference path* integrates ψ_ref = ∫ r_ref dt and moves along
//! it at the car's actual speed: Ẋ_ref = V cos ψ_ref, Ẏ_ref = V sin ψ_ref. So it is the path the
//! driver asked for, driven at the speed the car really has.
//! - `lateral_deviation`: the car's offset from the reference position, across the reference
//!   heading, −sin ψ_ref (X − X_ref) + cos ψ_ref (Y − Y_ref) \[m\].
//! - `yaw_rate_rms_error`: √(mean (r − r_ref)²) over the whole run [rad/s].
//! - `spun`: |β| above 15° at any time, or the heading more than 45° off ψ_ref.
//! - `obstacle_cleared`: no contact point of the car (the four wheels at (x_i, y_i)) ever inside
//!   the obstacle's box.

use crate::scenario::{Obstacle, chapter};
use controller::ControllerModel;
use plant::signals::{STATE_LEN, WHEELS, idx};
use plant::{ModelKind, TruthState, VehicleParams};

/// Side slip above which a car has spun \[rad\] (15°).
pub const SPIN_SIDE_SLIP: f64 = 15.0 * std::f64::consts::PI / 180.0;
/// Heading error above which a car has spun \[rad\] (45°).
pub const SPIN_HEADING: f64 = 45.0 * std::f64::consts::PI / 180.0;

/// The driver's reference and the measures of how well the car followed it.
#[derive(Debug, Clone)]
pub struct Tracker {
    wheelbase: f64,
    understeer_gradient: f64,
    contact: [(f64, f64); WHEELS],
    obstacle: Option<Obstacle>,
    /// r_ref at the last observation [rad/s].
    pub yaw_rate_ref: f64,
    /// ψ_ref \[rad\].
    pub yaw_ref: f64,
    /// X_ref \[m\].
    pub x_ref: f64,
    /// Y_ref \[m\].
    pub y_ref: f64,
    /// The last lateral deviation \[m\].
    pub lateral_deviation: f64,
    sum_sq: f64,
    samples: u64,
    /// max |lateral deviation| \[m\].
    pub max_lateral_deviation: f64,
    /// max |ψ − ψ_ref| \[rad\].
    pub max_heading_error: f64,
    /// Whether the car has spun: |β| above [`SPIN_SIDE_SLIP`] or the heading error above
    /// [`SPIN_HEADING`] at some observation.
    pub spun: bool,
    hit: bool,
}

impl Tracker {
    /// A tracker whose reference uses the understeer gradient of `model_params` (the controller
    /// file's vehicle, or the scenario's) for the chapter of `model`.
    pub fn new(model_params: &VehicleParams, model: ModelKind, obstacle: Option<Obstacle>) -> Self {
        let m = ControllerModel::new(model_params, chapter(model));
        let g = &model_params.geometry;
        Self {
            wheelbase: g.wheelbase,
            understeer_gradient: m.understeer_gradient,
            contact: std::array::from_fn(|i| (g.x(i), g.y(i))),
            obstacle,
            yaw_rate_ref: 0.0,
            yaw_ref: 0.0,
            x_ref: 0.0,
            y_ref: 0.0,
            lateral_deviation: 0.0,
            sum_sq: 0.0,
            samples: 0,
            max_lateral_deviation: 0.0,
            max_heading_error: 0.0,
            spun: false,
            hit: false,
        }
    }

    /// r_ref for the driver's front steering and the car's speed (3.2).
    pub fn reference(&self, front_steer: f64, vx: f64) -> f64 {
        front_steer * vx / (self.wheelbase + self.understeer_gradient * vx * vx)
    }

    /// Starts the reference at the car's initial pose.
    pub fn start(&mut self, truth: &TruthState, front_steer: f64) {
        let s = &truth.state;
        self.x_ref = s[idx::X];
        self.y_ref = s[idx::Y];
        self.yaw_ref = s[idx::YAW];
        self.yaw_rate_ref = self.reference(front_steer, s[idx::VX]);
        self.observe_state(&truth.state, truth.side_slip());
    }

    /// Advances the reference over a step of `dt` during which the driver steered `front_steer`,
    /// and measures the car's state at the end of it.
    pub fn step(&mut self, truth: &TruthState, front_steer: f64, dt: f64) {
        let s = &truth.state;
        let speed = s[idx::VX].hypot(s[idx::VY]);
        // Midpoint rule for the heading over the step: the same r_ref acts over the step.
        let r = self.reference(front_steer, s[idx::VX]);
        let mid = self.yaw_ref + 0.5 * r * dt;
        self.x_ref += speed * mid.cos() * dt;
        self.y_ref += speed * mid.sin() * dt;
        self.yaw_ref += r * dt;
        self.yaw_rate_ref = r;
        self.observe_state(&truth.state, truth.side_slip());
    }

    fn observe_state(&mut self, s: &[f64; STATE_LEN], side_slip: f64) {
        let (sin, cos) = self.yaw_ref.sin_cos();
        self.lateral_deviation = -sin * (s[idx::X] - self.x_ref) + cos * (s[idx::Y] - self.y_ref);
        self.max_lateral_deviation = self.max_lateral_deviation.max(self.lateral_deviation.abs());
        let heading = (s[idx::YAW] - self.yaw_ref).abs();
        self.max_heading_error = self.max_heading_error.max(heading);
        if side_slip.abs() > SPIN_SIDE_SLIP || heading > SPIN_HEADING {
            self.spun = true;
        }
        let e = s[idx::R] - self.yaw_rate_ref;
        self.sum_sq += e * e;
        self.samples += 1;
        if let Some(o) = self.obstacle {
            let (sy, cy) = s[idx::YAW].sin_cos();
            for (x, y) in self.contact {
                let gx = s[idx::X] + cy * x - sy * y;
                let gy = s[idx::Y] + sy * x + cy * y;
                if (o.x_min..=o.x_max).contains(&gx) && (o.y_min..=o.y_max).contains(&gy) {
                    self.hit = true;
                }
            }
        }
    }

    /// √(mean (r − r_ref)²) over the observations [rad/s].
    pub fn yaw_rate_rms_error(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            (self.sum_sq / self.samples as f64).sqrt()
        }
    }

    /// Whether the obstacle was cleared (`None` without an obstacle).
    pub fn obstacle_cleared(&self) -> Option<bool> {
        self.obstacle.map(|_| !self.hit)
    }
}
