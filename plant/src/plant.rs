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

/// The most RK4 sub-steps a plant step may take.
pub const MAX_SUB_STEPS: u32 = 1000;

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
         h·λ = {product:.2} > {limit}): {}",
        unstable_advice(*.needed, .remedy)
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
        /// Sub-steps that would do, when at most [`MAX_SUB_STEPS`] would; `None` when no
        /// number of sub-steps the plant accepts would (the mode is too stiff for the step, or
        /// its rate is not a number).
        needed: Option<u32>,
        /// Which parameters make the mode this stiff, with their values, and which way to move
        /// them.
        remedy: String,
    },
}

/// What the message of [`PlantBuildError::Unstable`] advises.
fn unstable_advice(needed: Option<u32>, remedy: &str) -> String {
    match needed {
        Some(n) => format!("use at least {n} sub-steps, or: {remedy}"),
        None => format!(
            "no number of sub-steps up to the limit of {MAX_SUB_STEPS} makes it stable at this \
             step: {remedy}; or take a smaller step"
        ),
    }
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

// One per plant, built once and never moved on a step: the variants' sizes do not matter, and
// keeping the 14-DOF model inline spares its derivative an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Model {
    Three(ThreeDof, [f64; 6]),
    Fourteen(FourteenDof, [f64; STATE_LEN]),
    LinearThree(Box<LinearThreeDof>, [f64; 6]),
    LinearFourteen(Box<LinearFourteenDof>, [f64; STATE_LEN]),
}

/// The rear wheels' indices (3 rear left, 4 rear right).
const REAR_WHEELS: [usize; 2] = [2, 3];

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
    /// ẋ of the output evaluation at the current state (the first N entries for an N-state
    /// model), with the actuation and grip it was evaluated for: the next step's first RK4
    /// stage when the input is held (a controller's command lasts its control period).
    outputs_derivative: [f64; STATE_LEN],
    outputs_for: (Actuation, [[f64; 2]; WHEELS]),
}

/// Whether two actuations are the same bits (a NaN equals itself, −0 differs from 0: what
/// decides whether a derivative evaluated for one serves for the other).
fn same_bits(a: &Actuation, b: &Actuation) -> bool {
    let arrays = |u: &Actuation| {
        [
            u.steer,
            u.cos_steer,
            u.sin_steer,
            u.wheel_torque,
            u.brake_torque,
            u.suspension_force,
            u.road_height,
        ]
    };
    let (x, y) = (arrays(a), arrays(b));
    (0..x.len()).all(|k| (0..WHEELS).all(|i| x[k][i].to_bits() == y[k][i].to_bits()))
}

