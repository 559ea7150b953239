//! The continuous Lyapunov equation Aᵀ P + P A = −Q, solved for P.
//!
//! The adaptive law of the allocator, θ̇ = Γ Proj(θ, −v eᵀ P B) (thesis 3.16, 4.18; SPEC
//! section 5), needs the P that solves A_mᵀ P + P A_m = −Q for its reference model A_m.
//! nalgebra has no Lyapunov solver, so this module vectorises the equation
//! (column-major vec):
//!
//! (Iₙ ⊗ Aᵀ + Aᵀ ⊗ Iₙ) vec(P) = −vec(Q)
//!
//! and solves that N²×N² system with a fully pivoted LU plus one step of iterative refinement,
//! then symmetrises P = (P + Pᵀ)/2. It allocates and costs O(N⁶): it is meant for setup, not for
//! the control loop (N is 3 or 5 there: a 9×9 or 25×25 system).
//!
//! Scale: the thesis' A_m = −1e7·I (C.2, C.3) is far from unit size. Before solving, A and Q are
//! each divided by the power of two nearest to their largest entry, which is exact in floating
//! point, and P is scaled back afterwards; so A_m = −1e7·I with Q = 2e7·I gives P = I to the last
//! bits, as C.2/C.3 set it.
//!
//! A must be Hurwitz (every eigenvalue in the open left half plane); only then does a unique
//! solution exist for every Q, positive definite when Q is.
//!
//! # Examples
//! ```
//! use controller::lyapunov::{residual, solve_lyapunov};
//! use nalgebra::Matrix3;
//!
//! // The thesis' reference model and the Q for which C.2/C.3's P = I is the solution.
//! let a_m = Matrix3::<f64>::identity() * -1e7;
//! let q = Matrix3::<f64>::identity() * 2e7;
//! let p = solve_lyapunov(&a_m, &q).unwrap();
//! assert!((p - Matrix3::identity()).norm() < 1e-12);
//! assert!(residual(&a_m, &q, &p) < 1e-12);
//! ```

use nalgebra::{DMatrix, DVector, SMatrix, Schur};

/// Q counts as symmetric when every |q_ij − q_ji| is at most this times max |q_ij|.
///
/// A Q computed as a product such as MᵀM is symmetric up to a few roundoffs (about 1e-16
/// relative); 1e-10 admits that and still rejects a Q that was meant to be something else.
pub const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// A is treated as not stable when an eigenvalue's real part is at least −this × max |a_ij|.
///
/// Eigenvalues computed in f64 are off by roughly 1e-16 × ‖A‖ (more for non-normal A); a real
/// part within 1e-12 × ‖A‖ of zero is zero at working precision, and the Kronecker system would
/// then have a condition number above 1e12, so its P would carry no correct digit worth using.
pub const STABILITY_MARGIN: f64 = 1e-12;

/// Why [`solve_lyapunov`] could not solve Aᵀ P + P A = −Q.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LyapunovError {
    /// A or Q has a NaN or infinite entry.
    #[error("A or Q has a NaN or infinite entry: check the matrices passed to the Lyapunov solver")]
    NotFinite,
    /// A has an eigenvalue with real part >= 0 (zero to within [`STABILITY_MARGIN`]): no
    /// positive definite solution exists. `max_real_part` is the largest real part found, in the
    /// units of A (1/s for a reference model).
    #[error(
        "A is not stable (an eigenvalue has real part {max_real_part:e} >= 0): \
         choose a reference model A_m whose eigenvalues all have negative real parts"
    )]
    NotStable {
        /// The largest real part of A's eigenvalues, in the units of A.
        max_real_part: f64,
    },
    /// The LU factorisation of the Kronecker system found it singular, or its solution was not
    /// finite. For a stable A this means A is so ill-conditioned that its eigenvalues sum to
    /// zero at working precision.
    #[error(
        "the vectorised Lyapunov system is singular: A is too ill-conditioned, \
         move its eigenvalues away from the imaginary axis"
    )]
    Singular,
    /// Q is not symmetric (to within [`SYMMETRY_TOLERANCE`] relative).
    #[error("Q is not symmetric: pass a symmetric (normally positive definite) weight Q")]
    QNotSymmetric,
    /// The Schur decomposition that finds A's eigenvalues did not converge, even after an
    /// orthogonal change of basis. Practically unreachable for a finite A; perturbing A slightly
    /// gets around it.
    #[error(
        "the eigenvalues of A did not converge: perturb A slightly (this should not happen \
         for a finite matrix; please report it)"
    )]
    EigenvaluesNotConverged,
}

/// Solves the continuous Lyapunov equation Aᵀ P + P A = −Q for P.
///
/// `a` is the (Hurwitz) system matrix, for the allocator the reference model A_m of (3.10);
/// `q` the symmetric weight. Returns the symmetric P; it is positive definite when `q` is.
/// The relative residual ([`residual`]) is normally within a few 1e-16 × the condition number
/// of the Kronecker system, which is about max|λ(A)| / min|Re λ(A)| for a normal A.
///
/// # Errors
/// [`LyapunovError::NotFinite`] if `a` or `q` has a NaN or infinite entry,
/// [`LyapunovError::QNotSymmetric`] if `q` is not symmetric,
/// [`LyapunovError::NotStable`] if `a` has an eigenvalue with a real part >= 0,
/// [`LyapunovError::Singular`] if the vectorised system cannot be solved,
/// [`LyapunovError::EigenvaluesNotConverged`] if `a`'s eigenvalues cannot be computed.
pub fn solve_lyapunov<const N: usize>(
    a: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
) -> Result<SMatrix<f64, N, N>, LyapunovError> {
    let a = DMatrix::from_column_slice(N, N, a.as_slice());
    let q = DMatrix::from_column_slice(N, N, q.as_slice());
    let p = solve_dyn(&a, &q)?;
    Ok(SMatrix::from_column_slice(p.as_slice()))
}

