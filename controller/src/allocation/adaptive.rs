//! The adaptive control allocation of Tohidi, Yildiz & Kolmanovsky (2016, 2017), as used in
//! sections 3.2 and 4.2-4.3: written once for any number of virtual inputs `NV` and actuators
//! `NU`, with fixed-size nalgebra types and no allocation per step.
//!
//! - Allocation u = θᵀ v (3.12, 4.14), θ ∈ R^{NV×NU}.
//! - Allocation error dynamics ẏ = A_m y + B Λ u − v with the reference model ẏ_m = A_m y_m,
//!   e = y − y_m (3.10-3.15). B Λ u, the virtual control the actuators actually produced, is not
//!   computed from Λ (which the controller never knows): the caller passes an estimate made from
//!   measurements.
//! - Adaptive law θ̇ = Γ Proj(θ, −v eᵀ P B) (3.16, 4.18), element by element with the
//!   Lavretsky-Gibson projection, P from A_mᵀP + P A_m = −Q.
//! - Discretisation: A_m = a_m I is diagonal, so y and y_m are integrated exactly over the
//!   control period with the produced and demanded virtual controls held
//!   (y⁺ = e^{a_m dt} y + (e^{a_m dt} − 1)/a_m · w); this is stable for any a_m < 0, also
//!   −1e7 at 1 ms, where explicit Euler would multiply y by −9999 every step. θ advances by one
//!   projected Euler step, clamped to its bound (the discrete safeguard of
//!   [`crate::projection::ProjectionBound::step`]).
//! - Saturation (Tohidi 2017): what the actuator limits take away is not an effectiveness loss.
//!   The caller passes the virtual control the *clipped* command nominally produces, B u_sat,
//!   instead of v; the error then compares the produced virtual control with what the clipped
//!   command should have produced, so θ does not learn the limits as a fault.

use crate::config::Group;
use crate::lyapunov::{LyapunovError, solve_lyapunov};
use crate::projection::ProjectionBound;
use nalgebra::{SMatrix, SVector};

/// Why an adaptive allocation (3-DOF or 14-DOF) could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AdaptiveBuildError {
    /// The Lyapunov equation of the adaptive law has no usable solution.
    #[error(transparent)]
    Lyapunov(#[from] crate::lyapunov::LyapunovError),
    /// The loop delay of `adaptive.loop_delay` needs a history longer than memory allows.
    #[error(transparent)]
    LoopDelay(#[from] crate::delay_line::DelayLineTooLong),
}

/// Per-element projection bound, tolerance and rate of θ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    /// Projection bound and tolerance.
    pub projection: ProjectionBound,
    /// γ.
    pub rate: f64,
}

/// The adaptive allocator's state and parameters.
#[derive(Debug, Clone)]
pub struct AdaptiveAllocator<const NV: usize, const NU: usize> {
    theta: SMatrix<f64, NV, NU>,
    elements: [[Element; NU]; NV],
    b: SMatrix<f64, NV, NU>,
    p: SMatrix<f64, NV, NV>,
    am: f64,
    y: SVector<f64, NV>,
    ym: SVector<f64, NV>,
    adapt: bool,
}

impl<const NV: usize, const NU: usize> AdaptiveAllocator<NV, NU> {
    /// An allocator for the known input matrix `b` (B, or B_1 for the 14-DOF chapter) with
    /// A_m = am·I, Q = q·I, and θ's elements given by `groups(row, column)`.
    pub fn new(
        b: SMatrix<f64, NV, NU>,
        am: f64,
        q: f64,
        adapt: bool,
        groups: impl Fn(usize, usize) -> Group,
    ) -> Result<Self, LyapunovError> {
        let a = SMatrix::<f64, NV, NV>::identity() * am;
        let p = solve_lyapunov(&a, &(SMatrix::<f64, NV, NV>::identity() * q))?;
        let mut theta = SMatrix::<f64, NV, NU>::zeros();
        let dummy = Element {
            projection: ProjectionBound {
                bound: 1.0,
                tolerance: 0.1,
            },
            rate: 0.0,
        };
        let mut elements = [[dummy; NU]; NV];
        for i in 0..NV {
            for j in 0..NU {
                let g = groups(i, j);
                theta[(i, j)] = g.init;
                elements[i][j] = Element {
                    projection: g.projection(),
                    rate: g.rate,
                };
            }
        }
        Ok(Self {
            theta,
            elements,
            b,
            p,
            am,
            y: SVector::zeros(),
            ym: SVector::zeros(),
            adapt,
        })
    }

    /// u = θᵀ v.
    pub fn allocate(&self, v: &SVector<f64, NV>) -> SVector<f64, NU> {
        self.theta.tr_mul(v)
    }

    /// Advances y, y_m and θ over `dt` with the demanded virtual control `v`, the one the
    /// (clipped) command nominally produces `v_nominal` (= v when nothing saturated; see the
    /// module doc) and the one estimated as actually produced `produced`.
    pub fn update(
        &mut self,
        v: &SVector<f64, NV>,
        v_nominal: &SVector<f64, NV>,
        produced: &SVector<f64, NV>,
        dt: f64,
    ) {
        let decay = (self.am * dt).exp();
        let gain = (decay - 1.0) / self.am;
        // ẏ = A_m y + (B Λ u − v): with saturation accounted for, the forcing is the produced
        // virtual control minus what the clipped command should nominally produce.
        let w = produced - v_nominal;
        self.y = self.y * decay + w * gain;
        self.ym *= decay;
        if !self.adapt {
            return;
        }
        let e = self.y - self.ym;
        // −v eᵀ P B: NV × NU, the same shape as θ.
        let pb = self.p * self.b;
        let grad = -(v * (e.transpose() * pb));
        for i in 0..NV {
            for j in 0..NU {
                let el = self.elements[i][j];
                if el.rate == 0.0 {
                    continue;
                }
                self.theta[(i, j)] =
                    el.projection
                        .step(self.theta[(i, j)], el.rate, grad[(i, j)], dt);
            }
        }
    }

    /// θ.
    pub fn theta(&self) -> &SMatrix<f64, NV, NU> {
        &self.theta
    }

    /// e = y − y_m.
    pub fn error(&self) -> SVector<f64, NV> {
        self.y - self.ym
    }

    /// The known input matrix B.
    pub fn b(&self) -> &SMatrix<f64, NV, NU> {
        &self.b
    }

    /// Replaces the known input matrix (the 3-DOF B depends on the measured loads).
    pub fn set_b(&mut self, b: SMatrix<f64, NV, NU>) {
        self.b = b;
    }

    /// P of the Lyapunov equation.
    pub fn p(&self) -> &SMatrix<f64, NV, NV> {
        &self.p
    }

    /// Whether θ adapts.
    pub fn adapts(&self) -> bool {
        self.adapt
    }
}
