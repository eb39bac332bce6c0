//! The simulation: the steering loop integrated exactly between communication points.
//!
//! Over any interval where the inputs are smooth, everything that drives the loop
//! solves a linear ODE itself: the sinusoidal steering (a harmonic oscillator), the
//! held inputs (constants) and the delayed perceived error (a ramp, see below). So the
//! loop and its drivers form one autonomous linear system `ξ̇ = M ξ`, advanced by
//! `ξ(t + h) = exp(M h) ξ(t)` (nalgebra's scaling-and-squaring Padé `exp`). The
//! interval is split where something jumps: the steering pulse's edges, a change of
//! `y_ref` arriving through the driver's delay, and the delay line's grid points.
//!
//! **The step's arithmetic.** ξ has 13 components and the step path works on fixed-size
//! matrices (nalgebra's `SMatrix`): a step allocates nothing. At a constant speed `exp(M h)`
//! depends only on the sub-step's length h. The map of a full grid cell is computed with the
//! model. The others are kept in [`State`] with the generator and length they come from,
//! [`MapCache`]. That cache is no FMU state: a map is a pure function of them, computed again
//! to the same bits after a restore. The maps come from the Padé `exp` on a dynamic matrix,
//! whose products round as matrixmultiply's kernels do. The fixed-size product with ξ sums
//! in the dynamic one's order (`fixed_size_map_is_the_dynamic_one_to_the_bit`).
//!
//! A speed that is an input changes M every step. There the step sums the Taylor series of
//! `exp(M h) ξ` on the vector, [`taylor`]: one product with M per term instead of a new
//! matrix exponential, truncated below the unit roundoff u. With θ = ‖M h‖∞ ≤ 1 it differs
//! from the exact exp(M h) ξ by at most about 120 u ‖ξ‖∞. The parts:
//! - u of truncation;
//! - each term's product (13 long, then a division by k) off by γ₁₄ θ/k of the previous
//!   term, carried on by at most e^θ;
//! - the sum of at most 19 terms whose norms add to at most e^θ ‖ξ‖∞.
//!
//! Together u + γ₁₄ e (e − 1) + γ₁₉ e ≈ 120 u. The test
//! `taylor_step_matches_the_pade_map_at_random_speeds` holds the difference from the Padé
//! map to 128 u ‖ξ‖∞ over the speed range. Beyond θ = 1 (long steps at low speed) the step
//! takes the map.
//!
//! **The delay line.** The driver's perceived error `e = Δy + T_L Δẏ` is sampled on a grid
//! `t₀ + k dt` with `dt = τ/N ≤ h_max`. So the delayed argument of a grid cell is exactly an
//! earlier cell. Between samples it is interpolated linearly (a first-order hold), the one
//! approximation here. The delayed signal is exact at the grid points and within
//! `dt²/8 · max|ë|` between them. A `y_ref` change makes e jump. It is not smeared over a
//! cell but kept exactly: the delayed reference is piecewise constant, from a short list of
//! change times. Before the start the driver perceived no error (the disturbances act from
//! t₀ on, as in the paper). All of it — samples, change list, grid index — is in [`State`],
//! so it survives get/set FMU state.
//!
//! **A varying speed** (`speed_input`): the forward speed is an input, held over each
//! communication step as FMI 2.0 co-simulation inputs are (the FMU cannot interpolate
//! inputs). Within a step the loop is linear and time-invariant. So the stepping stays exact
//! (to the series' rounding, above) for the staircase V(t) the master gives. The body-fixed
//! state of [`crate::vehicle`] makes each step of V exact too: ẏ = v_y + V ε moves by ΔV ε,
//! the integral of the V̇ ε term. Against a smooth V(t) the staircase is first order in the
//! communication step (tests/python/lateral_fmpy.py, check `speed`, measures it against
//! SciPy's solve_ivp). The LQR gain follows V from a table of algebraic Riccati solutions,
//! [`GainTable`].
//!
//! **The finite-horizon gain** K(t) = R⁻¹ Bᵀ P(t) changes with time. It is held at its
//! value at the middle of each sub-step, sub-steps being at most `h_max` long. That is a
//! sampled-data controller updated every `h_max`; the error is second order in h_max. P(t) is
//! the closed-form solution of the backward Riccati equation (paper eq. 17), [`DreFlow`],
//! evaluated where it is needed: no integration, no step size and no stored schedule. For
//! t > t_f the problem is not defined (with S = 0 the gain would go open). So steps past t_f
//! are refused; the FMU ends there instead.

use crate::control::{Driver, FixedLoop, LOOP_STATES};
use crate::riccati::{self, care, gain_factors, DreFlow, RiccatiError};
use crate::vehicle::{self, Vehicle, V_CUTOFF};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Which controller steers (the FMU's `controller`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Controller {
    /// Fixed steering wheel: only the external steering and the disturbances.
    None,
    Driver,
    Lqr,
    DriverAndLqr,
}

impl Controller {
    pub fn from_code(code: i32) -> Option<Controller> {
        match code {
            0 => Some(Controller::None),
            1 => Some(Controller::Driver),
            2 => Some(Controller::Lqr),
            3 => Some(Controller::DriverAndLqr),
            _ => None,
        }
    }
    pub fn driver(self) -> bool {
        matches!(self, Controller::Driver | Controller::DriverAndLqr)
    }
    pub fn lqr(self) -> bool {
        matches!(self, Controller::Lqr | Controller::DriverAndLqr)
    }
}

/// Steering-wheel disturbances (paper 2, Figs. 9–13).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbances {
    /// Amplitude (rad) and frequency (Hz) of `A sin(2π f t)`.
    pub sine_amplitude: f64,
    pub sine_frequency: f64,
    /// A rectangular steering-wheel pulse of `impulse_angle` (rad) on
    /// `[impulse_time, impulse_time + impulse_duration)`.
    pub impulse_angle: f64,
    pub impulse_time: f64,
    pub impulse_duration: f64,
}

impl Disturbances {
    fn pulse(&self, t: f64) -> f64 {
        if t >= self.impulse_time && t < self.impulse_time + self.impulse_duration {
            self.impulse_angle
        } else {
            0.0
        }
    }
    fn omega(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.sine_frequency
    }
}

/// The LQR's weights: Q diagonal on [y, ẏ, ε, ε̇], R on δ, S for the finite horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    pub q: [f64; 4],
    pub r: f64,
    pub s: [f64; 4],
}

impl Weights {
    /// Bryson's rule, Q_i = 1/x_i,max², R = 1/δ_max², no terminal weight: the FMU's defaults.
    /// δ_max = 0.034 rad is the front-wheel angle of a 4 m/s² steady turn at 20 m/s. For
    /// the sedan (L = 2.68 m, K_us = 1.76e-3 rad s²/m) that is δ = a_y (L + K_us V²)/V². 4 m/s² is
    /// the lateral acceleration to which a linear tyre model holds. The state limits:
    /// y_max = 1 m (the paper's disturbance), ẏ_max = 2 m/s, ε_max = 0.2 rad,
    /// ε̇_max = 0.5 rad/s.
    pub const BRYSON: Weights = Weights {
        q: [1.0, 0.25, 25.0, 4.0],
        r: 1.0 / (0.034 * 0.034),
        s: [0.0; 4],
    };
}

/// Everything the simulation is built from (the FMU's parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    pub vehicle: Vehicle,
    /// The constant forward speed (m/s), used unless `speed_input`.
    pub v_x: f64,
    /// The forward speed comes from [`Inputs::v_x`] (the FMU's `use_V_x_in`).
    pub speed_input: bool,
    pub i_s: f64,
    pub controller: Controller,
    pub weights: Weights,
    /// `Some(t_f)`: the finite-horizon gain for the horizon ending at t_f.
    pub horizon_end: Option<f64>,
    pub driver: Driver,
    pub disturbances: Disturbances,
    /// Largest internal step (s): the delay line's resolution and the finite-horizon
    /// gain's update interval.
    pub h_max: f64,
}

/// The finite-horizon gain: K(t) = R⁻¹ Bᵀ P(t_f − t) from the closed-form flow.
#[derive(Debug, Clone, PartialEq)]
pub struct Horizon {
    pub t_f: f64,
    pub flow: DreFlow,
    pub r_inv_bt: DMatrix<f64>,
    /// The algebraic solution, for `P_converged`.
    pub p_inf: DMatrix<f64>,
}

/// The `P_converged` test of the finite horizon: P(t) within 1e-6 relative
/// (Frobenius) of the algebraic solution, i.e. the gain is stationary to about six
/// digits.
pub const P_CONVERGED_TOLERANCE: f64 = 1e-6;