/// The relative residual ‖Aᵀ P + P A + Q‖_F / ‖Q‖_F of a candidate solution P.
///
/// When Q = 0 it is the absolute residual ‖Aᵀ P + P A‖_F. The matrices are scaled by powers of
/// two (exactly) before the products, so extreme magnitudes such as A = −1e7·I neither overflow
/// nor lose digits here.
pub fn residual<const N: usize>(
    a: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
) -> f64 {
    let sa = power_of_two_scale(a.amax());
    let sq = power_of_two_scale(q.amax());
    // Aᵀ P + P A + Q = sq (A_sᵀ P_s + P_s A_s + Q_s) with A_s = A/sa, Q_s = Q/sq, P_s = P sa/sq.
    let a_s = a / sa;
    let q_s = q / sq;
    let p_s = p * (sa / sq);
    let r = a_s.transpose() * p_s + p_s * a_s + q_s;
    let q_norm = q_s.norm();
    if q_norm == 0.0 {
        r.norm() * sq
    } else {
        r.norm() / q_norm
    }
}

/// The solver on dynamically sized matrices (both N×N, already checked by the caller).
fn solve_dyn(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LyapunovError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    if a.iter().chain(q.iter()).any(|x| !x.is_finite()) {
        return Err(LyapunovError::NotFinite);
    }
    let q_max = q.amax();
    for j in 0..n {
        for i in 0..j {
            if (q[(i, j)] - q[(j, i)]).abs() > SYMMETRY_TOLERANCE * q_max {
                return Err(LyapunovError::QNotSymmetric);
            }
        }
    }

    let a_max = a.amax();
    if a_max == 0.0 {
        // Every eigenvalue of the zero matrix is 0.
        return Err(LyapunovError::NotStable { max_real_part: 0.0 });
    }
    // Powers of two: the scaling and its undoing are exact.
    let sa = power_of_two_scale(a_max);
    let a_s = a / sa;

    let max_real_part = max_real_eigenvalue(&a_s)?;
    if max_real_part >= -STABILITY_MARGIN * a_s.amax() {
        return Err(LyapunovError::NotStable {
            max_real_part: max_real_part * sa,
        });
    }
    if q_max == 0.0 {
        // A stable: the solution is unique, and P = 0 solves Q = 0.
        return Ok(DMatrix::zeros(n, n));
    }
    let sq = power_of_two_scale(q_max);
    let q_s = q / sq;

    // (I ⊗ A_sᵀ + A_sᵀ ⊗ I) vec(P_s) = −vec(Q_s), then P = P_s sq / sa.
    let at = a_s.transpose();
    let identity = DMatrix::<f64>::identity(n, n);
    let k = identity.kronecker(&at) + at.kronecker(&identity);
    let rhs = -DVector::from_column_slice(q_s.as_slice());
    let lu = k.clone().full_piv_lu();
    let mut x = lu.solve(&rhs).ok_or(LyapunovError::Singular)?;
    // One step of iterative refinement: the residual of the LU solution, solved for again,
    // recovers the digits the elimination lost when the system is moderately ill-conditioned.
    let r = &rhs - &k * &x;
    if let Some(dx) = lu.solve(&r) {
        x += dx;
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(LyapunovError::Singular);
    }
    let p_s = DMatrix::from_column_slice(n, n, x.as_slice());
    // The exact solution is symmetric for a symmetric Q; averaging removes the roundoff's
    // asymmetry (and makes P bitwise symmetric, since f64 addition commutes).
    let p = (&p_s + p_s.transpose()) * (0.5 * sq / sa);
    if p.iter().any(|v| !v.is_finite()) {
        return Err(LyapunovError::Singular);
    }
    Ok(p)
}

/// The largest real part of the eigenvalues of `a` (scaled to unit size by the caller).
fn max_real_eigenvalue(a: &DMatrix<f64>) -> Result<f64, LyapunovError> {
    let n = a.nrows();
    // nalgebra's double-shift QR has no exceptional shifts, so it can cycle on structured
    // matrices (a shifted cyclic permutation does): retry once in a rotated basis, which has
    // the same eigenvalues and none of that structure.
    let max_niter = 1000 * n.max(1);
    let schur = Schur::try_new(a.clone(), f64::EPSILON, max_niter).or_else(|| {
        let v = DVector::from_fn(n, |i, _| 1.0 / (i as f64 + 1.0));
        let h = DMatrix::<f64>::identity(n, n) - &v * v.transpose() * (2.0 / v.norm_squared());
        Schur::try_new(&h * a * &h, f64::EPSILON, max_niter)
    });
    let schur = schur.ok_or(LyapunovError::EigenvaluesNotConverged)?;
    Ok(schur
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// The power of two nearest to `magnitude` (1 for 0 or non-finite input), so that dividing by
/// it brings the largest entry into [1/√2, √2] without any rounding.
fn power_of_two_scale(magnitude: f64) -> f64 {
    if magnitude == 0.0 || !magnitude.is_finite() {
        return 1.0;
    }
    // Clamped so that 2^k stays a normal number.
    let k = magnitude.log2().round().clamp(-1022.0, 1023.0) as i32;
    2f64.powi(k)
}