/// Whether two sets of grip factors are the same bits.
fn same_grip(a: &[[f64; 2]; WHEELS], b: &[[f64; 2]; WHEELS]) -> bool {
    (0..WHEELS).all(|i| (0..2).all(|j| a[i][j].to_bits() == b[i][j].to_bits()))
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
        if config.sub_steps == 0 || config.sub_steps > MAX_SUB_STEPS {
            return Err(PlantBuildError::InvalidStep(format!(
                "sub-steps must be 1 to {MAX_SUB_STEPS}, got {}",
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
            outputs_derivative: [0.0; STATE_LEN],
            outputs_for: (Actuation::default(), [[1.0; 2]; WHEELS]),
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
        // The rear-steer actuators' slew rate (steering.rear_rate_limit): each rear angle moves
        // towards the commanded one by at most the rate times the step.
        if let Some(rate) = self.params.steering.rear_rate_limit {
            let most = rate * self.config.step;
            for i in REAR_WHEELS {
                let from = self.actuation.steer[i];
                steer[i] = from + (steer[i] - from).clamp(-most, most);
            }
        }
        // The steering's sine and cosine only when the angles change.
        if (0..WHEELS).any(|i| steer[i].to_bits() != self.actuation.steer[i].to_bits()) {
            self.actuation.set_steer(steer);
        }

        let (dt, n) = (self.config.step, self.config.sub_steps);
        let u = &self.actuation;
        let first = (same_bits(u, &self.outputs_for.0)
            && same_grip(&self.grip, &self.outputs_for.1))
        .then_some(&self.outputs_derivative);
        let mut scratch = TireState::default();
        let result = match &mut self.model {
            Model::Three(m, x) => advance(m, x, u, dt, n, &mut scratch, first),
            Model::Fourteen(m, x) => advance(m, x, u, dt, n, &mut scratch, first),
            Model::LinearThree(m, x) => advance(m.as_ref(), x, u, dt, n, &mut scratch, first),
            Model::LinearFourteen(m, x) => advance(m.as_ref(), x, u, dt, n, &mut scratch, first),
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
        let dx = &mut self.outputs_derivative;
        match &self.model {
            Model::Three(m, x) => m.derivative(x, u, first_n(dx), t),
            Model::Fourteen(m, x) => m.derivative(x, u, dx, t),
            Model::LinearThree(m, x) => m.derivative(x, u, first_n(dx), t),
            Model::LinearFourteen(m, x) => m.derivative(x, u, dx, t),
        }
        self.outputs_for = (self.actuation, self.grip);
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

/// The first N entries of a state-length array (N ≤ [`STATE_LEN`]: every model's state fits).
fn first_n<const N: usize>(a: &mut [f64; STATE_LEN]) -> &mut [f64; N] {
    const { assert!(N <= STATE_LEN) };
    (&mut a[..N]).try_into().expect("N <= STATE_LEN")
}

fn advance<M: VehicleModel<N>, const N: usize>(
    model: &M,
    x: &mut [f64; N],
    u: &Actuation,
    dt: f64,
    sub_steps: u32,
    tires: &mut TireState,
    first_derivative: Option<&[f64; STATE_LEN]>,
) -> Result<(), NonFiniteState> {
    let before = *x;
    let first = first_derivative.and_then(|d| <&[f64; N]>::try_from(&d[..N]).ok());
    let r = integrate::rk4_from(model, x, u, dt, sub_steps, tires, first);
    if r.is_err() {
        *x = before;
    }
    r
}

/// `v` to six significant digits, for the values a message quotes (not for the value it refuses,
/// which [`crate::params::shown`] writes exactly).
fn approx(v: f64) -> String {
    fn trim(s: &str) -> &str {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            s
        }
    }
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let exponent = v.abs().log10().floor() as i32;
    if !(-3..5).contains(&exponent) {
        let s = format!("{v:.5e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        return format!("{}e{exponent}", trim(mantissa));
    }
    let decimals = (5 - exponent).max(0) as usize;
    trim(&format!("{v:.decimals$}")).to_string()
}

/// The largest |λ| of m ẍ + c ẋ + k x = 0: ω = √(k/m) when it is underdamped, else the fast
/// real root c/(2m) + √((c/(2m))² − ω²) \[1/s\].
fn oscillator_rate(k: f64, c: f64, m: f64) -> f64 {
    let w = (k / m).sqrt();
    let half = 0.5 * c / m;
    if half <= w {
        w
    } else {
        half + (half * half - w * w).sqrt()
    }
}

/// A stiff mode of a model: its name, its rate λ \[1/s\], and the parameters that set it.
struct Mode {
    name: &'static str,
    rate: f64,
    remedy: String,
}

/// Refuses sub-steps for which RK4 is unstable on the model's stiffest modes (SPEC section 4:
/// dt R² C_x/(I_w v_min) < 2.78 for the slip dynamics near standstill). It only refuses: it
/// changes nothing a plant it accepts computes. Each refusal quotes the mode's rate as the
/// parameters give it, with their values, so that the one out of place shows.
fn check_stability(p: &VehicleParams, c: &PlantConfig, h: f64) -> Result<(), PlantBuildError> {
    let tires = SlipStiffness::new(p, c);
    let mut modes = model_modes(p, c, &tires);
    if matches!(
        c.model,
        ModelKind::FourteenDof | ModelKind::LinearFourteenDof
    ) {
        modes.extend(body_modes(p));
    }
    for mode in modes {
        check_mode(mode, h, c.step)?;
    }
    Ok(())
}

/// The tires' slip stiffnesses the stiff modes are checked at, and where they come from: K_x
/// and K_y at 1.25 times the largest static load (braking or cornering moves load onto a
/// wheel), from the magic formula's slopes at zero slip when the 14-DOF model uses it, else
/// from the linear tire.
struct SlipStiffness {
    /// The load \[N\], as the messages quote it.
    at_load: String,
    /// K_x \[N\].
    kx: f64,
    /// K_y [N/rad] (the larger axle's).
    ky: f64,
    /// The parameters K_x comes from.
    kx_from: &'static str,
    /// The parameters K_y comes from.
    ky_from: &'static str,
}

impl SlipStiffness {
    fn new(p: &VehicleParams, c: &PlantConfig) -> Self {
        let max_static = p.static_loads().iter().fold(0.0_f64, |a, &b| a.max(b));
        // Braking or cornering moves load onto a wheel: check at 1.25 times the largest static
        // load.
        let load = 1.25 * max_static;
        let mf = MagicFormula::new(&p.tire);
        let magic = c.model == ModelKind::FourteenDof && c.tire_model == TireModel::MagicFormula;
        let (kx, ky) = if magic {
            (
                mf.longitudinal_curve(load).slope(),
                mf.lateral_curve(load).slope(),
            )
        } else {
            (
                p.tire.linear.longitudinal * load,
                p.tire
                    .linear
                    .front_cornering
                    .max(p.tire.linear.rear_cornering)
                    * load,
            )
        };
        let (kx_from, ky_from) = if magic {
            (
                "tire.longitudinal.b3, b4, b5",
                "tire.lateral.pky1, pky2, pcy1",
            )
        } else {
            (
                "tire.linear.longitudinal",
                "tire.linear.front_cornering, rear_cornering",
            )
        };
        Self {
            at_load: format!("{} N", approx(load)),
            kx,
            ky,
            kx_from,
            ky_from,
        }
    }
}

/// The model's own stiff modes, in the order they are checked: for the 14-DOF models the wheel
/// spin (the nonlinear model's slips divide by their low-speed floors, the linear model's by
/// V_0), the lateral and yaw dynamics and the wheel hop; for the 3-DOF models the lateral and
/// yaw dynamics (the sprung mass alone).
fn model_modes(p: &VehicleParams, c: &PlantConfig, tires: &SlipStiffness) -> Vec<Mode> {
    let low = &p.low_speed;
    let (r, iw, kx) = (p.geometry.wheel_radius, p.inertia.wheel, tires.kx);
    // The linear models' slips divide by V_0 where the nonlinear ones divide by their floors.
    let v0 = c
        .linearization_speed
        .unwrap_or(c.initial_speed)
        .abs()
        .max(1e-3);
    let total = ("mass.sprung + 4 mass.unsprung", p.total_mass());
    match c.model {
        ModelKind::FourteenDof => {
            let slip = r * r * kx / (iw * low.slip_speed);
            let brake = low.max_brake_torque / (iw * low.wheel_speed);
            vec![
                Mode {
                    name: "wheel slip and brake dynamics at standstill",
                    rate: slip + brake,
                    remedy: wheel_spin_remedy(
                        p,
                        tires,
                        slip,
                        brake,
                        ("low_speed.slip_speed", low.slip_speed),
                    ),
                },
                lateral_mode(
                    p,
                    tires,
                    "lateral tire dynamics at standstill",
                    ("low_speed.slip_angle_speed", low.slip_angle_speed),
                    total,
                ),
                wheel_hop(p),
            ]
        }
        ModelKind::ThreeDof => vec![lateral_mode(
            p,
            tires,
            "lateral tire dynamics at standstill",
            ("low_speed.slip_angle_speed", low.slip_angle_speed),
            ("mass.sprung", p.mass.sprung),
        )],
        ModelKind::LinearFourteenDof => {
            let slip = r * r * kx / (iw * v0);
            vec![
                Mode {
                    name: "linear wheel slip dynamics, R² C_λ N/(I_w V_0)",
                    rate: slip,
                    remedy: wheel_spin_remedy(p, tires, slip, 0.0, ("the linearization speed", v0)),
                },
                lateral_mode(
                    p,
                    tires,
                    "linear lateral dynamics",
                    ("the linearization speed", v0),
                    total,
                ),
                wheel_hop(p),
            ]
        }
        ModelKind::LinearThreeDof => vec![lateral_mode(
            p,
            tires,
            "linear lateral dynamics",
            ("the linearization speed", v0),
            ("mass.sprung", p.mass.sprung),
        )],
    }
}

/// What the wheel's spin, λ = R² K_x/(I_w v) + T_b/(I_w ω_ε), takes from the parameters: the
/// slip part `slip` at the speed `speed` (its name and value) and the brake part `brake`
/// (none when 0), with the values, and which to move.
fn wheel_spin_remedy(
    p: &VehicleParams,
    tires: &SlipStiffness,
    slip: f64,
    brake: f64,
    speed: (&str, f64),
) -> String {
    let low = &p.low_speed;
    let SlipStiffness {
        at_load,
        kx,
        kx_from,
        ..
    } = tires;
    let (speed_name, v) = speed;
    let brake_part = if brake > 0.0 {
        format!(
            " + T_b/(I_w ω_ε) = {} (low_speed.max_brake_torque = {} N m, \
             low_speed.wheel_speed = {} rad/s)",
            approx(brake),
            approx(low.max_brake_torque),
            approx(low.wheel_speed)
        )
    } else {
        String::new()
    };
    let lower = if brake > slip {
        "low_speed.max_brake_torque, or raise low_speed.wheel_speed"
    } else {
        "the slip stiffness"
    };
    format!(
        "λ = R² K_x/(I_w v) = {} (K_x = {} N at {at_load} from {kx_from}, \
         geometry.wheel_radius = {} m, {speed_name} = {} m/s){brake_part}, with \
         inertia.wheel = {} kg m²: raise inertia.wheel or {speed_name}, or lower {lower}",
        approx(slip),
        approx(*kx),
        approx(p.geometry.wheel_radius),
        approx(v),
        approx(p.inertia.wheel)
    )
}

/// The wheel hop: the unsprung mass between the tire and the suspension (the stiffer axle's
/// tire, spring and damper). An undamped oscillator is stable for h ω < 2.83; the real-axis
/// margin is stricter.
fn wheel_hop(p: &VehicleParams) -> Mode {
    let s = &p.suspension;
    let ku = s.front_tire_stiffness.max(s.rear_tire_stiffness);
    let ks = s.front_spring.max(s.rear_spring);
    let cs = s.front_damper.max(s.rear_damper);
    Mode {
        name: "wheel hop",
        rate: oscillator_rate(ku + ks, cs, p.mass.unsprung),
        remedy: format!(
            "mass.unsprung = {} kg on a tire of {} N/m, a spring of {} N/m and a damper of {} N \
             s/m (the stiffer axle's): raise mass.unsprung, or lower the suspension's tire \
             stiffness, spring or damper",
            approx(p.mass.unsprung),
            approx(ku),
            approx(ks),
            approx(cs)
        ),
    }
}

/// The body on its springs and dampers (the wheels held): heave, pitch and roll, in that order.
fn body_modes(p: &VehicleParams) -> [Mode; 3] {
    let (fa, rb, half_track) = (p.geometry.a(), p.b(), 0.5 * p.geometry.track);
    [
        body_mode(
            p,
            "body heave",
            ("mass.sprung", p.mass.sprung, "kg"),
            [1.0, 1.0],
        ),
        body_mode(
            p,
            "body pitch",
            ("inertia.pitch", p.inertia.pitch, "kg m²"),
            [fa * fa, rb * rb],
        ),
        body_mode(
            p,
            "body roll",
            ("inertia.roll", p.inertia.roll, "kg m²"),
            [half_track * half_track, half_track * half_track],
        ),
    ]
}

/// One mode of the body on the suspension: `inertia` (its field, value and unit) on the
/// springs and dampers of both axles, each pair's weighted by its squared arm `arm2` (front,
/// rear).
fn body_mode(
    p: &VehicleParams,
    name: &'static str,
    inertia: (&str, f64, &str),
    arm2: [f64; 2],
) -> Mode {
    let s = &p.suspension;
    let k = 2.0 * (s.front_spring * arm2[0] + s.rear_spring * arm2[1]);
    let d = 2.0 * (s.front_damper * arm2[0] + s.rear_damper * arm2[1]);
    let (field, value, unit) = inertia;
    let by = if 0.5 * d / value > (k / value).sqrt() {
        "dampers"
    } else {
        "springs"
    };
    Mode {
        name,
        rate: oscillator_rate(k, d, value),
        remedy: format!(
            "{field} = {} {unit} on the suspension's {by} (springs {} and {} N/m, dampers \
             {} and {} N s/m): raise {field}, or lower the suspension's {by}",
            approx(value),
            approx(s.front_spring),
            approx(s.rear_spring),
            approx(s.front_damper),
            approx(s.rear_damper)
        ),
    }
}

/// The lateral and yaw dynamics at the speed `speed` with the mass `mass` (each its name and
/// value): λ = 4 K_y/v (1/m + a²/I_z), a the longer of a and b.
fn lateral_mode(
    p: &VehicleParams,
    tires: &SlipStiffness,
    name: &'static str,
    speed: (&str, f64),
    mass: (&str, f64),
) -> Mode {
    let SlipStiffness {
        at_load,
        ky,
        ky_from,
        ..
    } = tires;
    let ky = *ky;
    let a = p.geometry.a().max(p.b());
    let ((speed_name, v), (mass_name, m)) = (speed, mass);
    let rate = 4.0 * ky / v * (1.0 / m + a * a / p.inertia.yaw);
    let raise = if 1.0 / m >= a * a / p.inertia.yaw {
        mass_name
    } else {
        "inertia.yaw"
    };
    Mode {
        name,
        rate,
        remedy: format!(
            "λ = 4 K_y/v (1/m + a²/I_z) with K_y = {} N/rad at {at_load} from {ky_from}, v = \
             {speed_name} = {} m/s, m = {mass_name} = {} kg, a = {} m (the longer of a and \
             b) and inertia.yaw = {} kg m²: raise {speed_name} or {raise}, or lower the \
             cornering stiffness",
            approx(ky),
            approx(v),
            approx(m),
            approx(a),
            approx(p.inertia.yaw)
        ),
    }
}

/// Refuses `mode` if RK4 at the sub-step `h` is unstable on it (h λ above the real-axis limit,
/// or not a number), saying how many sub-steps of the plant's `step` would do.
fn check_mode(mode: Mode, h: f64, step: f64) -> Result<(), PlantBuildError> {
    let product = h * mode.rate;
    // A rate that is not a number is refused too.
    if product.is_nan() || product > RK4_REAL_LIMIT {
        let needed = (step * mode.rate / RK4_REAL_LIMIT).ceil();
        return Err(PlantBuildError::Unstable {
            sub_step_s: h,
            mode: mode.name,
            rate: mode.rate,
            product,
            limit: RK4_REAL_LIMIT,
            needed: (needed <= f64::from(MAX_SUB_STEPS)).then_some(needed as u32),
            remedy: mode.remedy,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{approx, oscillator_rate};

    #[test]
    fn quoted_values_have_six_significant_digits() {
        assert_eq!(approx(3.9459999999999997), "3.946");
        assert_eq!(approx(2.7), "2.7");
        assert_eq!(approx(21000.0), "21000");
        assert_eq!(approx(1e10), "1e10");
        assert_eq!(approx(2.5e6), "2.5e6");
        assert_eq!(approx(1e-5), "1e-5");
        assert_eq!(approx(-0.001234567), "-0.00123457");
        assert_eq!(approx(0.0), "0");
    }

    #[test]
    fn the_oscillator_rate_is_the_largest_root() {
        // Underdamped: |λ| = ω.
        assert_eq!(oscillator_rate(100.0, 1.0, 1.0), 10.0);
        // Overdamped: λ² + 100 λ + 100 = 0 has its fast root at −50 − √2400.
        let fast = 50.0 + 2400f64.sqrt();
        assert!((oscillator_rate(100.0, 100.0, 1.0) - fast).abs() < 1e-12);
    }
}
