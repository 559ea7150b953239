//! Vehicle parameters (Table 2.1 and Appendix C.1 of the thesis, SPEC section 2), read from TOML.
//!
//! Every number of the models is here and configurable; nothing physical is hard-coded in the
//! model code. A file is rejected, with an error that names the file and the field, when it has
//! an unknown key (a typo must not fall back silently to a default) or an impossible value
//! (a non-positive mass, `a >= L`, a negative stiffness...).
//!
//! # Examples
//! ```
//! let p = plant::VehicleParams::from_toml_str(
//!     include_str!("../../vehicles/thesis.toml"), "thesis.toml").unwrap();
//! assert_eq!(p.mass.sprung, 1300.0);
//! assert!((p.geometry.b() - 1.446).abs() < 1e-12);
//! ```

use files::{FieldError, FileError, FileKind};
use serde::{Deserialize, Serialize};
use std::path::Path;

// The tire's parameters live with the tire model; a vehicle file names them here.
pub use crate::tire::{Curvature, LateralMf, LinearTire, LongitudinalMf, Tire};

/// Why a vehicle parameter file could not be used: the input files' one error
/// ([`files::FileError`], of kind [`files::FileKind::Vehicle`]).
pub type ParamsError = FileError;

/// All parameters of one vehicle. Units are SI; each field's doc names the thesis' symbol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// A name for reports.
    pub name: String,
    /// m and m_u \[kg\].
    pub mass: Mass,
    /// I_x, I_y, I_z and I_w \[kg m²\].
    pub inertia: Inertia,
    /// a, L, w, h and R \[m\].
    pub geometry: Geometry,
    /// The steering gear between the steering wheel and the front road wheels.
    pub steering: SteeringGear,
    /// Gravity, air and road.
    pub environment: Environment,
    /// C_d and A_f of the aerodynamic drag.
    pub aero: Aero,
    /// Springs and dampers of the vertical model.
    pub suspension: Suspension,
    /// Tire models: linear (3-DOF, linearized 14-DOF) and magic formula (14-DOF).
    pub tire: Tire,
    /// Rolling resistance (2.37, 2.49).
    pub rolling_resistance: RollingResistance,
    /// How the drive torque reaches the wheels.
    pub powertrain: Powertrain,
    /// Regularisations that keep the models well-posed near standstill (SPEC section 4).
    pub low_speed: LowSpeed,
}

/// The body's mass and each corner's unsprung mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mass {
    /// m: sprung (body) mass \[kg\]. The 3-DOF model moves m; the 14-DOF model moves m + 4 m_u.
    pub sprung: f64,
    /// m_u: unsprung mass of each corner \[kg\].
    pub unsprung: f64,
}

/// Moments of inertia of the body (roll, pitch), of the car (yaw) and of one wheel (spin).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inertia {
    /// I_x: roll inertia of the body [kg m²].
    pub roll: f64,
    /// I_y: pitch inertia of the body [kg m²].
    pub pitch: f64,
    /// I_z: yaw inertia of the car [kg m²].
    pub yaw: f64,
    /// I_w: spin inertia of one wheel [kg m²].
    pub wheel: f64,
}

/// Where the centre of gravity and the wheels are, and the wheel size; all in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// a: distance from the centre of gravity to the front axle \[m\].
    pub cg_to_front_axle: f64,
    /// L: wheelbase \[m\]; b = L − a.
    pub wheelbase: f64,
    /// w: track width \[m\].
    pub track: f64,
    /// h: height of the centre of gravity \[m\].
    pub cg_height: f64,
    /// R: wheel radius \[m\].
    pub wheel_radius: f64,
}

impl Geometry {
    /// a: distance from the centre of gravity to the front axle \[m\] (`cg_to_front_axle`).
    pub fn a(&self) -> f64 {
        self.cg_to_front_axle
    }
    /// b = L − a \[m\].
    pub fn b(&self) -> f64 {
        self.wheelbase - self.cg_to_front_axle
    }
    /// Longitudinal position x_i of contact point i in the body frame \[m\] (a, a, −b, −b).
    pub fn x(&self, i: usize) -> f64 {
        if i < 2 { self.a() } else { -self.b() }
    }
    /// Lateral position y_i of contact point i in the body frame \[m\] (+w/2 left, −w/2 right).
    pub fn y(&self, i: usize) -> f64 {
        if i.is_multiple_of(2) {
            0.5 * self.track
        } else {
            -0.5 * self.track
        }
    }
}

