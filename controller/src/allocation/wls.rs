//! A comparator for the adaptive allocation: weighted least-squares allocation of the same
//! virtual control, with the same actuator limits, and no adaptation (the `wls-alloc` crate's
//! active-set solver).
//!
//! At each control period it solves min ‖W_v (B u − v)‖² + γ ‖W_u u‖² subject to the limits,
//! with B the nominal input matrix of the chapter (3.17, or B_1 B_n(t) of (4.19) with the
//! measured loads). It knows B but not Λ: a lost actuator is simply asked for what it can no
//! longer give, which is what adaptation is meant to fix.
//!
//! The solver works in `f32`; actuators are scaled by their limits (so every bound is ±1) and
//! virtual controls by a characteristic size (5 kN, 5 kN m), so that the numbers it sees are of
//! order one.

use super::{fourteen_dof, three_dof};
use crate::config::{ActuatorLimits, ControllerConfig};
use crate::model::{Chapter, ControllerModel};
use crate::virtual_control::VirtualControlLaw;
use crate::{Controller, DriverRequest, Telemetry};
use nalgebra::{SMatrix, SVector};
use plant::{PlantInput, SensorMeasurement, VehicleParams};
use wls_alloc::wls::ControlAllocator;
use wls_alloc::{MatA, VecN};

/// Characteristic size of each virtual control (N or N m): the weights make a 5 kN error of
/// force and a 5 kN m error of moment cost the same.
const VIRTUAL_SCALE: f64 = 5000.0;
/// γ of the regulariser: a small preference for small actuator use (wls-alloc's θ).
const REGULARISATION: f32 = 1e-4;
/// Condition bound of the regularised problem (wls-alloc's default scale).
const CONDITION_BOUND: f32 = 4e5;
/// Active-set iterations per solve.
const MAX_ITERATIONS: usize = 100;

/// Defines a solver of one box-constrained WLS allocation in scaled coordinates for fixed sizes.
/// wls-alloc brings its own nalgebra (0.34, without `alloc`: with `alloc` it does not compile),
/// whose dimension traits this crate cannot name, so the sizes are concrete, and its matrices
/// are built here from plain numbers.
macro_rules! wls_solver {
    ($name:ident, $nv:literal, $nu:literal, $nc:literal) => {
        fn $name(
            b: &SMatrix<f64, $nv, $nu>,
            v: &SVector<f64, $nv>,
            limits: &[f64; $nu],
            warm: &mut [f32; $nu],
        ) -> SVector<f64, $nu> {
            let mut g = MatA::<$nv, $nu>::zeros();
            for i in 0..$nv {
                for j in 0..$nu {
                    g[(i, j)] = (b[(i, j)] * limits[j] / VIRTUAL_SCALE) as f32;
                }
            }
            let wv = VecN::<$nv>::from_element(1.0);
            let wu = VecN::<$nu>::from_element(1.0);
            let mut alloc = ControlAllocator::<$nu, $nv, $nc>::new(
                &g,
                &wv,
                wu,
                REGULARISATION,
                CONDITION_BOUND,
            );
            alloc.set_warmstart(&VecN::<$nu>::from_column_slice(warm));
            let vs = VecN::<$nv>::from_fn(|i, _| (v[i] / VIRTUAL_SCALE) as f32);
            let zero = VecN::<$nu>::from_element(0.0);
            let lo = VecN::<$nu>::from_element(-1.0);
            let hi = VecN::<$nu>::from_element(1.0);
            alloc.solve(&vs, &zero, &lo, &hi, MAX_ITERATIONS);
            let u = alloc.solution();
            for j in 0..$nu {
                warm[j] = u[j];
            }
            SVector::<f64, $nu>::from_fn(|j, _| f64::from(warm[j]).clamp(-1.0, 1.0) * limits[j])
        }
    };
}

wls_solver!(solve_three_dof, 3, 6, 9);
wls_solver!(solve_fourteen_dof, 5, 12, 17);

