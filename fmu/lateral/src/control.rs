//! The steering loop: vehicle, optimal controller and driver (paper 2, Fig. 2), and the
//! driver's stability against its delay.
//!
//! **Driver** (paper eq. 8, the quasi-linear compensatory model of McRuer): the
//! steering-wheel angle answers the lateral deviation Δy through
//!
//! ```text
//! β_d(s) = −K_D (1 + T_L s) e^{−τ s} / ((1 + T_I s)(1 + T_N s)) · Δy(s)
//! ```
//!
//! Eq. 8 as printed is `β̈ (τ + T_N) T_I + β̇ (τ + T_N + T_I) + β = −K T_L Δẏ − K Δy`. It is
//! this model with the delay folded into the neuromuscular lag,
//! `e^{−τs}/(1 + T_N s) ≈ 1/(1 + (τ + T_N) s)`. The two agree to first order in s (the same
//! gain and the same total lag τ + T_N) and differ by τ (T_N + τ/2) s² + O(s³). We keep the
//! delay as a true transport delay on the perceived error `e = Δy + T_L Δẏ`; the delay line
//! lives in the simulation state. Eq. 8 is recovered as τ → 0, its responses differing by
//! O(τ (T_N + τ/2)) (`sim::tests::true_delay_tends_to_paper_eq8_as_the_delay_vanishes`).
//! The loss of stability at large τ is that of the real delay (0.596 s at 20 m/s), not of a
//! lag (eq. 8 as printed loses it only at τ = 0.960 s).
//!
//! **Combined control** (controller 3): the driver's steering-wheel angle plus the
//! optimal controller's correction `i_s δ_LQR`, `δ_LQR = −K (x − x_ref)`.
//!
//! **Critical delay**: [`critical_delay`] bisects on τ with the closed-loop eigenvalues of
//! the loop with a Padé model of the delay. [`phase_margin_delay`] gives the same number
//! exactly from the delay-free loop's crossovers (τ_c = min φ_m / ω_c). The tests compare
//! both with simulations of the true delay.

use crate::riccati::{eigenvalues, spectral_abscissa};
use crate::vehicle::Vehicle;
use nalgebra::{Complex, DMatrix, DVector, RowDVector, RowSVector, SMatrix, SVector};

/// The driver's parameters (paper eq. 8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Driver {
    /// Transport delay τ (s) of the perceived error.
    pub tau: f64,
    /// Neuromuscular lag T_N (s).
    pub t_n: f64,
    /// Lead T_L (s) (the driver's anticipation: he perceives Δy + T_L Δẏ).
    pub t_l: f64,
    /// Lag equalisation T_I (s).
    pub t_i: f64,
    /// Gain K_D [rad of steering wheel per m].
    pub k_d: f64,
}

impl Driver {
    /// The driver's typical parameters, the FMU's defaults (their sources are in the
    /// variable table of lib.rs).
    pub const TYPICAL: Driver = Driver {
        tau: 0.2,
        t_n: 0.1,
        t_l: 1.5,
        t_i: 0.1,
        k_d: 0.1,
    };
}

/// Number of loop states: the vehicle's body-fixed [y, v_y, ε, r] (see
/// [`crate::vehicle`]), then the driver's lag equaliser output d₁ and his
/// steering-wheel angle β_d.
pub const LOOP_STATES: usize = 6;

/// The loop at one forward speed V with the driver's delayed input cut open:
/// `ż = A z + b_w w + b_beta β + b_ref y_ref + b_rate ẏ_ref`. The perceived error is
/// `e = c_e z − (y_ref + T_L ẏ_ref)` (Δy + T_L Δẏ). `w(t) = e(t − τ)` is the delayed
/// perceived error and β an external steering-wheel angle. The front-wheel angle is
/// `δ = (β + β_d)/i_s − K (x − x_ref)`, with the path-error state x = T(V) z. The reference
/// `x_ref = [y_ref, ẏ_ref, ẏ_ref / V, 0]` is the state that follows a straight slanted path
/// exactly (heading along it, no side slip, no yaw rate). So a ramp of y_ref is tracked
/// without a steady error and without feedforward steering.
#[derive(Debug, Clone, PartialEq)]
pub struct SteeringLoop {
    pub a: DMatrix<f64>,
    pub b_w: DVector<f64>,
    pub b_beta: DVector<f64>,
    pub b_ref: DVector<f64>,
    pub b_rate: DVector<f64>,
    pub c_e: RowDVector<f64>,
    /// `δ = c_delta z + d_beta β + d_ref y_ref + d_rate ẏ_ref`.
    pub c_delta: RowDVector<f64>,
    pub d_beta: f64,
    pub d_ref: f64,
    pub d_rate: f64,
    /// The driver's lead T_L (0 without driver): the reference rate's weight in e.
    pub t_l: f64,
}

