"""Random stabilisable LQR problems, solved by SciPy and by an exact-residual reference.

Run by tests/tests/lateral_scipy.rs as `python care_random.py <count> <seed> <out.json>`;
writes one JSON document, a list of cases {kind, n, m, a, b, q, r, p_scipy, p_exact,
kappa, reference_error} with matrices as row-major lists, and prints a summary.

Four kinds of problem, `count` of them in turn (2 to 6 states, 1 to 3 inputs):
- `generic`: A, B standard normal (A mostly unstable), Q = C'C with C of 1 to n rows
  (semidefinite when fewer than n), R = D'D + 0.1 I; kept if (A, B) is controllable and
  (A, C) observable (Kalman ranks).
- `uncontrollable`: (A, B) stabilisable but not controllable: in exact arithmetic
  A = S^-1 [[A11, A12], [0, A22]] S, B = S^-1 [B1; 0], with A22 stable (its modes
  1/8 or more left of the axis) and S an integer matrix of determinant 1, so the float
  data hold the uncontrollable subspace exactly (entries are multiples of 1/64).
- `jordan`: A has an exact double zero eigenvalue with one Jordan block (the vehicle
  model's structure: a position and its rate), built as `uncontrollable` with a
  [[0, 1], [0, 0]] block and B generic.
- `scaled`: a generic problem in badly scaled state coordinates x = D x' with
  D = diag(10^u), u uniform in [-4, 4], and Q, R multiplied by 10^u, u in [-6, 6]:
  entries spanning up to 16 decades, rounded (not powers of 2, so that the scaling
  is not undone exactly by a balancing).

The reference P* solves the CARE of the float data (taken as exact rationals): from
SciPy's P, three Newton steps P <- P + X with A_c' X + X A_c = -Res(P), where the
residual Res(P) = A'P + PA - P B R^-1 B' P + Q is computed exactly with Python's
Fractions (R^-1 exactly too) and only the correction X is solved in floating point.
Newton converges quadratically, and the correction's own relative error (the
Lyapunov solve's conditioning times 1e-16) only touches the next, smaller
correction: `reference_error` = |last correction| / |P*| bounds what is left.

`kappa` is the relative condition number of the CARE (Byers; Kenney & Hewer 1990),
kappa = |Omega^-1| (|Q| + 2 |A| |P| + |G| |P|^2) / |P| with Omega(X) = A_c' X + X A_c,
|Omega^-1| = 1 / sigma_min(I (x) A_c' + A_c' (x) I) (Frobenius norms): a backward-stable
solver's relative error in P is up to about kappa * 1.1e-16.
"""
import json
import sys
from fractions import Fraction

import mpmath as mp
import numpy as np
import scipy.linalg as sl


def kalman_rank(a, b):
    n = a.shape[0]
    blocks = [b]
    for _ in range(n - 1):
        blocks.append(a @ blocks[-1])
    return np.linalg.matrix_rank(np.hstack(blocks))


# --- exact rational matrices (lists of lists of Fraction) -----------------------------

def frac(m):
    return [[Fraction(float(x)) for x in row] for row in np.atleast_2d(m)]


def mul(x, y):
    return [[sum(x[i][k] * y[k][j] for k in range(len(y))) for j in range(len(y[0]))] for i in range(len(x))]


def add(*ms):
    return [[sum(m[i][j] for m in ms) for j in range(len(ms[0][0]))] for i in range(len(ms[0]))]


def neg(x):
    return [[-v for v in row] for row in x]


def tr(x):
    return [list(col) for col in zip(*x)]


def inverse(x):
    """Gauss-Jordan in exact arithmetic (R is small and positive definite)."""
    n = len(x)
    aug = [row[:] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(x)]
    for c in range(n):
        p = next(r for r in range(c, n) if aug[r][c] != 0)
        aug[c], aug[p] = aug[p], aug[c]
        piv = aug[c][c]
        aug[c] = [v / piv for v in aug[c]]
        for r in range(n):
            if r != c and aug[r][c] != 0:
                f = aug[r][c]
                aug[r] = [v - f * w for v, w in zip(aug[r], aug[c])]
    return [row[n:] for row in aug]


def to_float(x):
    return np.array([[float(v) for v in row] for row in x])


