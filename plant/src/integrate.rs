//! A fixed-step fourth-order Runge-Kutta integrator with sub-steps.
//!
//! Deterministic to the bit: the same model, state, input and step give the same result on every
//! run (plain `f64` arithmetic in a fixed order, no threads, no fused operations chosen at run
//! time). It works on fixed-size arrays on the stack and allocates nothing.
//!
//! A state that turns non-finite stops the step with an error naming the state variable, so a
//! run ends with a clear message instead of a trace full of NaN.

use crate::model::{Actuation, VehicleModel};
use crate::signals::TireState;

/// A state variable turned non-finite during a step.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("state `{variable}` became {value} during the step")]
pub struct NonFiniteState {
    /// The state's name (see [`crate::signals::STATE_NAMES`]).
    pub variable: &'static str,
    /// The non-finite value.
    pub value: f64,
}

/// Advances `x` by `dt` seconds in `sub_steps` equal RK4 steps with the input held constant.
///
/// `tires` receives the forces of the last derivative evaluation's first stage; callers that
/// record call [`VehicleModel::derivative`] at the final state for consistent outputs.
pub fn rk4<M: VehicleModel<N>, const N: usize>(
    model: &M,
    x: &mut [f64; N],
    u: &Actuation,
    dt: f64,
    sub_steps: u32,
    tires: &mut TireState,
) -> Result<(), NonFiniteState> {
    rk4_from(model, x, u, dt, sub_steps, tires, None)
}

/// [`rk4`] given, optionally, the first stage's derivative f(x, u) already evaluated (the
/// plant's output evaluation at the end of the previous step is that derivative whenever the
/// input is held): the step then evaluates the model three times instead of four in its first
/// sub-step, with the same result to the bit. `tires` is then left as it was for that sub-step.
pub fn rk4_from<M: VehicleModel<N>, const N: usize>(
    model: &M,
    x: &mut [f64; N],
    u: &Actuation,
    dt: f64,
    sub_steps: u32,
    tires: &mut TireState,
    first_derivative: Option<&[f64; N]>,
) -> Result<(), NonFiniteState> {
    let h = dt / f64::from(sub_steps.max(1));
    let mut k1 = [0.0; N];
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let mut xs = [0.0; N];
    for sub_step in 0..sub_steps.max(1) {
        match first_derivative {
            Some(d) if sub_step == 0 => k1 = *d,
            _ => model.derivative(x, u, &mut k1, tires),
        }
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
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(NonFiniteState {
                variable: M::STATE_NAMES[i],
                value: x[i],
            });
        }
    }
    Ok(())
}
