//! The scalar results of a run: where the car ended, how hard it was pushed (side slip, yaw rate,
//! accelerations, roll, pitch) and how close the tires came to their limits.
//!
//! The extremes are taken over every plant step, not only over the rows written to the trace,
//! and include the initial state. Nothing here depends on the wall clock, so a summary is the same
//! bit for bit on every run of the same scenario; the wall time goes to `timing.json`.
//!
//! # Examples
//! ```
//! use simulation::record::summary::Extremes;
//! let mut e = Extremes::default();
//! let mut truth = plant::TruthState::default();
//! truth.state[plant::signals::idx::VX] = 15.0;
//! truth.tires.fz = [3000.0, 3100.0, 2000.0, 2500.0];
//! e.observe(&truth);
//! assert_eq!(e.min_tire_load, 2000.0);
//! assert_eq!(e.min_tire_load_wheel, 3);
//! ```

use plant::TruthState;
use plant::signals::{WHEELS, idx};
use serde::{Deserialize, Serialize};

/// Running extremes of a run, updated at every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    /// Steps observed (the initial state counts).
    pub samples: u64,
    /// max |β| \[rad\].
    pub max_abs_side_slip: f64,
    /// max |r| [rad/s].
    pub max_abs_yaw_rate: f64,
    /// max |a_x| [m/s²].
    pub max_abs_longitudinal_acceleration: f64,
    /// max |a_y| [m/s²].
    pub max_abs_lateral_acceleration: f64,
    /// max |φ| \[rad\].
    pub max_abs_roll: f64,
    /// max |θ| \[rad\].
    pub max_abs_pitch: f64,
    /// max |Y| \[m\].
    pub max_abs_lateral_position: f64,
    /// min √(V_x² + V_y²) [m/s].
    pub min_speed: f64,
    /// max √(V_x² + V_y²) [m/s].
    pub max_speed: f64,
    /// min N_i over all wheels \[N\].
    pub min_tire_load: f64,
    /// Wheel (1-4) of the smallest load.
    pub min_tire_load_wheel: usize,
    /// max N_i over all wheels \[N\].
    pub max_tire_load: f64,
    /// Wheel (1-4) of the largest load.
    pub max_tire_load_wheel: usize,
    /// max |κ_i| [-].
    pub max_abs_slip_ratio: f64,
    /// max |α_i| \[rad\].
    pub max_abs_slip_angle: f64,
    /// max |δ_i| that acted \[rad\].
    pub max_abs_steer: f64,
    /// Path length of the centre of gravity, the sum of the straight segments between steps
    /// \[m\].
    pub distance: f64,
    last_position: Option<(f64, f64)>,
}

impl Default for Extremes {
    fn default() -> Self {
        Self {
            samples: 0,
            max_abs_side_slip: 0.0,
            max_abs_yaw_rate: 0.0,
            max_abs_longitudinal_acceleration: 0.0,
            max_abs_lateral_acceleration: 0.0,
            max_abs_roll: 0.0,
            max_abs_pitch: 0.0,
            max_abs_lateral_position: 0.0,
            min_speed: f64::INFINITY,
            max_speed: 0.0,
            min_tire_load: f64::INFINITY,
            min_tire_load_wheel: 0,
            max_tire_load: f64::NEG_INFINITY,
            max_tire_load_wheel: 0,
            max_abs_slip_ratio: 0.0,
            max_abs_slip_angle: 0.0,
            max_abs_steer: 0.0,
            distance: 0.0,
            last_position: None,
        }
    }
}

fn raise(max: &mut f64, v: f64) {
    // `max` drops NaN; the plant stops on non-finite states, and a NaN force would show in the
    // trace.
    *max = max.max(v.abs());
}

