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

use serde::{Deserialize, Serialize};
use std::path::Path;

/// Why a vehicle parameter file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    /// The file could not be read.
    #[error("{file}: cannot read the vehicle file: {source}")]
    Io {
        /// The file named by the user.
        file: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not valid TOML, has an unknown key, a missing key or a value of the wrong type.
    #[error("{file}: {message}")]
    Parse {
        /// The file named by the user.
        file: String,
        /// The TOML parser's message, which names the key and shows the line.
        message: String,
    },
    /// A value is physically impossible.
    #[error("{file}: field `{field}`: {reason}")]
    Invalid {
        /// The file named by the user.
        file: String,
        /// The dotted path of the field, as written in the file.
        field: String,
        /// What is wrong with it and what is allowed.
        reason: String,
    },
}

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

/// The tire models: the linear tire (3-DOF, linearized 14-DOF) and the two magic-formula
/// curves (14-DOF).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tire {
    /// Linear tire of the 3-DOF and the linearized 14-DOF model.
    pub linear: LinearTire,
    /// Longitudinal magic formula (1989 form, C.4).
    pub longitudinal: LongitudinalMf,
    /// Lateral magic formula (MF 5.2 form, C.5).
    pub lateral: LateralMf,
}

/// Linear tire: forces proportional to slip and load (2.20, 2.46), saturated in the 3-DOF model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearTire {
    /// C_αf: front lateral force per unit load per radian [1/rad] (45000/N_f in C.1).
    pub front_cornering: f64,
    /// C_αr: rear lateral force per unit load per radian [1/rad] (37590/N_r in C.1).
    pub rear_cornering: f64,
    /// C_λ: longitudinal force per unit load per unit slip [-].
    pub longitudinal: f64,
    /// μ: friction coefficient that saturates the 3-DOF model's lateral force at μ N.
    pub friction: f64,
}

impl LinearTire {
    /// C_α of wheel i [1/rad].
    pub fn cornering(&self, i: usize) -> f64 {
        if i < 2 {
            self.front_cornering
        } else {
            self.rear_cornering
        }
    }
}

/// Coefficients b0..b12 of the longitudinal magic formula (C.4): F_z in kN, slip in percent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct LongitudinalMf {
    pub b0: f64,
    pub b1: f64,
    pub b2: f64,
    pub b3: f64,
    pub b4: f64,
    pub b5: f64,
    pub b6: f64,
    pub b7: f64,
    pub b8: f64,
    pub b9: f64,
    pub b10: f64,
    pub b11: f64,
    pub b12: f64,
}

/// Coefficients of the lateral magic formula (C.5, MF 5.2 form, camber 0, no shifts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LateralMf {
    /// F_z0: nominal load \[N\].
    pub nominal_load: f64,
    /// pcy1: shape factor.
    pub pcy1: f64,
    /// pdy1: peak friction at nominal load.
    pub pdy1: f64,
    /// pdy2: variation of peak friction with load.
    pub pdy2: f64,
    /// pey1: curvature at nominal load (used only with `curvature = "mf52"`).
    pub pey1: f64,
    /// pey2: variation of curvature with load (used only with `curvature = "mf52"`).
    pub pey2: f64,
    /// pey3: asymmetry of the curvature (used only with `curvature = "mf52"`).
    pub pey3: f64,
    /// pky1: maximum cornering stiffness over F_z0 (its magnitude is used).
    pub pky1: f64,
    /// pky2: load (over F_z0) at which the cornering stiffness peaks.
    pub pky2: f64,
    /// Curvature E: `"zero"` as every thesis curve (C.5 multiplies E by the zero camber), or
    /// `"mf52"`, E = (pey1 + pey2 df)(1 − pey3 sgn α).
    pub curvature: Curvature,
}

/// Which curvature factor E the lateral magic formula uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Curvature {
    /// E = 0: the odd curve the thesis plots.
    Zero,
    /// MF 5.2's asymmetric curvature.
    Mf52,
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