/// The LQR gain in force.
#[derive(Debug, Clone, PartialEq)]
pub enum Gain {
    /// No gain (the Riccati problem has no stabilising solution and no controller
    /// uses it).
    Unavailable,
    Steady([f64; 4]),
    /// Following the speed input.
    Scheduled(GainTable),
    Finite(Box<Horizon>),
}

impl Gain {
    /// K at time t and speed v (zero when unavailable) and whether P is converged
    /// there.
    pub fn at(&self, t: f64, v: f64) -> ([f64; 4], bool) {
        match self {
            Gain::Unavailable => ([0.0; 4], false),
            Gain::Steady(k) => (*k, true),
            Gain::Finite(h) => {
                // At most t_f (steps past it are refused): σ ≥ 0. A failure of the
                // closed form (it has none for S ≥ 0) would show as no gain.
                match h.flow.at((h.t_f - t).max(0.0)) {
                    Ok(p) => {
                        let k = &h.r_inv_bt * &p;
                        let gap = (&p - &h.p_inf).norm() / h.p_inf.norm();
                        // NaN is not converged.
                        let converged = gap <= P_CONVERGED_TOLERANCE;
                        (std::array::from_fn(|i| k[(0, i)]), converged)
                    }
                    Err(_) => ([0.0; 4], false),
                }
            }
            Gain::Scheduled(table) => (table.at(v), true),
        }
    }
}

/// Cubic Hermite interpolation at `s` ∈ [0, 1] of a cell of width h between knots
/// (value, derivative) 0 and 1.
fn hermite(
    s: f64,
    h: f64,
    (k0, d0): ([f64; 4], [f64; 4]),
    (k1, d1): ([f64; 4], [f64; 4]),
) -> [f64; 4] {
    let (s2, s3) = (s * s, s * s * s);
    let (h00, h10, h01, h11) = (
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        3.0 * s2 - 2.0 * s3,
        s3 - s2,
    );
    std::array::from_fn(|i| h00 * k0[i] + h10 * h * d0[i] + h01 * k1[i] + h11 * h * d1[i])
}

/// The highest speed of the gain table (m/s): the top of `V_x_in`'s range.
pub const V_MAX: f64 = 100.0;

/// The LQR gain as a function of the forward speed, for a speed that is an input. It holds
/// the algebraic Riccati solution at knots equally spaced in ln V from [`V_CUTOFF`] to
/// [`V_MAX`], with the exact derivative dK/d ln V at each. That derivative comes from the
/// Riccati equation differentiated in V, a Lyapunov equation. Between knots cubic Hermite
/// polynomials interpolate; below the cutoff the gain stays at K(V_CUTOFF).
///
/// Why a table rather than solving the Riccati equation whenever V changes: the model is
/// immutable during a step (all state is FMU state), and a solve costs far more than a step.
/// The table's error is bounded: the Hermite remainder is h⁴/384 max |d⁴K/ds⁴|. With
/// [`GAIN_KNOTS`] knots the relative error against the exact gain over 1–100 m/s is within
/// 1e-9 (`gain_table_matches_the_exact_gain_across_the_speed_range`), far below what any
/// speed signal resolves.
#[derive(Debug, Clone, PartialEq)]
pub struct GainTable {
    /// ln V of the first knot and the knot spacing in ln V.
    pub s0: f64,
    pub h: f64,
    /// (K, dK/d ln V) at the knots.
    pub knots: Vec<([f64; 4], [f64; 4])>,
}

/// Knots of the gain table (see [`GainTable`]).
pub const GAIN_KNOTS: usize = 256;

