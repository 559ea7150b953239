//! Vehicle models of "Development of control oriented vehicle models and their application to
//! adaptive control allocation problems" (Bilkent, 2018), as read and corrected by SPEC.md.
//!
//! - [`params`]: vehicle parameters from TOML, validated.
//! - [`tire`]: magic-formula and linear tires, combined slip, grip factors.
//! - [`three_dof`]: the 3-DOF nonlinear two-track model; [`fourteen_dof`]: the 14-DOF model.
//! - [`linear`]: the linear 3-DOF model and the linearized 14-DOF model.
//! - [`integrate`]: the fixed-step RK4 integrator.
//! - [`signals`]: the plant's inputs and outputs as fixed-size data.
//! - [`plant`]: a model with its state and its secrets (effectiveness, grip), stepped.
//!
//! Conventions (ISO 8855): x forward, y left, z up; yaw rate > 0 turns left; pitch > 0 nose
//! down; roll > 0 lifts the left side. Wheels 1 front left, 2 front right, 3 rear left, 4 rear
//! right. SI units, radians.
#![warn(missing_docs)]

pub mod fourteen_dof;
pub mod integrate;
pub mod linear;
pub mod math;
pub mod model;
pub mod params;
pub mod plant;
pub mod signals;
pub mod three_dof;
pub mod tire;

pub use fourteen_dof::{FourteenDof, TireModel};
pub use linear::{LinearFourteenDof, LinearThreeDof};
pub use params::{ParamsError, VehicleParams};
pub use plant::{
    Effectiveness, ModelKind, Plant, PlantBuildError, PlantConfig, StepError, StepFailure,
};
pub use signals::{PlantInput, SensorMeasurement, TireState, TruthState};
pub use three_dof::ThreeDof;