impl VehicleParams {
    /// Reads and validates a vehicle file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ParamsError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ParamsError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_toml_str(&text, &file)
    }

    /// Parses and validates vehicle parameters; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ParamsError> {
        let p: VehicleParams = toml::from_str(text).map_err(|e| ParamsError::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        p.validate()
            .map_err(|(field, reason)| ParamsError::Invalid {
                file: file.to_string(),
                field,
                reason,
            })?;
        Ok(p)
    }

    /// Checks that every value is physically possible; returns the field and the reason.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let positive = [
            ("mass.sprung", self.mass.sprung),
            ("mass.unsprung", self.mass.unsprung),
            ("inertia.roll", self.inertia.roll),
            ("inertia.pitch", self.inertia.pitch),
            ("inertia.yaw", self.inertia.yaw),
            ("inertia.wheel", self.inertia.wheel),
            ("geometry.cg_to_front_axle", self.geometry.cg_to_front_axle),
            ("geometry.wheelbase", self.geometry.wheelbase),
            ("geometry.track", self.geometry.track),
            ("geometry.cg_height", self.geometry.cg_height),
            ("geometry.wheel_radius", self.geometry.wheel_radius),
            ("environment.gravity", self.environment.gravity),
            ("suspension.front_spring", self.suspension.front_spring),
            ("suspension.rear_spring", self.suspension.rear_spring),
            (
                "suspension.front_tire_stiffness",
                self.suspension.front_tire_stiffness,
            ),
            (
                "suspension.rear_tire_stiffness",
                self.suspension.rear_tire_stiffness,
            ),
            (
                "tire.linear.front_cornering",
                self.tire.linear.front_cornering,
            ),
            (
                "tire.linear.rear_cornering",
                self.tire.linear.rear_cornering,
            ),
            ("tire.linear.longitudinal", self.tire.linear.longitudinal),
            ("tire.linear.friction", self.tire.linear.friction),
            ("tire.lateral.nominal_load", self.tire.lateral.nominal_load),
            ("tire.lateral.pcy1", self.tire.lateral.pcy1),
            ("tire.lateral.pky2", self.tire.lateral.pky2),
            ("tire.longitudinal.b0", self.tire.longitudinal.b0),
            ("low_speed.slip_speed", self.low_speed.slip_speed),
            (
                "low_speed.slip_angle_speed",
                self.low_speed.slip_angle_speed,
            ),
            ("low_speed.wheel_speed", self.low_speed.wheel_speed),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err((
                    field.into(),
                    format!("must be a positive finite number, got {v}"),
                ));
            }
        }
        let non_negative = [
            ("environment.air_density", self.environment.air_density),
            ("aero.drag_coefficient", self.aero.drag_coefficient),
            ("aero.frontal_area", self.aero.frontal_area),
            ("suspension.front_damper", self.suspension.front_damper),
            ("suspension.rear_damper", self.suspension.rear_damper),
            ("rolling_resistance.f0", self.rolling_resistance.f0),
            ("rolling_resistance.f1", self.rolling_resistance.f1),
            ("rolling_resistance.f2", self.rolling_resistance.f2),
            ("rolling_resistance.linear", self.rolling_resistance.linear),
            (
                "low_speed.max_brake_torque",
                self.low_speed.max_brake_torque,
            ),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err((
                    field.into(),
                    format!("must be zero or positive and finite, got {v}"),
                ));
            }
        }
        let g = &self.geometry;
        if g.cg_to_front_axle >= g.wheelbase {
            return Err((
                "geometry.cg_to_front_axle".into(),
                format!(
                    "the centre of gravity must lie between the axles: a = {} m must be less than \
                     the wheelbase L = {} m",
                    g.cg_to_front_axle, g.wheelbase
                ),
            ));
        }
        if !(self.environment.road_slope.is_finite() && self.environment.road_slope.abs() < 0.5) {
            return Err((
                "environment.road_slope".into(),
                format!(
                    "must be a slope in radians within ±0.5, got {}",
                    self.environment.road_slope
                ),
            ));
        }
        let mf = &self.tire.longitudinal;
        let all_lon = [
            mf.b0, mf.b1, mf.b2, mf.b3, mf.b4, mf.b5, mf.b6, mf.b7, mf.b8, mf.b9, mf.b10, mf.b11,
            mf.b12,
        ];
        if let Some(k) = all_lon.iter().position(|v| !v.is_finite()) {
            return Err((format!("tire.longitudinal.b{k}"), "must be finite".into()));
        }
        let lat = &self.tire.lateral;
        for (field, v) in [
            ("tire.lateral.pdy1", lat.pdy1),
            ("tire.lateral.pdy2", lat.pdy2),
            ("tire.lateral.pey1", lat.pey1),
            ("tire.lateral.pey2", lat.pey2),
            ("tire.lateral.pey3", lat.pey3),
            ("tire.lateral.pky1", lat.pky1),
        ] {
            if !v.is_finite() {
                return Err((field.into(), "must be finite".into()));
            }
        }
        if lat.pky1 == 0.0 {
            return Err((
                "tire.lateral.pky1".into(),
                "must not be zero (no cornering stiffness)".into(),
            ));
        }
        // The tire must make force at the static loads: a peak that is not positive there means
        // the coefficients are wrong (for example a sign slip in b1/b2 or pdy1).
        for (i, n) in self.static_loads().iter().enumerate() {
            let fz_kn = n / 1000.0;
            if (mf.b1 * fz_kn + mf.b2) * fz_kn <= 0.0 {
                return Err((
                    "tire.longitudinal.b1".into(),
                    format!(
                        "peak longitudinal force (b1 Fz + b2) Fz is not positive at the static load of wheel {} ({n:.0} N)",
                        i + 1
                    ),
                ));
            }
            let df = (n - lat.nominal_load) / lat.nominal_load;
            if lat.pdy1 + lat.pdy2 * df <= 0.0 {
                return Err((
                    "tire.lateral.pdy1".into(),
                    format!(
                        "lateral friction pdy1 + pdy2 df is not positive at the static load of wheel {} ({n:.0} N)",
                        i + 1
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