def lyapunov(ac, c):
    """X of Ac' X + X Ac = C, solved in balanced coordinates Ac = D Ab D^-1 (D diagonal,
    powers of 2), Ab' Y + Y Ab = D C D, X = D^-1 Y D^-1: without it the Bartels-Stewart
    solve loses the accuracy of the badly scaled problems."""
    _, (d, _) = sl.matrix_balance(ac, permute=False, separate=True)
    ab = ac * d[None, :] / d[:, None]
    y = sl.solve_continuous_lyapunov(ab.T, c * d[:, None] * d[None, :])
    x = y / d[:, None] / d[None, :]
    return 0.5 * (x + x.T)


class Exact:
    """The CARE of float data A, B, Q, R, with its residual in exact arithmetic."""

    def __init__(self, a, b, q, r):
        self.a, self.b, self.q = frac(a), frac(b), frac(q)
        self.r_inv_bt = mul(inverse(frac(r)), tr(self.b))
        self.g = mul(self.b, self.r_inv_bt)
        self.g_float = to_float(self.g)
        self.a_float = np.asarray(a)

    def residual(self, p):
        pa = mul(p, self.a)
        return add(tr(pa), pa, neg(mul(mul(p, self.g), p)), self.q)

    def refine(self, p_float, steps=8):
        """P* from a good start: Newton steps with the exact residual, until the
        correction is below 1e-16 of P or stops shrinking. Returns P* (exact) and the
        relative size of the last correction."""
        p = frac(p_float)
        last = np.inf
        for _ in range(steps):
            res = to_float(self.residual(p))
            pf = to_float(p)
            ac = self.a_float - self.g_float @ pf
            x = lyapunov(ac, -res)
            size = np.linalg.norm(x) / np.linalg.norm(pf)
            if size >= last:
                break
            p = add(p, frac(x))
            last = size
            if last < 1e-16:
                break
        return p, last

    def gain(self, p):
        return to_float(mul(self.r_inv_bt, p))


UNIT_ROUNDOFF = 2.0 ** -53


def sensitivity(a, b, q, r, p, rng, hard, draws=8):
    """The noise floor of K: the first-order change of K = R^-1 B' P when every entry of
    A, B, Q, R moves by the unit roundoff relative to itself (random signs, Q and R
    kept symmetric), the largest of `draws` draws, relative to |K|. Storing the data
    in floating point already costs this much; no solver can promise less. For the
    `hard` cases in 60-digit arithmetic (their Lyapunov operator is too ill-conditioned
    for double precision)."""
    def signs(m, sym=False):
        e = rng.choice([-1.0, 1.0], m.shape)
        if sym:
            e = np.triu(e) + np.triu(e, 1).T
        return UNIT_ROUNDOFF * e * m
    perturbations = [(signs(a), signs(b), signs(q, True), signs(r, True)) for _ in range(draws)]
    if hard:
        ctx = mp.workdps(MP_DIGITS)
        M, inv, lyap = (lambda x: mp.matrix(np.atleast_2d(x).tolist())), mp.inverse, mp_lyapunov
        norm = lambda x: float(mp.mnorm(x, "f"))
    else:
        import contextlib
        ctx = contextlib.nullcontext()
        M, inv, lyap, norm = np.atleast_2d, np.linalg.inv, lyapunov, np.linalg.norm
    with ctx:
        A, B, Q, R, P = M(a), M(b), M(q), M(r), M(p)
        r_inv = inv(R)
        G = B @ r_inv @ B.T
        ac = A - G @ P
        K = r_inv @ B.T @ P
        worst = 0.0
        for da, db, dq, dr in perturbations:
            da, db, dq, dr = M(da), M(db), M(dq), M(dr)
            dg = db @ r_inv @ B.T + B @ r_inv @ db.T - B @ r_inv @ dr @ r_inv @ B.T
            dp = lyap(ac, -(da.T @ P + P @ da + dq - P @ dg @ P))
            dk = r_inv @ (db.T @ P + B.T @ dp - dr @ K)
            worst = max(worst, norm(dk) / norm(K))
        return worst


MP_DIGITS = 60


