//! The thesis' baseline controller (sections 3.3 and 4.4.1): rear steering proportional to the
//! driver's front steering, the traction PI's force split over the wheels, and PI active
//! suspension on pitch and roll.
//!
//! - Rear steer δ_r = K_s δ_f with the zero-side-slip gain (4.20),
//!   K_s = (m V² a − b L C_r)/(m V² b + a L C_f) · C_f/C_r (counter-phase at low speed, in phase
//!   at high speed), or a fixed ratio (SPEC section 5: the 3-DOF chapter gives no gain, and only a
//!   counter-phase ratio reproduces its "oversteers and spins at 20 m/s"; both are offered and
//!   reported, never tuned to fail).
//! - Traction: F_c of the PI (3.1, 4.1), split evenly (3-DOF, 3.3) or in proportion to the tire
//!   load, F_xi = F_c N_i/Σ N (14-DOF; **erratum** 4.21 prints F_c m g/(4 N_i), which is
//!   inversely proportional).
//! - Active suspension (14-DOF): f_pitch = −PI(θ), f_roll = −PI(φ) (4.22), distributed as
//!   f_fl = −f_pitch + f_roll, f_fr = −f_pitch − f_roll, f_rl = f_pitch + f_roll,
//!   f_rr = f_pitch − f_roll (4.23, whose last line misprints f_fl for f_rr).

use crate::config::{ActuatorLimits, ControllerConfig, RearSteerLaw};
use crate::model::{Chapter, ControllerModel};
use crate::pi::Pi;
use crate::virtual_control::VirtualControlLaw;
use crate::{Controller, DriverRequest, Telemetry};
use plant::{PlantInput, SensorMeasurement, VehicleParams};

/// The thesis' baseline controller for one chapter (see the module doc for its laws).
#[derive(Debug, Clone)]
pub struct Baseline {
    model: ControllerModel,
    laws: VirtualControlLaw,
    law: RearSteerLaw,
    fixed_ratio: f64,
    pitch: Pi,
    roll: Pi,
    period: f64,
    limits: ActuatorLimits,
    telemetry: Telemetry,
}

impl Baseline {
    /// The baseline of a chapter, with a controller file's gains and limits.
    pub fn new(c: &ControllerConfig, vehicle: &VehicleParams, chapter: Chapter) -> Self {
        Self {
            model: ControllerModel::new(vehicle, chapter),
            laws: VirtualControlLaw::new(c),
            law: c.baseline.rear_steer,
            fixed_ratio: c.baseline.fixed_ratio,
            pitch: Pi::new(c.baseline.pitch),
            roll: Pi::new(c.baseline.roll),
            period: c.period,
            limits: ActuatorLimits::new(c),
            telemetry: Telemetry::default(),
        }
    }

    /// K_s at forward speed `v` [m/s].
    pub fn rear_steer_ratio(&self, v: f64) -> f64 {
        match self.law {
            RearSteerLaw::Fixed => self.fixed_ratio,
            RearSteerLaw::ZeroSideSlip => {
                let p = &self.model.params;
                let (m, a, b, l) = (self.model.mass, p.geometry.a(), p.b(), p.geometry.wheelbase);
                let (cf, cr) = self.model.axle_stiffness();
                let v2 = v * v;
                (m * v2 * a - b * l * cr) / (m * v2 * b + a * l * cf) * cf / cr
            }
        }
    }
}

impl Controller for Baseline {
    fn control(&mut self, m: &SensorMeasurement, driver: &DriverRequest) -> PlantInput {
        let dt = self.period;
        let radius = self.model.params.geometry.wheel_radius;
        let vc = self.laws.update(&self.model, m, driver, dt);
        let rear = (self.rear_steer_ratio(m.vx) * driver.front_steer)
            .clamp(-self.limits.steer, self.limits.steer);
        let total: f64 = m.tire_load.iter().sum();
        let share = |i: usize| match self.model.chapter {
            Chapter::ThreeDof => 0.25,
            Chapter::FourteenDof if total > 0.0 => m.tire_load[i].max(0.0) / total,
            Chapter::FourteenDof => 0.25,
        };
        let torque: [f64; 4] = std::array::from_fn(|i| {
            (vc.traction_force * share(i) * radius)
                .clamp(-self.limits.wheel_torque, self.limits.wheel_torque)
        });
        let suspension = match self.model.chapter {
            Chapter::ThreeDof => [0.0; 4],
            Chapter::FourteenDof => {
                let fp = -self.pitch.update(m.pitch, dt);
                let fr = -self.roll.update(m.roll, dt);
                [-fp + fr, -fp - fr, fp + fr, fp - fr]
                    .map(|f| f.clamp(-self.limits.suspension_force, self.limits.suspension_force))
            }
        };
        let t = &mut self.telemetry;
        t.yaw_rate_ref = self.laws.yaw_rate_ref;
        t.virtual_demand = [vc.traction_force, 0.0, 0.0, 0.0, 0.0];
        t.virtual_produced = [self.laws.achieved_force, 0.0, 0.0, 0.0, 0.0];
        t.actuators = [0.0; 12];
        t.actuators[2] = rear;
        t.actuators[3] = rear;
        t.actuators[4..8].copy_from_slice(&torque);
        t.actuators[8..12].copy_from_slice(&suspension);
        PlantInput {
            steer: [driver.front_steer, driver.front_steer, rear, rear],
            wheel_torque: torque,
            brake_torque: [0.25 * driver.brake_torque.max(0.0); 4],
            suspension_force: suspension,
            ..PlantInput::default()
        }
    }

    fn telemetry(&self) -> Telemetry {
        self.telemetry
    }
}
