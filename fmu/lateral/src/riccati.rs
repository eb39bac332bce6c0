//! The Riccati equations of the linear-quadratic regulator (paper 2, eqs. 11–18). The
//! plant is `ẋ = A x + B u`, the cost `½ x(t_f)ᵀ S x(t_f) + ½ ∫ xᵀ Q x + uᵀ R u dt`. The
//! control is `u = −K x`, with `K = R⁻¹ Bᵀ P`.
//!
//! **Algebraic (steady gain)**, `Aᵀ P + P A − P G P + Q = 0` with `G = B R⁻¹ Bᵀ`. The
//! stabilising solution is the graph `[I; P]` of the stable invariant subspace of the
//! Hamiltonian `H = [A −G; −Q −Aᵀ]`. The solver works in scaled coordinates: a power of 2
//! balancing ‖G‖ against ‖Q‖, and a diagonal state scaling that balances H with the
//! reciprocal scaling of each state and its costate. It gets that subspace from the **matrix
//! sign function** of H (Roberts 1980; Newton iteration with Byers' 1987 determinant
//! scaling). Then it refines P by **Newton's method as defect correction** (Kleinman 1968;
//! Benner & Byers 1998 with their exact line search). Each step solves the Lyapunov equation
//! `A_cᵀ Δ + Δ A_c = −Res(P)` by Bartels & Stewart (1972), with the residual `Res(P)` summed
//! in double-double. So P is as accurate as the data determine it, not as the rounding of
//! the residual's large terms allows. Why this combination:
//! - the ordered real Schur method (Laub 1979, what SciPy does with QZ) needs Schur
//!   reordering, which nalgebra does not have;
//! - the sign iteration needs only LU inverses. It converges quadratically and globally
//!   whenever a stabilising solution exists (H has no imaginary-axis eigenvalues). It
//!   stalls or hits a singular iterate exactly when it does not — the failure we must
//!   report;
//! - Newton's method converges from any stabilising start, which the sign solution
//!   provides, but cannot start alone here: the vehicle's open loop has a double zero
//!   eigenvalue, so K = 0 is not stabilising. It turns the sign solution's
//!   conditioning-limited accuracy into the data's own (tests/tests/lateral_scipy.rs
//!   measures it against an exact-residual reference on 900 random problems).
//!
//! The result is accepted when A − B K is stable and the residual is small relative to
//! each of its terms. Stability is checked by the eigenvalues and by the Lyapunov
//! certificate `A_cᵀ X + X A_c = −I` with X positive definite. When the solver fails,
//! a Popov–Belevitch–Hautus test on A's modes with Re λ ≥ 0 names the culprit (a mode
//! the input cannot move: not stabilisable; one the cost does not see: not detectable),
//! next to the solver's own reason.
//!
//! **Differential (finite horizon)**, paper eq. 17, `Ṗ = −P A − Aᵀ P + P G P − Q` with
//! `P(t_f) = S`: in closed form from the algebraic solution, [`DreFlow`], exact at any
//! time-to-go σ = t_f − t. [`dre_hamiltonian`] gives the same solution another way
//! (from `exp(−H σ)`), an independent check for moderate σ.

use nalgebra::{Complex, DMatrix, DVector};
use std::fmt;

/// A solved algebraic Riccati equation.
#[derive(Debug, Clone)]
pub struct Lqr {
    /// The stabilising solution P (symmetric, positive semidefinite).
    pub p: DMatrix<f64>,
    /// The gain K = R⁻¹ Bᵀ P of u = −K x.
    pub k: DMatrix<f64>,
    /// Eigenvalues of A − B K (all with negative real part).
    pub closed_loop: Vec<Complex<f64>>,
    /// `‖Aᵀ P + P A − P G P + Q‖_F` relative to the size of its terms.
    pub residual: f64,
    /// Sign-function iterations, then Newton (defect correction) steps.
    pub iterations: (usize, usize),
}

/// Why no stabilising solution was found.
#[derive(Debug, Clone, PartialEq)]
pub enum RiccatiError {
    /// Shapes that do not fit, values that are not finite, R not symmetric positive
    /// definite, Q not symmetric positive semidefinite.
    BadInput(String),
    /// A mode with Re λ ≥ 0 that no input reaches: (A, B) is not stabilisable.
    /// `solver`: why the solver itself stopped.
    NotStabilisable {
        eigenvalue: Complex<f64>,
        solver: String,
    },
    /// A mode with Re λ ≥ 0 that the cost does not see: (A, Q) is not detectable.
    NotDetectable {
        eigenvalue: Complex<f64>,
        mode: DVector<Complex<f64>>,
        solver: String,
    },
    /// The iterations failed for another reason (a very ill-conditioned problem).
    NoConvergence(String),
}

impl fmt::Display for RiccatiError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RiccatiError::BadInput(m) => write!(f, "{m}"),
            RiccatiError::NotStabilisable { eigenvalue, solver } => write!(
                f,
                "(A, B) is not stabilisable: the mode with eigenvalue {} cannot be moved by the input, so no stabilising Riccati solution exists (the solver stopped with: {solver})",
                show(eigenvalue)
            ),
            RiccatiError::NotDetectable {
                eigenvalue,
                mode,
                solver,
            } => write!(
                f,
                "(A, Q) is not detectable: the mode with eigenvalue {} (direction [{}]) is not weighted by Q, so no stabilising Riccati solution exists (the solver stopped with: {solver})",
                show(eigenvalue),
                mode.iter().map(show).collect::<Vec<_>>().join(", ")
            ),
            RiccatiError::NoConvergence(m) => {
                write!(f, "the algebraic Riccati equation did not converge: {m}")
            }
        }
    }
}

