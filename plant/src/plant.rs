//! The plant: one vehicle model, its state, and the secrets a controller must not see (actuator
//! effectiveness, road grip), stepped at a fixed period with RK4 sub-steps.
//!
//! # Examples
//! ```
//! use plant::{Plant, PlantConfig, PlantInput, ModelKind, VehicleParams};
//! let p = VehicleParams::thesis();
//! let cfg = PlantConfig { model: ModelKind::FourteenDof, initial_speed: 15.0, ..PlantConfig::default() };
//! let mut plant = Plant::new(&p, &cfg).unwrap();
//! let mut input = PlantInput::default();
//! input.steer = [0.02, 0.02, 0.0, 0.0];
//! for _ in 0..200 {
//!     plant.step(&input).unwrap();
//! }
//! assert!(plant.measurement().yaw_rate > 0.0); // steering left turns left
//! ```

use crate::fourteen_dof::{FourteenDof, TireModel};
use crate::integrate::{self, NonFiniteState};
use crate::linear::{LinearFourteenDof, LinearThreeDof};
use crate::model::{Actuation, VehicleModel};
use crate::params::VehicleParams;
use crate::signals::{
    PlantInput, STATE_LEN, SensorMeasurement, TireState, TruthState, WHEELS, idx,
};
use crate::three_dof::ThreeDof;
use crate::tire::MagicFormula;
use serde::{Deserialize, Serialize};

/// RK4's stability limit on the negative real axis is h λ ≈ 2.785; the plant refuses steps
/// above this margin of it.
const RK4_REAL_LIMIT: f64 = 2.6;

/// Which vehicle model the plant runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The 3-DOF nonlinear two-track model (section 2.2).
    ThreeDof,
    /// The 14-DOF nonlinear model (section 2.3).
    #[default]
    FourteenDof,
    /// The linear 3-DOF model around the linearization speed (2.24-2.28).
    LinearThreeDof,
    /// The linearized 14-DOF model around the linearization speed (section 2.3.5).
    LinearFourteenDof,
}

impl ModelKind {
    /// The name used in files and reports.
    pub fn name(&self) -> &'static str {
        match self {
            ModelKind::ThreeDof => "three_dof",
            ModelKind::FourteenDof => "fourteen_dof",
            ModelKind::LinearThreeDof => "linear_three_dof",
            ModelKind::LinearFourteenDof => "linear_fourteen_dof",
        }
    }
}

/// How the plant is built and stepped.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig {
    /// Which vehicle model runs: 3-DOF, 14-DOF, or a linearization of either.
    pub model: ModelKind,
    /// Tire law of the nonlinear 14-DOF model.
    pub tire_model: TireModel,
    /// Step period: the plant advances this much per [`Plant::step`] \[s\].
    pub step: f64,
    /// RK4 sub-steps per step.
    pub sub_steps: u32,
    /// Initial forward speed, wheels rolling freely [m/s].
    pub initial_speed: f64,
    /// V_0 of the linear models; `None` takes the initial speed [m/s].
    pub linearization_speed: Option<f64>,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            model: ModelKind::FourteenDof,
            tire_model: TireModel::MagicFormula,
            step: 0.0005,
            sub_steps: 1,
            initial_speed: 0.0,
            linearization_speed: None,
        }
    }
}

/// Why a plant could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantBuildError {
    /// The step or the number of sub-steps is not usable.
    #[error("step: {0}")]
    InvalidStep(String),
    /// The initial or linearization speed is not usable.
    #[error("speed: {0}")]
    InvalidSpeed(String),
    /// The integration sub-step is too long for the stiffest dynamics of the model.
    #[error(
        "the RK4 sub-step of {sub_step_s} s is unstable for the {mode} (stiffness {rate:.0} 1/s, \
         h·λ = {product:.2} > {limit}): use at least {needed} sub-steps, or raise {remedy}"
    )]
    Unstable {
        /// h = step / sub_steps \[s\].
        sub_step_s: f64,
        /// Which dynamics limit it.
        mode: &'static str,
        /// The mode's rate λ [1/s].
        rate: f64,
        /// h λ.
        product: f64,
        /// The accepted limit of h λ.
        limit: f64,
        /// Sub-steps that would do.
        needed: u32,
        /// Which parameters soften the mode.
        remedy: &'static str,
    },
}

