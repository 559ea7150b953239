//! Today's 14-DOF step as it was before issue 13 (commit 1ebe908), kept as the bench's
//! reference: the derivative of `fourteen_dof.rs`, the magic formula and combined slip of
//! `tire.rs`, the RK4 of `integrate.rs` and the 14-DOF path of `Plant::step` (actuation, RK4,
//! range check, the output evaluation), copied unchanged but for names. `benches/step.rs` times
//! it beside the plant's step in the same run, and `tests/reference.rs` checks that the plant's
//! model agrees with it (tire curves within 1e-9 of their peak, derivatives, trajectories).
#![allow(dead_code, missing_docs)]

use plant::model::{Actuation, regularised_sign, slip_ratio, wheel_velocity};
use plant::params::{Curvature, LateralMf, LongitudinalMf, Tire};
use plant::signals::{PlantInput, STATE_LEN, TireState, WHEELS, idx};
use plant::{TireModel, VehicleParams};

pub const MIN_COEFFICIENT_LOAD: f64 = 1.0;

/// `model::slip_angle` as it was (glibc's atan2).
#[inline]
pub fn slip_angle(v_wx: f64, v_wy: f64, v_alpha_min: f64) -> f64 {
    -v_wy.atan2(v_wx.abs().max(v_alpha_min))
}