impl GainTable {
    pub fn new(vehicle: &Vehicle, w: &Weights) -> Result<GainTable, ConfigError> {
        let s0 = V_CUTOFF.ln();
        let h = (V_MAX.ln() - s0) / (GAIN_KNOTS - 1) as f64;
        let knots = (0..GAIN_KNOTS)
            .map(|i| {
                let v = (s0 + i as f64 * h).exp();
                let v = if i == GAIN_KNOTS - 1 { V_MAX } else { v };
                steady_gain_and_slope(vehicle, w, v)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(GainTable { s0, h, knots })
    }

    /// K at speed v (held at the cutoff below it).
    pub fn at(&self, v: f64) -> [f64; 4] {
        let x = ((v.clamp(V_CUTOFF, V_MAX).ln() - self.s0) / self.h).max(0.0);
        let j = (x.floor() as usize).min(self.knots.len() - 2);
        hermite(x - j as f64, self.h, self.knots[j], self.knots[j + 1])
    }
}

/// K(V) and dK/d ln V = V dK/dV. With A = A₀ + A₁/V (B does not depend on V in path-error
/// coordinates), the Riccati equation differentiated in V is a Lyapunov equation:
/// `A_cᵀ P' + P' A_c = −(A'ᵀ P + P A')`, A' = −A₁/V², and K' = R⁻¹ Bᵀ P'.
pub fn steady_gain_and_slope(
    vehicle: &Vehicle,
    w: &Weights,
    v: f64,
) -> Result<([f64; 4], [f64; 4]), ConfigError> {
    let (a, b) = vehicle.error_dynamics(v);
    let lqr = solve(&a, &b, w)?;
    // A(V) − A(2V) = A₁/(2V), so A' = −2 (A(V) − A(2V)) / V.
    let (a2, _) = vehicle.error_dynamics(2.0 * v);
    let a_prime = (&a - a2) * (-2.0 / v);
    let ac = &a - &b * &lqr.k;
    let rhs = -(a_prime.transpose() * &lqr.p + &lqr.p * &a_prime);
    let p_prime = riccati::lyapunov(&ac, &rhs).map_err(|e| {
        ConfigError::Riccati(RiccatiError::NoConvergence(format!(
            "the gain's slope at V = {v} m/s: {e}"
        )))
    })?;
    let k_prime = b.transpose() * p_prime / w.r;
    Ok((
        std::array::from_fn(|i| lqr.k[(0, i)]),
        std::array::from_fn(|i| v * k_prime[(0, i)]),
    ))
}

/// The algebraic Riccati solution of the weights for the error model (A, b).
fn solve(a: &DMatrix<f64>, b: &DVector<f64>, w: &Weights) -> Result<riccati::Lqr, ConfigError> {
    if w.q[0] == 0.0 {
        return Err(ConfigError::LateralDeviationUnweighted);
    }
    let q = DMatrix::from_diagonal(&DVector::from_column_slice(&w.q));
    let r = DMatrix::from_element(1, 1, w.r);
    let bm = DMatrix::from_column_slice(4, 1, b.as_slice());
    care(a, &bm, &q, &r).map_err(ConfigError::Riccati)
}

/// The grid of the delay line and of the finite-horizon gain updates.
#[derive(Debug, Clone)]
struct Grid {
    dt: f64,
    /// τ = N dt (0: no delay line).
    delay_cells: usize,
    /// `exp(M dt)` for a full cell when the gain and the speed are constant.
    cell_map: Option<Aug>,
}

/// Layout of the augmented state ξ: the loop's 6 states, then the drivers.
const SIN: usize = LOOP_STATES;
const COS: usize = SIN + 1;
const W: usize = SIN + 2;
const W_RATE: usize = SIN + 3;
const BETA: usize = SIN + 4;
const REF: usize = SIN + 5;
const RATE: usize = SIN + 6;
const AUGMENTED: usize = SIN + 7;

/// A map or generator of ξ, and ξ itself, at fixed size: the step allocates nothing.
type Aug = SMatrix<f64, AUGMENTED, AUGMENTED>;
type AugVec = SVector<f64, AUGMENTED>;

/// `exp(M h)` by nalgebra's scaling-and-squaring Padé `exp` on a dynamic matrix,
/// whose products (matrixmultiply's kernels) round differently from fixed-size ones:
/// the maps stay those of the dynamic `exp`, to the bit.
fn exp_map(m: &Aug, h: f64) -> Aug {
    let scaled = DMatrix::from_column_slice(AUGMENTED, AUGMENTED, (m * h).as_slice());
    Aug::from_column_slice(scaled.exp().as_slice())
}

/// The largest `‖M h‖∞` that [`taylor`] takes; beyond it the step uses the map.
pub const TAYLOR_NORM_MAX: f64 = 1.0;

/// A cap on the terms of [`taylor`], above the 18 it needs at θ = [`TAYLOR_NORM_MAX`]
/// (the first k with `θ^(k+1)/(k+1)! / (1 − θ/(k+2))` below the unit roundoff).
const TAYLOR_TERMS_MAX: usize = 24;

/// `exp(M h) ξ` by the Taylor series on the vector, `Σ (M h)^k ξ / k!`, for
/// `θ = ‖M h‖∞ ≤` [`TAYLOR_NORM_MAX`] (`None` beyond it). It
/// stops at the first k where the remainder's bound `θ^(k+1)/(k+1)! / (1 − θ/(k+2))`
/// is below the unit roundoff u, so the truncation is at most u ‖ξ‖∞ (the module
/// docs bound the rounding). A product with the generator per term (its six loop
/// rows and four entries), where the Padé `exp` takes a dozen matrix products and a
/// solve.
pub fn taylor(m: &Aug, h: f64, xi: &AugVec) -> Option<AugVec> {
    let mh = m * h;
    let theta = mh
        .row_iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    // A non-finite generator makes a non-finite ξ on either path, which the step
    // reports.
    if theta > TAYLOR_NORM_MAX {
        return None;
    }
    // The drivers' rows of M are a rotation and two ramps (see `generator`): the
    // product takes the loop's rows in full and those four entries, to the same bits
    // as the whole product (the other entries add zeros).
    let top = mh.fixed_rows::<LOOP_STATES>(0).into_owned();
    let (sin, cos, ramp_w, ramp_ref) = (
        mh[(SIN, COS)],
        mh[(COS, SIN)],
        mh[(W, W_RATE)],
        mh[(REF, RATE)],
    );
    let u = f64::EPSILON / 2.0;
    let (mut term, mut sum, mut bound) = (*xi, *xi, 1.0);
    for k in 1..=TAYLOR_TERMS_MAX {
        let kf = k as f64;
        let mut next = AugVec::zeros();
        next.fixed_rows_mut::<LOOP_STATES>(0)
            .copy_from(&(top * term));
        next[SIN] = sin * term[COS];
        next[COS] = cos * term[SIN];
        next[W] = ramp_w * term[W_RATE];
        next[REF] = ramp_ref * term[RATE];
        term = next / kf;
        sum += term;
        bound *= theta / kf;
        if bound * theta / (kf + 1.0) / (1.0 - theta / (kf + 2.0)) <= u {
            break;
        }
    }
    Some(sum)
}

/// The maps `exp(M h)` of the last two sub-step lengths h at a constant speed. Two, since
/// the communication step's `(t + h) − t` takes one or two values per binade of t.
/// A map is a pure function of M and h, which a lookup compares bit for bit, so this
/// is no FMU state: it is not serialised, not compared, and a restored state without
/// it computes the same bits again. Keyed by M itself rather than by what makes it
/// (speed, parameters), it cannot serve a map of another model.
#[derive(Clone)]
pub struct MapCache {
    /// (speed, length) of each map, as bits.
    keys: [Option<(u64, u64)>; 2],
    generators: [Aug; 2],
    maps: [Aug; 2],
    next: usize,
}

impl Default for MapCache {
    fn default() -> MapCache {
        MapCache {
            keys: [None; 2],
            generators: [Aug::zeros(); 2],
            maps: [Aug::zeros(); 2],
            next: 0,
        }
    }
}

impl MapCache {
    /// The map of length `h` of the generator `m` (at speed `v`).
    fn get(&mut self, v: f64, h: f64, m: &Aug) -> &Aug {
        let key = Some((v.to_bits(), h.to_bits()));
        // On the slices: nalgebra's matrix iterators compare an element at a time.
        let same = |g: &Aug| {
            g.as_slice()
                .iter()
                .zip(m.as_slice())
                .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        let i = match (0..self.keys.len())
            .find(|&i| self.keys[i] == key && same(&self.generators[i]))
        {
            Some(i) => i,
            None => {
                let i = self.next;
                self.next = (i + 1) % self.keys.len();
                self.keys[i] = key;
                self.generators[i] = *m;
                self.maps[i] = exp_map(m, h);
                i
            }
        };
        &self.maps[i]
    }
}

impl PartialEq for MapCache {
    /// Not state: any two are equal.
    fn eq(&self, _: &MapCache) -> bool {
        true
    }
}

impl std::fmt::Debug for MapCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.keys.iter().flatten().count();
        write!(f, "MapCache({n} maps)")
    }
}

/// What evolves: loop states and the delay line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// [y, v_y, ε, r, d₁, β_d] (body-fixed lateral velocity and yaw rate).
    pub z: [f64; LOOP_STATES],
    /// The start time, origin of the grid.
    pub t0: f64,
    /// Index of the last grid point reached.
    pub cell: u64,
    /// `y + T_L ẏ` at the grid points `max(0, cell − N) ..= cell`.
    pub samples: VecDeque<f64>,
    /// `(time, y_ref then, ẏ_ref from then on)`: the path from `time` on is
    /// `y_ref + ẏ_ref (t − time)`; oldest first, the first entry is at or before the
    /// current time minus τ.
    pub refs: VecDeque<(f64, f64, f64)>,
    /// Maps of the steps taken, not state (see [`MapCache`]).
    #[serde(skip)]
    pub maps: MapCache,
}

// Read from the variable table, where the crate declares them.
pub use crate::Inputs;

/// What the FMU reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    pub y: f64,
    pub y_dot: f64,
    pub y_ddot: f64,
    pub eps: f64,
    pub eps_dot: f64,
    pub eps_ddot: f64,
    pub delta: f64,
    pub beta: f64,
    pub beta_driver: f64,
    pub k: [f64; 4],
    pub p_converged: bool,
}

/// The simulation's constants, derived from a [`Config`].
#[derive(Debug, Clone)]
pub struct Dynamics {
    pub config: Config,
    pub gain: Gain,
    grid: Option<Grid>,
}

/// Why a configuration cannot run.
#[derive(Debug, Clone, PartialEq)]
pub enum ConfigError {
    /// The LQR is asked for and its Riccati problem has no stabilising solution.
    Riccati(RiccatiError),
    /// `Q_1 = 0`: the lateral deviation is not weighted, and it is a zero-eigenvalue
    /// mode of the error model, so no stabilising gain exists.
    LateralDeviationUnweighted,
    Other(String),
}

impl Dynamics {
    pub fn new(config: Config) -> Result<Dynamics, ConfigError> {
        if config.speed_input && config.horizon_end.is_some() && config.controller.lqr() {
            return Err(ConfigError::Other(
                "finite_horizon needs the speed over the whole horizon, which use_V_x_in does not give in advance: use the steady gain (finite_horizon = false) or the constant V_x".into(),
            ));
        }
        let gain = match lqr_gain(&config) {
            Ok(g) => g,
            Err(e) if config.controller.lqr() => return Err(e),
            Err(_) => Gain::Unavailable,
        };
        let mut d = Dynamics {
            config,
            gain,
            grid: None,
        };
        let delay = config.controller.driver() && config.driver.tau > 0.0;
        let varying = config.controller.lqr() && matches!(d.gain, Gain::Finite { .. });
        if delay || varying {
            let (dt, delay_cells) = if delay {
                let n = (config.driver.tau / config.h_max).ceil().max(1.0);
                (config.driver.tau / n, n as usize)
            } else {
                (config.h_max, 0)
            };
            let cell_map = if varying || config.speed_input {
                None
            } else {
                Some(exp_map(
                    &d.generator(&d.steering_loop(0.0, config.v_x).0),
                    dt,
                ))
            };
            d.grid = Some(Grid {
                dt,
                delay_cells,
                cell_map,
            });
        }
        Ok(d)
    }

    /// The forward speed in force with these inputs.
    pub fn speed(&self, inputs: Inputs) -> f64 {
        if self.config.speed_input {
            inputs.v_x
        } else {
            self.config.v_x
        }
    }

    /// The loop in force at time t and speed v (with the gain of that time and speed).
    fn steering_loop(&self, t: f64, v: f64) -> (FixedLoop, [f64; 4], bool) {
        let c = &self.config;
        let (k, converged) = self.gain.at(t, v);
        let lp = FixedLoop::new(
            &c.vehicle,
            v,
            c.i_s,
            c.controller.lqr().then_some(&k),
            c.controller.driver().then_some(&c.driver),
        );
        let lp = if c.controller.driver() && c.driver.tau == 0.0 {
            lp.undelayed()
        } else {
            lp
        };
        (lp, k, converged)
    }