impl Extremes {
    /// Takes one step's truth into account.
    pub fn observe(&mut self, t: &TruthState) {
        let s = &t.state;
        self.samples += 1;
        raise(&mut self.max_abs_side_slip, t.side_slip());
        raise(&mut self.max_abs_yaw_rate, s[idx::R]);
        raise(&mut self.max_abs_longitudinal_acceleration, t.tires.ax);
        raise(&mut self.max_abs_lateral_acceleration, t.tires.ay);
        raise(&mut self.max_abs_roll, s[idx::PHI]);
        raise(&mut self.max_abs_pitch, s[idx::THETA]);
        raise(&mut self.max_abs_lateral_position, s[idx::Y]);
        let speed = s[idx::VX].hypot(s[idx::VY]);
        self.min_speed = self.min_speed.min(speed);
        self.max_speed = self.max_speed.max(speed);
        for i in 0..WHEELS {
            let fz = t.tires.fz[i];
            if fz < self.min_tire_load {
                self.min_tire_load = fz;
                self.min_tire_load_wheel = i + 1;
            }
            if fz > self.max_tire_load {
                self.max_tire_load = fz;
                self.max_tire_load_wheel = i + 1;
            }
            raise(&mut self.max_abs_slip_ratio, t.tires.slip_ratio[i]);
            raise(&mut self.max_abs_slip_angle, t.tires.slip_angle[i]);
            raise(&mut self.max_abs_steer, t.steer[i]);
        }
        let position = (s[idx::X], s[idx::Y]);
        if let Some((x, y)) = self.last_position {
            self.distance += (position.0 - x).hypot(position.1 - y);
        }
        self.last_position = Some(position);
    }
}

