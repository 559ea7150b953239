//! The controller file: gains of the virtual control laws, the adaptive allocation's parameter
//! groups, actuator limits and the baseline's laws, from TOML.
//!
//! Defaults are the thesis' values where it prints them (C.2 for the 3-DOF chapter, C.3 for the
//! 14-DOF chapter); where it does not (the PI gains of the yaw and traction laws live in its
//! Simulink model), the files in `controllers/` say what was chosen and why. Loading rejects
//! unknown keys and impossible values with an error naming the file and the field.

use crate::projection::ProjectionBound;
use files::{FieldError, FileError, FileKind, in_range};
use plant::VehicleParams;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::pi::PiGains;

/// Why a controller file could not be used: the input files' one error ([`files::FileError`],
/// of kind [`files::FileKind::Controller`]); a controller file whose vehicle model file is not
/// usable is [`files::ErrorKind::Named`] `vehicle`, with the vehicle file's error.
pub type ControllerConfigError = FileError;

/// The side-slip guard F_yc = −K_p β − K_d β̇ when |β| ≥ β_th and β β̇ > 0 (3.4, 4.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SideSlipGuard {
    /// K_p [N/rad].
    pub kp: f64,
    /// K_d [N s/rad].
    pub kd: f64,
    /// β_th is (10 − 7 V_0²/40²) degrees at this V_0 (C.2) [m/s].
    pub threshold_reference_speed: f64,
}

impl SideSlipGuard {
    /// β_threshold \[rad\].
    pub fn threshold(&self) -> f64 {
        let v = self.threshold_reference_speed;
        (10.0 - 7.0 * v * v / (40.0 * 40.0)).max(0.5).to_radians()
    }
}

/// The yaw-rate reference r_ref = δ V/(L + K_us V²) (3.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Limit |r_ref| to 0.85 μ g/V, as stability controllers do (off in the thesis).
    pub friction_limit: bool,
    /// μ of that limit.
    pub friction: f64,
}

/// Actuator limits (not in the thesis; a real car has them, SPEC section 5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Front steering correction and rear steering angle bound \[deg\].
    pub steer_deg: f64,
    /// Motor torque bound per wheel [N m].
    pub wheel_torque: f64,
    /// Friction share of the torque bound: |T_i| ≤ this · μ N_i R with the measured load.
    pub friction_torque_share: f64,
    /// Active suspension force bound \[N\].
    pub suspension_force: f64,
}

/// The actuator limits in the units the controllers use, shared by all of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorLimits {
    /// Steering correction and rear steer bound \[rad\].
    pub steer: f64,
    /// Motor torque bound per wheel [N m].
    pub wheel_torque: f64,
    /// μ times the friction share: |T_i| ≤ this · N_i R.
    pub friction: f64,
    /// Suspension force bound \[N\].
    pub suspension_force: f64,
}

impl ActuatorLimits {
    /// The limits of a controller file.
    pub fn new(c: &ControllerConfig) -> Self {
        Self {
            steer: c.limits.steer_deg.to_radians(),
            wheel_torque: c.limits.wheel_torque,
            friction: c.limits.friction_torque_share * c.reference.friction,
            suspension_force: c.limits.suspension_force,
        }
    }

    /// The torque bound of a wheel carrying `load` \[N\] with radius `radius` \[m\]: the motor's,
    /// or what friction can transmit if that is less [N m].
    pub fn torque(&self, load: f64, radius: f64) -> f64 {
        self.wheel_torque
            .min(self.friction * load.max(0.0) * radius)
    }
}

/// One group of elements of θ: initial value, projection bound and tolerance, rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    /// θ(0).
    pub init: f64,
    /// θ_max (C.2/C.3's `v_*`).
    pub bound: f64,
    /// ε, dimensionless (C.2/C.3's `E_*` is ε θ_max: a tenth of the bound).
    pub tolerance: f64,
    /// γ (C.2/C.3's `gamma_*`).
    pub rate: f64,
}

impl Group {
    /// The projection bound of the group.
    pub fn projection(&self) -> ProjectionBound {
        ProjectionBound {
            bound: self.bound,
            tolerance: self.tolerance,
        }
    }
}