impl std::error::Error for RiccatiError {}

fn show(z: &Complex<f64>) -> String {
    if z.im.abs() <= 1e-9 * z.re.abs().max(1e-300) {
        format!("{:.4}", z.re)
    } else {
        format!("{:.4}{:+.4}i", z.re, z.im)
    }
}

const MAX_SIGN_ITERATIONS: usize = 100;
const MAX_NEWTON_STEPS: usize = 50;

/// `G = B R⁻¹ Bᵀ` (symmetrised) and `R⁻¹ Bᵀ`, after checking R and the shapes.
pub fn gain_factors(
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RiccatiError> {
    let m = b.ncols();
    if r.shape() != (m, m) {
        return Err(RiccatiError::BadInput(format!(
            "R is {}x{}, B has {m} columns",
            r.nrows(),
            r.ncols()
        )));
    }
    if !is_symmetric(r) {
        return Err(RiccatiError::BadInput("R is not symmetric".into()));
    }
    let chol = r
        .clone()
        .cholesky()
        .ok_or_else(|| RiccatiError::BadInput("R is not positive definite".into()))?;
    let r_inv_bt = chol.solve(&b.transpose());
    let g = symmetrised(&(b * &r_inv_bt));
    Ok((g, r_inv_bt))
}

/// The stabilising solution of `Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0`.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Lqr, RiccatiError> {
    let n = a.nrows();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || n == 0 {
        return Err(RiccatiError::BadInput(format!(
            "shapes do not fit: A {:?}, B {:?}, Q {:?}",
            a.shape(),
            b.shape(),
            q.shape()
        )));
    }
    let finite = |m: &DMatrix<f64>| m.iter().all(|x| x.is_finite());
    if !(finite(a) && finite(b) && finite(q) && finite(r)) {
        return Err(RiccatiError::BadInput(
            "A, B, Q and R must be finite".into(),
        ));
    }
    if !is_symmetric(q) {
        return Err(RiccatiError::BadInput("Q is not symmetric".into()));
    }
    let q_eig = q.clone().symmetric_eigenvalues();
    if q_eig.min() < -1e-12 * q.norm() {
        return Err(RiccatiError::BadInput(
            "Q is not positive semidefinite".into(),
        ));
    }
    let (g, _) = gain_factors(b, r)?;
    let scaling = Scaling::new(a, &g, q);
    let (sa, sg, sq) = scaling.apply(a, &g, q);
    // B̃ = D⁻¹ B and R̃ = R / α give G̃ = B̃ R̃⁻¹ B̃ᵀ.
    let sb = DMatrix::from_fn(n, b.ncols(), |i, j| b[(i, j)] / scaling.d[i]);
    let r_inv = r
        .clone()
        .cholesky()
        .map(|c| c.inverse())
        .ok_or_else(|| RiccatiError::BadInput("R is not positive definite".into()))?;
    let sr_inv = &r_inv * scaling.alpha;
    sign_solution(&sa, &sg, &sq)
        .and_then(|(p0, sign_its)| {
            defect_correction(&sa, &sb, &sr_inv, &sq, p0).map(|(p, nk)| (p, (sign_its, nk)))
        })
        .and_then(|(p, its)| verified(a, b, q, &r_inv, scaling.undo(&p), its))
        // A failure is explained by the mode responsible where the PBH test finds
        // one, with the solver's own reason beside it.
        .map_err(|e| diagnose(a, b, q, &scaling, e))
}

/// The scaling the solver works in: states `x = D x̃` (D diagonal, powers of 2) and
/// `P = α D⁻¹ P̃ D⁻¹`. Then `Ã = D⁻¹ A D`, `G̃ = α D⁻¹ G D⁻¹`, `Q̃ = D Q D / α`. α
/// balances ‖G̃‖ against ‖Q̃‖. D balances the Hamiltonian's rows and columns by
/// Parlett–Reinsch, with the reciprocal scaling of a state and its costate that keeps the
/// Hamiltonian structure. Powers of 2 make both exact.
#[derive(Debug, Clone)]
struct Scaling {
    d: DVector<f64>,
    alpha: f64,
}