impl SteeringLoop {
    /// The loop for the vehicle at forward speed `v` and steering ratio `i_s`. It has an
    /// optional LQR gain K on δ (on the path-error state [y, ẏ, ε, ε̇]) and an optional
    /// driver: [`FixedLoop::new`] in dynamic matrices.
    pub fn new(
        vehicle: &Vehicle,
        v: f64,
        i_s: f64,
        lqr: Option<&RowDVector<f64>>,
        driver: Option<&Driver>,
    ) -> SteeringLoop {
        let k = lqr.map(|k| [k[0], k[1], k[2], k[3]]);
        SteeringLoop::from(&FixedLoop::new(vehicle, v, i_s, k.as_ref(), driver))
    }

    /// The same loop with the driver's input fed back without delay (τ = 0):
    /// `w = e = c_e z − y_ref − T_L ẏ_ref`.
    pub fn undelayed(&self) -> SteeringLoop {
        let mut l = self.clone();
        l.a += &self.b_w * &self.c_e;
        l.b_ref -= &self.b_w;
        l.b_rate -= &self.b_w * self.t_l;
        l.b_w.fill(0.0);
        l
    }

    /// The autonomous loop with the delay replaced by its (n, n) Padé model: state
    /// `[z, Padé states]`.
    pub fn with_pade(&self, tau: f64, order: usize) -> DMatrix<f64> {
        let (ap, bp, cp, dp) = pade(tau, order);
        let n = self.a.nrows();
        let k = ap.nrows();
        let mut m = DMatrix::<f64>::zeros(n + k, n + k);
        // ż = A z + b_w (C_p ξ + D_p e), ξ̇ = A_p ξ + B_p e, e = c_e z.
        m.view_mut((0, 0), (n, n))
            .copy_from(&(&self.a + &self.b_w * &self.c_e * dp));
        m.view_mut((0, n), (n, k)).copy_from(&(&self.b_w * &cp));
        m.view_mut((n, 0), (k, n)).copy_from(&(&bp * &self.c_e));
        m.view_mut((n, n), (k, k)).copy_from(&ap);
        m
    }

    /// The delay-free open loop seen by the delay, `L(s) = −c_e (sI − A)⁻¹ b_w`
    /// (negative feedback: the loop closes as `1 + L(s) e^{−τs} = 0`).
    pub fn open_loop(&self, omega: f64) -> Option<Complex<f64>> {
        transfer(&self.a, &self.b_w, &self.c_e, 0.0, omega).map(|e| -e)
    }
}

/// [`SteeringLoop`] at fixed size: the form the simulation steps with (no allocation),
/// and the one place the loop is assembled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedLoop {
    pub a: SMatrix<f64, LOOP_STATES, LOOP_STATES>,
    pub b_w: Col,
    pub b_beta: Col,
    pub b_ref: Col,
    pub b_rate: Col,
    pub c_e: Row,
    pub c_delta: Row,
    pub d_beta: f64,
    pub d_ref: f64,
    pub d_rate: f64,
    pub t_l: f64,
}

type Col = SVector<f64, LOOP_STATES>;
type Row = RowSVector<f64, LOOP_STATES>;