/// The steering gear: how the driver's steering-wheel angle becomes the front road-wheel angle.
///
/// The thesis gives no steering ratio (its car is Amesim iCar's generic one, and its manoeuvres
/// are written as road-wheel angles); the bundled files take 16, the middle of the 14-18:1 of
/// passenger cars' rack-and-pinion gears (Gillespie, *Fundamentals of Vehicle Dynamics*, 1992,
/// ch. 8: "typically 15-20:1" for cars; electric racks of mid-size cars 14-16:1). It matters only
/// where a manoeuvre is given at the steering wheel (FMVSS 126's sine with dwell, `supervisor
/// esc`): the models steer the road wheels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteeringGear {
    /// i_s: steering-wheel angle over front road-wheel angle [-], constant (no speed-dependent
    /// or variable-ratio rack, no compliance).
    pub ratio: f64,
    /// |δ̇_3|, |δ̇_4| at most this [rad/s]: the rear-steer actuators' slew rate (optional; absent,
    /// as in the thesis, the rear wheels take each commanded angle within the step).
    ///
    /// The plant moves each rear road-wheel angle towards the commanded one (after the
    /// actuator's effectiveness) by at most this rate times the step. Only the rear: the front
    /// road-wheel angle is the driver's and the allocator's correction summed, and the plant
    /// cannot tell which part is the actuator's. Not written when absent, so a file without it
    /// resolves to the same bytes as before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rear_rate_limit: Option<f64>,
}

impl SteeringGear {
    /// The front road-wheel angle δ of a steering-wheel angle δ_SW: δ_SW / i_s (any unit).
    pub fn road_wheel(&self, steering_wheel: f64) -> f64 {
        steering_wheel / self.ratio
    }
    /// The steering-wheel angle δ_SW of a front road-wheel angle δ: i_s δ (any unit).
    pub fn steering_wheel(&self, road_wheel: f64) -> f64 {
        road_wheel * self.ratio
    }
}

/// Gravity, air and road.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// g [m/s²].
    pub gravity: f64,
    /// ρ: air density [kg/m³].
    pub air_density: f64,
    /// Q: road slope \[rad\], positive uphill.
    pub road_slope: f64,
}

/// Aerodynamic drag ½ ρ C_d A_f V².
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aero {
    /// C_d [-].
    pub drag_coefficient: f64,
    /// A_f \[m²\].
    pub frontal_area: f64,
}

/// Suspension springs and dampers, tire vertical stiffness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suspension {
    /// k_sf [N/m].
    pub front_spring: f64,
    /// k_sr [N/m].
    pub rear_spring: f64,
    /// c_sf [N s/m].
    pub front_damper: f64,
    /// c_sr [N s/m].
    pub rear_damper: f64,
    /// k_uf: vertical stiffness of a front tire [N/m].
    pub front_tire_stiffness: f64,
    /// k_ur: vertical stiffness of a rear tire [N/m].
    pub rear_tire_stiffness: f64,
}

impl Suspension {
    /// Spring rate of corner i [N/m].
    pub fn spring(&self, i: usize) -> f64 {
        if i < 2 {
            self.front_spring
        } else {
            self.rear_spring
        }
    }
    /// Damper rate of corner i [N s/m].
    pub fn damper(&self, i: usize) -> f64 {
        if i < 2 {
            self.front_damper
        } else {
            self.rear_damper
        }
    }
    /// Tire vertical stiffness of corner i [N/m].
    pub fn tire_stiffness(&self, i: usize) -> f64 {
        if i < 2 {
            self.front_tire_stiffness
        } else {
            self.rear_tire_stiffness
        }
    }
}

/// Rolling resistance F_r = F_z (f0 + f1 (v/30) + f2 (v/30)⁴) (2.37); C_r for the linear model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollingResistance {
    /// f0 [-].
    pub f0: f64,
    /// f1 [-] (per 30 m/s).
    pub f1: f64,
    /// f2 [-] (per (30 m/s)⁴).
    pub f2: f64,
    /// C_r: the linear model's coefficient (2.49) [-].
    pub linear: f64,
}