impl Scaling {
    fn new(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> Scaling {
        let n = a.nrows();
        let pow2 = |x: f64| {
            if x > 0.0 && x.is_finite() {
                x.log2().round().exp2()
            } else {
                1.0
            }
        };
        let alpha = pow2((q.norm() / g.norm()).sqrt());
        let mut d = DVector::from_element(n, 1.0);
        for _sweep in 0..100 {
            let mut changed = false;
            for i in 0..n {
                // Entries that scale with 1/d_i (row i of Ã and of G̃) and with d_i
                // (column i of Ã, row i of Q̃).
                let (mut shrink, mut grow) = (0.0, 0.0);
                for j in 0..n {
                    let (di, dj) = (d[i], d[j]);
                    if j != i {
                        shrink += (a[(i, j)] * dj / di).abs();
                        grow += (a[(j, i)] * di / dj).abs();
                    }
                    shrink += (alpha * g[(i, j)] / (di * dj)).abs();
                    grow += (q[(i, j)] * di * dj / alpha).abs();
                }
                if shrink == 0.0 || grow == 0.0 {
                    continue;
                }
                let f = pow2((shrink / grow).sqrt());
                // Only a change that reduces the sum, as LAPACK's balancing does.
                if f != 1.0 && grow * f + shrink / f < 0.95 * (grow + shrink) {
                    d[i] *= f;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        Scaling { d, alpha }
    }

    fn apply(
        &self,
        a: &DMatrix<f64>,
        g: &DMatrix<f64>,
        q: &DMatrix<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let d = &self.d;
        let sa = DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * d[j] / d[i]);
        let sg = DMatrix::from_fn(g.nrows(), g.ncols(), |i, j| {
            self.alpha * g[(i, j)] / (d[i] * d[j])
        });
        let sq = DMatrix::from_fn(q.nrows(), q.ncols(), |i, j| {
            q[(i, j)] * d[i] * d[j] / self.alpha
        });
        (sa, sg, sq)
    }

    /// `P = α D⁻¹ P̃ D⁻¹`.
    fn undo(&self, p: &DMatrix<f64>) -> DMatrix<f64> {
        let d = &self.d;
        DMatrix::from_fn(p.nrows(), p.ncols(), |i, j| {
            self.alpha * p[(i, j)] / (d[i] * d[j])
        })
    }
}

/// P from the matrix sign of the Hamiltonian: sign(H) [I; P] = −[I; P].
fn sign_solution(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, usize), String> {
    let n = a.nrows();
    let h = hamiltonian(a, g, q);
    let (w, iterations) = matrix_sign(&h)?;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + &eye));
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n))));
    // Least squares on the overdetermined (2n x n) system, which has full column
    // rank exactly when the stable subspace is a graph over the first n coordinates.
    // Only a rank lost to rounding is refused here: an ill-conditioned start is the
    // Newton steps' to correct, and the final checks judge the result.
    let svd = lhs.svd(true, true);
    let smallest = svd.singular_values.min();
    if smallest.is_nan() || smallest <= 4.0 * f64::EPSILON * svd.singular_values.max() {
        return Err(
            "the stable invariant subspace of the Hamiltonian is not a graph [I; P]".into(),
        );
    }
    let p = svd.solve(&rhs, 0.0).map_err(|e| e.to_string())?;
    Ok((symmetrised(&p), iterations))
}