/// The groups of θ's elements (SPEC section 5's table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Groups {
    /// Each wheel's traction per F_c.
    pub traction_per_force: Group,
    /// Each wheel's traction per yaw moment (the sign follows the wheel's side).
    pub traction_per_moment: Group,
    /// Front steering correction per yaw moment.
    pub front_steer_per_moment: Group,
    /// Rear steering per yaw moment.
    pub rear_steer_per_moment: Group,
    /// Front steering correction per lateral force.
    pub front_steer_per_lateral: Group,
    /// Rear steering per lateral force.
    pub rear_steer_per_lateral: Group,
    /// Suspension forces per roll moment (14-DOF).
    pub suspension_per_roll: Group,
    /// Suspension forces per pitch moment (14-DOF).
    pub suspension_per_pitch: Group,
    /// Every other element.
    pub other: Group,
}

/// The adaptive allocation's settings: the reference model A_m, the Lyapunov weight Q, whether
/// θ adapts, the load floor of B_n(t), the known loop delay and θ's groups.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Adaptive {
    /// A_m = am · I (C.2/C.3: −1e7).
    pub am: f64,
    /// Q = q · I of the Lyapunov equation (2e7 gives C.2's P = I with A_m = −1e7 I).
    pub q: f64,
    /// Adapt θ (false freezes θ at its initial value: the comparator "no adaptation").
    pub adapt: bool,
    /// Floor of the tire loads in B_n(t), as a fraction of the static load (14-DOF).
    pub load_floor_fraction: f64,
    /// The loop's known dead time \[s\] (sensor plus actuator delay, a whole number of control
    /// periods; 0 by default, as in the thesis): the adaptive law then pairs the allocation
    /// error with the virtual control of the command that caused it, that many periods older.
    #[serde(default)]
    pub loop_delay: f64,
    /// Initial value, projection bound, tolerance and rate of each group of θ's elements.
    pub groups: Groups,
}

/// How the baseline steers the rear wheels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RearSteerLaw {
    /// The zero-side-slip gain K_s(V) of (4.20).
    ZeroSideSlip,
    /// A fixed ratio δ_r = K δ_f.
    Fixed,
}

/// The baseline controller (sections 3.3, 4.4.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// How the rear wheels are steered: the zero-side-slip gain or a fixed ratio.
    pub rear_steer: RearSteerLaw,
    /// K of the fixed law δ_r = K δ_f, within ±1 (used only with the fixed law).
    pub fixed_ratio: f64,
    /// PI on pitch for the active suspension (4.22) [N/rad].
    pub pitch: PiGains,
    /// PI on roll (4.22) [N/rad].
    pub roll: PiGains,
}

/// The contents of a controller file (`controllers/*.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// A name for reports.
    pub name: String,
    /// The controller's own model of the car (it may differ from the plant's truth), relative
    /// to the controller file.
    pub vehicle: PathBuf,
    /// Control period \[s\].
    pub period: f64,
    /// Traction PI F_c = PI(F_in − F) (3.1, 4.1) [-].
    pub traction: PiGains,
    /// Yaw PI M = PI(r_ref − r) (3.3, 4.2) [N m s/rad].
    pub yaw: PiGains,
    /// PI on β added to M_z in the 14-DOF chapter (4.2) [N m/rad]; zero gains disable it.
    pub side_slip: PiGains,
    /// The side-slip guard (3.4, 4.4).
    pub side_slip_guard: SideSlipGuard,
    /// Yaw-rate reference options.
    pub reference: Reference,
    /// Roll moment correction M_x = −PI(φ) (4.3) [N m/rad].
    pub roll: PiGains,
    /// Pitch moment correction M_y = −PI(θ) (4.3) [N m/rad].
    pub pitch: PiGains,
    /// Actuator limits, in the file's units (degrees for the steering).
    pub limits: Limits,
    /// The adaptive allocation's reference model, adaptation and θ's groups.
    pub adaptive: Adaptive,
    /// The baseline controller's rear-steer law and active-suspension PIs.
    pub baseline: Baseline,
}

/// A loaded controller file with its vehicle model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoadedController {
    /// The controller file, parsed and validated.
    pub config: ControllerConfig,
    /// The controller's model of the car.
    pub model: VehicleParams,
}