def mp_reference(a, b, q, r):
    """P* and K* in 60-digit arithmetic, for the cases where the double-precision
    correction cannot converge (its Lyapunov operator too ill-conditioned): the matrix
    sign function of the Hamiltonian (Newton with determinant scaling), then Newton
    steps until the correction is below 1e-45 of P. Also the noise floor, in the same
    precision."""
    with mp.workdps(MP_DIGITS):
        n = a.shape[0]
        A, B, Q, R = (mp.matrix(np.atleast_2d(x).tolist()) for x in (a, b, q, r))
        r_inv_bt = mp.inverse(R) * B.T
        G = B * r_inv_bt
        H = mp.matrix(2 * n, 2 * n)
        for i in range(n):
            for j in range(n):
                H[i, j], H[i, n + j] = A[i, j], -G[i, j]
                H[n + i, j], H[n + i, n + j] = -Q[i, j], -A[j, i]
        Z = H
        for _ in range(200):
            c = abs(mp.det(Z)) ** (-mp.mpf(1) / (2 * n))
            nxt = (Z * c + mp.inverse(Z) / c) / 2
            done = mp.mnorm(nxt - Z, 1) <= mp.mpf(10) ** (-MP_DIGITS + 10) * mp.mnorm(nxt, 1)
            Z = nxt
            if done:
                break
        W11, W12 = Z[:n, :n], Z[:n, n:]
        W21, W22 = Z[n:, :n], Z[n:, n:]
        eye = mp.eye(n)
        lhs = mp.matrix(2 * n, n)
        rhs = mp.matrix(2 * n, n)
        for i in range(n):
            for j in range(n):
                lhs[i, j], lhs[n + i, j] = W12[i, j], W22[i, j] + eye[i, j]
                rhs[i, j], rhs[n + i, j] = -(W11[i, j] + eye[i, j]), -W21[i, j]
        normal, right = lhs.T * lhs, lhs.T * rhs
        P = mp.matrix(n, n)
        for j in range(n):
            col = mp.lu_solve(normal, right[:, j])
            for i in range(n):
                P[i, j] = col[i]
        P = (P + P.T) / 2
        for _ in range(30):
            res = A.T * P + P * A - P * G * P + Q
            ac = A - G * P
            X = mp_lyapunov(ac, -res)
            P = P + (X + X.T) / 2
            if mp.mnorm(X, 1) <= mp.mpf(10) ** -45 * mp.mnorm(P, 1):
                break
        K = r_inv_bt * P
        stable = max(mp.re(e) for e in mp.eig(A - G * P)[0]) < 0
        to_np = lambda m: np.array([[float(m[i, j]) for j in range(m.cols)] for i in range(m.rows)])
        return to_np(P), to_np(K), stable


def mp_lyapunov(ac, c):
    """X of Ac' X + X Ac = C by the Kronecker form in mp arithmetic (n <= 6)."""
    n = ac.rows
    big = mp.matrix(n * n, n * n)
    for i in range(n):
        for j in range(n):
            for k in range(n):
                # row (i, j): sum_k Ac[k, i] X[k, j] + sum_k X[i, k] Ac[k, j]
                big[i * n + j, k * n + j] += ac[k, i]
                big[i * n + j, i * n + k] += ac[k, j]
    rhs = mp.matrix([c[i, j] for i in range(n) for j in range(n)])
    x = mp.lu_solve(big, rhs)
    out = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            out[i, j] = x[i * n + j]
    return out


def dyadic(rng, shape, scale=1.0):
    """Standard normal entries rounded to multiples of 1/64 (exact in products with
    small integers)."""
    return np.round(scale * rng.standard_normal(shape) * 64) / 64


def unimodular(rng, n):
    """An integer matrix of determinant 1 and its integer inverse (products of
    elementary row operations with small multipliers)."""
    s = np.eye(n, dtype=np.int64)
    for _ in range(n):
        i, j = rng.choice(n, 2, replace=False)
        s[i] += int(rng.choice([-1, 1])) * s[j]
    s_inv = np.round(np.linalg.inv(s)).astype(np.int64)
    assert np.array_equal(s @ s_inv, np.eye(n, dtype=np.int64))
    return s.astype(float), s_inv.astype(float)