    /// `M` of `ξ̇ = M ξ` for one loop.
    fn generator(&self, lp: &FixedLoop) -> Aug {
        let n = LOOP_STATES;
        let mut m = Aug::zeros();
        m.fixed_view_mut::<LOOP_STATES, LOOP_STATES>(0, 0)
            .copy_from(&lp.a);
        for i in 0..n {
            m[(i, SIN)] = lp.b_beta[i];
            m[(i, W)] = lp.b_w[i];
            m[(i, BETA)] = lp.b_beta[i];
            m[(i, REF)] = lp.b_ref[i];
            m[(i, RATE)] = lp.b_rate[i];
        }
        m[(REF, RATE)] = 1.0;
        let omega = self.config.disturbances.omega();
        m[(SIN, COS)] = omega;
        m[(COS, SIN)] = -omega;
        m[(W, W_RATE)] = 1.0;
        m
    }

    /// The state at the start time `t0`: the initial disturbances, the driver at rest.
    pub fn initial_state(
        &self,
        t0: f64,
        y0: f64,
        vy0: f64,
        inputs: Inputs,
    ) -> Result<State, String> {
        if let Gain::Finite(h) = &self.gain {
            if self.config.controller.lqr() && h.t_f <= t0 {
                return Err(format!(
                    "t_f = {} s must be after the start time {t0} s",
                    h.t_f
                ));
            }
        }
        let mut z = [0.0; LOOP_STATES];
        z[0] = y0;
        z[1] = vy0;
        let mut state = State {
            z,
            t0,
            cell: 0,
            samples: VecDeque::new(),
            refs: VecDeque::new(),
            maps: MapCache::default(),
        };
        if self.delay_cells() > 0 {
            state
                .samples
                .push_back(self.perceived(&state.z, self.speed(inputs)));
            state.refs.push_back((t0, inputs.y_ref, inputs.y_ref_rate));
        }
        Ok(state)
    }

    fn delay_cells(&self) -> usize {
        self.grid.as_ref().map_or(0, |g| g.delay_cells)
    }

    /// `y + T_L ẏ` at speed v (the perceived error before the path is taken off).
    fn perceived(&self, z: &[f64; LOOP_STATES], v: f64) -> f64 {
        let x = vehicle::error_state(z, v);
        x[0] + self.config.driver.t_l * x[1]
    }

    /// The external steering-wheel angle at t (input, pulse, sine).
    fn steering(&self, inputs: Inputs, t: f64) -> f64 {
        let d = &self.config.disturbances;
        inputs.steer + d.pulse(t) + d.sine_amplitude * (d.omega() * t).sin()
    }

    /// The outputs at time t.
    pub fn outputs(&self, state: &State, inputs: Inputs, t: f64) -> Outputs {
        let v = self.speed(inputs);
        let (lp, k, p_converged) = self.steering_loop(t, v);
        let z = SVector::<f64, LOOP_STATES>::from(state.z);
        let beta_ext = self.steering(inputs, t);
        let delta = (lp.c_delta * z)[0]
            + lp.d_beta * beta_ext
            + lp.d_ref * inputs.y_ref
            + lp.d_rate * inputs.y_ref_rate;
        let (a, b) = self.config.vehicle.body_dynamics_fixed(v);
        let z_dot = a * z.fixed_rows::<4>(0) + b * delta;
        let x = vehicle::error_state(&state.z, v);
        Outputs {
            y: x[0],
            y_dot: x[1],
            // v̇_y + V r: the lateral acceleration the tyres carry (= ÿ at constant
            // speed; the path-frame ÿ adds V̇ ε, which a held speed does not have).
            y_ddot: z_dot[1] + v * state.z[3],
            eps: x[2],
            eps_dot: x[3],
            eps_ddot: z_dot[3],
            delta,
            beta: self.config.i_s * delta,
            beta_driver: if self.config.controller.driver() {
                state.z[5]
            } else {
                0.0
            },
            k,
            p_converged,
        }
    }

    /// The end t_f of the finite horizon if a step to `end` goes past it (beyond
    /// rounding): the optimal control problem is not defined after it.
    pub fn past_horizon(&self, end: f64) -> Option<f64> {
        match &self.gain {
            Gain::Finite(hz)
                if self.config.controller.lqr() && end > hz.t_f * (1.0 + 1e-12) + 1e-12 =>
            {
                Some(hz.t_f)
            }
            _ => None,
        }
    }

    /// Advances `state` from `t` to `t + h` with the inputs held.
    pub fn advance(&self, state: &mut State, inputs: Inputs, t: f64, h: f64) -> Result<(), String> {
        let end = t + h;
        if let Some(t_f) = self.past_horizon(end) {
            return Err(format!(
                "the step to {end} s goes past the finite horizon's end t_f = {t_f} s, after which the optimal control problem is not defined: stop at t_f or use the steady gain (finite_horizon = false)"
            ));
        }
        let v = self.speed(inputs);
        // The loop's generator where it is the same over the whole step (a steady or
        // speed-scheduled gain); `None` for the finite horizon's time-varying gain.
        let varying = matches!(self.gain, Gain::Finite { .. }) && self.config.controller.lqr();
        let m = (!varying).then(|| self.generator(&self.steering_loop(t, v).0));
        if let Some(g) = &self.grid {
            // The kit's limit on substeps, scaled to what a cell costs here. With a fixed
            // generator it is the kit's. Where each cell needs its own exponential (the
            // finite horizon's time-varying gain) it is a twentieth, since such a cell
            // costs about twenty of the first kind.
            let limit = if m.is_some() {
                fmu_export::integrate::MAX_SUBSTEPS
            } else {
                fmu_export::integrate::MAX_SUBSTEPS / 20
            };
            let cells = (h / g.dt).ceil();
            if cells > limit as f64 {
                return Err(format!(
                    "a step of {h} s would take {cells:e} internal steps of {} s (the delay line's or the finite-horizon gain's resolution, set by tau and h_max), more than {limit:e}: take shorter communication steps or a larger h_max",
                    g.dt
                ));
            }
        }
        if let Some(g) = &self.grid {
            // The state's grid point must be the one at or just before t (they are
            // saved and restored together); anything else is a corrupted state.
            let (at, next) = (
                state.t0 + state.cell as f64 * g.dt,
                state.t0 + (state.cell + 1) as f64 * g.dt,
            );
            if !(at <= t + 1e-9 * g.dt && next > t - 1e-9 * g.dt) {
                return Err(format!(
                    "the internal grid (point {} at {at} s) does not match the step's start t = {t} s",
                    state.cell
                ));
            }
        }
        let tau = self.config.driver.tau;
        // A new path segment unless the inputs continue the last one.
        let continues = |r: &(f64, f64, f64)| {
            r.2 == inputs.y_ref_rate
                && (r.1 + r.2 * (t - r.0) - inputs.y_ref).abs()
                    <= 1e-12 * (1.0 + inputs.y_ref.abs())
        };
        if self.delay_cells() > 0 && !state.refs.back().is_some_and(continues) {
            state.refs.push_back((t, inputs.y_ref, inputs.y_ref_rate));
        }
        let d = &self.config.disturbances;
        let edges = [d.impulse_time, d.impulse_time + d.impulse_duration];
        let mut ta = t;
        while ta < end {
            let mut tb = end;
            let mut grid_point = false;
            if let Some(g) = &self.grid {
                let next = state.t0 + (state.cell + 1) as f64 * g.dt;
                // A grid point within 1e-9 of a cell from the step's end is taken
                // as reached at the end: no sliver sub-steps from rounding.
                if next <= end + 1e-9 * g.dt {
                    if next < end - 1e-9 * g.dt {
                        tb = next;
                    }
                    grid_point = true;
                }
            }
            let cut = |b: f64, tb: &mut f64, grid_point: &mut bool| {
                let eps = 1e-12 * (1.0 + b.abs());
                if b > ta + eps && b < *tb - eps {
                    *tb = b;
                    *grid_point = false;
                }
            };
            for e in edges {
                cut(e, &mut tb, &mut grid_point);
            }
            if self.delay_cells() > 0 {
                for &(time, _, _) in state.refs.iter() {
                    cut(time + tau, &mut tb, &mut grid_point);
                }
            }
            self.propagate(state, inputs, t, ta, tb, m.as_ref())?;
            if grid_point {
                state.cell += 1;
                if self.delay_cells() > 0 {
                    let e = self.perceived(&state.z, v);
                    state.samples.push_back(e);
                    let keep = self.delay_cells() + 1;
                    while state.samples.len() > keep {
                        state.samples.pop_front();
                    }
                }
            }
            ta = tb;
        }
        // The change list keeps the entry in force at end − τ and all later ones.
        while state.refs.len() > 1 && state.refs[1].0 <= end - tau {
            state.refs.pop_front();
        }
        Ok(())
    }