impl RollingResistance {
    /// Rolling resistance coefficient at wheel speed `v` [m/s] (2.37).
    pub fn coefficient(&self, v: f64) -> f64 {
        let s = v / 30.0;
        let s2 = s * s;
        self.f0 + self.f1 * s + self.f2 * s2 * s2
    }
}

/// How the drive torque reaches the wheels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields, tag = "kind")]
pub enum Powertrain {
    /// One motor per wheel: each wheel gets its own torque T_i (what the allocator needs).
    InWheel,
    /// A central motor through open differentials (2.33-2.35): T_1 = T_2 = T_m/2 on the driven
    /// axle, or, for `both`, a quarter of T_m on each wheel (two open differentials and an open
    /// centre differential).
    OpenDifferential {
        /// Which axle the motor drives.
        driven_axle: DrivenAxle,
    },
}

/// Driven axle of a central motor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DrivenAxle {
    /// Wheels 1 and 2.
    Front,
    /// Wheels 3 and 4.
    Rear,
    /// All four wheels.
    Both,
}

impl Powertrain {
    /// Share of the central motor torque that wheel i receives.
    pub fn share(&self, i: usize) -> f64 {
        match self {
            Powertrain::InWheel => 0.0,
            Powertrain::OpenDifferential { driven_axle } => match (driven_axle, i < 2) {
                (DrivenAxle::Both, _) => 0.25,
                (DrivenAxle::Front, true) | (DrivenAxle::Rear, false) => 0.5,
                _ => 0.0,
            },
        }
    }
}

/// Regularisations near standstill (SPEC section 4). They bound the stiffness of the slip and
/// brake dynamics, so they also bound the integration step (checked when a plant is built).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LowSpeed {
    /// v_min: floor of the longitudinal slip's denominator [m/s].
    pub slip_speed: f64,
    /// v_αmin: floor of the longitudinal velocity in the slip angle [m/s].
    pub slip_angle_speed: f64,
    /// ω_ε: wheel speed below which brake torque and rolling resistance fade out linearly
    /// (the regularised sign sat(ω/ω_ε)) [rad/s].
    pub wheel_speed: f64,
    /// The largest brake torque a wheel can apply [N m]; larger requests are clipped.
    pub max_brake_torque: f64,
}

// How an input file is read and a number checked, shared by the three kinds of file.
pub use files::{MAX_INPUT_FILE_BYTES, in_range, read_input_file, shown};

