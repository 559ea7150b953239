//! Tests of the Lyapunov solver: the thesis' reference model, random stable systems, errors.

use controller::lyapunov::{LyapunovError, residual, solve_lyapunov};
use nalgebra::{Cholesky, DMatrix, SMatrix};

/// A tiny deterministic generator (xorshift64*), so the random cases are the same on every run
/// and platform without a rand dependency.
struct XorShift(u64);

impl XorShift {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn matrix<const N: usize>(&mut self, lo: f64, hi: f64) -> SMatrix<f64, N, N> {
        SMatrix::from_fn(|_, _| self.uniform(lo, hi))
    }
}

/// A random stable A of the first family: −(MᵀM + 0.1 I)·scale plus a skew-symmetric part.
/// Its symmetric part is negative definite, so every eigenvalue has a real part <= −0.1·scale.
fn stable_symmetric_plus_skew<const N: usize>(rng: &mut XorShift) -> SMatrix<f64, N, N> {
    let m = rng.matrix::<N>(-1.0, 1.0);
    let s = rng.matrix::<N>(-3.0, 3.0);
    let scale = 10f64.powf(rng.uniform(-1.0, 1.0));
    (-(m.transpose() * m + SMatrix::identity() * 0.1) + (s - s.transpose())) * scale
}

/// A random stable A of the second family: eigenvalues placed with real parts in
/// [−100, −0.01] (log-uniform) and, for pairs, imaginary parts up to 10·|real part|, in a basis
/// T = Q (I + 0.3 U) with Q orthogonal and U strictly upper triangular random, so A is
/// moderately non-normal (κ(T) of a few).
fn stable_placed<const N: usize>(rng: &mut XorShift) -> SMatrix<f64, N, N> {
    let mut d = SMatrix::<f64, N, N>::zeros();
    let mut i = 0;
    while i < N {
        let re = -(10f64.powf(rng.uniform(-2.0, 2.0)));
        if i + 1 < N && rng.unit() < 0.5 {
            let im = re.abs() * rng.uniform(0.0, 10.0);
            d[(i, i)] = re;
            d[(i + 1, i + 1)] = re;
            d[(i, i + 1)] = im;
            d[(i + 1, i)] = -im;
            i += 2;
        } else {
            d[(i, i)] = re;
            i += 1;
        }
    }
    // QR on the dynamic type: the fixed-size one needs typenum bounds a const N lacks.
    let m = rng.matrix::<N>(-1.0, 1.0);
    let q = DMatrix::from_column_slice(N, N, m.as_slice()).qr().q();
    let q = SMatrix::<f64, N, N>::from_column_slice(q.as_slice());
    let mut u = SMatrix::<f64, N, N>::identity();
    for c in 0..N {
        for r in 0..c {
            u[(r, c)] = 0.3 * rng.uniform(-1.0, 1.0);
        }
    }
    let t = q * u;
    let t_inv = t.try_inverse().expect("Q (I + 0.3 U) is invertible");
    t * d * t_inv
}

/// A random symmetric positive definite Q = (MᵀM + 0.1 I)·scale.
fn random_spd<const N: usize>(rng: &mut XorShift) -> SMatrix<f64, N, N> {
    let m = rng.matrix::<N>(-1.0, 1.0);
    let scale = 10f64.powf(rng.uniform(-3.0, 3.0));
    (m.transpose() * m + SMatrix::identity() * 0.1) * scale
}

/// Relative Frobenius distance.
fn rel_err<const N: usize>(x: &SMatrix<f64, N, N>, reference: &SMatrix<f64, N, N>) -> f64 {
    (x - reference).norm() / reference.norm()
}

/// A_m = −1e7·I (C.2/C.3) with Q = I and Q = 2e7·I. Here A and Q are powers of two times
/// numbers near 1, the scaled system is diagonal and every operation rounds at most a few
/// times: the exact P = Q/2e7 comes out to a few ulps, so 1e-12 relative has a margin of 1e3
/// and 1e-9 for the residual is far from binding.
fn thesis_reference_model<const N: usize>() -> f64 {
    let a_m = SMatrix::<f64, N, N>::identity() * -1e7;
    let mut worst: f64 = 0.0;
    for (q, p_exact) in [
        (SMatrix::identity(), SMatrix::identity() * 5e-8),
        (SMatrix::identity() * 2e7, SMatrix::identity()),
    ] {
        let p = solve_lyapunov(&a_m, &q).unwrap();
        let res = residual(&a_m, &q, &p);
        assert!(res < 1e-9, "N = {N}: residual {res:e}");
        let err = rel_err(&p, &p_exact);
        assert!(err < 1e-12, "N = {N}: P off by {err:e} relative");
        worst = worst.max(res);
    }
    worst
}