    /// One sub-step [ta, tb] without jumps inside, of the communication step that
    /// began at `t` (`m`: the loop's generator, where it is fixed over the step).
    fn propagate(
        &self,
        state: &mut State,
        inputs: Inputs,
        t: f64,
        ta: f64,
        tb: f64,
        m: Option<&Aug>,
    ) -> Result<(), String> {
        let hs = tb - ta;
        let mid = 0.5 * (ta + tb);
        let v = self.speed(inputs);
        let d = &self.config.disturbances;
        let mut xi = AugVec::zeros();
        for (i, z) in state.z.iter().enumerate() {
            xi[i] = *z;
        }
        let omega = d.omega();
        xi[SIN] = d.sine_amplitude * (omega * ta).sin();
        xi[COS] = d.sine_amplitude * (omega * ta).cos();
        xi[BETA] = inputs.steer + d.pulse(mid);
        xi[REF] = inputs.y_ref + inputs.y_ref_rate * (ta - t);
        xi[RATE] = inputs.y_ref_rate;
        let (w, w_rate) = self.delayed(state, ta, mid)?;
        xi[W] = w;
        xi[W_RATE] = w_rate;
        // A full cell of the grid is taken as exactly dt long.
        let full = self
            .grid
            .as_ref()
            .filter(|g| (hs - g.dt).abs() <= 1e-9 * g.dt);
        let next = match (m, full) {
            // The finite horizon: the loop of the sub-step's middle.
            (None, _) => exp_map(&self.generator(&self.steering_loop(mid, v).0), hs) * xi,
            (
                Some(_),
                Some(Grid {
                    cell_map: Some(map),
                    ..
                }),
            ) => map * xi,
            (Some(m), _) => {
                let len = full.map_or(hs, |g| g.dt);
                // A speed that is an input changes from step to step: no map is
                // reused, and the series on ξ costs a fraction of one.
                let series = if self.config.speed_input {
                    taylor(m, len, &xi)
                } else {
                    None
                };
                match series {
                    Some(next) => next,
                    None => state.maps.get(v, len, m) * xi,
                }
            }
        };
        if !next.iter().all(|x| x.is_finite()) {
            return Err(format!(
                "the state is no longer finite at t = {tb} s (the loop diverged)"
            ));
        }
        for (i, z) in state.z.iter_mut().enumerate() {
            *z = next[i];
        }
        Ok(())
    }

    /// The delayed perceived error `e(t − τ)` at the start `ta` of a sub-step and its
    /// rate over it. `mid` is the sub-step's middle: it decides the delayed reference
    /// without rounding questions at its change times.
    fn delayed(&self, state: &State, ta: f64, mid: f64) -> Result<(f64, f64), String> {
        let (Some(g), n) = (&self.grid, self.delay_cells()) else {
            return Ok((0.0, 0.0));
        };
        if n == 0 {
            return Ok((0.0, 0.0));
        }
        let k = state.cell as i64;
        let c = k - n as i64;
        if c < 0 {
            // Before the start: no error perceived.
            return Ok((0.0, 0.0));
        }
        let first = (k - (state.samples.len() as i64 - 1)).max(0);
        let i = (c - first) as usize;
        let (Some(e0), Some(e1)) = (state.samples.get(i), state.samples.get(i + 1)) else {
            // The line holds the cells cell − N ..= cell; anything else is a state that
            // was not written by this model.
            return Err(format!(
                "corrupted FMU state: the delay line holds {} samples at grid point {}, but the delay needs the samples of points {c} and {}",
                state.samples.len(),
                state.cell,
                c + 1
            ));
        };
        let g_k = state.t0 + k as f64 * g.dt;
        let frac = ((ta - g_k) / g.dt).clamp(0.0, 1.0);
        let rate = (e1 - e0) / g.dt;
        // The path perceived then: y_ref + T_L ẏ_ref of the segment in force at ta − τ.
        let tau = self.config.driver.tau;
        let (path, path_rate) = state
            .refs
            .iter()
            .rev()
            .find(|r| r.0 <= mid - tau)
            .map_or((0.0, 0.0), |&(t0, y, r)| {
                (y + r * (ta - tau - t0) + self.config.driver.t_l * r, r)
            });
        Ok((e0 + rate * frac * g.dt - path, rate - path_rate))
    }
}