/// The plausible range of a physical quantity: inclusive bounds and the unit, for messages.
type Range = (f64, f64, &'static str);

// Plausibility ranges of the vehicle file's numbers. Each is generous, usually orders of
// magnitude around what road vehicles have, from a 1 kg model car to a 100 t truck: the point is
// to refuse what no vehicle has (a typo, a unit slip, 1e308, a subnormal), not to judge a design.
// A range that starts above zero does so because the models divide by the value.

/// m: the thesis car is 1300 kg; a 1 kg model car to a 100 t road train.
const MASS: Range = (1.0, 1e5, "kg");
/// m_u per corner: 30 kg in the thesis, 10 g (a model car) to 10 t (a loaded truck axle end).
const UNSPRUNG_MASS: Range = (1e-2, 1e4, "kg");
/// I_x, I_y, I_z: passenger cars have 250-5000 kg m², a model car about 1e-2, a truck 1e5-1e6.
const BODY_INERTIA: Range = (1e-3, 1e7, "kg m^2");
/// I_w: a car's wheel 0.5-3 kg m², a truck's about 30, a mining truck's some hundreds, a model
/// car's 1e-5.
const WHEEL_INERTIA: Range = (1e-5, 1e3, "kg m^2");
/// a: from a model car's centimetres to a long bus's metres (and less than L, checked apart).
const CG_TO_FRONT_AXLE: Range = (1e-2, 20.0, "m");
/// L: a model car's wheelbase is 0.1-0.3 m, a car's 2.5-3, a long bus's 7-8.
const WHEELBASE: Range = (0.1, 20.0, "m");
/// w: 1.6 m in the thesis; 0.1 m (a model car) to 10 m (beyond a mining truck's 6-7 m).
const TRACK: Range = (0.1, 10.0, "m");
/// h: a race car's 0.25 m, a truck's 2 m; 1 cm to 5 m.
const CG_HEIGHT: Range = (1e-2, 5.0, "m");
/// R: a scooter's 0.1 m to a mining truck's 2 m (a 4 m tire).
const WHEEL_RADIUS: Range = (0.05, 2.0, "m");
/// i_s: a go-kart's or a race car's direct 1-10:1, cars' 14-20:1, trucks' and buses' 20-30:1;
/// 1 to 50.
const STEERING_RATIO: Range = (1.0, 50.0, "");
/// |δ̇_rear|: electromechanical rear-steer actuators move their few degrees of travel in tenths
/// of a second (some tens of °/s, 0.5-1 rad/s); 1e-3 rad/s (a full 5° in a minute and a half) to
/// 100 rad/s (faster than one 0.5 ms step could show for any travel a car has).
const STEER_RATE: Range = (1e-3, 100.0, "rad/s");
/// g: the Moon's 1.6, the Earth's 9.81, Jupiter's 24.8 m/s².
const GRAVITY: Range = (0.1, 100.0, "m/s^2");
/// ρ: vacuum (0), sea level 1.2, the surface of Venus 65 kg/m³.
const AIR_DENSITY: Range = (0.0, 100.0, "kg/m^3");
/// C_d: cars 0.2-0.4, trucks 0.6-1, a flat plate 1.2, a parachute about 2.
const DRAG: Range = (0.0, 5.0, "");
/// A_f: cars 2-2.5 m², trucks about 10 m², a mining truck some 50 m².
const FRONTAL_AREA: Range = (0.0, 100.0, "m^2");
/// k_s: a car's 1e4-1e5 N/m, a truck's 1e6; a model car's some hundreds.
const SPRING: Range = (10.0, 1e8, "N/m");
/// c_s: a car's 1e3-5e3 N s/m, a truck's up to 5e4; 0 is an undamped suspension.
const DAMPER: Range = (0.0, 1e7, "N s/m");
/// k_u: a car tire's 2e5 N/m, a truck tire's 1e6-2e6, a model car's 1e3.
const TIRE_STIFFNESS: Range = (100.0, 1e9, "N/m");
/// C_α per unit load: 10-20 /rad for car tires (0.17-0.35 per degree).
const CORNERING: Range = (1e-2, 200.0, "1/rad");
/// C_λ per unit load: 10-50 for car tires (29.6 in the thesis).
const LONGITUDINAL_STIFFNESS: Range = (1e-2, 1000.0, "");
/// μ: wet ice about 0.05, dry asphalt 0.8-1.2, racing slicks 1.5-2; up to 5.
const FRICTION: Range = (1e-2, 5.0, "");
/// The magic formula's shape factors (b0 = C_x, pcy1 = C_y): 1.3-1.7 in every published set.
const SHAPE: Range = (1e-2, 10.0, "");
/// b1..b12 of the 1989 form (F_z in kN, slip in percent): the thesis' largest is b2 = 1225 N
/// per kN, published sets stay within some thousands.
const MF_COEFFICIENT: Range = (-1e5, 1e5, "");
/// b5, the stiffness' exponential decay with load per kN: −0.027 in the thesis; at ±1 the
/// stiffness changes by a factor e per kN already.
const MF_DECAY: Range = (-1.0, 1.0, "1/kN");
/// F_z0: a car tire's 3-5 kN, a truck tire's 30 kN; 1 N (a model car) to 1 MN.
const NOMINAL_LOAD: Range = (1.0, 1e6, "N");
/// pdy1, pdy2: peak friction about 1 and its variation with load about −0.2.
const MF_FRICTION: Range = (-100.0, 100.0, "");
/// pey1..3: curvature and its variations, of order 1-10 (pey3 is −10 in C.5).
const MF_CURVATURE: Range = (-1e3, 1e3, "");
/// |pky1|: the cornering stiffness over F_z0, 10-30 /rad for car tires (21.9 in C.5).
const MF_CORNERING: Range = (1e-2, 1e3, "");
/// pky2: the load (over F_z0) where the cornering stiffness peaks, 1.5-3 for car tires.
const MF_CORNERING_PEAK: Range = (1e-2, 100.0, "");
/// f0, f1, f2, C_r: a car tire's 0.01, sand's 0.3.
const ROLLING: Range = (0.0, 1.0, "");
/// v_min, v_αmin: the thesis' 2.5 and 0.5 m/s; a floor beyond road speeds means nothing.
const FLOOR_SPEED: Range = (1e-2, 100.0, "m/s");
/// ω_ε: 1 rad/s in the thesis; 1000 rad/s is a wheel at 330 m/s.
const FLOOR_WHEEL_SPEED: Range = (1e-3, 1e3, "rad/s");
/// A wheel's brake: a car's 2000-4000 N m, a truck's 2e4-5e4.
const BRAKE_TORQUE: Range = (0.0, 1e6, "N m");
/// The largest peak friction coefficient the magic formula may give at a static load: as μ.
const MAX_PEAK_FRICTION: f64 = 5.0;

impl VehicleParams {
    /// Reads and validates a vehicle file (at most [`MAX_INPUT_FILE_BYTES`]).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ParamsError> {
        let path = path.as_ref();
        let text = files::read(FileKind::Vehicle, path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates vehicle parameters; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ParamsError> {
        let p: VehicleParams = files::parse(FileKind::Vehicle, Path::new(file), text)?;
        p.validate()
            .map_err(|e| FileError::invalid(FileKind::Vehicle, file, e))?;
        Ok(p)
    }

    /// Every numeric field with its plausibility range, in the file's order.
    fn ranged_fields(&self) -> Vec<(&'static str, f64, Range)> {
        let (lin, lon, lat) = (
            &self.tire.linear,
            &self.tire.longitudinal,
            &self.tire.lateral,
        );
        let (s, rr, low) = (&self.suspension, &self.rolling_resistance, &self.low_speed);
        let mut fields = vec![
            ("mass.sprung", self.mass.sprung, MASS),
            ("mass.unsprung", self.mass.unsprung, UNSPRUNG_MASS),
            ("inertia.roll", self.inertia.roll, BODY_INERTIA),
            ("inertia.pitch", self.inertia.pitch, BODY_INERTIA),
            ("inertia.yaw", self.inertia.yaw, BODY_INERTIA),
            ("inertia.wheel", self.inertia.wheel, WHEEL_INERTIA),
            (
                "geometry.cg_to_front_axle",
                self.geometry.cg_to_front_axle,
                CG_TO_FRONT_AXLE,
            ),
            ("geometry.wheelbase", self.geometry.wheelbase, WHEELBASE),
            ("geometry.track", self.geometry.track, TRACK),
            ("geometry.cg_height", self.geometry.cg_height, CG_HEIGHT),
            (
                "geometry.wheel_radius",
                self.geometry.wheel_radius,
                WHEEL_RADIUS,
            ),
            ("steering.ratio", self.steering.ratio, STEERING_RATIO),
            ("environment.gravity", self.environment.gravity, GRAVITY),
            (
                "environment.air_density",
                self.environment.air_density,
                AIR_DENSITY,
            ),
            ("aero.drag_coefficient", self.aero.drag_coefficient, DRAG),
            ("aero.frontal_area", self.aero.frontal_area, FRONTAL_AREA),
            ("suspension.front_spring", s.front_spring, SPRING),
            ("suspension.rear_spring", s.rear_spring, SPRING),
            ("suspension.front_damper", s.front_damper, DAMPER),
            ("suspension.rear_damper", s.rear_damper, DAMPER),
            (
                "suspension.front_tire_stiffness",
                s.front_tire_stiffness,
                TIRE_STIFFNESS,
            ),
            (
                "suspension.rear_tire_stiffness",
                s.rear_tire_stiffness,
                TIRE_STIFFNESS,
            ),
            (
                "tire.linear.front_cornering",
                lin.front_cornering,
                CORNERING,
            ),
            ("tire.linear.rear_cornering", lin.rear_cornering, CORNERING),
            (
                "tire.linear.longitudinal",
                lin.longitudinal,
                LONGITUDINAL_STIFFNESS,
            ),
            ("tire.linear.friction", lin.friction, FRICTION),
            ("tire.longitudinal.b0", lon.b0, SHAPE),
            ("tire.longitudinal.b1", lon.b1, MF_COEFFICIENT),
            ("tire.longitudinal.b2", lon.b2, MF_COEFFICIENT),
            ("tire.longitudinal.b3", lon.b3, MF_COEFFICIENT),
            ("tire.longitudinal.b4", lon.b4, MF_COEFFICIENT),
            ("tire.longitudinal.b5", lon.b5, MF_DECAY),
            ("tire.longitudinal.b6", lon.b6, MF_COEFFICIENT),
            ("tire.longitudinal.b7", lon.b7, MF_COEFFICIENT),
            ("tire.longitudinal.b8", lon.b8, MF_COEFFICIENT),
            ("tire.longitudinal.b9", lon.b9, MF_COEFFICIENT),
            ("tire.longitudinal.b10", lon.b10, MF_COEFFICIENT),
            ("tire.longitudinal.b11", lon.b11, MF_COEFFICIENT),
            ("tire.longitudinal.b12", lon.b12, MF_COEFFICIENT),
            ("tire.lateral.nominal_load", lat.nominal_load, NOMINAL_LOAD),
            ("tire.lateral.pcy1", lat.pcy1, SHAPE),
            ("tire.lateral.pdy1", lat.pdy1, MF_FRICTION),
            ("tire.lateral.pdy2", lat.pdy2, MF_FRICTION),
            ("tire.lateral.pey1", lat.pey1, MF_CURVATURE),
            ("tire.lateral.pey2", lat.pey2, MF_CURVATURE),
            ("tire.lateral.pey3", lat.pey3, MF_CURVATURE),
            // Its magnitude is used: the range is checked on |pky1| below.
            ("tire.lateral.pky1", lat.pky1.abs(), MF_CORNERING),
            ("tire.lateral.pky2", lat.pky2, MF_CORNERING_PEAK),
            ("rolling_resistance.f0", rr.f0, ROLLING),
            ("rolling_resistance.f1", rr.f1, ROLLING),
            ("rolling_resistance.f2", rr.f2, ROLLING),
            ("rolling_resistance.linear", rr.linear, ROLLING),
            ("low_speed.slip_speed", low.slip_speed, FLOOR_SPEED),
            (
                "low_speed.slip_angle_speed",
                low.slip_angle_speed,
                FLOOR_SPEED,
            ),
            ("low_speed.wheel_speed", low.wheel_speed, FLOOR_WHEEL_SPEED),
            (
                "low_speed.max_brake_torque",
                low.max_brake_torque,
                BRAKE_TORQUE,
            ),
        ];
        if let Some(rate) = self.steering.rear_rate_limit {
            let at = fields
                .iter()
                .position(|f| f.0 == "steering.ratio")
                .map_or(0, |i| i + 1);
            fields.insert(at, ("steering.rear_rate_limit", rate, STEER_RATE));
        }
        fields
    }

    /// Checks that every value is physically plausible (docs/file-formats.md, "Vehicle parameter file
    /// reference" lists the ranges); the error names the field and the reason.
    ///
    /// Every number is checked against its own range first, in the file's order, so a wrong
    /// value is named itself rather than through a quantity derived from it (a gravity of 1e308
    /// is `environment.gravity`, not the tire that makes no sense at the loads it gives). Then
    /// what ties fields together: a < L and the tire curves at the static loads.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (field, v, (min, max, unit)) in self.ranged_fields() {
            if field == "tire.lateral.pky1" {
                // Checked on its magnitude; the message shows the value as written.
                if !(v >= min && v <= max) {
                    return Err(FieldError::new(
                        field,
                        format!(
                            "its magnitude (the cornering stiffness over F_z0) must be from {} \
                             to {}, got {}",
                            shown(min),
                            shown(max),
                            shown(self.tire.lateral.pky1)
                        ),
                    ));
                }
                continue;
            }
            in_range(field, v, min, max, unit)?;
        }
        let g = &self.geometry;
        if g.cg_to_front_axle >= g.wheelbase {
            return Err(FieldError::new(
                "geometry.cg_to_front_axle",
                format!(
                    "the centre of gravity must lie between the axles: a = {} m must be less than \
                     the wheelbase L = {} m",
                    g.cg_to_front_axle, g.wheelbase
                ),
            ));
        }
        if !(self.environment.road_slope.is_finite() && self.environment.road_slope.abs() < 0.5) {
            return Err(FieldError::new(
                "environment.road_slope",
                format!(
                    "must be a slope in radians within ±0.5, got {}",
                    self.environment.road_slope
                ),
            ));
        }
        let mf = &self.tire.longitudinal;
        let lat = &self.tire.lateral;
        let curves = crate::tire::MagicFormula::new(&self.tire);
        // The tire must make force at the static loads, and as the load grows under braking or
        // cornering (the load the plant's stability check takes, 1.25 times the largest): a
        // peak that is not positive there means the coefficients are wrong (for example a sign
        // slip in b1/b2 or pdy1), one above μ = 5 is no tire.
        let static_loads = self.static_loads();
        let largest = static_loads.iter().fold(0.0_f64, |a, &b| a.max(b));
        let loads = static_loads
            .iter()
            .enumerate()
            .map(|(i, &n)| (format!("the static load of wheel {}", i + 1), n))
            .chain([(
                "1.25 times the largest static load".to_string(),
                1.25 * largest,
            )]);
        for (at, n) in loads {
            let fz_kn = n / 1000.0;
            let peak = (mf.b1 * fz_kn + mf.b2) * fz_kn;
            if peak.is_nan() || peak <= 0.0 {
                return Err(FieldError::new(
                    "tire.longitudinal.b1",
                    format!(
                        "peak longitudinal force (b1 Fz + b2) Fz is not positive at {at} ({n:.0} N)"
                    ),
                ));
            }
            if peak > MAX_PEAK_FRICTION * n {
                return Err(FieldError::new(
                    "tire.longitudinal.b2",
                    format!(
                        "peak longitudinal force (b1 Fz + b2) Fz = {peak:.0} N at {at} ({n:.0} N) \
                         is a friction coefficient above {MAX_PEAK_FRICTION}"
                    ),
                ));
            }
            let slope = curves.longitudinal_curve(n).slope();
            if !(slope > 0.0 && slope.is_finite()) {
                return Err(FieldError::new(
                    "tire.longitudinal.b4",
                    format!(
                        "longitudinal slip stiffness (b3 Fz² + b4 Fz) e^(−b5 Fz) is not a positive \
                         finite number at {at} ({n:.0} N), got {}",
                        shown(slope)
                    ),
                ));
            }
            let df = (n - lat.nominal_load) / lat.nominal_load;
            let mu_y = lat.pdy1 + lat.pdy2 * df;
            if mu_y.is_nan() || mu_y <= 0.0 {
                return Err(FieldError::new(
                    "tire.lateral.pdy1",
                    format!("lateral friction pdy1 + pdy2 df is not positive at {at} ({n:.0} N)"),
                ));
            }
            if mu_y > MAX_PEAK_FRICTION {
                return Err(FieldError::new(
                    "tire.lateral.pdy1",
                    format!(
                        "lateral friction pdy1 + pdy2 df = {mu_y:.3} at {at} ({n:.0} N) is above \
                         {MAX_PEAK_FRICTION}"
                    ),
                ));
            }
        }
        Ok(())
    }
    /// b = L − a \[m\].
    pub fn b(&self) -> f64 {
        self.geometry.b()
    }

    /// m + 4 m_u: the mass the 14-DOF planar equations move \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.mass.sprung + 4.0 * self.mass.unsprung
    }

    /// Static corner loads of the 14-DOF model, N_f = m g b/(2L) + m_u g, N_r = m g a/(2L) + m_u g
    /// (C.1 lines 44-45), in wheel order \[N\]. They sum to (m + 4 m_u) g.
    pub fn static_loads(&self) -> [f64; 4] {
        let g = self.environment.gravity;
        let l = self.geometry.wheelbase;
        let nf = self.mass.sprung * g * self.b() / (2.0 * l) + self.mass.unsprung * g;
        let nr = self.mass.sprung * g * self.geometry.a() / (2.0 * l) + self.mass.unsprung * g;
        [nf, nf, nr, nr]
    }

    /// Static corner loads of the 3-DOF model (no unsprung masses) \[N\]: m g b/(2L) at the front
    /// wheels, m g a/(2L) at the rear.
    pub fn static_loads_three_dof(&self) -> [f64; 4] {
        let g = self.environment.gravity;
        let l = self.geometry.wheelbase;
        let nf = self.mass.sprung * g * self.b() / (2.0 * l);
        let nr = self.mass.sprung * g * self.geometry.a() / (2.0 * l);
        [nf, nf, nr, nr]
    }

    /// The thesis' vehicle (SPEC section 2), as in `vehicles/thesis.toml`.
    pub fn thesis() -> Self {
        Self::from_toml_str(
            include_str!("../../vehicles/thesis.toml"),
            "vehicles/thesis.toml",
        )
        .expect("the bundled thesis vehicle file is valid")
    }
}