#[test]
fn thesis_reference_model_gives_p_identity() {
    let worst = thesis_reference_model::<3>().max(thesis_reference_model::<5>());
    println!("worst residual, A_m = -1e7 I: {worst:e}");
}

/// 200 random stable A and SPD Q for one N: residual, exact symmetry, positive definiteness.
///
/// Tolerance: LU with full pivoting plus a refinement step leaves a relative residual of about
/// N² · 1e-16 · κ, κ the condition number of the Kronecker system; with real parts down to
/// 0.01 against moduli up to ~1000 (family 2) and a non-normal basis, κ stays below ~1e6, so
/// the residual stays below ~1e-9 with room; the measured worst is printed (about 1e-12, much
/// of which is the roundoff of evaluating the residual itself, also ~ 1e-16 · κ).
fn random_stable_systems<const N: usize>(seed: u64) -> f64 {
    let mut rng = XorShift(seed);
    let mut worst: f64 = 0.0;
    for case in 0..200 {
        let a = if case % 2 == 0 {
            stable_symmetric_plus_skew::<N>(&mut rng)
        } else {
            stable_placed::<N>(&mut rng)
        };
        let q = random_spd::<N>(&mut rng);
        let p =
            solve_lyapunov(&a, &q).unwrap_or_else(|e| panic!("N = {N}, case {case}: {e}\nA = {a}"));
        let res = residual(&a, &q, &p);
        assert!(
            res < 1e-9,
            "N = {N}, case {case}: residual {res:e}\nA = {a}"
        );
        // (P + Pᵀ)/2 is symmetric to the bit: f64 addition commutes.
        assert_eq!(p, p.transpose(), "N = {N}, case {case}: P not symmetric");
        assert!(
            Cholesky::new(p).is_some(),
            "N = {N}, case {case}: P not positive definite\nP = {p}"
        );
        worst = worst.max(res);
    }
    worst
}

#[test]
fn random_stable_systems_n3() {
    let worst = random_stable_systems::<3>(0x9E37_79B9_7F4A_7C15);
    println!("worst residual, 200 random stable A, N = 3: {worst:e}");
}

#[test]
fn random_stable_systems_n5() {
    let worst = random_stable_systems::<5>(0xD1B5_4A32_D192_ED03);
    println!("worst residual, 200 random stable A, N = 5: {worst:e}");
}

#[test]
fn extreme_scales_are_handled() {
    // The scaling by powers of two makes the solver indifferent to the magnitude of A and Q:
    // the same tolerance as for unit-size systems holds.
    let mut rng = XorShift(42);
    for &sa in &[1e-150, 1e-7, 1e7, 1e150] {
        for &sq in &[1e-100, 1.0, 1e100] {
            let a = stable_symmetric_plus_skew::<3>(&mut rng) * sa;
            let q = random_spd::<3>(&mut rng) * sq;
            let p = solve_lyapunov(&a, &q).unwrap();
            let res = residual(&a, &q, &p);
            assert!(res < 1e-9, "scale A {sa:e}, Q {sq:e}: residual {res:e}");
        }
    }
}

#[test]
fn diagonal_a_matches_closed_form() {
    // For A = diag(a): p_ij = −q_ij/(a_i + a_j). An independent check of P itself, not only of
    // the residual; each p_ij is one division away from exact, hence 1e-14 relative.
    let mut rng = XorShift(7);
    for _ in 0..50 {
        let d: [f64; 5] = core::array::from_fn(|_| -(10f64.powf(rng.uniform(-2.0, 2.0))));
        let a = SMatrix::<f64, 5, 5>::from_diagonal(&d.into());
        let q = random_spd::<5>(&mut rng);
        let p = solve_lyapunov(&a, &q).unwrap();
        let exact = SMatrix::<f64, 5, 5>::from_fn(|i, j| -q[(i, j)] / (d[i] + d[j]));
        for i in 0..5 {
            for j in 0..5 {
                let err = (p[(i, j)] - exact[(i, j)]).abs() / exact.amax();
                assert!(err < 1e-14, "p[{i},{j}] off by {err:e}");
            }
        }
    }
}