/// Why a step failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepFailure {
    /// A state turned non-finite (NaN or infinite).
    #[error(transparent)]
    NonFinite(#[from] NonFiniteState),
    /// A state left the range in which the model means anything: the integration diverged or
    /// the inputs are beyond what the model describes.
    #[error(
        "state `{variable}` = {value:e} left the model's range of ±{limit} (the integration \
         diverged, or the inputs are beyond what the model describes)"
    )]
    OutOfRange {
        /// The state's name (see [`crate::signals::STATE_NAMES`]).
        variable: &'static str,
        /// The value it reached, beyond ±`limit`.
        value: f64,
        /// The bound it crossed.
        limit: f64,
    },
}

/// A step failed: the model's state turned non-finite or left its range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("step {step} (t = {time:.6} s): {source}")]
pub struct StepError {
    /// The index of the step that failed.
    pub step: u64,
    /// Simulated time at the start of the failed step \[s\].
    pub time: f64,
    /// What went wrong, naming the state variable.
    pub source: StepFailure,
}

/// Ranges beyond which a state means nothing for a road vehicle: speeds above 300 m/s, yaw rates
/// above 50 rad/s, wheel speeds above 3000 rad/s, body angles above 1.2 rad (a car on its side),
/// heights above 2 m. A state there is reported instead of integrated on into overflow, so the
/// error names the variable that diverged rather than whichever turned NaN first.
fn range_of(i: usize) -> f64 {
    match i {
        idx::VX | idx::VY => 300.0,
        idx::R => 50.0,
        idx::THETA | idx::PHI => 1.2,
        idx::THETAD | idx::PHID => 100.0,
        idx::Z | idx::ZD => 2.0,
        i if (idx::OMEGA..idx::OMEGA + WHEELS).contains(&i) => 3000.0,
        i if (idx::ZU..idx::ZU + WHEELS).contains(&i) => 2.0,
        i if (idx::ZUD..idx::ZUD + WHEELS).contains(&i) => 100.0,
        _ => f64::INFINITY,
    }
}

/// Per-actuator effectiveness factors Λ (1 = healthy): the plant's secret.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Effectiveness {
    /// Steering actuators: the angle that acts is this times the commanded angle.
    pub steer: [f64; WHEELS],
    /// Drive torque: the torque that acts is this times the commanded torque.
    pub wheel_torque: [f64; WHEELS],
    /// Active suspension: the force that acts is this times the commanded force.
    pub suspension: [f64; WHEELS],
}

impl Default for Effectiveness {
    fn default() -> Self {
        Self {
            steer: [1.0; WHEELS],
            wheel_torque: [1.0; WHEELS],
            suspension: [1.0; WHEELS],
        }
    }
}

#[derive(Debug, Clone)]
enum Model {
    Three(ThreeDof, [f64; 6]),
    Fourteen(FourteenDof, [f64; STATE_LEN]),
    LinearThree(Box<LinearThreeDof>, [f64; 6]),
    LinearFourteen(Box<LinearFourteenDof>, [f64; STATE_LEN]),
}

/// A vehicle model with its state, stepped at a fixed period.
#[derive(Debug, Clone)]
pub struct Plant {
    model: Model,
    params: VehicleParams,
    config: PlantConfig,
    step_index: u64,
    time: f64,
    actuation: Actuation,
    tires: TireState,
    effectiveness: Effectiveness,
    grip: [[f64; 2]; WHEELS],
}