impl FixedLoop {
    /// See [`SteeringLoop::new`]; `lqr` is K = [K_1, K_2, K_3, K_4].
    pub fn new(
        vehicle: &Vehicle,
        v: f64,
        i_s: f64,
        lqr: Option<&[f64; 4]>,
        driver: Option<&Driver>,
    ) -> FixedLoop {
        let (a_vehicle, b_vehicle) = vehicle.body_dynamics_fixed(v);
        let mut c_delta = Row::zeros();
        let (mut d_ref, mut d_rate) = (0.0, 0.0);
        if let Some(k) = lqr {
            // K x = K T z with T: ẏ = v_y + V ε.
            c_delta[0] = -k[0];
            c_delta[1] = -k[1];
            c_delta[2] = -(k[1] * v + k[2]);
            c_delta[3] = -k[3];
            d_ref = k[0];
            d_rate = k[1] + k[2] / v.max(crate::vehicle::V_CUTOFF);
        }
        let mut b_w = Col::zeros();
        let mut c_e = Row::zeros();
        let mut a = SMatrix::<f64, LOOP_STATES, LOOP_STATES>::zeros();
        let mut t_l = 0.0;
        if let Some(d) = driver {
            c_delta[5] = 1.0 / i_s;
            // T_I ḋ₁ = −K_D w − d₁, T_N β̇_d = d₁ − β_d.
            a[(4, 4)] = -1.0 / d.t_i;
            b_w[4] = -d.k_d / d.t_i;
            a[(5, 4)] = 1.0 / d.t_n;
            a[(5, 5)] = -1.0 / d.t_n;
            // y + T_L ẏ = y + T_L (v_y + V ε).
            c_e[0] = 1.0;
            c_e[1] = d.t_l;
            c_e[2] = d.t_l * v;
            t_l = d.t_l;
        }
        // ż = A z + B δ.
        a.fixed_view_mut::<4, 4>(0, 0).copy_from(&a_vehicle);
        for i in 0..4 {
            for j in 0..LOOP_STATES {
                a[(i, j)] += b_vehicle[i] * c_delta[j];
            }
        }
        let below =
            |f: &dyn Fn(f64) -> f64| Col::from_fn(|i, _| if i < 4 { f(b_vehicle[i]) } else { 0.0 });
        FixedLoop {
            a,
            b_w,
            b_beta: below(&|b| b / i_s),
            b_ref: below(&|b| b * d_ref),
            b_rate: below(&|b| b * d_rate),
            c_e,
            c_delta,
            d_beta: 1.0 / i_s,
            d_ref,
            d_rate,
            t_l,
        }
    }

    /// See [`SteeringLoop::undelayed`].
    pub fn undelayed(&self) -> FixedLoop {
        let mut l = *self;
        l.a += self.b_w * self.c_e;
        l.b_ref -= self.b_w;
        l.b_rate -= self.b_w * self.t_l;
        l.b_w.fill(0.0);
        l
    }
}

impl From<&FixedLoop> for SteeringLoop {
    fn from(l: &FixedLoop) -> SteeringLoop {
        let col = |c: &Col| DVector::from_column_slice(c.as_slice());
        let row = |r: &Row| RowDVector::from_row_slice(r.as_slice());
        SteeringLoop {
            a: DMatrix::from_column_slice(LOOP_STATES, LOOP_STATES, l.a.as_slice()),
            b_w: col(&l.b_w),
            b_beta: col(&l.b_beta),
            b_ref: col(&l.b_ref),
            b_rate: col(&l.b_rate),
            c_e: row(&l.c_e),
            c_delta: row(&l.c_delta),
            d_beta: l.d_beta,
            d_ref: l.d_ref,
            d_rate: l.d_rate,
            t_l: l.t_l,
        }
    }
}

/// `c (jω I − A)⁻¹ b + d`, the frequency response of a single-input single-output
/// state-space model (`None` where jω is an eigenvalue of A).
pub fn transfer(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &RowDVector<f64>,
    d: f64,
    omega: f64,
) -> Option<Complex<f64>> {
    let n = a.nrows();
    let s = Complex::new(0.0, omega);
    let m = DMatrix::<Complex<f64>>::identity(n, n) * s - a.map(|x| Complex::new(x, 0.0));
    let x = m.lu().solve(&b.map(|x| Complex::new(x, 0.0)))?;
    Some(
        c.iter()
            .zip(x.iter())
            .map(|(c, xi)| xi * *c)
            .sum::<Complex<f64>>()
            + d,
    )
}