def structured(rng, n, m, jordan):
    """A = S^-1 [[A11, A12], [0, A22]] S and B = S^-1 [B1; 0] (uncontrollable, A22
    stable), or with A's leading block [[0, 1], [0, 0]] and B generic (jordan)."""
    k = int(rng.integers(1, n)) if not jordan else 2
    t = dyadic(rng, (n, n))
    b0 = dyadic(rng, (n, m))
    if jordan:
        t[:2, :2] = [[0.0, 1.0], [0.0, 0.0]]
        t[2:, :2] = 0.0
    else:
        # A22 upper triangular with diagonal in [-3, -1/8]: stable, exactly.
        t[k:, :k] = 0.0
        a22 = np.triu(dyadic(rng, (n - k, n - k)), 1)
        a22 += np.diag(-np.round(rng.uniform(0.125, 3.0, n - k) * 64) / 64)
        t[k:, k:] = a22
        b0[k:, :] = 0.0
    s, s_inv = unimodular(rng, n)
    return s_inv @ t @ s, s_inv @ b0


def problem(rng, kind):
    while True:
        n = int(rng.integers(2, 7))
        m = int(rng.integers(1, 4))
        p = int(rng.integers(1, n + 1))
        if kind in ("generic", "scaled"):
            a = rng.standard_normal((n, n))
            b = rng.standard_normal((n, m))
        else:
            if kind == "jordan" and n < 3:
                continue
            a, b = structured(rng, n, m, kind == "jordan")
        c = rng.standard_normal((p, n))
        d = rng.standard_normal((m, m))
        q = c.T @ c
        r = d.T @ d + 0.1 * np.eye(m)
        if kind == "scaled":
            dx = 10.0 ** rng.uniform(-2, 2, n)
            a = (a * dx[None, :]) / dx[:, None]
            b = b / dx[:, None]
            q = (q / dx[None, :]) / dx[:, None] * 10.0 ** rng.uniform(-3, 3)
            r = r * 10.0 ** rng.uniform(-3, 3)
        q = 0.5 * (q + q.T)
        r = 0.5 * (r + r.T)
        if kind in ("generic", "scaled") and kalman_rank(a, b) < n:
            continue
        if kind == "uncontrollable" and kalman_rank(a, b) == n:
            continue
        if kalman_rank(a.T, c.T) < n:
            continue
        return a, b, q, r


KINDS = ["generic", "uncontrollable", "jordan", "scaled"]


def main(count, seed, path):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        kind = KINDS[i % len(KINDS)]
        a, b, q, r = problem(rng, kind)
        try:
            p_scipy = sl.solve_continuous_are(a, b, q, r)
        except ValueError as e:
            print(f"case {i} ({kind}): SciPy fails: {e}")
            raise
        exact = Exact(a, b, q, r)
        p_star, ref_err = exact.refine(p_scipy)
        k_star = exact.gain(p_star)
        p_f = to_float(p_star)
        reference = "double"
        if not ref_err < 1e-16:
            # The double-precision correction does not converge: 60 digits.
            p_f, k_star, stable = mp_reference(a, b, q, r)
            assert stable, f"case {i}: the 60-digit reference is not stabilising"
            reference, ref_err = "mp60", 0.0
        k_scipy = np.linalg.solve(r, b.T @ p_scipy)
        out.append({
            "kind": kind, "n": a.shape[0], "m": b.shape[1],
            "a": a.tolist(), "b": b.tolist(), "q": q.tolist(), "r": r.tolist(),
            "p_scipy": p_scipy.tolist(), "p_exact": p_f.tolist(), "k_exact": k_star.tolist(),
            "scipy_error": float(np.linalg.norm(k_scipy - k_star) / np.linalg.norm(k_star)),
            "noise_floor": float(sensitivity(a, b, q, r, p_f, np.random.default_rng([seed, i]),
                                             reference == "mp60")),
            "reference_error": float(ref_err), "reference": reference,
        })
    with open(path, "w") as f:
        json.dump(out, f)
    worst = max(out, key=lambda c: c["scipy_error"])
    print(f"{len(out)} problems (seed {seed}; {', '.join(KINDS)}): SciPy's gain within "
          f"{worst['scipy_error']:.1e} of the exact-residual reference (case {out.index(worst)}, "
          f"{worst['kind']}, noise floor {worst['noise_floor']:.1e}); largest noise floor "
          f"{max(c['noise_floor'] for c in out):.1e}; reference corrections below "
          f"{max(c['reference_error'] for c in out):.1e}")


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]), sys.argv[3])