impl Plant {
    /// Builds a plant at the initial speed, driving straight, at rest vertically.
    pub fn new(params: &VehicleParams, config: &PlantConfig) -> Result<Self, PlantBuildError> {
        if !(config.step.is_finite() && config.step > 0.0 && config.step <= 0.1) {
            return Err(PlantBuildError::InvalidStep(format!(
                "the step must be in (0, 0.1] s, got {}",
                config.step
            )));
        }
        if config.sub_steps == 0 || config.sub_steps > 1000 {
            return Err(PlantBuildError::InvalidStep(format!(
                "sub-steps must be 1 to 1000, got {}",
                config.sub_steps
            )));
        }
        if !(config.initial_speed.is_finite() && config.initial_speed.abs() <= 100.0) {
            return Err(PlantBuildError::InvalidSpeed(format!(
                "the initial speed must be finite and within ±100 m/s, got {}",
                config.initial_speed
            )));
        }
        let v0 = config.linearization_speed.unwrap_or(config.initial_speed);
        let linear = matches!(
            config.model,
            ModelKind::LinearThreeDof | ModelKind::LinearFourteenDof
        );
        if linear && !(v0.is_finite() && v0 >= 1.0) {
            return Err(PlantBuildError::InvalidSpeed(format!(
                "a linear model needs a linearization speed of at least 1 m/s, got {v0}"
            )));
        }
        let h = config.step / f64::from(config.sub_steps);
        check_stability(params, config, h)?;

        let v = config.initial_speed;
        let model = match config.model {
            ModelKind::ThreeDof => {
                Model::Three(ThreeDof::new(params), [0.0, 0.0, 0.0, v, 0.0, 0.0])
            }
            ModelKind::FourteenDof => {
                let m = FourteenDof::new(params, config.tire_model);
                let x = m.rolling_state(v);
                Model::Fourteen(m, x)
            }
            ModelKind::LinearThreeDof => Model::LinearThree(
                Box::new(LinearThreeDof::three_dof(params, v0)),
                [0.0, 0.0, 0.0, v, 0.0, 0.0],
            ),
            ModelKind::LinearFourteenDof => {
                let x = FourteenDof::new(params, TireModel::Linear).rolling_state(v);
                Model::LinearFourteen(Box::new(LinearFourteenDof::fourteen_dof(params, v0)), x)
            }
        };
        let mut plant = Self {
            model,
            params: params.clone(),
            config: config.clone(),
            step_index: 0,
            time: 0.0,
            actuation: Actuation::default(),
            tires: TireState::default(),
            effectiveness: Effectiveness::default(),
            grip: [[1.0; 2]; WHEELS],
        };
        plant.actuation.set_steer([0.0; WHEELS]);
        plant.refresh_outputs();
        Ok(plant)
    }