/// `[A −G; −Q −Aᵀ]`.
pub fn hamiltonian(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

/// Newton's iteration for the matrix sign, `Z ← (c Z + Z⁻¹/c)/2`. It scales by the
/// determinant, `c = |det Z|^(−1/N)`, until the iterates are close. Then it goes on
/// unscaled, so that the last steps converge quadratically.
fn matrix_sign(h: &DMatrix<f64>) -> Result<(DMatrix<f64>, usize), String> {
    let dim = h.nrows();
    let mut z = h.clone();
    let mut scaled = true;
    let mut converged_at = None;
    for it in 1..=MAX_SIGN_ITERATIONS {
        let lu = z.clone().lu();
        let u = lu.u();
        let mut log_det = 0.0;
        for i in 0..dim {
            let d = u[(i, i)].abs();
            if !(d > 0.0 && d.is_finite()) {
                return Err(format!(
                    "sign iteration {it}: singular iterate (the Hamiltonian has eigenvalues on the imaginary axis)"
                ));
            }
            log_det += d.ln();
        }
        let inv = lu
            .try_inverse()
            .ok_or_else(|| format!("sign iteration {it}: singular iterate"))?;
        let c = if scaled {
            (-log_det / dim as f64).exp()
        } else {
            1.0
        };
        let next = (&z * c + inv / c) * 0.5;
        if !next.iter().all(|x| x.is_finite()) {
            return Err(format!("sign iteration {it}: the iterate overflowed"));
        }
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < 1e-2 {
            scaled = false;
        }
        // One more step after the change is small: quadratic convergence takes it to
        // rounding level, and the Newton steps polish what is left.
        if converged_at.is_some() {
            return Ok((z, it));
        }
        if change <= 1e-10 {
            converged_at = Some(it);
        }
    }
    Err(format!(
        "the sign iteration did not converge in {MAX_SIGN_ITERATIONS} steps (Hamiltonian eigenvalues near the imaginary axis)"
    ))
}

/// Newton's method on the CARE as defect correction (Kleinman 1968 in the form of Mehrmann &
/// Tan 1988). The residual is `Res(P) = Aᵀ P + P A − P G P + Q`, and `A_c = A − G P`. A
/// step solves `A_cᵀ Δ + Δ A_c = −Res(P)` and sets `P ← P + Δ`. These are the same iterates as
/// Kleinman's `A_cᵀ P⁺ + P⁺ A_c = −(Q + P G P)`. But the correction is computed from the
/// residual, so P's accuracy is the residual's (rounding of its terms), not the Lyapunov
/// solve's. Stops when Δ is at rounding level or no longer shrinks (the floor the problem's
/// conditioning sets).
fn defect_correction(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    q: &DMatrix<f64>,
    mut p: DMatrix<f64>,
) -> Result<(DMatrix<f64>, usize), String> {
    let (mut res, mut k) = riccati_residual(a, b, r_inv, q, &p);
    let mut stalled = 0;
    for step in 1..=MAX_NEWTON_STEPS {
        let ac = a - b * &k;
        let delta = symmetrised(&lyapunov(&ac, &(-symmetrised(&res)))?);
        let size = delta.norm() / p.norm().max(f64::MIN_POSITIVE);
        if !size.is_finite() {
            return Err(format!("Newton step {step}: the correction is not finite"));
        }
        // Exact line search (Benner & Byers 1998). Along the Newton direction the
        // residual is Res(P + tΔ) = (1 − t) Res(P) − t² Δ G Δ. So the t that
        // minimises its norm comes from a scalar quartic. Far from the solution it
        // keeps the iteration from overshooting; near it t = 1 (plain Newton).
        let bd = b.transpose() * &delta;
        let t = line_search(&res, &(bd.transpose() * r_inv * &bd));
        let next = symmetrised(&(&p + &delta * t));
        let (next_res, next_k) = riccati_residual(a, b, r_inv, q, &next);
        let better = next_res.norm() < res.norm();
        if better {
            p = next;
            res = next_res;
            k = next_k;
            stalled = 0;
        } else {
            // No longer decreasing: rounding decides now. Two such steps end it.
            stalled += 1;
            if stalled >= 2 {
                return Ok((p, step));
            }
        }
        if better && size * t <= 4.0 * f64::EPSILON {
            return Ok((p, step));
        }
    }
    Ok((p, MAX_NEWTON_STEPS))
}

/// The step t in [0, 2] that minimises `‖(1 − t) R − t² V‖_F²`. Expanded, that is
/// `(1 − t)² α − 2 (1 − t) t² β + t⁴ δ`, with α = ‖R‖², β = ⟨R, V⟩, δ = ‖V‖². A scan of
/// the quartic, then golden-section refinement around the best point.
fn line_search(r: &DMatrix<f64>, v: &DMatrix<f64>) -> f64 {
    let (alpha, beta, delta) = (r.dot(r), r.dot(v), v.dot(v));
    let f = |t: f64| (1.0 - t).powi(2) * alpha - 2.0 * (1.0 - t) * t * t * beta + t.powi(4) * delta;
    if alpha.is_nan() || alpha <= 0.0 || !f(1.0).is_finite() {
        return 1.0;
    }
    let n = 64;
    let best = (0..=n)
        .map(|i| 2.0 * i as f64 / n as f64)
        .fold(1.0, |b, t| if f(t) < f(b) { t } else { b });
    let (mut lo, mut hi) = (
        (best - 2.0 / n as f64).max(0.0),
        (best + 2.0 / n as f64).min(2.0),
    );
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (x1, x2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
        if f(x1) < f(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    let t = 0.5 * (lo + hi);
    if f(t) <= f(1.0) {
        t
    } else {
        1.0
    }
}

/// `Aᵀ P + P A − P G P + Q`, each entry summed in double-double arithmetic (Dekker's exact
/// product by fused multiply-add and Knuth's exact sum) and rounded once. In plain double
/// precision the residual of an ill-conditioned problem is lost in the rounding of its large
/// terms: ‖P A‖ can be 1e10 times the residual that is left. Newton's correction can be no
/// better than the residual it is given. This is Wilkinson's iterative refinement with a
/// residual in twice the working precision.
fn riccati_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    // V = Bᵀ P as double-doubles, K = R⁻¹ V, and P G P = Vᵀ K. G = B R⁻¹ Bᵀ is never formed:
    // rounding its entries gives it full rank. For a nearly uncontrollable direction that is a
    // change of the problem far above the rounding of the data.
    let v: Vec<Vec<Dd>> = (0..m)
        .map(|k| {
            (0..n)
                .map(|j| (0..n).fold(Dd::ZERO, |acc, l| acc.add_prod(b[(l, k)], p[(l, j)])))
                .collect()
        })
        .collect();
    let v_rounded = DMatrix::from_fn(m, n, |k, j| v[k][j].value());
    let k = r_inv * &v_rounded;
    let res = DMatrix::from_fn(n, n, |i, j| {
        let mut acc = Dd::from(q[(i, j)]);
        for l in 0..n {
            acc = acc.add_prod(a[(l, i)], p[(l, j)]);
            acc = acc.add_prod(p[(i, l)], a[(l, j)]);
        }
        for l in 0..m {
            acc = acc.sub_prod_dd(k[(l, j)], v[l][i]);
        }
        acc.value()
    });
    (res, k)
}

/// A double-double number hi + lo (|lo| ≤ ulp(hi)/2).
#[derive(Debug, Clone, Copy)]
struct Dd {
    hi: f64,
    lo: f64,
}

impl Dd {
    const ZERO: Dd = Dd { hi: 0.0, lo: 0.0 };

    fn from(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }

    /// Knuth's two-sum: s + e = a + b exactly.
    fn two_sum(a: f64, b: f64) -> (f64, f64) {
        let s = a + b;
        let bb = s - a;
        (s, (a - (s - bb)) + (b - bb))
    }

    fn add(self, hi: f64, lo: f64) -> Dd {
        let (s, e) = Dd::two_sum(self.hi, hi);
        let (s, e2) = Dd::two_sum(s, e + self.lo + lo);
        Dd { hi: s, lo: e2 }
    }

    /// self + x y, the product exact (x y = p + fma(x, y, −p)).
    fn add_prod(self, x: f64, y: f64) -> Dd {
        let p = x * y;
        self.add(p, x.mul_add(y, -p))
    }

    /// self − x (y.hi + y.lo).
    fn sub_prod_dd(self, x: f64, y: Dd) -> Dd {
        let p = x * y.hi;
        self.add(-p, -(x.mul_add(y.hi, -p)) - x * y.lo)
    }

    fn value(self) -> f64 {
        self.hi + self.lo
    }
}

/// The final checks: A − B K stable, P symmetric positive semidefinite, small residual.
fn verified(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    p: DMatrix<f64>,
    iterations: (usize, usize),
) -> Result<Lqr, String> {
    let k = r_inv * (b.transpose() * &p);
    let ac = a - b * &k;
    let closed_loop = eigenvalues(&ac)?;
    let worst = closed_loop
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    // Stability without a threshold in A's units: Re λ < 0, and the Lyapunov
    // certificate Ac X + X Acᵀ... in its transposed form, Acᵀ X + X Ac = −I with X
    // positive definite (Cholesky), which holds exactly when Ac is stable.
    let eye = DMatrix::<f64>::identity(a.nrows(), a.nrows());
    let certificate = lyapunov(&ac, &(-&eye))
        .ok()
        .and_then(|x| symmetrised(&x).cholesky());
    if worst.is_nan() || worst >= 0.0 || certificate.is_none() {
        return Err(format!(
            "the solution leaves A - B K with an eigenvalue of real part {worst:.3e} (not stabilising)"
        ));
    }
    if p.clone().symmetric_eigenvalues().min() < -1e-9 * p.norm() {
        return Err("the solution is not positive semidefinite".into());
    }
    let residual = care_residual(a, b, r_inv, q, &p);
    // After the defect correction the residual (in double-double) is at the rounding level of
    // its largest term, below 1e-9 even on the most ill-conditioned problems of the tests.
    // 1e-9 still refuses anything that did not converge: an unpolished sign solution is orders
    // of magnitude above it.
    if residual.is_nan() || residual > 1e-9 {
        return Err(format!(
            "relative residual {residual:.3e} after the Newton steps"
        ));
    }
    Ok(Lqr {
        p,
        k,
        closed_loop,
        residual,
        iterations,
    })
}

/// `‖Aᵀ P + P A − P G P + Q‖_F / (‖Q‖ + ‖Aᵀ P‖ + ‖P A‖ + ‖P G P‖)` with `G = B R⁻¹ Bᵀ`.
/// That is the residual (summed in double-double) relative to the size of each term, so
/// that no term can swamp it. (‖G‖‖P‖² can be a million times the ‖P G P‖ that actually
/// appears.)
pub fn care_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let (res, k) = riccati_residual(a, b, r_inv, q, p);
    let pgp = (b.transpose() * p).transpose() * k;
    let scale = q.norm() + 2.0 * (p * a).norm() + pgp.norm();
    res.norm() / scale.max(f64::MIN_POSITIVE)
}

/// X of `Aᵀ X + X A = C` by Bartels & Stewart (1972). First the real Schur form `A = U T Uᵀ`
/// (T quasi-triangular). Then `Tᵀ Y + Y T = Uᵀ C U` block by block: 1×1 and 2×2 diagonal
/// blocks, each a system of at most 4 unknowns. Finally `X = U Y Uᵀ`. Backward stable,
/// O(n³); singular exactly when two eigenvalues sum to zero.
pub fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
    let n = a.nrows();
    if !a.iter().all(|x| x.is_finite()) {
        return Err("the Lyapunov equation has entries that are not finite".into());
    }
    let schur = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 10_000)
        .ok_or("the Schur iteration of the Lyapunov equation did not converge")?;
    let (u, t) = schur.unpack();
    let f = u.transpose() * c * &u;
    // The diagonal blocks: starts and sizes.
    let mut blocks = Vec::new();
    let mut i = 0;
    while i < n {
        let size = if i + 1 < n && t[(i + 1, i)] != 0.0 {
            2
        } else {
            1
        };
        blocks.push((i, size));
        i += size;
    }
    let mut y = DMatrix::<f64>::zeros(n, n);
    for &(ri, si) in &blocks {
        for &(cj, sj) in &blocks {
            // T_iiᵀ Y_ij + Y_ij T_jj = F_ij − Σ_{k<i} T_kiᵀ Y_kj − Σ_{l<j} Y_il T_lj.
            let mut rhs = f.view((ri, cj), (si, sj)).into_owned();
            if ri > 0 {
                rhs -= t.view((0, ri), (ri, si)).transpose() * y.view((0, cj), (ri, sj));
            }
            if cj > 0 {
                rhs -= y.view((ri, 0), (si, cj)) * t.view((0, cj), (cj, sj));
            }
            let tii = t.view((ri, ri), (si, si));
            let tjj = t.view((cj, cj), (sj, sj));
            // vec(Y) column-major: (I ⊗ T_iiᵀ + T_jjᵀ ⊗ I) vec(Y) = vec(rhs).
            let m = DMatrix::<f64>::identity(sj, sj).kronecker(&tii.transpose())
                + tjj.transpose().kronecker(&DMatrix::<f64>::identity(si, si));
            let v = m
                .full_piv_lu()
                .solve(&DVector::from_column_slice(rhs.as_slice()))
                .ok_or("the Lyapunov equation is singular (eigenvalues λ_i + λ_j = 0)")?;
            y.view_mut((ri, cj), (si, sj))
                .copy_from(&DMatrix::from_column_slice(si, sj, v.as_slice()));
        }
    }
    Ok(&u * y * u.transpose())
}