/// State-space model `(A, B, C, D)` of the (n, n) Padé approximant of `e^{−τs}`
/// (controllable canonical form in the normalised variable τs, then scaled to time);
/// order 0 or τ = 0 is the identity.
pub fn pade(tau: f64, order: usize) -> (DMatrix<f64>, DVector<f64>, RowDVector<f64>, f64) {
    if order == 0 || tau == 0.0 {
        return (
            DMatrix::zeros(0, 0),
            DVector::zeros(0),
            RowDVector::zeros(0),
            1.0,
        );
    }
    let n = order;
    // e^{−p} ≈ N(p)/D(p), D(p) = Σ c_k p^k, N(p) = D(−p),
    // c_k = (2n − k)! n! / ((2n)! k! (n − k)!).
    let mut c = vec![1.0; n + 1];
    for k in 0..n {
        c[k + 1] = c[k] * (n - k) as f64 / ((2 * n - k) as f64 * (k + 1) as f64);
    }
    let d: Vec<f64> = c.iter().map(|ck| ck / c[n]).collect();
    let num: Vec<f64> = (0..=n)
        .map(|k| if k % 2 == 0 { d[k] } else { -d[k] })
        .collect();
    let direct = num[n];
    let mut a = DMatrix::<f64>::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..n {
        a[(n - 1, j)] = -d[j];
    }
    let mut b = DVector::<f64>::zeros(n);
    b[n - 1] = 1.0;
    let cvec = RowDVector::from_iterator(n, (0..n).map(|k| num[k] - direct * d[k]));
    (a / tau, b / tau, cvec, direct)
}

/// Whether the loop with delay τ is asymptotically stable, judged on its Padé model
/// of order `order` (all eigenvalues in the open left half-plane).
pub fn is_stable(lp: &SteeringLoop, tau: f64, order: usize) -> Result<bool, String> {
    let m = if tau == 0.0 {
        lp.undelayed().a
    } else {
        lp.with_pade(tau, order)
    };
    Ok(spectral_abscissa(&m)? < 0.0)
}

/// Padé order of the stability test. The (6, 6) approximant's error is
/// (6!)²/(12! 13!) (ωτ)¹³ ≈ 1.7e-13 at ωτ = 1 (the driver loops here cross over at
/// ωτ ≈ 0.6–0.75): far below what the bisection resolves. Its companion form has
/// entries spanning six decades; the balancing in [`eigenvalues`] keeps the
/// eigenvalues accurate (without it the critical delay moved by 1e-8 relative).
pub const PADE_ORDER: usize = 6;

