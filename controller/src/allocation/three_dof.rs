//! The adaptive allocation of the 3-DOF chapter (section 3.2): v = [F_c, F_yc, M] (3.5),
//! u = [Δδ_f, δ_r, F_x1, F_x2, F_x3, F_x4] (3.6), B of (3.17) with the model's static loads.
//! The front wheels share one correction and the rear wheels one angle (δ_1 = δ_2, δ_3 = δ_4).

use super::adaptive::AdaptiveAllocator;
use crate::config::{ActuatorLimits, ControllerConfig, Group};
use crate::model::{Chapter, ControllerModel};
use crate::virtual_control::VirtualControlLaw;
use crate::{Controller, DriverRequest, Telemetry, VirtualControl};
use nalgebra::{SMatrix, SVector};
use plant::{PlantInput, SensorMeasurement, VehicleParams};

/// Virtual inputs of the 3-DOF chapter.
pub const NV: usize = 3;
/// Allocated actuators of the 3-DOF chapter.
pub const NU: usize = 6;

/// B of (3.17): rows F_c, F_yc, M; columns Δδ_f, δ_r, F_x1..F_x4.
pub fn input_matrix(model: &ControllerModel) -> SMatrix<f64, NV, NU> {
    let g = &model.params.geometry;
    let n = model.static_loads;
    let cf = model.cornering[0] * (n[0] + n[1]);
    let cr = model.cornering[2] * (n[2] + n[3]);
    let hw = 0.5 * g.track;
    SMatrix::<f64, NV, NU>::from_row_slice(&[
        0.0,
        0.0,
        1.0,
        1.0,
        1.0,
        1.0, //
        cf,
        cr,
        0.0,
        0.0,
        0.0,
        0.0, //
        cf * g.a(),
        -cr * g.b(),
        -hw,
        hw,
        -hw,
        hw,
    ])
}

/// The group of θ's element (virtual input `row`, actuator `col`), with the initial value's sign
/// following the sign of B's entry (so that, for example, a positive yaw moment asks more of
/// the right wheels).
pub fn group(c: &ControllerConfig, b: &SMatrix<f64, NV, NU>, row: usize, col: usize) -> Group {
    let g = &c.adaptive.groups;
    match (row, col) {
        (0, 2..=5) => g.traction_per_force,
        (1, 0) => g.front_steer_per_lateral,
        (1, 1) => g.rear_steer_per_lateral,
        (2, 0) => g.front_steer_per_moment,
        (2, 1) => g.rear_steer_per_moment,
        (2, 2..=5) => {
            let mut t = g.traction_per_moment;
            t.init = t.init.abs() * b[(row, col)].signum();
            t
        }
        _ => g.other,
    }
}

/// The adaptive controller of the 3-DOF chapter.
#[derive(Debug, Clone)]
pub struct AdaptiveThreeDof {
    model: ControllerModel,
    laws: VirtualControlLaw,
    allocator: AdaptiveAllocator<NV, NU>,
    period: f64,
    limits: ActuatorLimits,
    /// The (v, v_nominal) of the command whose effect the next measurement shows: the last
    /// one, or with a known loop delay of n periods the one n periods before it.
    caused: (SVector<f64, NV>, SVector<f64, NV>),
    history: crate::DelayLine<(SVector<f64, NV>, SVector<f64, NV>)>,
    telemetry: Telemetry,
}

impl AdaptiveThreeDof {
    /// The controller of a controller file with its vehicle model.
    pub fn new(
        c: &ControllerConfig,
        vehicle: &VehicleParams,
    ) -> Result<Self, super::adaptive::AdaptiveBuildError> {
        let model = ControllerModel::new(vehicle, Chapter::ThreeDof);
        let b = input_matrix(&model);
        let a = &c.adaptive;
        let allocator = AdaptiveAllocator::new(b, a.am, a.q, a.adapt, |i, j| group(c, &b, i, j))?;
        Ok(Self {
            laws: VirtualControlLaw::new(c),
            model,
            allocator,
            period: c.period,
            limits: ActuatorLimits::new(c),
            caused: (SVector::zeros(), SVector::zeros()),
            history: crate::DelayLine::new(
                c.loop_delay_periods(),
                0,
                Some((SVector::zeros(), SVector::zeros())),
            )?,
            telemetry: Telemetry::default(),
        })
    }

    /// The allocator (θ, e).
    pub fn allocator(&self) -> &AdaptiveAllocator<NV, NU> {
        &self.allocator
    }
}

impl Controller for AdaptiveThreeDof {
    fn control(&mut self, m: &SensorMeasurement, driver: &DriverRequest) -> PlantInput {
        let dt = self.period;
        let radius = self.model.params.geometry.wheel_radius;
        // First learn from what the previous command produced (its v and the measurement now).
        let produced = self.model.produced(m, driver).chapter_three();
        self.allocator
            .update(&self.caused.0, &self.caused.1, &produced, dt);

        let vc = self.laws.update(&self.model, m, driver, dt);
        let v = vc.chapter_three();
        let u = self.allocator.allocate(&v);
        let mut clipped = u;
        let lim = self.limits;
        clipped[0] = u[0].clamp(-lim.steer, lim.steer);
        clipped[1] = u[1].clamp(-lim.steer, lim.steer);
        for i in 0..4 {
            let cap = lim.torque(m.tire_load[i], radius) / radius;
            clipped[2 + i] = u[2 + i].clamp(-cap, cap);
        }
        let nominal = v + self.allocator.b() * (clipped - u);
        self.caused = self.history.push((v, nominal));

        let t = &mut self.telemetry;
        t.yaw_rate_ref = self.laws.yaw_rate_ref;
        t.virtual_demand = VirtualControl::from_chapter_three(&v).to_array();
        t.virtual_produced = VirtualControl::from_chapter_three(&produced).to_array();
        t.theta_norm = self.allocator.theta().norm();
        // Actuators in the common layout: steering corrections, wheel torques, suspension.
        t.actuators = [0.0; 12];
        t.actuators[..4].copy_from_slice(&[clipped[0], clipped[0], clipped[1], clipped[1]]);
        for i in 0..4 {
            t.actuators[4 + i] = clipped[2 + i] * radius;
        }

        let front = driver.front_steer + clipped[0];
        PlantInput {
            steer: [front, front, clipped[1], clipped[1]],
            wheel_torque: std::array::from_fn(|i| clipped[2 + i] * radius),
            brake_torque: [0.25 * driver.brake_torque.max(0.0); 4],
            ..PlantInput::default()
        }
    }

    fn telemetry(&self) -> Telemetry {
        self.telemetry
    }
}