/// `summary.json`: what a run was and what came of it. Angles in degrees where the key says
/// `_deg`, SI units otherwise. Read back by the tools that read a run's outcome from its files
/// (the real-time study).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// The model (`three_dof`, `fourteen_dof`, `linear_three_dof`, `linear_fourteen_dof`).
    pub model: String,
    /// The tire law (`magic_formula` or `linear`).
    pub tire_model: String,
    /// The vehicle's name (from its file).
    pub vehicle: String,
    /// Plant step \[s\].
    pub step: f64,
    /// RK4 sub-steps per plant step.
    pub sub_steps: u32,
    /// Planned simulated time \[s\].
    pub duration: f64,
    /// Planned number of plant steps.
    pub steps: u64,
    /// Plant steps that completed.
    pub steps_completed: u64,
    /// Rows written to `trace.csv` (without the header).
    pub trace_rows: u64,
    /// Whether every planned step completed and every output was written.
    pub completed: bool,
    /// Why the run stopped early, or `null`.
    pub error: Option<String>,
    /// Initial forward speed [m/s].
    pub initial_speed: f64,
    /// Simulated time of the last state \[s\].
    pub final_time: f64,
    /// √(V_x² + V_y²) at the end [m/s].
    pub final_speed: f64,
    /// V_x at the end [m/s].
    pub final_vx: f64,
    /// X at the end \[m\].
    pub final_x: f64,
    /// Y at the end \[m\].
    pub final_y: f64,
    /// ψ at the end \[deg\].
    pub final_yaw_deg: f64,
    /// Path length of the centre of gravity \[m\].
    pub distance: f64,
    /// min √(V_x² + V_y²) over the run [m/s].
    pub min_speed: f64,
    /// max √(V_x² + V_y²) over the run [m/s].
    pub max_speed: f64,
    /// max |Y| \[m\].
    pub max_abs_lateral_position: f64,
    /// max |β| \[deg\].
    pub max_abs_side_slip_deg: f64,
    /// max |r| [rad/s].
    pub max_abs_yaw_rate: f64,
    /// max |a_x| [m/s²].
    pub max_abs_longitudinal_acceleration: f64,
    /// max |a_y| [m/s²].
    pub max_abs_lateral_acceleration: f64,
    /// max |φ| \[deg\].
    pub max_abs_roll_deg: f64,
    /// max |θ| \[deg\].
    pub max_abs_pitch_deg: f64,
    /// max |δ_i| that acted \[deg\].
    pub max_abs_steer_deg: f64,
    /// max |κ_i| over all wheels [-].
    pub max_abs_slip_ratio: f64,
    /// max |α_i| over all wheels \[deg\].
    pub max_abs_slip_angle_deg: f64,
    /// min N_i over all wheels and steps \[N\].
    pub min_tire_load: f64,
    /// Wheel (1 FL, 2 FR, 3 RL, 4 RR) of `min_tire_load`.
    pub min_tire_load_wheel: usize,
    /// max N_i over all wheels and steps \[N\].
    pub max_tire_load: f64,
    /// Wheel of `max_tire_load`.
    pub max_tire_load_wheel: usize,
    /// Whether a wheel left the ground (a load of 0 N) at some step.
    pub wheel_lift: bool,
    /// The controller (`adaptive`, `baseline`, `none`, or a comparator: `adaptive_frozen`,
    /// `wls`, `baseline_fixed`).
    pub controller: String,
    /// The controller file, or `null`.
    pub controller_file: Option<String>,
    /// Whether the controller's θ adapted (`false` for a frozen θ and for controllers without).
    pub adaptation: bool,
    /// |β| above 15° at any time, or the heading more than 45° off the reference.
    pub spun: bool,
    /// √(mean (r − r_ref)²) over the run [rad/s].
    pub yaw_rate_rms_error: f64,
    /// max |offset from the driver's reference path| \[m\] (see `closed_loop`).
    pub max_lateral_deviation_m: f64,
    /// max |ψ − ψ_ref| \[deg\].
    pub max_abs_heading_error_deg: f64,
    /// Whether the car stayed clear of the obstacle; `null` without one.
    pub obstacle_cleared: Option<bool>,
    /// ‖θ‖ at the end (0 without θ).
    pub final_theta_norm: f64,
    /// Events that acted.
    pub events_applied: usize,
    /// Simulated sensor delay \[s\] (0 without).
    pub sensor_delay_s: f64,
    /// Simulated actuator delay \[s\] (0 without).
    pub actuator_delay_s: f64,
    /// Largest extra sensor delay of the jitter \[s\] (0 without).
    pub sensor_jitter_s: f64,
    /// Largest extra actuator delay of the jitter \[s\] (0 without).
    pub actuator_jitter_s: f64,
    /// In a real-time run and its replay: what the wall clock decided, from the command log
    /// (the delays of the commands that acted, the overruns); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub command_timing: Option<crate::realtime::CommandTimingSummary>,
}

/// The closed-loop part of a summary.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopFacts {
    /// The controller's name ([`controller::ControllerKind::name`]).
    pub controller: String,
    /// The controller file's path, `None` without one.
    pub controller_file: Option<String>,
    /// Whether θ adapted.
    pub adaptation: bool,
    /// Whether the car spun ([`crate::tracker::Tracker::spun`]).
    pub spun: bool,
    /// Yaw-rate RMS error [rad/s].
    pub yaw_rate_rms_error: f64,
    /// Max lateral deviation \[m\].
    pub max_lateral_deviation_m: f64,
    /// max |ψ − ψ_ref| \[rad\] (the summary gives it in degrees).
    pub max_abs_heading_error: f64,
    /// Whether the car stayed clear of the obstacle; `None` without one.
    pub obstacle_cleared: Option<bool>,
    /// ‖θ‖ at the end of the run (0 without θ).
    pub final_theta_norm: f64,
    /// How many of the scenario's events acted.
    pub events_applied: usize,
    /// The simulated delays.
    pub delay: crate::scenario::Delay,
}

/// What a summary is made of besides the extremes.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFacts {
    /// The scenario's name.
    pub scenario: String,
    /// The model's name.
    pub model: &'static str,
    /// The tire law's name.
    pub tire_model: &'static str,
    /// The vehicle's name.
    pub vehicle: String,
    /// Plant step \[s\].
    pub step: f64,
    /// RK4 sub-steps.
    pub sub_steps: u32,
    /// Planned duration \[s\].
    pub duration: f64,
    /// Planned steps.
    pub steps: u64,
    /// Initial speed [m/s].
    pub initial_speed: f64,
}

