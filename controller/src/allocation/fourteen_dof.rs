//! The adaptive allocation of the 14-DOF chapter (sections 4.2-4.3, Appendix A):
//! v = [F_c, M_z, F_yc, M_y, M_x], u = [Δδ_1, Δδ_2, δ_3, δ_4, T_1..T_4, f_1..f_4] (4.8).
//!
//! B(t) = B_1 B_n(t) (4.19): B_1 of (A.5) is constant, B_n(t) = diag(N_i cos δ_i/m_q, 1/R, 1)
//! (A.6) carries the measured tire loads and steering angles, m_q = m g/4 + m_u g. The allocator
//! adapts ū = θᵀ v against B_1, and u = B_n(t)⁻¹ ū. The loads in B_n are floored at a fraction
//! of the static load (C.3's floors of 3500/2800 N sit near the static loads and nearly freeze
//! B_n; SPEC section 6 found 0.3 of the static load to work).

use super::adaptive::AdaptiveAllocator;
use crate::config::{ActuatorLimits, ControllerConfig, Group};
use crate::model::{Chapter, ControllerModel};
use crate::virtual_control::VirtualControlLaw;
use crate::{Controller, DriverRequest, Telemetry};
use nalgebra::{SMatrix, SVector};
use plant::{PlantInput, SensorMeasurement, VehicleParams};

/// Virtual inputs of the 14-DOF chapter.
pub const NV: usize = 5;
/// Allocated actuators of the 14-DOF chapter.
pub const NU: usize = 12;

/// m_q = m g/4 + m_u g: the normalising load of B_1 (C.3's `qm`) \[N\].
pub fn normal_load(model: &ControllerModel) -> f64 {
    let p = &model.params;
    p.mass.sprung * p.environment.gravity / 4.0 + p.mass.unsprung * p.environment.gravity
}

/// B_1 of (A.5): rows F_c, M_z, F_yc, M_y, M_x; columns Δδ_1, Δδ_2, δ_3, δ_4, T_1..T_4 (as
/// forces T/R), f_1..f_4.
pub fn input_matrix(model: &ControllerModel) -> SMatrix<f64, NV, NU> {
    let g = &model.params.geometry;
    let mq = normal_load(model);
    let c = model.cornering;
    let (a, b, hw) = (g.a(), g.b(), 0.5 * g.track);
    SMatrix::<f64, NV, NU>::from_row_slice(&[
        0.0,
        0.0,
        0.0,
        0.0,
        1.0,
        1.0,
        1.0,
        1.0,
        0.0,
        0.0,
        0.0,
        0.0, //
        c[0] * a * mq,
        c[1] * a * mq,
        -c[2] * b * mq,
        -c[3] * b * mq,
        -hw,
        hw,
        -hw,
        hw,
        0.0,
        0.0,
        0.0,
        0.0, //
        c[0] * mq,
        c[1] * mq,
        c[2] * mq,
        c[3] * mq,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0, //
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        -a,
        -a,
        b,
        b, //
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        hw,
        -hw,
        hw,
        -hw,
    ])
}

/// The group of θ's element (virtual input `row`, actuator `col`); initial values take the sign
/// of B_1's entry.
pub fn group(c: &ControllerConfig, b: &SMatrix<f64, NV, NU>, row: usize, col: usize) -> Group {
    let g = &c.adaptive.groups;
    let signed = |mut group: Group| {
        group.init = group.init.abs() * b[(row, col)].signum();
        group
    };
    match (row, col) {
        (0, 4..=7) => g.traction_per_force,
        (1, 0 | 1) => g.front_steer_per_moment,
        (1, 2 | 3) => g.rear_steer_per_moment,
        (1, 4..=7) => signed(g.traction_per_moment),
        (2, 0 | 1) => g.front_steer_per_lateral,
        (2, 2 | 3) => g.rear_steer_per_lateral,
        (3, 8..=11) => signed(g.suspension_per_pitch),
        (4, 8..=11) => signed(g.suspension_per_roll),
        _ => g.other,
    }
}

/// The adaptive controller of the 14-DOF chapter.
#[derive(Debug, Clone)]
pub struct AdaptiveFourteenDof {
    model: ControllerModel,
    laws: VirtualControlLaw,
    allocator: AdaptiveAllocator<NV, NU>,
    period: f64,
    limits: ActuatorLimits,
    load_floor: [f64; 4],
    /// The (v, v_nominal) of the command whose effect the next measurement shows: the last
    /// one, or with a known loop delay of n periods the one n periods before it.
    caused: (SVector<f64, NV>, SVector<f64, NV>),
    history: crate::DelayLine<(SVector<f64, NV>, SVector<f64, NV>)>,
    last_steer: [f64; 4],
    telemetry: Telemetry,
}