/// The WLS comparator of either chapter.
#[derive(Debug, Clone)]
pub struct WlsController {
    model: ControllerModel,
    laws: VirtualControlLaw,
    period: f64,
    limits: ActuatorLimits,
    b3: SMatrix<f64, 3, 6>,
    b14: SMatrix<f64, 5, 12>,
    warm3: [f32; 6],
    warm14: [f32; 12],
    load_floor: [f64; 4],
    last_steer: [f64; 4],
    telemetry: Telemetry,
}

impl WlsController {
    /// The comparator for a chapter, with a controller file's laws and limits.
    pub fn new(c: &ControllerConfig, vehicle: &VehicleParams, chapter: Chapter) -> Self {
        let model = ControllerModel::new(vehicle, chapter);
        let load_floor = model
            .static_loads
            .map(|n| n * c.adaptive.load_floor_fraction);
        Self {
            b3: three_dof::input_matrix(&model),
            b14: fourteen_dof::input_matrix(&model),
            laws: VirtualControlLaw::new(c),
            model,
            period: c.period,
            limits: ActuatorLimits::new(c),
            warm3: [0.0; 6],
            warm14: [0.0; 12],
            load_floor,
            last_steer: [0.0; 4],
            telemetry: Telemetry::default(),
        }
    }
}

impl Controller for WlsController {
    fn control(&mut self, m: &SensorMeasurement, driver: &DriverRequest) -> PlantInput {
        let dt = self.period;
        let radius = self.model.params.geometry.wheel_radius;
        let vc = self.laws.update(&self.model, m, driver, dt);
        let lim = self.limits;
        // A zero bound would make the scaled problem singular: keep a hair of torque.
        let torque_cap = |i: usize| lim.torque(m.tire_load[i], radius).max(1e-3);
        let brake = [0.25 * driver.brake_torque.max(0.0); 4];
        let t = &mut self.telemetry;
        t.yaw_rate_ref = self.laws.yaw_rate_ref;
        t.virtual_demand = vc.to_array();
        t.virtual_produced = self.model.produced(m, driver).to_array();
        match self.model.chapter {
            Chapter::ThreeDof => {
                let v = vc.chapter_three();
                let limits = [
                    lim.steer,
                    lim.steer,
                    torque_cap(0) / radius,
                    torque_cap(1) / radius,
                    torque_cap(2) / radius,
                    torque_cap(3) / radius,
                ];
                let u = solve_three_dof(&self.b3, &v, &limits, &mut self.warm3);
                let front = driver.front_steer + u[0];
                t.actuators = [0.0; 12];
                t.actuators[..4].copy_from_slice(&[u[0], u[0], u[1], u[1]]);
                for i in 0..4 {
                    t.actuators[4 + i] = u[2 + i] * radius;
                }
                PlantInput {
                    steer: [front, front, u[1], u[1]],
                    wheel_torque: std::array::from_fn(|i| u[2 + i] * radius),
                    brake_torque: brake,
                    ..PlantInput::default()
                }
            }
            Chapter::FourteenDof => {
                let v = vc.chapter_four();
                // B(t) = B_1 B_n(t), with the measured loads floored as the adaptive allocator does.
                let mq = fourteen_dof::normal_load(&self.model);
                let mut b = self.b14;
                for i in 0..4 {
                    let bn = m.tire_load[i].max(self.load_floor[i]) * self.last_steer[i].cos() / mq;
                    for r in 0..5 {
                        b[(r, i)] *= bn;
                        b[(r, 4 + i)] /= radius;
                    }
                }
                let mut limits = [0.0; 12];
                for i in 0..4 {
                    limits[i] = lim.steer;
                    limits[4 + i] = torque_cap(i);
                    limits[8 + i] = lim.suspension_force;
                }
                let u = solve_fourteen_dof(&b, &v, &limits, &mut self.warm14);
                let front = driver.front_steer;
                let steer = [front + u[0], front + u[1], u[2], u[3]];
                self.last_steer = steer;
                t.actuators.copy_from_slice(u.as_slice());
                PlantInput {
                    steer,
                    wheel_torque: std::array::from_fn(|i| u[4 + i]),
                    brake_torque: brake,
                    suspension_force: std::array::from_fn(|i| u[8 + i]),
                    ..PlantInput::default()
                }
            }
        }
    }

    fn telemetry(&self) -> Telemetry {
        self.telemetry
    }
}