/// The smallest delay at which the driver loop loses stability, by a scan in steps of
/// `tau_max / 1000` for the first unstable delay, then bisection to `tol` seconds.
/// `Ok(None)`: stable for every delay up to `tau_max`.
pub fn critical_delay(lp: &SteeringLoop, tau_max: f64, tol: f64) -> Result<Option<f64>, String> {
    if !(tol > 0.0 && tau_max > 0.0 && tol.is_finite() && tau_max.is_finite()) {
        return Err(format!(
            "critical delay search: tau_max = {tau_max} s and tol = {tol} s must be positive and finite"
        ));
    }
    if !is_stable(lp, 0.0, PADE_ORDER)? {
        return Err("the driver loop is unstable even without delay".into());
    }
    let steps = 1000;
    let mut lo = 0.0;
    let mut hi = None;
    for i in 1..=steps {
        let tau = tau_max * i as f64 / steps as f64;
        if is_stable(lp, tau, PADE_ORDER)? {
            lo = tau;
        } else {
            hi = Some(tau);
            break;
        }
    }
    let Some(mut hi) = hi else {
        return Ok(None);
    };
    // Bounded: each halving gains a bit, and 200 of them reach any tolerance down to
    // an ulp of tau_max (a tol below that would otherwise never be met).
    for _ in 0..200 {
        if hi - lo <= tol {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if is_stable(lp, mid, PADE_ORDER)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(Some(0.5 * (lo + hi)))
}

/// A gain crossover of the delay-free loop: `|L(jω)| = 1` at ω, with phase margin φ
/// (in (0, 2π]) — the delay τ = φ/ω puts the loop exactly on the stability boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossover {
    pub omega: f64,
    pub phase_margin: f64,
}

/// The crossovers of `|L(jω)| = 1` on [ω_lo, ω_hi] (log scan, bisection to rounding).
pub fn crossovers(lp: &SteeringLoop, omega_lo: f64, omega_hi: f64) -> Vec<Crossover> {
    let gain = |w: f64| lp.open_loop(w).map(|l| l.norm().ln());
    let n = 20_000;
    let at = |i: usize| omega_lo * (omega_hi / omega_lo).powf(i as f64 / n as f64);
    let mut out = Vec::new();
    let mut prev = gain(at(0));
    for i in 1..=n {
        let cur = gain(at(i));
        if let (Some(g0), Some(g1)) = (prev, cur) {
            if g0.signum() != g1.signum() {
                let (mut a, mut b) = (at(i - 1), at(i));
                for _ in 0..200 {
                    let mid = (a * b).sqrt();
                    match gain(mid) {
                        Some(g) if g.signum() == g0.signum() => a = mid,
                        Some(_) => b = mid,
                        None => break,
                    }
                    if b - a <= 1e-15 * b {
                        break;
                    }
                }
                let omega = (a * b).sqrt();
                if let Some(l) = lp.open_loop(omega) {
                    // Margin to −180°, brought into (0, 2π].
                    let mut phi =
                        (l.arg() + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI);
                    if phi == 0.0 {
                        phi = 2.0 * std::f64::consts::PI;
                    }
                    out.push(Crossover {
                        omega,
                        phase_margin: phi,
                    });
                }
            }
        }
        prev = cur;
    }
    out
}

/// The critical delay from the crossovers: `min φ/ω`. It is valid when the delay-free loop is
/// stable: the first root crossing the imaginary axis as τ grows does so at a crossover
/// frequency, when the delay's phase lag ωτ uses up the margin.
pub fn phase_margin_delay(lp: &SteeringLoop) -> Option<f64> {
    crossovers(lp, 1e-4, 1e4)
        .iter()
        .map(|c| c.phase_margin / c.omega)
        .fold(None, |acc: Option<f64>, t| {
            Some(acc.map_or(t, |a| a.min(t)))
        })
}

/// Eigenvalues of the loop with the Padé model of the delay (for reports).
pub fn loop_eigenvalues(lp: &SteeringLoop, tau: f64) -> Result<Vec<Complex<f64>>, String> {
    if tau == 0.0 {
        eigenvalues(&lp.undelayed().a)
    } else {
        eigenvalues(&lp.with_pade(tau, PADE_ORDER))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SEDAN: Vehicle = Vehicle::RAJAMANI_SEDAN;
    const DRIVER: Driver = Driver::TYPICAL;

    #[test]
    fn pade_model_approximates_the_delay() {
        // |e^{−jx} − R_n(jx)| ≈ (n!)² / ((2n)! (2n+1)!) x^{2n+1}: for n = 6, 1.7e-13
        // at x = 1 and 2.8e-7 at x = 3; at x = 0.1 only the realisation's rounding is
        // left. Tolerances: a few times those.
        let tau = 0.3;
        for (x, tol) in [(0.1, 1e-14), (1.0, 1e-12), (3.0, 1e-6)] {
            let (a, b, c, d) = pade(tau, PADE_ORDER);
            let g = transfer(&a, &b, &c, d, x / tau).unwrap();
            let exact = Complex::new(0.0, -x).exp();
            assert!((g - exact).norm() <= tol, "x = {x}: {g} vs {exact}");
        }
    }

    #[test]
    fn critical_delay_by_bisection_equals_the_phase_margin_formula() {
        for v in [10.0, 20.0, 30.0] {
            let lp = SteeringLoop::new(&SEDAN, v, 16.0, None, Some(&DRIVER));
            let bis = critical_delay(&lp, 2.0, 1e-10).unwrap().unwrap();
            let pm = phase_margin_delay(&lp).unwrap();
            // The Padé model's error at the crossover (ωτ about 0.6–0.75) is below 1e-14.
            // The bisection stops at 1e-10 s. The critical eigenvalue (simple, crossing the
            // axis at d Re λ/dτ ≈ 0.2 1/s²) is computed to about 1e-12. 1e-8 relative
            // covers all three.
            assert!(
                (bis - pm).abs() <= 1e-8 * pm,
                "V = {v}: bisection {bis}, phase margin {pm}"
            );
            println!("V = {v} m/s: critical driver delay {bis:.10} s (phase margin {pm:.10} s)");
        }
    }
}