/// `Actuation::set_steer` as it was (glibc's sincos).
pub fn set_steer(u: &mut Actuation, steer: [f64; WHEELS]) {
    u.steer = steer;
    for i in 0..WHEELS {
        let (s, c) = steer[i].sin_cos();
        u.sin_steer[i] = s;
        u.cos_steer[i] = c;
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TireForce {
    pub longitudinal: f64,
    pub lateral: f64,
}

#[derive(Debug, Clone, Copy)]
pub struct MagicFormula<'a> {
    lon: &'a LongitudinalMf,
    lat: &'a LateralMf,
}

#[derive(Debug, Clone, Copy)]
pub struct LongitudinalCurve {
    b: f64,
    c: f64,
    d: f64,
    e: f64,
    sh: f64,
    sv: f64,
    scale: f64,
}

#[derive(Debug, Clone, Copy)]
pub struct LateralCurve {
    b: f64,
    c: f64,
    d: f64,
    e_pos: f64,
    e_neg: f64,
    scale: f64,
}

impl<'a> MagicFormula<'a> {
    pub fn new(tire: &'a Tire) -> Self {
        Self {
            lon: &tire.longitudinal,
            lat: &tire.lateral,
        }
    }

    pub fn longitudinal_curve(&self, fz: f64) -> LongitudinalCurve {
        let p = self.lon;
        let load = fz.max(MIN_COEFFICIENT_LOAD);
        let scale = fz.max(0.0) / load;
        let f = load / 1000.0;
        let c = p.b0;
        let d = (p.b1 * f + p.b2) * f;
        let bcd = (p.b3 * f * f + p.b4 * f) * (-p.b5 * f).exp();
        LongitudinalCurve {
            b: bcd / (c * d),
            c,
            d,
            e: p.b6 * f * f + p.b7 * f + p.b8,
            sh: p.b9 * f + p.b10,
            sv: p.b11 * f + p.b12,
            scale,
        }
    }

    pub fn lateral_curve(&self, fz: f64) -> LateralCurve {
        let p = self.lat;
        let load = fz.max(MIN_COEFFICIENT_LOAD);
        let scale = fz.max(0.0) / load;
        let fz0 = p.nominal_load;
        let df = (load - fz0) / fz0;
        let c = p.pcy1;
        let d = (p.pdy1 + p.pdy2 * df) * load;
        let q = load / (p.pky2 * fz0);
        let k = p.pky1.abs() * fz0 * (2.0 * q / (1.0 + q * q));
        let (e_pos, e_neg) = match p.curvature {
            Curvature::Zero => (0.0, 0.0),
            Curvature::Mf52 => {
                let e0 = p.pey1 + p.pey2 * df;
                (
                    (e0 * (1.0 - p.pey3)).min(1.0),
                    (e0 * (1.0 + p.pey3)).min(1.0),
                )
            }
        };
        LateralCurve {
            b: k / (c * d),
            c,
            d,
            e_pos,
            e_neg,
            scale,
        }
    }

    pub fn force(&self, kappa: f64, alpha: f64, fz: f64) -> TireForce {
        if fz <= 0.0 {
            return TireForce::default();
        }
        let lon = self.longitudinal_curve(fz);
        let lat = self.lateral_curve(fz);
        combined(&lon, &lat, kappa, alpha)
    }
}

pub fn combined(lon: &LongitudinalCurve, lat: &LateralCurve, kappa: f64, alpha: f64) -> TireForce {
    let (kx, dx) = (lon.slope(), lon.peak());
    let (ky, dy) = (lat.slope(), lat.peak());
    if dx <= 0.0 || dy <= 0.0 {
        return TireForce::default();
    }
    let sx = kx * kappa / dx;
    let sy = ky * alpha / dy;
    let s = (sx * sx + sy * sy).sqrt();
    if s < 1e-12 {
        return TireForce {
            longitudinal: kx * kappa,
            lateral: ky * alpha,
        };
    }
    let fx = (sx.abs() / s) * lon.force((s * dx / kx).copysign(kappa));
    let fy = (sy.abs() / s) * lat.force((s * dy / ky).copysign(alpha));
    TireForce {
        longitudinal: fx,
        lateral: fy,
    }
}

impl LongitudinalCurve {
    #[inline]
    pub fn force(&self, kappa: f64) -> f64 {
        let k = 100.0 * kappa + self.sh;
        let phi = (1.0 - self.e) * k + (self.e / self.b) * (self.b * k).atan();
        self.scale * (self.d * (self.c * (self.b * phi).atan()).sin() + self.sv)
    }
    pub fn peak(&self) -> f64 {
        self.scale * (self.d + self.sv)
    }
    pub fn slope(&self) -> f64 {
        self.scale * self.b * self.c * self.d * 100.0
    }
}

impl LateralCurve {
    #[inline]
    pub fn force(&self, alpha: f64) -> f64 {
        let e = if alpha >= 0.0 { self.e_pos } else { self.e_neg };
        let ba = self.b * alpha;
        let arg = if e == 0.0 {
            ba
        } else {
            ba - e * (ba - ba.atan())
        };
        self.scale * self.d * (self.c * arg.atan()).sin()
    }
    pub fn peak(&self) -> f64 {
        self.scale * self.d
    }
    pub fn slope(&self) -> f64 {
        self.scale * self.b * self.c * self.d
    }
}

#[inline]
pub fn linear_force(c_lambda: f64, c_alpha: f64, kappa: f64, alpha: f64, fz: f64) -> TireForce {
    let n = fz.max(0.0);
    TireForce {
        longitudinal: c_lambda * kappa * n,
        lateral: c_alpha * alpha * n,
    }
}

/// The 14-DOF model as it was.
#[derive(Debug, Clone)]
pub struct FourteenDof {
    p: VehicleParams,
    tire_model: TireModel,
    static_loads: [f64; WHEELS],
    pub grip: [[f64; 2]; WHEELS],
}

impl FourteenDof {
    pub fn new(p: &VehicleParams, tire_model: TireModel) -> Self {
        Self {
            p: p.clone(),
            tire_model,
            static_loads: p.static_loads(),
            grip: [[1.0; 2]; WHEELS],
        }
    }

    pub fn rolling_state(&self, speed: f64) -> [f64; STATE_LEN] {
        let mut x = [0.0; STATE_LEN];
        x[idx::VX] = speed;
        for i in 0..WHEELS {
            x[idx::OMEGA + i] = speed / self.p.geometry.wheel_radius;
        }
        x
    }

    #[inline]
    pub fn tire_load(&self, i: usize, zu: f64, zr: f64) -> f64 {
        (self.static_loads[i] + self.p.suspension.tire_stiffness(i) * (zr - zu)).max(0.0)
    }

    pub fn derivative(
        &self,
        x: &[f64; STATE_LEN],
        u: &Actuation,
        dx: &mut [f64; STATE_LEN],
        tires: &mut TireState,
    ) {
        let p = &self.p;
        let geo = &p.geometry;
        let (yaw, vx, vy, r) = (x[idx::YAW], x[idx::VX], x[idx::VY], x[idx::R]);
        let (zd, theta, thetad, phi, phid) = (
            x[idx::ZD],
            x[idx::THETA],
            x[idx::THETAD],
            x[idx::PHI],
            x[idx::PHID],
        );
        let m = p.mass.sprung;
        let total = p.total_mass();
        let radius = geo.wheel_radius;
        let mf = MagicFormula::new(&p.tire);
        let low = &p.low_speed;

        let (sin_theta, cos_theta) = theta.sin_cos();
        let (sin_phi, cos_phi) = phi.sin_cos();

        let (mut sum_x, mut sum_y, mut moment) = (0.0, 0.0, 0.0);
        let mut wheel_accel = [0.0; WHEELS];
        let mut suspension = [0.0; WHEELS];
        for i in 0..WHEELS {
            let (xi, yi) = (geo.x(i), geo.y(i));
            let zu = x[idx::ZU + i];
            let zud = x[idx::ZUD + i];
            let omega = x[idx::OMEGA + i];

            let n = self.tire_load(i, zu, u.road_height[i]);
            let (c, s) = (u.cos_steer[i], u.sin_steer[i]);
            let (v_wx, v_wy) = wheel_velocity(vx, vy, r, xi, yi, c, s);
            let kappa = slip_ratio(omega * radius, v_wx, low.slip_speed);
            let alpha = slip_angle(v_wx, v_wy, low.slip_angle_speed);
            let (force, rolling) = match self.tire_model {
                TireModel::MagicFormula => (
                    mf.force(kappa, alpha, n),
                    n * p.rolling_resistance.coefficient(v_wx.abs()),
                ),
                TireModel::Linear => (
                    linear_force(
                        p.tire.linear.longitudinal,
                        p.tire.linear.cornering(i),
                        kappa,
                        alpha,
                        n,
                    ),
                    n * p.rolling_resistance.linear,
                ),
            };
            let fx = force.longitudinal * self.grip[i][0];
            let fy = force.lateral * self.grip[i][1];

            let bx = fx * c - fy * s;
            let by = fx * s + fy * c;
            sum_x += bx;
            sum_y += by;
            moment += xi * by - yi * bx;

            let sign = regularised_sign(omega, low.wheel_speed);
            wheel_accel[i] = (u.wheel_torque[i]
                - u.brake_torque[i] * sign
                - radius * fx
                - radius * rolling * sign)
                / p.inertia.wheel;

            let zc = x[idx::Z] - xi * sin_theta + yi * sin_phi;
            let zcd = zd - xi * cos_theta * thetad + yi * cos_phi * phid;
            suspension[i] = p.suspension.spring(i) * (zu - zc)
                + p.suspension.damper(i) * (zud - zcd)
                + u.suspension_force[i];
            dx[idx::ZU + i] = zud;
            dx[idx::ZUD + i] = (-suspension[i] + (n - self.static_loads[i])) / p.mass.unsprung;
            dx[idx::OMEGA + i] = wheel_accel[i];

            tires.fx[i] = fx;
            tires.fy[i] = fy;
            tires.fz[i] = n;
            tires.slip_ratio[i] = kappa;
            tires.slip_angle[i] = alpha;
        }

        let drag = 0.5
            * p.environment.air_density
            * p.aero.drag_coefficient
            * p.aero.frontal_area
            * vx
            * vx.abs();
        let grade = total * p.environment.gravity * p.environment.road_slope.sin();
        let ax = (sum_x - drag - grade) / total;
        let ay = sum_y / total;

        let (sin_yaw, cos_yaw) = yaw.sin_cos();
        dx[idx::X] = vx * cos_yaw - vy * sin_yaw;
        dx[idx::Y] = vx * sin_yaw + vy * cos_yaw;
        dx[idx::YAW] = r;
        dx[idx::VX] = ax + vy * r;
        dx[idx::VY] = ay - vx * r;
        dx[idx::R] = moment / p.inertia.yaw;

        let h = geo.cg_height;
        let mut heave = 0.0;
        let mut pitch = 0.0;
        let mut roll = 0.0;
        for (i, f) in suspension.iter().enumerate() {
            heave += f;
            pitch -= geo.x(i) * f;
            roll += geo.y(i) * f;
        }
        dx[idx::Z] = zd;
        dx[idx::ZD] = heave / m;
        dx[idx::THETA] = thetad;
        dx[idx::THETAD] = (pitch - m * ax * h) / p.inertia.pitch;
        dx[idx::PHI] = phid;
        dx[idx::PHID] = (roll + m * ay * h) / p.inertia.roll;

        tires.ax = ax;
        tires.ay = ay;
        tires.yaw_acceleration = dx[idx::R];
        tires.roll_acceleration = dx[idx::PHID];
        tires.pitch_acceleration = dx[idx::THETAD];
    }
}

/// The RK4 of `integrate.rs` (one sub-step, the plant's default), with its finiteness check.
fn rk4(model: &FourteenDof, x: &mut [f64; STATE_LEN], u: &Actuation, h: f64) -> bool {
    const N: usize = STATE_LEN;
    let mut tires = TireState::default();
    let mut k1 = [0.0; N];
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let mut xs = [0.0; N];
    model.derivative(x, u, &mut k1, &mut tires);
    for i in 0..N {
        xs[i] = x[i] + 0.5 * h * k1[i];
    }
    let mut scratch = TireState::default();
    model.derivative(&xs, u, &mut k2, &mut scratch);
    for i in 0..N {
        xs[i] = x[i] + 0.5 * h * k2[i];
    }
    model.derivative(&xs, u, &mut k3, &mut scratch);
    for i in 0..N {
        xs[i] = x[i] + h * k3[i];
    }
    model.derivative(&xs, u, &mut k4, &mut scratch);
    for i in 0..N {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    x.iter().all(|v| v.is_finite())
}

/// The ranges of `Plant::step`'s check.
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

/// The 14-DOF path of `Plant::step` as it was: healthy actuators, in-wheel motors.
#[derive(Debug, Clone)]
pub struct Plant {
    pub model: FourteenDof,
    pub x: [f64; STATE_LEN],
    pub actuation: Actuation,
    pub tires: TireState,
    step: f64,
    max_brake: f64,
}

impl Plant {
    pub fn new(p: &VehicleParams, tire_model: TireModel, speed: f64, step: f64) -> Self {
        let model = FourteenDof::new(p, tire_model);
        let x = model.rolling_state(speed);
        let mut plant = Self {
            model,
            x,
            actuation: Actuation::default(),
            tires: TireState::default(),
            step,
            max_brake: p.low_speed.max_brake_torque,
        };
        set_steer(&mut plant.actuation, [0.0; WHEELS]);
        plant.refresh_outputs();
        plant
    }

    fn refresh_outputs(&mut self) {
        self.model.derivative(
            &self.x,
            &self.actuation,
            &mut [0.0; STATE_LEN],
            &mut self.tires,
        );
    }

    /// One step; `false` if the state turned non-finite or left its range (state restored).
    pub fn step(&mut self, input: &PlantInput) -> bool {
        let before_state = self.x;
        let before_actuation = self.actuation;
        let mut steer = [0.0; WHEELS];
        for i in 0..WHEELS {
            steer[i] = input.steer[i] * 1.0;
            let drive = input.wheel_torque[i] + input.central_torque * 0.25;
            self.actuation.wheel_torque[i] = drive * 1.0;
            self.actuation.brake_torque[i] = input.brake_torque[i].clamp(0.0, self.max_brake);
            self.actuation.suspension_force[i] = input.suspension_force[i] * 1.0;
            self.actuation.road_height[i] = input.road_height[i];
        }
        set_steer(&mut self.actuation, steer);
        let ok = rk4(&self.model, &mut self.x, &self.actuation, self.step)
            && (0..STATE_LEN).all(|i| self.x[i].abs() <= range_of(i));
        if !ok {
            self.actuation = before_actuation;
            self.x = before_state;
            self.refresh_outputs();
            return false;
        }
        self.refresh_outputs();
        true
    }
}