#[test]
fn zero_q_gives_zero_p() {
    let a = SMatrix::<f64, 3, 3>::identity() * -2.0;
    let p = solve_lyapunov(&a, &SMatrix::zeros()).unwrap();
    assert_eq!(p, SMatrix::<f64, 3, 3>::zeros());
}

#[test]
fn shifted_cyclic_permutation_converges() {
    // A structured stable matrix on which unshifted-structure QR cycles: eigenvalues
    // −2 + (4th roots of unity) = −1, −3, −2 ± i.
    let mut a = SMatrix::<f64, 4, 4>::identity() * -2.0;
    for i in 0..4 {
        a[((i + 1) % 4, i)] = 1.0;
    }
    let q = SMatrix::identity();
    let p = solve_lyapunov(&a, &q).unwrap();
    assert!(residual(&a, &q, &p) < 1e-12);
}

#[test]
fn unstable_a_is_rejected() {
    let q = SMatrix::<f64, 3, 3>::identity();
    // One eigenvalue at +0.5.
    let a = SMatrix::<f64, 3, 3>::from_diagonal(&[-1.0, 0.5, -3.0].into());
    match solve_lyapunov(&a, &q) {
        Err(LyapunovError::NotStable { max_real_part }) => {
            assert!((max_real_part - 0.5).abs() < 1e-12, "{max_real_part}")
        }
        other => panic!("expected NotStable, got {other:?}"),
    }
    // A complex pair on the right: real part +1e7 (the thesis' scale, wrong sign).
    let a = SMatrix::<f64, 3, 3>::new(1e7, 2e7, 0.0, -2e7, 1e7, 0.0, 0.0, 0.0, -1e7);
    match solve_lyapunov(&a, &q) {
        Err(LyapunovError::NotStable { max_real_part }) => {
            assert!((max_real_part / 1e7 - 1.0).abs() < 1e-12, "{max_real_part}")
        }
        other => panic!("expected NotStable, got {other:?}"),
    }
    // Marginal: an integrator and an undamped oscillator.
    for a in [
        SMatrix::<f64, 3, 3>::from_diagonal(&[-1.0, 0.0, -3.0].into()),
        SMatrix::<f64, 3, 3>::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0),
        SMatrix::zeros(),
    ] {
        assert!(
            matches!(solve_lyapunov(&a, &q), Err(LyapunovError::NotStable { .. })),
            "marginal A accepted: {a}"
        );
    }
}

#[test]
fn non_finite_input_is_rejected() {
    let a = SMatrix::<f64, 3, 3>::identity() * -1.0;
    let q = SMatrix::<f64, 3, 3>::identity();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut a_bad = a;
        a_bad[(1, 2)] = bad;
        assert_eq!(solve_lyapunov(&a_bad, &q), Err(LyapunovError::NotFinite));
        let mut q_bad = q;
        q_bad[(0, 0)] = bad;
        assert_eq!(solve_lyapunov(&a, &q_bad), Err(LyapunovError::NotFinite));
    }
}

#[test]
fn asymmetric_q_is_rejected() {
    let a = SMatrix::<f64, 3, 3>::identity() * -1.0;
    let mut q = SMatrix::<f64, 3, 3>::identity();
    q[(0, 1)] = 0.5;
    assert_eq!(solve_lyapunov(&a, &q), Err(LyapunovError::QNotSymmetric));
    // Roundoff-level asymmetry is accepted.
    q[(1, 0)] = 0.5 * (1.0 + 1e-15);
    assert!(solve_lyapunov(&a, &q).is_ok());
}

#[test]
fn residual_of_a_wrong_p_is_large() {
    let a = SMatrix::<f64, 3, 3>::identity() * -1e7;
    let q = SMatrix::<f64, 3, 3>::identity() * 2e7;
    let p = SMatrix::<f64, 3, 3>::identity() * 2.0;
    // Aᵀ P + P A + Q = −4e7 I + 2e7 I = −2e7 I: relative residual 1.
    assert!((residual(&a, &q, &p) - 1.0).abs() < 1e-15);
}