/// The eigenvalues of a real square matrix: balanced first (Parlett–Reinsch, by
/// powers of 2, so exactly similar), which matters for the companion-form Padé
/// models whose entries span many decades; then the real Schur form with bounded
/// iterations.
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, String> {
    if !m.iter().all(|x| x.is_finite()) {
        return Err("the matrix has entries that are not finite".into());
    }
    let mut balanced = m.clone();
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut balanced);
    let schur = nalgebra::Schur::try_new(balanced, f64::EPSILON, 10_000)
        .ok_or("the eigenvalue (Schur) iteration did not converge")?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// The largest real part of the eigenvalues.
pub fn spectral_abscissa(m: &DMatrix<f64>) -> Result<f64, String> {
    Ok(eigenvalues(m)?
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// After a failure (`solver` says why the solver stopped): the PBH test on each mode with
/// Re λ ≥ 0 (up to rounding). It works in the solver's balanced coordinates, so that the
/// states' units do not decide. B and Q enter scaled to A's norm, so each rank test compares
/// like with like. The threshold is √ε of that scale because a defective eigenvalue (a
/// Jordan block, like the vehicle's double zero) is only computed to about √ε. It never
/// decides success, only which message a failure gets.
fn diagnose(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    scaling: &Scaling,
    solver: String,
) -> RiccatiError {
    let n = a.nrows();
    let (sa, _, sq) = scaling.apply(a, &DMatrix::zeros(n, n), q);
    let sb = DMatrix::from_fn(n, b.ncols(), |i, j| b[(i, j)] / scaling.d[i]);
    let scale = sa.norm().max(f64::MIN_POSITIVE);
    let tol = f64::EPSILON.sqrt() * scale;
    let c = |m: &DMatrix<f64>, to: f64| {
        let norm = m.norm();
        let f = if norm > 0.0 { to / norm } else { 0.0 };
        m.map(|x| Complex::new(x * f, 0.0))
    };
    let (ac, bc, qc) = (c(&sa, sa.norm()), c(&sb, scale), c(&sq, scale));
    let Ok(modes) = eigenvalues(&sa) else {
        return RiccatiError::NoConvergence(solver);
    };
    for lambda in modes {
        if lambda.re < -tol {
            continue;
        }
        let shifted = &ac - DMatrix::<Complex<f64>>::identity(n, n) * lambda;
        let mut reach = DMatrix::<Complex<f64>>::zeros(n, n + b.ncols());
        reach.view_mut((0, 0), (n, n)).copy_from(&shifted);
        reach.view_mut((0, n), (n, b.ncols())).copy_from(&bc);
        if reach.singular_values().min() <= tol {
            return RiccatiError::NotStabilisable {
                eigenvalue: lambda,
                solver,
            };
        }
        let mut seen = DMatrix::<Complex<f64>>::zeros(2 * n, n);
        seen.view_mut((0, 0), (n, n)).copy_from(&shifted);
        seen.view_mut((n, 0), (n, n)).copy_from(&qc);
        let svd = seen.svd(false, true);
        let (i, s) =
            svd.singular_values
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |acc, (i, &s)| if s < acc.1 { (i, s) } else { acc },
                );
        if s <= tol {
            let Some(v_t) = svd.v_t else {
                return RiccatiError::NoConvergence(solver);
            };
            // Back to the original states, x = D x̃.
            let mode = DVector::from_fn(n, |k, _| v_t[(i, k)].conj() * scaling.d[k]);
            return RiccatiError::NotDetectable {
                eigenvalue: lambda,
                mode: normalised(mode),
                solver,
            };
        }
    }
    RiccatiError::NoConvergence(solver)
}

/// Scaled so that the largest entry is real and 1 (a readable direction).
fn normalised(v: DVector<Complex<f64>>) -> DVector<Complex<f64>> {
    let big = v.iter().copied().fold(Complex::new(0.0, 0.0), |acc, z| {
        if z.norm() > acc.norm() {
            z
        } else {
            acc
        }
    });
    if big.norm() == 0.0 {
        v
    } else {
        v.map(|z| z / big)
    }
}

fn is_symmetric(m: &DMatrix<f64>) -> bool {
    m.is_square() && (m - m.transpose()).norm() <= 1e-12 * m.norm()
}

fn symmetrised(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// The finite-horizon solution from the algebraic one (Callier & Willems 1981; the
/// form of Kučera 1973): with the stabilising P∞, `A_c = A − G P∞` and `D₀ = S − P∞`,
///
/// ```text
/// P(σ) = P∞ + e^{A_cᵀσ} D₀ (I + Z(σ) D₀)⁻¹ e^{A_c σ},   Z(σ) = ∫₀^σ e^{A_c s} G e^{A_cᵀ s} ds,
/// ```
///
/// Z from the Lyapunov equation `A_c Z + Z A_cᵀ = e^{A_cσ} G e^{A_cᵀσ} − G`. Exact at
/// every σ (no step size, no stiffness: S = 1e12 is as easy as S = 0), and every term
/// decays or stays bounded as σ grows, since A_c is stable. (Δ = P − P∞ solves
/// `Δ' = A_cᵀ Δ + Δ A_c − Δ G Δ`, whose substitution Δ = e^{A_cᵀσ} W e^{A_cσ} leaves
/// `(W⁻¹)' = e^{A_cσ} G e^{A_cᵀσ}`.)
#[derive(Debug, Clone, PartialEq)]
pub struct DreFlow {
    ac: DMatrix<f64>,
    g: DMatrix<f64>,
    p_inf: DMatrix<f64>,
    d0: DMatrix<f64>,
}

impl DreFlow {
    pub fn new(
        a: &DMatrix<f64>,
        g: &DMatrix<f64>,
        p_inf: &DMatrix<f64>,
        s: &DMatrix<f64>,
    ) -> DreFlow {
        DreFlow {
            ac: a - g * p_inf,
            g: g.clone(),
            p_inf: p_inf.clone(),
            d0: s - p_inf,
        }
    }

    /// P at time-to-go σ ≥ 0.
    pub fn at(&self, sigma: f64) -> Result<DMatrix<f64>, String> {
        let n = self.ac.nrows();
        let e = (&self.ac * sigma).exp();
        let rhs = &e * &self.g * e.transpose() - &self.g;
        let z = lyapunov(&self.ac.transpose(), &rhs)?;
        let m = DMatrix::<f64>::identity(n, n) + &z * &self.d0;
        // W = D₀ (I + Z D₀)⁻¹, i.e. Wᵀ = (I + Z D₀)⁻ᵀ D₀ (D₀ symmetric).
        let w = m
            .transpose()
            .full_piv_lu()
            .solve(&self.d0)
            .ok_or_else(|| {
                format!("the finite-horizon Riccati solution is singular at time-to-go {sigma} s")
            })?
            .transpose();
        let p = &self.p_inf + e.transpose() * w * e;
        if p.iter().all(|x| x.is_finite()) {
            Ok(symmetrised(&p))
        } else {
            Err(format!(
                "the finite-horizon Riccati solution is not finite at time-to-go {sigma} s"
            ))
        }
    }
}

/// The finite-horizon solution in closed form: with `[X; Y] = exp(−H σ) [I; S]`,
/// `P(σ) = Y X⁻¹` (the costate λ = P x of the maximum principle, eqs. 13–16). X's columns
/// all grow, at rates spread over H's spectrum, so its condition number grows like
/// exp(σ · spread). Use it over short spans and chain them. The flow map of the Riccati
/// equation is exact: `P(σ₁ + σ₂)` is this with `S = P(σ₁)` over σ₂.
pub fn dre_hamiltonian(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    s: &DMatrix<f64>,
    sigma: f64,
) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let phi = (hamiltonian(a, g, q) * (-sigma)).exp();
    let mut end = DMatrix::<f64>::zeros(2 * n, n);
    end.view_mut((0, 0), (n, n))
        .copy_from(&DMatrix::<f64>::identity(n, n));
    end.view_mut((n, 0), (n, n)).copy_from(s);
    let xy = phi * end;
    let x = xy.rows(0, n).into_owned();
    let y = xy.rows(n, n).into_owned();
    let p = x.transpose().lu().solve(&y.transpose())?.transpose();
    Some(symmetrised(&p))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, v)
    }

    fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).norm() / b.norm()
    }

    #[test]
    fn scalar_care_matches_the_quadratic_formula() {
        // 2 a P − b² P² / r + q = 0  →  P = r (a + √(a² + b² q / r)) / b².
        for (a, b, q, r) in [
            (1.0, 1.0, 1.0, 1.0),
            (-2.0, 0.5, 3.0, 0.1),
            (0.0, 2.0, 1e-4, 10.0),
        ] {
            let lqr = care(
                &m(1, 1, &[a]),
                &m(1, 1, &[b]),
                &m(1, 1, &[q]),
                &m(1, 1, &[r]),
            )
            .unwrap();
            let p = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
            // Rounding level of a few operations on O(1) numbers.
            assert!(
                (lqr.p[(0, 0)] - p).abs() <= 1e-14 * p,
                "a={a}: {} vs {p}",
                lqr.p[(0, 0)]
            );
        }
    }

    #[test]
    fn double_integrator_care_matches_its_closed_form() {
        // ẍ = u, Q = diag(q1, q2), R = r: p12 = √(q1 r), p22 = √(r (q2 + 2 p12)),
        // p11 = p12 p22 / r (the three scalar equations of the CARE).
        for (q1, q2, r) in [(1.0, 0.0, 1.0), (4.0, 1.0, 0.25), (1e3, 2.0, 7.0)] {
            let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
            let b = m(2, 1, &[0.0, 1.0]);
            let lqr = care(&a, &b, &m(2, 2, &[q1, 0.0, 0.0, q2]), &m(1, 1, &[r])).unwrap();
            let p12 = (q1 * r).sqrt();
            let p22 = (r * (q2 + 2.0 * p12)).sqrt();
            let p11 = p12 * p22 / r;
            let expected = m(2, 2, &[p11, p12, p12, p22]);
            assert!(rel(&lqr.p, &expected) <= 1e-14, "{} vs {expected}", lqr.p);
            assert!(lqr.residual <= 1e-15, "residual {}", lqr.residual);
        }
    }

    #[test]
    fn unstabilisable_and_undetectable_problems_are_named() {
        // The unstable mode 1 of diag(1, -1) is not reached by B = [0; 1].
        let e = care(
            &m(2, 2, &[1.0, 0.0, 0.0, -1.0]),
            &m(2, 1, &[0.0, 1.0]),
            &DMatrix::identity(2, 2),
            &m(1, 1, &[1.0]),
        )
        .unwrap_err();
        match &e {
            RiccatiError::NotStabilisable { eigenvalue, .. } => {
                assert!((eigenvalue.re - 1.0).abs() < 1e-12 && eigenvalue.im == 0.0)
            }
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains("not stabilisable"), "{e}");
        // The position of a double integrator, unweighted (Q = diag(0, 1)).
        let e = care(
            &m(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            &m(2, 1, &[0.0, 1.0]),
            &m(2, 2, &[0.0, 0.0, 0.0, 1.0]),
            &m(1, 1, &[1.0]),
        )
        .unwrap_err();
        match &e {
            RiccatiError::NotDetectable {
                eigenvalue, mode, ..
            } => {
                assert!(eigenvalue.norm() < 1e-6, "{eigenvalue}");
                assert!((mode[0] - Complex::new(1.0, 0.0)).norm() < 1e-6, "{mode}");
            }
            other => panic!("{other}"),
        }
        // An undamped oscillator that the cost does not see: modes ±i on the axis.
        let e = care(
            &m(2, 2, &[0.0, 1.0, -1.0, 0.0]),
            &m(2, 1, &[0.0, 1.0]),
            &DMatrix::zeros(2, 2),
            &m(1, 1, &[1.0]),
        )
        .unwrap_err();
        assert!(matches!(e, RiccatiError::NotDetectable { .. }), "{e}");
        // Bad inputs.
        let a = DMatrix::identity(2, 2);
        let b = m(2, 1, &[0.0, 1.0]);
        let bad_r = care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[0.0])).unwrap_err();
        assert!(
            bad_r.to_string().contains("R is not positive definite"),
            "{bad_r}"
        );
        let bad_q = care(&a, &b, &m(2, 2, &[-1.0, 0.0, 0.0, 1.0]), &m(1, 1, &[1.0])).unwrap_err();
        assert!(
            bad_q.to_string().contains("Q is not positive semidefinite"),
            "{bad_q}"
        );
    }

    #[test]
    fn lyapunov_solution_satisfies_its_equation() {
        let a = m(3, 3, &[-1.0, 2.0, 0.0, 0.0, -3.0, 1.0, 0.5, 0.0, -2.0]);
        let c = m(3, 3, &[1.0, 0.2, 0.0, 0.2, 2.0, 0.3, 0.0, 0.3, 3.0]);
        let x = lyapunov(&a, &c).unwrap();
        let res = a.transpose() * &x + &x * &a - &c;
        assert!(res.norm() <= 1e-14 * c.norm(), "{res}");
    }

    #[test]
    fn bartels_stewart_handles_complex_pairs_and_refuses_singular_sums() {
        // 6×6 with two complex pairs and two real modes (2×2 blocks in the Schur form).
        let a = m(
            6,
            6,
            &[
                -1.0, 3.0, 0.2, 0.0, 0.5, 1.0, //
                -3.0, -1.0, 0.0, 0.7, 0.0, 0.3, //
                0.1, 0.0, -0.5, 2.0, 0.4, 0.0, //
                0.0, -0.3, -2.0, -0.5, 0.0, 0.2, //
                0.6, 0.0, 0.0, 0.1, -2.0, 0.0, //
                0.0, 0.2, 0.3, 0.0, 0.0, -4.0,
            ],
        );
        let c = DMatrix::from_fn(6, 6, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let x = lyapunov(&a, &c).unwrap();
        let res = a.transpose() * &x + &x * &a - &c;
        // Backward stable: rounding of ‖A‖‖X‖.
        assert!(res.norm() <= 1e-14 * a.norm() * x.norm(), "{res}");
        // λ = ±1: λ_i + λ_j = 0, no unique solution.
        let e = lyapunov(&m(2, 2, &[1.0, 0.0, 0.0, -1.0]), &DMatrix::identity(2, 2));
        assert!(e.is_err(), "{e:?}");
    }

    #[test]
    fn large_gains_are_accurate_and_their_residual_is_honest() {
        // Review finding A1: ẍ = u with R = 1e-12 has K = [√(q1/r), √(q2/r + 2√(q1/r))]
        // (the double-integrator closed form), gains of 1e6; the old residual
        // normalisation accepted a 9 % error here.
        let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = m(2, 1, &[0.0, 1.0]);
        for r in [1e-12, 1e-14] {
            let lqr = care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[r])).unwrap();
            let k1 = (1.0 / r).sqrt();
            let k2 = (1.0 / r + 2.0 * k1).sqrt();
            assert!((lqr.k[0] - k1).abs() <= 1e-12 * k1, "r = {r}: {}", lqr.k);
            assert!((lqr.k[1] - k2).abs() <= 1e-12 * k2, "r = {r}: {}", lqr.k);
            assert!(lqr.residual <= 1e-15, "residual {}", lqr.residual);
        }
    }

    #[test]
    fn scalar_dre_matches_its_closed_form() {
        // dP/dσ = 2 a P − (b²/r) P² + q, P(0) = s: the Riccati ODE of a scalar system. Solved by
        // separation, with μ = √(a² + b² q / r) and p± = r (a ± μ)/b²:
        // P(σ) = (p₊ (s − p₋) − p₋ (s − p₊) e^{−2μσ}) / ((s − p₋) − (s − p₊) e^{−2μσ}).
        let (a, b, q, r, s): (f64, f64, f64, f64, f64) = (0.5, 2.0, 3.0, 0.7, 4.0);
        let mu = (a * a + b * b * q / r).sqrt();
        let (pp, pm) = (r * (a + mu) / (b * b), r * (a - mu) / (b * b));
        let exact = |sig: f64| {
            let e = (-2.0 * mu * sig).exp();
            (pp * (s - pm) - pm * (s - pp) * e) / ((s - pm) - (s - pp) * e)
        };
        let (am, bm, qm, rm, sm) = (
            m(1, 1, &[a]),
            m(1, 1, &[b]),
            m(1, 1, &[q]),
            m(1, 1, &[r]),
            m(1, 1, &[s]),
        );
        let (g, _) = gain_factors(&bm, &rm).unwrap();
        let lqr = care(&am, &bm, &qm, &rm).unwrap();
        let flow = DreFlow::new(&am, &g, &lqr.p, &sm);
        for i in 0..=12 {
            let sig = i as f64 * 0.25;
            let p = flow.at(sig).unwrap();
            // Both closed forms: rounding of a few exponentials and one solve.
            assert!(
                (p[(0, 0)] - exact(sig)).abs() <= 1e-13 * exact(sig),
                "σ={sig}"
            );
            let closed = dre_hamiltonian(&am, &g, &qm, &sm, sig).unwrap();
            assert!(
                (closed[(0, 0)] - exact(sig)).abs() <= 1e-12 * exact(sig),
                "σ={sig}"
            );
        }
        assert!((lqr.p[(0, 0)] - pp).abs() <= 1e-14 * pp);
    }
}