    /// The vehicle parameters (the plant's truth).
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// The configuration the plant was built with.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// Index of the next step.
    pub fn step_index(&self) -> u64 {
        self.step_index
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Sets actuator effectiveness (a fault). The controller is never told.
    pub fn set_effectiveness(&mut self, e: Effectiveness) {
        self.effectiveness = e;
    }

    /// The current actuator effectiveness.
    pub fn effectiveness(&self) -> Effectiveness {
        self.effectiveness
    }

    /// Sets the road grip factors (longitudinal, lateral) of each wheel (1 = nominal).
    pub fn set_grip(&mut self, grip: [[f64; 2]; WHEELS]) {
        self.grip = grip;
        match &mut self.model {
            Model::Three(m, _) => m.grip = grip,
            Model::Fourteen(m, _) => m.grip = grip,
            // The linear models have no friction to scale.
            Model::LinearThree(..) | Model::LinearFourteen(..) => {}
        }
    }

    /// The current grip factors.
    pub fn grip(&self) -> [[f64; 2]; WHEELS] {
        self.grip
    }

    /// Advances the plant by one step period with `input` held.
    ///
    /// On error the state is left as it was before the step, so what was recorded stays valid.
    pub fn step(&mut self, input: &PlantInput) -> Result<(), StepError> {
        let before_state = self.state();
        let before_actuation = self.actuation;
        let e = &self.effectiveness;
        let mut steer = [0.0; WHEELS];
        for i in 0..WHEELS {
            steer[i] = input.steer[i] * e.steer[i];
            let drive =
                input.wheel_torque[i] + input.central_torque * central_share(&self.params, i);
            self.actuation.wheel_torque[i] = drive * e.wheel_torque[i];
            self.actuation.brake_torque[i] =
                input.brake_torque[i].clamp(0.0, self.params.low_speed.max_brake_torque);
            self.actuation.suspension_force[i] = input.suspension_force[i] * e.suspension[i];
            self.actuation.road_height[i] = input.road_height[i];
        }
        self.actuation.set_steer(steer);

        let (dt, n) = (self.config.step, self.config.sub_steps);
        let u = &self.actuation;
        let mut scratch = TireState::default();
        let result = match &mut self.model {
            Model::Three(m, x) => advance(m, x, u, dt, n, &mut scratch),
            Model::Fourteen(m, x) => advance(m, x, u, dt, n, &mut scratch),
            Model::LinearThree(m, x) => advance(m.as_ref(), x, u, dt, n, &mut scratch),
            Model::LinearFourteen(m, x) => advance(m.as_ref(), x, u, dt, n, &mut scratch),
        };
        let failure = match result {
            Err(e) => Some(StepFailure::NonFinite(e)),
            Ok(()) => {
                let s = self.state();
                (0..STATE_LEN).find(|&i| s[i].abs() > range_of(i)).map(|i| {
                    StepFailure::OutOfRange {
                        variable: crate::signals::STATE_NAMES[i],
                        value: s[i],
                        limit: range_of(i),
                    }
                })
            }
        };
        if let Some(source) = failure {
            // Leave the plant as it was before the step: state, actuation and outputs.
            self.actuation = before_actuation;
            self.set_state(&before_state);
            return Err(StepError {
                step: self.step_index,
                time: self.time,
                source,
            });
        }
        self.step_index += 1;
        self.time = self.step_index as f64 * self.config.step;
        self.refresh_outputs();
        Ok(())
    }

    /// Evaluates the model once at the current state so that outputs (forces, accelerations)
    /// belong to the state they are reported with.
    fn refresh_outputs(&mut self) {
        let u = &self.actuation;
        let t = &mut self.tires;
        match &self.model {
            Model::Three(m, x) => m.derivative(x, u, &mut [0.0; 6], t),
            Model::Fourteen(m, x) => m.derivative(x, u, &mut [0.0; STATE_LEN], t),
            Model::LinearThree(m, x) => m.derivative(x, u, &mut [0.0; 6], t),
            Model::LinearFourteen(m, x) => m.derivative(x, u, &mut [0.0; STATE_LEN], t),
        }
    }

    /// The state in the common 24-state layout (states the model lacks are 0; a 3-DOF car's
    /// wheels are reported as rolling, ω = V_x/R).
    pub fn state(&self) -> [f64; STATE_LEN] {
        match &self.model {
            Model::Three(_, x) | Model::LinearThree(_, x) => {
                let mut s = [0.0; STATE_LEN];
                s[..6].copy_from_slice(x);
                for i in 0..WHEELS {
                    s[idx::OMEGA + i] = x[3] / self.params.geometry.wheel_radius;
                }
                s
            }
            Model::Fourteen(_, x) | Model::LinearFourteen(_, x) => *x,
        }
    }

    /// Replaces the state (common layout; states the model lacks are ignored).
    pub fn set_state(&mut self, s: &[f64; STATE_LEN]) {
        match &mut self.model {
            Model::Three(_, x) | Model::LinearThree(_, x) => x.copy_from_slice(&s[..6]),
            Model::Fourteen(_, x) | Model::LinearFourteen(_, x) => *x = *s,
        }
        self.refresh_outputs();
    }

    /// What the sensors measure now.
    pub fn measurement(&self) -> SensorMeasurement {
        let s = self.state();
        SensorMeasurement {
            step: self.step_index,
            time: self.time,
            vx: s[idx::VX],
            vy: s[idx::VY],
            ax: self.tires.ax,
            ay: self.tires.ay,
            yaw_rate: s[idx::R],
            yaw_acceleration: self.tires.yaw_acceleration,
            roll_acceleration: self.tires.roll_acceleration,
            pitch_acceleration: self.tires.pitch_acceleration,
            side_slip: s[idx::VY].atan2(s[idx::VX]),
            roll: s[idx::PHI],
            roll_rate: s[idx::PHID],
            pitch: s[idx::THETA],
            pitch_rate: s[idx::THETAD],
            wheel_speed: std::array::from_fn(|i| s[idx::OMEGA + i]),
            tire_load: self.tires.fz,
        }
    }

    /// The full truth now, for recording.
    pub fn truth(&self) -> TruthState {
        TruthState {
            step: self.step_index,
            time: self.time,
            state: self.state(),
            tires: self.tires,
            steer: self.actuation.steer,
            wheel_torque: self.actuation.wheel_torque,
            brake_torque: self.actuation.brake_torque,
            suspension_force: self.actuation.suspension_force,
        }
    }
}

/// Share of the central motor torque that wheel i receives.
fn central_share(p: &VehicleParams, i: usize) -> f64 {
    match p.powertrain {
        crate::params::Powertrain::InWheel => 0.25,
        pt => pt.share(i),
    }
}

fn advance<M: VehicleModel<N>, const N: usize>(
    model: &M,
    x: &mut [f64; N],
    u: &Actuation,
    dt: f64,
    sub_steps: u32,
    tires: &mut TireState,
) -> Result<(), NonFiniteState> {
    let before = *x;
    let r = integrate::rk4(model, x, u, dt, sub_steps, tires);
    if r.is_err() {
        *x = before;
    }
    r
}

/// Refuses sub-steps for which RK4 is unstable on the model's stiffest modes (SPEC section 4:
/// dt R² C_x/(I_w v_min) < 2.78 for the slip dynamics near standstill).
fn check_stability(p: &VehicleParams, c: &PlantConfig, h: f64) -> Result<(), PlantBuildError> {
    let max_static = p.static_loads().iter().fold(0.0_f64, |a, &b| a.max(b));
    // Braking or cornering moves load onto a wheel: check at 1.25 times the largest static load.
    let load = 1.25 * max_static;
    let r = p.geometry.wheel_radius;
    let iw = p.inertia.wheel;
    let mf = MagicFormula::new(&p.tire);
    let (kx, ky) = match (c.model, c.tire_model) {
        (ModelKind::FourteenDof, TireModel::MagicFormula) => (
            mf.longitudinal_curve(load).slope(),
            mf.lateral_curve(load).slope(),
        ),
        _ => (
            p.tire.linear.longitudinal * load,
            p.tire
                .linear
                .front_cornering
                .max(p.tire.linear.rear_cornering)
                * load,
        ),
    };
    let low = &p.low_speed;
    let a = p.geometry.a().max(p.b());
    let ku = p
        .suspension
        .front_tire_stiffness
        .max(p.suspension.rear_tire_stiffness);
    let ks = p.suspension.front_spring.max(p.suspension.rear_spring);
    // An undamped oscillator is stable for h ω < 2.83; the real-axis margin is stricter.
    let wheel_hop = (
        "wheel hop",
        ((ku + ks) / p.mass.unsprung).sqrt(),
        "the unsprung mass or lower the tire stiffness",
    );
    let lateral = |speed: f64, mass: f64| 4.0 * ky / speed * (1.0 / mass + a * a / p.inertia.yaw);
    // The linear models' slips divide by V_0 where the nonlinear ones divide by their floors.
    let v0 = c
        .linearization_speed
        .unwrap_or(c.initial_speed)
        .abs()
        .max(1e-3);
    let modes: Vec<(&'static str, f64, &'static str)> = match c.model {
        ModelKind::FourteenDof => vec![
            (
                "wheel slip and brake dynamics at standstill",
                r * r * kx / (iw * low.slip_speed) + low.max_brake_torque / (iw * low.wheel_speed),
                "low_speed.slip_speed or low_speed.wheel_speed, or lower low_speed.max_brake_torque",
            ),
            (
                "lateral tire dynamics at standstill",
                lateral(low.slip_angle_speed, p.total_mass()),
                "low_speed.slip_angle_speed",
            ),
            wheel_hop,
        ],
        ModelKind::ThreeDof => vec![(
            "lateral tire dynamics at standstill",
            lateral(low.slip_angle_speed, p.mass.sprung),
            "low_speed.slip_angle_speed",
        )],
        ModelKind::LinearFourteenDof => vec![
            (
                "linear wheel slip dynamics, R² C_λ N/(I_w V_0)",
                r * r * kx / (iw * v0),
                "the linearization speed",
            ),
            (
                "linear lateral dynamics",
                lateral(v0, p.total_mass()),
                "the linearization speed",
            ),
            wheel_hop,
        ],
        ModelKind::LinearThreeDof => vec![(
            "linear lateral dynamics",
            lateral(v0, p.mass.sprung),
            "the linearization speed",
        )],
    };
    for (mode, rate, remedy) in modes {
        let product = h * rate;
        if product > RK4_REAL_LIMIT {
            let needed = (c.step * rate / RK4_REAL_LIMIT).ceil() as u32;
            return Err(PlantBuildError::Unstable {
                sub_step_s: h,
                mode,
                rate,
                product,
                limit: RK4_REAL_LIMIT,
                needed,
                remedy,
            });
        }
    }
    Ok(())
}
