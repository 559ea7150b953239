//! A discrete PI law with a clamped integrator, the building block of the virtual control laws
//! (3.1, 3.3, 4.1-4.3).

use serde::{Deserialize, Serialize};

/// Gains of a PI law u = K_p e + K_i ∫e dt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PiGains {
    /// K_p.
    pub kp: f64,
    /// K_i [1/s].
    pub ki: f64,
    /// Bound of the integral term's contribution |K_i ∫e| (anti-windup); in the output's units.
    pub integral_limit: f64,
}

/// A PI law with its integrator state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pi {
    gains: PiGains,
    integral: f64,
}

impl Pi {
    /// A PI law with a zero integrator.
    pub fn new(gains: PiGains) -> Self {
        Self {
            gains,
            integral: 0.0,
        }
    }

    /// The output for error `e` over a period `dt` (the integrator advances by forward Euler,
    /// and its contribution is clamped to the integral limit).
    pub fn update(&mut self, e: f64, dt: f64) -> f64 {
        let g = self.gains;
        if g.ki != 0.0 {
            let limit = g.integral_limit / g.ki.abs();
            self.integral = (self.integral + e * dt).clamp(-limit, limit);
        }
        g.kp * e + g.ki * self.integral
    }

    /// Forgets the integral.
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }
}