impl Summary {
    /// The first numeric field that is not finite (JSON writes NaN and infinities as `null`,
    /// which is how they are found; the fields that may be `null` on purpose are skipped).
    pub fn first_non_finite(&self) -> Option<String> {
        let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(self) else {
            return None;
        };
        const MAY_BE_NULL: [&str; 3] = ["error", "controller_file", "obstacle_cleared"];
        fields
            .into_iter()
            .find(|(k, v)| v.is_null() && !MAY_BE_NULL.contains(&k.as_str()))
            .map(|(k, _)| k)
    }

    /// The summary of a run that reached `last` after `steps_completed` steps.
    pub fn new(
        facts: &RunFacts,
        extremes: &Extremes,
        last: &TruthState,
        steps_completed: u64,
        trace_rows: u64,
        error: Option<String>,
        closed: &LoopFacts,
    ) -> Self {
        let s = &last.state;
        let e = extremes;
        Self {
            scenario: facts.scenario.clone(),
            model: facts.model.to_string(),
            tire_model: facts.tire_model.to_string(),
            vehicle: facts.vehicle.clone(),
            step: facts.step,
            sub_steps: facts.sub_steps,
            duration: facts.duration,
            steps: facts.steps,
            steps_completed,
            trace_rows,
            completed: error.is_none() && steps_completed == facts.steps,
            error,
            initial_speed: facts.initial_speed,
            final_time: last.time,
            final_speed: s[idx::VX].hypot(s[idx::VY]),
            final_vx: s[idx::VX],
            final_x: s[idx::X],
            final_y: s[idx::Y],
            final_yaw_deg: s[idx::YAW].to_degrees(),
            distance: e.distance,
            min_speed: e.min_speed,
            max_speed: e.max_speed,
            max_abs_lateral_position: e.max_abs_lateral_position,
            max_abs_side_slip_deg: e.max_abs_side_slip.to_degrees(),
            max_abs_yaw_rate: e.max_abs_yaw_rate,
            max_abs_longitudinal_acceleration: e.max_abs_longitudinal_acceleration,
            max_abs_lateral_acceleration: e.max_abs_lateral_acceleration,
            max_abs_roll_deg: e.max_abs_roll.to_degrees(),
            max_abs_pitch_deg: e.max_abs_pitch.to_degrees(),
            max_abs_steer_deg: e.max_abs_steer.to_degrees(),
            max_abs_slip_ratio: e.max_abs_slip_ratio,
            max_abs_slip_angle_deg: e.max_abs_slip_angle.to_degrees(),
            min_tire_load: e.min_tire_load,
            min_tire_load_wheel: e.min_tire_load_wheel,
            max_tire_load: e.max_tire_load,
            max_tire_load_wheel: e.max_tire_load_wheel,
            wheel_lift: e.min_tire_load <= 0.0,
            controller: closed.controller.clone(),
            controller_file: closed.controller_file.clone(),
            adaptation: closed.adaptation,
            spun: closed.spun,
            yaw_rate_rms_error: closed.yaw_rate_rms_error,
            max_lateral_deviation_m: closed.max_lateral_deviation_m,
            max_abs_heading_error_deg: closed.max_abs_heading_error.to_degrees(),
            obstacle_cleared: closed.obstacle_cleared,
            final_theta_norm: closed.final_theta_norm,
            events_applied: closed.events_applied,
            sensor_delay_s: closed.delay.sensor,
            actuator_delay_s: closed.delay.actuator,
            sensor_jitter_s: closed.delay.sensor_jitter,
            actuator_jitter_s: closed.delay.actuator_jitter,
            command_timing: None,
        }
    }
}