impl AdaptiveFourteenDof {
    /// The controller of a controller file with its vehicle model.
    pub fn new(
        c: &ControllerConfig,
        vehicle: &VehicleParams,
    ) -> Result<Self, super::adaptive::AdaptiveBuildError> {
        let model = ControllerModel::new(vehicle, Chapter::FourteenDof);
        let b = input_matrix(&model);
        let a = &c.adaptive;
        let allocator = AdaptiveAllocator::new(b, a.am, a.q, a.adapt, |i, j| group(c, &b, i, j))?;
        let load_floor = model.static_loads.map(|n| n * a.load_floor_fraction);
        Ok(Self {
            laws: VirtualControlLaw::new(c),
            model,
            allocator,
            period: c.period,
            limits: ActuatorLimits::new(c),
            load_floor,
            caused: (SVector::zeros(), SVector::zeros()),
            history: crate::DelayLine::new(
                c.loop_delay_periods(),
                0,
                Some((SVector::zeros(), SVector::zeros())),
            )?,
            last_steer: [0.0; 4],
            telemetry: Telemetry::default(),
        })
    }

    /// The allocator (θ, e).
    pub fn allocator(&self) -> &AdaptiveAllocator<NV, NU> {
        &self.allocator
    }

    /// The diagonal of B_n(t) for the measured loads and the last steering angles.
    fn b_n(&self, m: &SensorMeasurement) -> [f64; NU] {
        let mq = normal_load(&self.model);
        let radius = self.model.params.geometry.wheel_radius;
        let mut d = [1.0; NU];
        for i in 0..4 {
            d[i] = m.tire_load[i].max(self.load_floor[i]) * self.last_steer[i].cos() / mq;
            d[4 + i] = 1.0 / radius;
        }
        d
    }
}

impl Controller for AdaptiveFourteenDof {
    fn control(&mut self, m: &SensorMeasurement, driver: &DriverRequest) -> PlantInput {
        let dt = self.period;
        let radius = self.model.params.geometry.wheel_radius;
        let produced = self.model.produced(m, driver).chapter_four();
        self.allocator
            .update(&self.caused.0, &self.caused.1, &produced, dt);

        let vc = self.laws.update(&self.model, m, driver, dt);
        let v = vc.chapter_four();
        let u_bar = self.allocator.allocate(&v);
        let bn = self.b_n(m);
        let mut u = SVector::<f64, NU>::zeros();
        for k in 0..NU {
            u[k] = u_bar[k] / bn[k];
        }
        let mut clipped = u;
        for i in 0..4 {
            let lim = self.limits;
            clipped[i] = u[i].clamp(-lim.steer, lim.steer);
            let cap = lim.torque(m.tire_load[i], radius);
            clipped[4 + i] = u[4 + i].clamp(-cap, cap);
            clipped[8 + i] = u[8 + i].clamp(-lim.suspension_force, lim.suspension_force);
        }
        // What the limits took, in ū's coordinates, nominally seen through B_1.
        let mut taken = SVector::<f64, NU>::zeros();
        for k in 0..NU {
            taken[k] = (clipped[k] - u[k]) * bn[k];
        }
        let nominal = v + self.allocator.b() * taken;
        self.caused = self.history.push((v, nominal));

        let front = driver.front_steer;
        let steer = [
            front + clipped[0],
            front + clipped[1],
            clipped[2],
            clipped[3],
        ];
        self.last_steer = steer;

        let t = &mut self.telemetry;
        t.yaw_rate_ref = self.laws.yaw_rate_ref;
        t.virtual_demand = v.into();
        t.virtual_produced = produced.into();
        t.theta_norm = self.allocator.theta().norm();
        t.actuators.copy_from_slice(clipped.as_slice());

        PlantInput {
            steer,
            wheel_torque: std::array::from_fn(|i| clipped[4 + i]),
            brake_torque: [0.25 * driver.brake_torque.max(0.0); 4],
            suspension_force: std::array::from_fn(|i| clipped[8 + i]),
            ..PlantInput::default()
        }
    }

    fn telemetry(&self) -> Telemetry {
        self.telemetry
    }
}