/// `value / unit` when it is a whole number (within 1e-9 relative, for decimal times such as
/// 0.003 s over 0.0005 s), else `None`. Delays, periods and durations that must be whole
/// numbers of steps or periods are checked with it.
///
/// ```
/// use controller::config::whole_multiple;
/// assert_eq!(whole_multiple(0.003, 0.0005), Some(6));
/// assert_eq!(whole_multiple(0.0015, 0.001), None);
/// assert_eq!(whole_multiple(0.0, 0.001), Some(0));
/// ```
pub fn whole_multiple(value: f64, unit: f64) -> Option<u64> {
    let n = value / unit;
    (n.is_finite() && n >= 0.0 && (n - n.round()).abs() <= 1e-9 * n.max(1.0))
        .then(|| n.round() as u64)
}

/// The plausible range of a setting: inclusive bounds and the unit, for messages.
type Range = (f64, f64, &'static str);

// Plausibility ranges of the controller file's numbers: generous, to refuse what no controller
// has (a typo, 1e308, a subnormal, a sign slip), not to judge a tuning. The thesis' own values
// (C.2, C.3) lie well inside.

/// The control period: 1 µs (a 1 MHz loop) to the 0.1 s the plant's step may reach; 1 ms in
/// both files.
const PERIOD: Range = (1e-6, 0.1, "s");
/// PI and side-slip guard gains and integral limits, ≥ 0: the largest in the files is 4e5
/// (pitch); 1e9 N m per radian is a thousand times a car's roll stiffness.
const GAIN: Range = (0.0, 1e9, "");
/// The side-slip guard's reference speed V_0: road speeds, 16-17 m/s in the files.
const SPEED: Range = (0.0, 100.0, "m/s");
/// μ of the reference's friction limit: wet ice 0.05 to racing slicks 2, with margin.
const FRICTION: Range = (1e-2, 5.0, "");
/// The steering limit: 5° in the files; 30° is the whole road-wheel range of a car.
const STEER_DEG: Range = (1e-3, 30.0, "deg");
/// A wheel motor's torque: 1500 N m in the files; a truck's wheel takes some 1e4.
const WHEEL_TORQUE: Range = (1e-3, 1e6, "N m");
/// The share of μ N R a wheel's torque may use: 1 in the files.
const FRICTION_SHARE: Range = (1e-3, 10.0, "");
/// The active suspension's force: 3 kN in the files; a truck's axle carries 1e5 N.
const SUSPENSION_FORCE: Range = (1e-3, 1e7, "N");
/// A_m = am I: C.2/C.3's −1e7 (P = I with q = 2e7); negative (stable), its magnitude within
/// 1e-6 to 1e9 so that P = q/(2|am|) stays far from overflow and underflow.
const AM: Range = (-1e9, -1e-6, "");
/// Q = q I: C.2/C.3's 2e7.
const Q: Range = (1e-6, 1e9, "");
/// The load floor of B_n(t) as a fraction of the static load: 0.3 in the files.
const LOAD_FLOOR: Range = (1e-3, 1.0, "");
/// θ_max: the groups' bounds in the files span 1e-18 (the `other` elements, zero in effect)
/// to 0.5 (traction per force).
const GROUP_BOUND: Range = (1e-30, 1e9, "");
/// ε, the projection's dimensionless tolerance: 0.053 to 0.2 in the files.
const TOLERANCE: Range = (1e-3, 10.0, "");
/// γ, the adaptation rate, ≥ 0: 1e-9 to 10 in the files.
const RATE: Range = (0.0, 1e9, "");

impl ControllerConfig {
    /// The loop delay of `adaptive.loop_delay` in control periods.
    pub fn loop_delay_periods(&self) -> u64 {
        (self.adaptive.loop_delay / self.period).round() as u64
    }

    /// Reads a controller file and its vehicle model file (each at most
    /// [`plant::params::MAX_INPUT_FILE_BYTES`]).
    pub fn from_file(path: impl AsRef<Path>) -> Result<LoadedController, ControllerConfigError> {
        let path = path.as_ref();
        let text = files::read(FileKind::Controller, path)?;
        let config = Self::from_toml_str(&text, &path.display().to_string())?;
        let vehicle = path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&config.vehicle);
        let model = VehicleParams::from_file(&vehicle)
            .map_err(|source| FileError::named(FileKind::Controller, path, "vehicle", source))?;
        Ok(LoadedController { config, model })
    }

    /// Parses and validates a controller file's text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ControllerConfigError> {
        let c: ControllerConfig = files::parse(FileKind::Controller, Path::new(file), text)?;
        c.validate()
            .map_err(|e| FileError::invalid(FileKind::Controller, file, e))?;
        Ok(c)
    }

    fn validate(&self) -> Result<(), FieldError> {
        let range = |field: &str, v: f64, (min, max, unit): Range| {
            in_range(field, v, min, max, unit).map(|_| ())
        };
        let pi = |name: &str, g: &PiGains| {
            range(&format!("{name}.kp"), g.kp, GAIN)?;
            range(&format!("{name}.ki"), g.ki, GAIN)?;
            range(&format!("{name}.integral_limit"), g.integral_limit, GAIN)
        };
        // In the file's order, so that the first wrong field is the one named.
        range("period", self.period, PERIOD)?;
        pi("traction", &self.traction)?;
        pi("yaw", &self.yaw)?;
        pi("side_slip", &self.side_slip)?;
        range("side_slip_guard.kp", self.side_slip_guard.kp, GAIN)?;
        range("side_slip_guard.kd", self.side_slip_guard.kd, GAIN)?;
        range(
            "side_slip_guard.threshold_reference_speed",
            self.side_slip_guard.threshold_reference_speed,
            SPEED,
        )?;
        range("reference.friction", self.reference.friction, FRICTION)?;
        pi("roll", &self.roll)?;
        pi("pitch", &self.pitch)?;
        range("limits.steer_deg", self.limits.steer_deg, STEER_DEG)?;
        range(
            "limits.wheel_torque",
            self.limits.wheel_torque,
            WHEEL_TORQUE,
        )?;
        range(
            "limits.friction_torque_share",
            self.limits.friction_torque_share,
            FRICTION_SHARE,
        )?;
        range(
            "limits.suspension_force",
            self.limits.suspension_force,
            SUSPENSION_FORCE,
        )?;
        let a = &self.adaptive;
        if !(a.am.is_finite() && a.am < 0.0) {
            return Err(FieldError::new(
                "adaptive.am",
                format!(
                    "A_m = am I must be stable: am must be negative, got {}",
                    a.am
                ),
            ));
        }
        range("adaptive.am", a.am, AM)?;
        range("adaptive.q", a.q, Q)?;
        range(
            "adaptive.load_floor_fraction",
            a.load_floor_fraction,
            LOAD_FLOOR,
        )?;
        if !(a.loop_delay.is_finite() && (0.0..=1.0).contains(&a.loop_delay))
            || whole_multiple(a.loop_delay, self.period).is_none()
        {
            return Err(FieldError::new(
                "adaptive.loop_delay",
                format!(
                    "must be a delay from 0 to 1 s and a whole number of control periods of {} \
                     s, got {}",
                    self.period, a.loop_delay
                ),
            ));
        }
        let g = &a.groups;
        for (name, group) in [
            ("traction_per_force", &g.traction_per_force),
            ("traction_per_moment", &g.traction_per_moment),
            ("front_steer_per_moment", &g.front_steer_per_moment),
            ("rear_steer_per_moment", &g.rear_steer_per_moment),
            ("front_steer_per_lateral", &g.front_steer_per_lateral),
            ("rear_steer_per_lateral", &g.rear_steer_per_lateral),
            ("suspension_per_roll", &g.suspension_per_roll),
            ("suspension_per_pitch", &g.suspension_per_pitch),
            ("other", &g.other),
        ] {
            let f = |k: &str| format!("adaptive.groups.{name}.{k}");
            range(&f("bound"), group.bound, GROUP_BOUND)?;
            range(&f("tolerance"), group.tolerance, TOLERANCE)?;
            range(&f("rate"), group.rate, RATE)?;
            if !(group.init.is_finite() && group.init.abs() <= group.bound) {
                return Err(FieldError::new(
                    f("init"),
                    format!(
                        "must lie within ±bound ({}), got {}",
                        group.bound, group.init
                    ),
                ));
            }
        }
        if !self.baseline.fixed_ratio.is_finite() || self.baseline.fixed_ratio.abs() > 1.0 {
            return Err(FieldError::new(
                "baseline.fixed_ratio",
                format!("must be within ±1, got {}", self.baseline.fixed_ratio),
            ));
        }
        pi("baseline.pitch", &self.baseline.pitch)?;
        pi("baseline.roll", &self.baseline.roll)?;
        Ok(())
    }
}