/// The steady gain, the speed-scheduled one, or the finite-horizon one, for the
/// configuration.
fn lqr_gain(c: &Config) -> Result<Gain, ConfigError> {
    let w = &c.weights;
    if c.speed_input {
        return Ok(Gain::Scheduled(GainTable::new(&c.vehicle, w)?));
    }
    let (a, b) = c.vehicle.error_dynamics(c.v_x);
    let lqr = solve(&a, &b, w)?;
    let r = DMatrix::from_element(1, 1, w.r);
    let bm = DMatrix::from_column_slice(4, 1, b.as_slice());
    let steady: [f64; 4] = std::array::from_fn(|i| lqr.k[(0, i)]);
    let Some(t_f) = c.horizon_end else {
        return Ok(Gain::Steady(steady));
    };
    let (g, r_inv_bt) = gain_factors(&bm, &r).map_err(ConfigError::Riccati)?;
    let s = DMatrix::from_diagonal(&DVector::from_column_slice(&w.s));
    Ok(Gain::Finite(Box::new(Horizon {
        t_f,
        flow: DreFlow::new(&a, &g, &lqr.p, &s),
        r_inv_bt,
        p_inf: lqr.p,
    })))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::control;

    const SEDAN: Vehicle = Vehicle::RAJAMANI_SEDAN;

    pub(crate) fn config(controller: Controller) -> Config {
        Config {
            vehicle: SEDAN,
            v_x: 20.0,
            speed_input: false,
            i_s: 16.0,
            controller,
            weights: Weights::BRYSON,
            horizon_end: None,
            driver: Driver::TYPICAL,
            disturbances: Disturbances::default(),
            h_max: 1e-3,
        }
    }

    const STILL: Inputs = Inputs {
        steer: 0.0,
        y_ref: 0.0,
        y_ref_rate: 0.0,
        v_x: 20.0,
    };

    /// Runs from t = 0 with communication step h; the outputs at every point.
    pub(crate) fn run(
        c: Config,
        y0: f64,
        vy0: f64,
        inputs: impl Fn(f64) -> Inputs,
        t_end: f64,
        h: f64,
    ) -> Vec<(f64, Outputs)> {
        let d = Dynamics::new(c).unwrap();
        let mut s = d.initial_state(0.0, y0, vy0, inputs(0.0)).unwrap();
        let n = (t_end / h).round() as usize;
        let mut out = vec![(0.0, d.outputs(&s, inputs(0.0), 0.0))];
        for i in 0..n {
            let t = i as f64 * h;
            d.advance(&mut s, inputs(t), t, h).unwrap();
            let t1 = (i + 1) as f64 * h;
            out.push((t1, d.outputs(&s, inputs(t1), t1)));
        }
        out
    }

    /// The closed loop of paper eq. 8 as printed, driver state [β, β̇]:
    /// `(τ + T_N) T_I β̈ + (τ + T_N + T_I) β̇ + β = −K_D (T_L Δẏ + Δy)`, δ = β / i_s. It runs on
    /// the body-fixed vehicle (Δy = y, Δẏ = v_y + V ε on a straight path).
    fn eq8_loop(c: &Config) -> DMatrix<f64> {
        let (a, b) = c.vehicle.body_dynamics(c.v_x);
        let d = c.driver;
        let (a2, a1) = ((d.tau + d.t_n) * d.t_i, d.tau + d.t_n + d.t_i);
        let mut m = DMatrix::<f64>::zeros(6, 6);
        m.view_mut((0, 0), (4, 4)).copy_from(&a);
        for i in 0..4 {
            m[(i, 4)] = b[i] / c.i_s;
        }
        m[(4, 5)] = 1.0;
        // β̈ = (−β − a1 β̇ − K_D (y + T_L (v_y + V ε))) / a2.
        m[(5, 0)] = -d.k_d / a2;
        m[(5, 1)] = -d.k_d * d.t_l / a2;
        m[(5, 2)] = -d.k_d * d.t_l * c.v_x / a2;
        m[(5, 4)] = -1.0 / a2;
        m[(5, 5)] = -a1 / a2;
        m
    }

    #[test]
    fn true_delay_tends_to_paper_eq8_as_the_delay_vanishes() {
        // Review finding A7. Eq. 8 is the true-delay driver with e^{−τs}/(1 + T_N s) replaced by
        // 1/(1 + (τ + T_N) s). The two agree to first order in s, and their difference is
        // τ (T_N + τ/2) s² + O(s³). So as τ → 0 with T_N fixed the responses differ by O(τ). The
        // ratio of successive halvings is 2 (T_N + τ/2) / (T_N + τ/4), which the test checks to
        // 8 %. The next order in τ/T_N, 0.4 at the largest τ, makes 5 % there; the delay line's
        // 1e-7 hold error is far below. At τ = 0 they are the same loop (1e-12: rounding of two
        // exact propagations).
        let mut c = config(Controller::Driver);
        let dist = |c: &Config| {
            let out = run(*c, 1.0, 0.0, |_| STILL, 10.0, 0.01);
            let m = eq8_loop(c);
            out.iter()
                .map(|(t, o)| {
                    let x = (&m * *t).exp()
                        * DVector::from_column_slice(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
                    (o.y - x[0]).abs()
                })
                .fold(0.0, f64::max)
        };
        c.driver.tau = 0.0;
        assert!(dist(&c) <= 1e-12, "{}", dist(&c));
        let taus = [0.04, 0.02, 0.01];
        let d: Vec<f64> = taus
            .iter()
            .map(|&tau| {
                c.driver.tau = tau;
                dist(&c)
            })
            .collect();
        let t_n = c.driver.t_n;
        for i in 0..2 {
            let tau = taus[i];
            let predicted = 2.0 * (t_n + tau / 2.0) / (t_n + tau / 4.0);
            let ratio = d[i] / d[i + 1];
            println!("tau = {tau} s: max |y - y_eq8| = {:.3e} m; halving tau divides it by {ratio:.3} (predicted {predicted:.3})", d[i]);
            assert!(
                (ratio / predicted - 1.0).abs() <= 0.08,
                "ratio {ratio} vs {predicted}"
            );
        }
        // The critical delay of eq. 8 (its τ only lengthens a lag) next to the true
        // delay's.
        let stable = |tau: f64| {
            let mut c = c;
            c.driver.tau = tau;
            riccati::spectral_abscissa(&eq8_loop(&c)).unwrap() < 0.0
        };
        let (mut lo, mut hi) = (0.0, 20.0);
        assert!(stable(lo));
        let eq8 = if stable(hi) {
            None
        } else {
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if stable(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Some(lo)
        };
        let lp = control::SteeringLoop::new(&SEDAN, c.v_x, c.i_s, None, Some(&c.driver));
        let true_delay = control::critical_delay(&lp, 2.0, 1e-9).unwrap().unwrap();
        println!("critical tau at 20 m/s: true delay {true_delay:.4} s; paper eq. 8 as printed {eq8:?} s");
        assert!(
            eq8.is_none_or(|t| t > true_delay),
            "a lag destabilises later than a delay"
        );
    }

    #[test]
    fn gain_table_matches_the_exact_gain_across_the_speed_range() {
        // Issue 14: the scheduled gain against the algebraic Riccati solution solved at the speed
        // itself. It is checked at 997 speeds from 1 to 100 m/s, geometric so that they fall
        // everywhere in the cells, mid-cells included. The weights are the default ones and a
        // heavy, stiff, fast-steering variant. Tolerance 1e-9 relative: the Hermite remainder
        // h⁴/384 max|d⁴K/ds⁴| with h = ln(100)/255 is below it, and the solver itself is good to
        // 1e-12 here.
        for (vehicle, w) in [
            (SEDAN, Weights::BRYSON),
            (
                Vehicle {
                    m: 20000.0,
                    i_z: 1e5,
                    c_f: 3e5,
                    ..SEDAN
                },
                Weights {
                    q: [100.0, 1.0, 1.0, 1.0],
                    r: 1.0,
                    s: [0.0; 4],
                },
            ),
        ] {
            let table = GainTable::new(&vehicle, &w).unwrap();
            let mut worst = (0.0, 0.0);
            for i in 0..997 {
                let v = 100f64.powf(i as f64 / 996.0);
                let exact = steady_gain_and_slope(&vehicle, &w, v).unwrap().0;
                let k = table.at(v);
                let norm = exact.iter().map(|x| x * x).sum::<f64>().sqrt();
                let err = k
                    .iter()
                    .zip(&exact)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt()
                    / norm;
                if err > worst.0 {
                    worst = (err, v);
                }
            }
            println!(
                "gain table ({GAIN_KNOTS} knots, m = {} kg): largest relative error against the exact gain {:.1e} at {:.2} m/s",
                vehicle.m, worst.0, worst.1
            );
            assert!(worst.0 <= 1e-9, "{worst:?}");
            // Below the cutoff the gain holds its 1 m/s value.
            assert_eq!(table.at(0.0), table.at(V_CUTOFF));
        }
    }

    /// A reproducible stream of numbers in [0, 1) (xorshift64*).
    fn uniform(seed: &mut u64) -> f64 {
        *seed ^= *seed >> 12;
        *seed ^= *seed << 25;
        *seed ^= *seed >> 27;
        (seed.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn a_map_of_another_model_is_not_reused() {
        // The same state stepped by two models (another speed, then another gain):
        // the second must not take the first's cached map for the same step length,
        // and does what it does from a state without maps.
        let c = config(Controller::Lqr);
        let first = Dynamics::new(c).unwrap();
        let mut s = first.initial_state(0.0, 1.0, 0.0, STILL).unwrap();
        first.advance(&mut s, STILL, 0.0, 0.01).unwrap();
        let slower = Weights {
            r: 10.0 * c.weights.r,
            ..c.weights
        };
        // (Another speed keys apart; another gain at the same speed and length
        // differs only in the generator.)
        // Every step from t = 0 (no delay line: the time only places the inputs), so
        // that all have the same length to the bit.
        for other in [
            Config { v_x: 30.0, ..c },
            Config {
                weights: slower,
                ..c
            },
        ] {
            let second = Dynamics::new(other).unwrap();
            let mut cold = s.clone();
            cold.maps = MapCache::default();
            second.advance(&mut s, STILL, 0.0, 0.01).unwrap();
            second.advance(&mut cold, STILL, 0.0, 0.01).unwrap();
            assert_eq!(s.z, cold.z, "{other:?}");
        }
    }

    #[test]
    fn fixed_size_map_is_the_dynamic_one_to_the_bit() {
        // The step multiplies by the map at fixed size; nalgebra's dynamic
        // matrix-vector product (gemv, column by column) sums in the same order, so
        // the constant-speed results are the old ones bit for bit.
        let mut c = config(Controller::DriverAndLqr);
        c.disturbances.sine_amplitude = 0.1;
        let d = Dynamics::new(c).unwrap();
        let m = d.generator(&d.steering_loop(0.0, c.v_x).0);
        let dynamic = (DMatrix::from_column_slice(AUGMENTED, AUGMENTED, m.as_slice()) * 1e-3).exp();
        let fixed = exp_map(&m, 1e-3);
        assert_eq!(fixed.as_slice(), dynamic.as_slice());
        let mut seed = 7;
        for _ in 0..100 {
            let xi = AugVec::from_fn(|_, _| uniform(&mut seed) - 0.5);
            let slow = &dynamic * DVector::from_column_slice(xi.as_slice());
            assert_eq!((fixed * xi).as_slice(), slow.as_slice());
        }
    }

    /// [`taylor`] with the whole 13×13 product.
    fn dense_taylor(m: &Aug, h: f64, xi: &AugVec) -> AugVec {
        let mh = m * h;
        let theta = mh.row_iter().map(|r| r.abs().sum()).fold(0.0, f64::max);
        let (mut term, mut sum, mut bound) = (*xi, *xi, 1.0);
        for k in 1..=TAYLOR_TERMS_MAX {
            let kf = k as f64;
            term = (mh * term) / kf;
            sum += term;
            bound *= theta / kf;
            if bound * theta / (kf + 1.0) / (1.0 - theta / (kf + 2.0)) <= f64::EPSILON / 2.0 {
                break;
            }
        }
        sum
    }

    #[test]
    fn taylor_step_matches_the_pade_map_at_random_speeds() {
        // The series on ξ, which a speed input steps with, against the Padé map, which a constant
        // speed steps with. It runs at 3200 random speeds over V_x_in's range (0 to 100 m/s, the
        // cutoff below 1 m/s included), with random ξ and every controller. It includes the sine up
        // to 20 Hz, a stiff driver, and step lengths up to the series' norm limit. The bound
        // (module docs) is u ‖ξ‖∞ of truncation plus the rounding of at most 19 products of length
        // 13. Their terms sum to at most e^θ ‖ξ‖∞, so the bound is about 120 u ‖ξ‖∞ at θ =
        //     1. The Padé map's own rounding is in the difference too. Tolerance 128 u
        //     ‖ξ‖∞.
        let u = f64::EPSILON / 2.0;
        let mut seed = 12345;
        let mut worst: (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
        let mut taken = 0;
        for controller in [
            Controller::None,
            Controller::Driver,
            Controller::Lqr,
            Controller::DriverAndLqr,
        ] {
            for (stiff, f) in [(false, 0.0), (true, 0.1), (false, 5.0), (true, 20.0)] {
                let mut c = config(controller);
                c.speed_input = true;
                c.disturbances.sine_amplitude = 0.1;
                c.disturbances.sine_frequency = f;
                if stiff {
                    c.driver.t_i = 0.01;
                    c.driver.t_n = 0.01;
                    c.driver.k_d = 1.0;
                }
                let d = Dynamics::new(c).unwrap();
                for _ in 0..200 {
                    let v = 100.0 * uniform(&mut seed);
                    let m = d.generator(&d.steering_loop(0.0, v).0);
                    let xi = AugVec::from_fn(|_, _| {
                        10f64.powf(4.0 * uniform(&mut seed) - 2.0) * (uniform(&mut seed) - 0.5)
                    });
                    let h = 10f64.powf(-4.0 + 2.5 * uniform(&mut seed));
                    let Some(series) = taylor(&m, h, &xi) else {
                        continue;
                    };
                    assert_eq!(series, dense_taylor(&m, h, &xi), "the drivers' rows");
                    taken += 1;
                    let exact = exp_map(&m, h) * xi;
                    let err = (series - exact).amax() / (u * xi.amax());
                    if err > worst.0 {
                        let theta = (m * h)
                            .row_iter()
                            .map(|r| r.abs().sum())
                            .fold(0.0, f64::max);
                        worst = (err, v, h, theta);
                    }
                }
            }
        }
        println!(
            "series on xi against the Pade map, {taken} cases: largest difference {:.1} u |xi| (V = {:.2} m/s, h = {:.2e} s, theta = {:.3})",
            worst.0, worst.1, worst.2, worst.3
        );
        assert!(taken > 2000, "{taken}");
        assert!(worst.0 <= 128.0, "{worst:?}");
        // Past the norm limit the step takes the map.
        let d = Dynamics::new(config(Controller::Lqr)).unwrap();
        let m = d.generator(&d.steering_loop(0.0, 1.0).0);
        assert!(taylor(&m, 0.1, &AugVec::zeros()).is_none());
    }

    #[test]
    fn fixed_wheel_lateral_velocity_grows_without_bound() {
        // Paper Figs. 4-7: steering wheel fixed, ẏ(0) = 5 m/s at V = 20 m/s. The body-fixed
        // (v_y, r) system w' = A2 w is stable, so the heading error settles at ε∞ = [−A2⁻¹ w0]_r.
        // Then y runs off along y ≈ V ε∞ t + c with c = [−A2⁻¹ w0]_vy − V [A2⁻² w0]_r, the
        // integrals of e^{A2 t} and t e^{A2 t}. These closed forms do not use the matrix
        // exponential.
        let c = config(Controller::None);
        let v = c.v_x;
        let (a, _) = SEDAN.error_dynamics(v);
        let a2 = nalgebra::Matrix2::new(a[(1, 1)], a[(1, 3)] - v, a[(3, 1)], a[(3, 3)]);
        let inv = a2.try_inverse().unwrap();
        let w0 = nalgebra::Vector2::new(5.0, 0.0);
        let int1 = -inv * w0;
        let int2 = inv * inv * w0;
        let eps_inf = int1[1];
        let offset = int1[0] - v * int2[1];
        let out = run(c, 0.0, 5.0, |_| STILL, 30.0, 0.01);
        for &(t, o) in out.iter().filter(|(t, _)| *t >= 5.0) {
            let asymptote = v * eps_inf * t + offset;
            // The handling modes (Re λ ≈ −10 1/s) have decayed below 1e-20 by 5 s:
            // what is left is rounding, 1e-12 of the deviation.
            assert!(
                (o.y - asymptote).abs() <= 1e-12 * asymptote.abs().max(1.0),
                "t = {t}: {} vs {asymptote}",
                o.y
            );
        }
        let (t_last, last) = out[out.len() - 1];
        assert!(
            eps_inf.abs() > 0.01 && last.y.abs() > 10.0,
            "y({t_last}) = {}: it must run off",
            last.y
        );
        println!("fixed wheel, vy0 = 5 m/s at 20 m/s: heading error -> {eps_inf:.4} rad, y(30 s) = {:.2} m, still growing at {:.3} m/s", last.y, last.y_dot);
    }

    #[test]
    fn results_do_not_depend_on_the_communication_step() {
        // Exact propagation: the same run with different communication steps agrees to
        // rounding. It has the LQR, the driver's delay line (sampled on its own grid),
        // the sine and a pulse that starts and ends inside steps. 1e-11 relative to
        // the largest deviation: a few hundred operations' rounding.
        let mut c = config(Controller::DriverAndLqr);
        c.disturbances = Disturbances {
            sine_amplitude: 0.1,
            sine_frequency: 0.1,
            impulse_angle: 0.2,
            impulse_time: 0.5037,
            impulse_duration: 0.1211,
        };
        let steer = |t: f64| Inputs {
            steer: if t >= 1.0 { 0.05 } else { 0.0 },
            ..STILL
        };
        let reference = run(c, 0.3, 1.0, steer, 3.0, 0.01);
        let (_, r) = reference[reference.len() - 1];
        for h in [0.002, 0.05, 0.25] {
            let out = run(c, 0.3, 1.0, steer, 3.0, h);
            let (t, o) = out[out.len() - 1];
            assert!((t - 3.0).abs() < 1e-12);
            for (a, b) in [
                (o.y, r.y),
                (o.y_dot, r.y_dot),
                (o.eps, r.eps),
                (o.eps_dot, r.eps_dot),
                (o.beta_driver, r.beta_driver),
            ] {
                assert!(
                    (a - b).abs() <= 1e-11 * (1.0 + r.y.abs()),
                    "h = {h}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn realised_lqr_cost_equals_the_riccati_value() {
        // For the stabilising solution, ½ x0ᵀ P x0 = ½ ∫ xᵀ Q x + R δ² dt along the closed loop
        // (the optimal cost). Both sides are computed independently here: P by the Riccati solver,
        // the integral from the simulated outputs by Simpson's rule on 1 ms. Simpson's error,
        // ~ h⁴ max|f''''|, is below 1e-9 relative here.
        let c = config(Controller::Lqr);
        let q = c.weights.q;
        let h = 1e-3;
        for (y0, vy0) in [(1.0, 0.0), (0.0, 5.0)] {
            let out = run(c, y0, vy0, |_| STILL, 30.0, h);
            let f: Vec<f64> = out
                .iter()
                .map(|(_, o)| {
                    q[0] * o.y * o.y
                        + q[1] * o.y_dot * o.y_dot
                        + q[2] * o.eps * o.eps
                        + q[3] * o.eps_dot * o.eps_dot
                        + c.weights.r * o.delta * o.delta
                })
                .collect();
            let n = f.len() - 1;
            let simpson: f64 = (0..n / 2)
                .map(|i| f[2 * i] + 4.0 * f[2 * i + 1] + f[2 * i + 2])
                .sum::<f64>()
                * h
                / 3.0;
            let (a, b) = SEDAN.error_dynamics(c.v_x);
            let lqr = care(
                &a,
                &DMatrix::from_column_slice(4, 1, b.as_slice()),
                &DMatrix::from_diagonal(&DVector::from_column_slice(&q)),
                &DMatrix::from_element(1, 1, c.weights.r),
            )
            .unwrap();
            let x0 = DVector::from_column_slice(&[y0, vy0, 0.0, 0.0]);
            let j = (x0.transpose() * &lqr.p * &x0)[0];
            assert!(
                (simpson - j).abs() <= 1e-8 * j,
                "x0 = ({y0}, {vy0}): ∫ = {simpson}, x0ᵀPx0 = {j}"
            );
        }
    }

    /// P(σ) of the finite horizon at σ = 0, d, 2d, …, n d by the exact flow map of the
    /// Riccati equation chained over the spans d (see `riccati::dre_hamiltonian`).
    pub(crate) fn exact_dre(c: &Config, d: f64, n: usize) -> Vec<DMatrix<f64>> {
        let (a, b) = SEDAN.error_dynamics(c.v_x);
        let bm = DMatrix::from_column_slice(4, 1, b.as_slice());
        let q = DMatrix::from_diagonal(&DVector::from_column_slice(&c.weights.q));
        let (g, _) = gain_factors(&bm, &DMatrix::from_element(1, 1, c.weights.r)).unwrap();
        let mut p = DMatrix::from_diagonal(&DVector::from_column_slice(&c.weights.s));
        let mut out = vec![p.clone()];
        for _ in 0..n {
            p = riccati::dre_hamiltonian(&a, &g, &q, &p, d).unwrap();
            out.push(p.clone());
        }
        out
    }

    #[test]
    fn finite_horizon_gain_is_exact_for_stiff_terminal_weights() {
        // Review finding A4: RK4 at h_max diverged with S_1 = S_3 = 1e12 or at low
        // speed. The closed form against the Hamiltonian flow chained over 10 ms
        // spans (independent: exp(−H d), no algebraic solution), at the largest
        // terminal weights the ranges allow (S_i/R = 1e6) and at 1 and 20 m/s.
        for v_x in [1.0, 20.0] {
            let mut c = config(Controller::Lqr);
            c.v_x = v_x;
            let big = 1e6 * c.weights.r;
            c.weights.s = [big, 0.0, big, 0.0];
            c.horizon_end = Some(10.0);
            let d = Dynamics::new(c).unwrap();
            let Gain::Finite(hz) = &d.gain else {
                panic!("finite horizon expected")
            };
            let exact = exact_dre(&c, 0.01, 300);
            let (mut early, mut late): (f64, f64) = (0.0, 0.0);
            for (j, p) in exact.iter().enumerate() {
                let ours = hz.flow.at(0.01 * j as f64).unwrap();
                let e = (&ours - p).norm() / p.norm();
                if j < 50 {
                    early = early.max(e);
                } else {
                    late = late.max(e);
                }
            }
            println!("finite horizon, S = 1e6 R, V = {v_x} m/s: closed form within {early:.1e} of the Hamiltonian flow over the first 0.5 s, {late:.1e} over 0.5-3 s");
            // Both are exact formulas; what differs is rounding. In the first 0.5 s P falls
            // from 1e9 by five decades. The flow's X = Φ₁₁ + Φ₁₂ S is conditioned like ‖G‖
            // ‖S‖ d ≈ 1e8 over a 10 ms span: 1e-4 there, shrinking with P. After it both
            // agree to 1e-7.
            assert!(early <= 1e-4 && late <= 1e-7, "{early} {late}");
        }
        // h_max = 1e-5 with a 10 s horizon (beyond the old schedule's cap): runs.
        let mut c = config(Controller::Lqr);
        c.horizon_end = Some(10.0);
        c.h_max = 1e-5;
        let out = run(c, 1.0, 0.0, |_| STILL, 0.02, 0.01);
        assert!(out[2].1.y < 1.0 && out[2].1.y > 0.99, "{:?}", out[2].1);
    }

    #[test]
    fn finite_horizon_loop_follows_the_exact_time_varying_gain() {
        // Reference: ẋ = (A − B K(t)) x with K(t) = R⁻¹ Bᵀ P(t_f − t) from the exact Riccati flow
        // (not the FMU's RK4 schedule). It is integrated by RK4 at 0.5 ms, whose error
        // ~h⁴ |λ|⁵ with |λ| ≲ 15 1/s is below 1e-9. The FMU holds K at each 1 ms sub-step's
        // middle. The held gain's error is third order per sub-step. h²/24 |K̈| |B| |x| over the
        // ~0.3 s where K moves fast near t_f bounds it by about 1e-5. Tolerance 5e-6.
        let mut c = config(Controller::Lqr);
        let t_f = 3.0;
        c.horizon_end = Some(t_f);
        c.weights.s = [10.0, 1.0, 10.0, 1.0];
        let (a, b) = SEDAN.error_dynamics(c.v_x);
        let h = 5e-4;
        let steps = (t_f / h).round() as usize;
        // P at every RK4 stage time, t = t_f − j h/2.
        let p = exact_dre(&c, h / 2.0, 2 * steps);
        let gain = |t: f64| {
            let j = (2.0 * (t_f - t) / h).round() as usize;
            (b.transpose() * &p[j]) / c.weights.r
        };
        let f = |t: f64, x: [f64; 4]| {
            let x = DVector::from_column_slice(&x);
            let dx = &a * &x - &b * (gain(t) * &x)[0];
            std::array::from_fn(|i| dx[i])
        };
        let mut x = [1.0, 0.0, 0.0, 0.0];
        let out = run(c, 1.0, 0.0, |_| STILL, t_f, 0.01);
        let mut worst: f64 = 0.0;
        for i in 0..=steps {
            let t = i as f64 * h;
            if i % 20 == 0 {
                let o = out[i / 20].1;
                for (j, v) in [o.y, o.y_dot, o.eps, o.eps_dot].iter().enumerate() {
                    worst = worst.max((v - x[j]).abs());
                }
            }
            if i == steps {
                break;
            }
            x = fmu_export::integrate::rk4_step(f, t, x, h);
        }
        println!("finite horizon t_f = {t_f} s: largest state error against the exact time-varying gain {worst:.2e}");
        assert!(worst <= 5e-6, "largest state error {worst}");
    }

    /// Growth rate and angular frequency of the oscillation in y over [t_from, end],
    /// from its successive extrema (log-linear fit of |y| at the extrema).
    fn envelope(out: &[(f64, Outputs)], t_from: f64) -> (f64, f64) {
        let mut peaks = Vec::new();
        for w in out.windows(3) {
            let (y0, y1, y2) = (w[0].1.y, w[1].1.y, w[2].1.y);
            if w[1].0 >= t_from && (y1 - y0) * (y2 - y1) < 0.0 {
                // Parabola through the three points: the extremum's time and value.
                let h = w[1].0 - w[0].0;
                let denom = y0 - 2.0 * y1 + y2;
                let dt = 0.5 * h * (y0 - y2) / denom;
                let peak = y1 - 0.25 * (y0 - y2) * dt / h;
                peaks.push((w[1].0 + dt, peak.abs().ln()));
            }
        }
        let n = peaks.len() as f64;
        let (st, sl) = peaks.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let (mt, ml) = (st / n, sl / n);
        let (sxy, sxx) = peaks.iter().fold((0.0, 0.0), |a, p| {
            (a.0 + (p.0 - mt) * (p.1 - ml), a.1 + (p.0 - mt).powi(2))
        });
        let half_period = (peaks[peaks.len() - 1].0 - peaks[0].0) / (n - 1.0);
        (sxy / sxx, std::f64::consts::PI / half_period)
    }

    #[test]
    fn true_delay_grows_and_decays_as_the_eigenvalues_say() {
        // The driver alone at 20 m/s, 1 m initial offset, delays either side of the
        // critical one. The simulated delay line is exact but for its 1 ms linear hold.
        // It must show the growth rate and frequency of the rightmost eigenvalue of the
        // Padé model. The fit starts at 40 s, when the next mode (real, about 1 1/s
        // further left) is down by e^{-40}. What is left is the fit's resolution, which
        // the tolerance of 1e-4 (1/s and rad/s) covers.
        let mut c = config(Controller::Driver);
        let lp = control::SteeringLoop::new(&SEDAN, c.v_x, c.i_s, None, Some(&c.driver));
        let tau_c = control::critical_delay(&lp, 2.0, 1e-9).unwrap().unwrap();
        for factor in [0.8, 1.2] {
            c.driver.tau = factor * tau_c;
            let eig = control::loop_eigenvalues(&lp, c.driver.tau).unwrap();
            let lead = eig
                .iter()
                .copied()
                .fold(eig[0], |a, z| if z.re > a.re { z } else { a });
            let out = run(c, 1.0, 0.0, |_| STILL, 100.0, 0.01);
            let (rate, omega) = envelope(&out, 40.0);
            println!("tau = {:.4} s ({factor} tau_c): simulated growth {rate:.5} 1/s at {omega:.4} rad/s; Pade eigenvalue {:.5}{:+.4}i", c.driver.tau, lead.re, lead.im);
            assert!(
                (rate - lead.re).abs() <= 1e-4,
                "growth {rate} vs {}",
                lead.re
            );
            assert!(
                (omega - lead.im.abs()).abs() <= 1e-4,
                "frequency {omega} vs {}",
                lead.im
            );
            assert_eq!(rate > 0.0, factor > 1.0);
        }
    }
}
