//! The Engine FMU: paper 1 (Radonjić & Janković, MVM 36(1), 2010), section 3.
//!
//! Its inputs, outputs and how to run it are in `fmu/engine/README.md`. This page is
//! the model.
//!
//! Full-load torque from the empirical cubic power law (eqs. 1–8, d = 0):
//! `T_full(ω) = a ω² + b ω + c`, with a, b, c fixed by P_emax at n_P and the torque
//! maximum at n_T = e_n · n_P. Part load (the paper's "non-steady" model):
//! `T = K_th · T_full(ω)`.
//!
//! Choices the paper leaves open, each a named parameter:
//! - **Throttle dynamics** ("speeds of throttle opening", Fig. 12): the throttle
//!   position K_th follows the demand at a limited rate `throttle_rate` [1/s],
//!   integrated exactly (it is piecewise linear in time).
//! - **Below idle** (n < n_idle): the torque falls linearly from T_full(n_idle) to zero
//!   at standstill — a stalled engine gives no torque, and the ramp keeps the
//!   characteristic continuous for integrators and iterating masters. n_idle = 0
//!   turns the ramp off (the pure polynomial, as in the paper's Fig. 9). So a stopped
//!   engine stays stopped on the bench (it would need a starter).
//! - **Cut-off at n_max**: no torque at and above n_max (MODELS.md's suggestion). The
//!   governor cuts the fuel over the `n_droop` below n_max, where the torque falls linearly
//!   to zero. So a bench whose brake cannot hold the engine below n_max still has a steady
//!   state (in the droop), not a rev-limiter saw-tooth. n_max may not lie beyond the speed
//!   where T_full itself reaches zero.
//!
//! Two ways to run, chosen by the Boolean parameter `bench`:
//! - driven (`bench = false`): the crank speed is the input `speed`, e.g. from a
//!   driveline; the outputs follow it directly (feedthrough). The engine's inertia is
//!   then the driveline's to integrate (the Driveline FMU's `J_e`); this FMU's `J_e`
//!   is the bench's and has no effect.
//! - test bench (`bench = true`, paper Figs. 10–11): crank inertia J_e with the hydraulic
//!   brake load `T_load = k_brake ω²`, so `J_e dω/dt = K_th T_full(ω) − k ω²`. RK4
//!   integrates it with steps of at most `h_max` (the kit's `integrate::substeps`). That
//!   rounds to one part in 10⁹, so a communication step of `h_max` is one RK4 step whatever
//!   its rounding. The bench starts in its steady state for the initial throttle and runs a
//!   programmed throttle step: demand = throttle + bench_step_height from bench_step_time
//!   on (20 → 60 % by default, the paper's experiment).

use fmu_export::integrate::{rk4_step, substeps};
use fmu_export::{variables, Env, Initially, Model, ModelError, ModelInfo, Values, Variable};
use std::f64::consts::PI;

const RPM: f64 = PI / 30.0;

/// Initial values of the bench's steady state depend on all of these.
const STEADY: Initially = Initially::On(&[
    THROTTLE,
    SPEED,
    P_EMAX,
    N_P,
    E_N,
    N_IDLE,
    N_MAX,
    N_DROOP,
    BENCH,
    K_BRAKE,
    BENCH_STEP_TIME,
    BENCH_STEP_HEIGHT,
]);

variables! {
    pub static VARIABLES;
    THROTTLE = Variable::real("throttle", "1").input(0.2).range(0.0, 1.0)
        .describe("Throttle demand K_th from the pedal (0 closed, 1 = 100 % open, alpha_th = 0-90 deg)");
    SPEED = Variable::real("speed", "rad/s").input(0.0).range(0.0, 2000.0)
        .describe("Crank speed omega imposed by the driveline (used when bench = false)");
    P_EMAX = Variable::real("P_emax", "W").parameter(60e3).range(1e3, 2e6)
        .describe("Maximum engine power P_emax, reached at n_P")
        .source("paper 1, Fig. 9 (60 kW); bounds: from a moped's to above any road vehicle's engine");
    N_P = Variable::real("n_P", "rpm").parameter(6000.0).range(1000.0, 20000.0)
        .describe("Engine speed n_P of maximum power")
        .source("paper 1, Fig. 9 (6000 rpm); bounds: from large diesels to motorcycle engines");
    E_N = Variable::real("e_n", "1").parameter(0.6).range_above(0.0, 0.75)
        .describe("Speed elasticity e_n = n_T / n_P (eq. 7); e_n <= 0.75 keeps T_e(0) = c >= 0")
        .source("range: paper 1, eq. 8 and Fig. 9 (0.1-0.75); value: typical value for petrol engines, whose torque peak lies at 0.5-0.7 n_P");
    N_IDLE = Variable::real("n_idle", "rpm").parameter(800.0).range(0.0, 3000.0)
        .describe("Idle speed: below it the torque falls linearly to zero at standstill (0 turns the ramp off)")
        .source("typical value: passenger-car petrol engines idle at 700-900 rpm");
    N_MAX = Variable::real("n_max", "rpm").parameter(6500.0).range(1000.0, 30000.0)
        .describe("Fuel cut-off speed: no torque at and above it")
        .source("typical value: petrol engines cut fuel some 5-10 % above n_P");
    N_DROOP = Variable::real("n_droop", "rpm").parameter(100.0).range(1.0, 2000.0)
        .describe("Governor droop: the full-load torque falls linearly to zero over this band below n_max")
        .source("typical value: fuel cut-off governors act over some 100-200 rpm");
    BENCH = Variable::boolean("bench").parameter(1.0)
        .describe("true: engine on the hydraulic-brake test bench (speed integrated); false: driven (speed is the input)")
        .source("paper 1, Figs. 10-11 (bench); true by default so that the default experiment is the bench run");
    J_E = Variable::real("J_e", "kg.m2").parameter(0.2).range(1e-3, 100.0)
        .describe("Inertia of crank, flywheel and brake rotor on the bench; used only with bench = true (driven, the speed is an input and the driveline integrates it with its own J_e, e.g. the Driveline's J_e: setting this one then has no effect)")
        .source("typical value: crank and flywheel of a 1.4 l engine are about 0.1-0.15 kg.m2, plus the brake rotor");
    K_BRAKE = Variable::real("k_brake", "N.m.s2").parameter(2.5e-4).range(0.0, 1.0)
        .describe("Load coefficient of the hydraulic brake, T_load = k_brake omega^2")
        .source("paper 1, Figs. 5 and 10-11 (k = 2.5e-4 N.m.s2)");
    THROTTLE_RATE = Variable::real("throttle_rate", "1/s").parameter(5.0).range_above(0.0, 1e4)
        .describe("Largest rate of throttle opening and closing (the paper's speed of throttle opening, Fig. 12)")
        .source("typical value: a driver moves the pedal through its full travel in about 0.2 s");
    BENCH_STEP_TIME = Variable::real("bench_step_time", "s").parameter(2.0).range(-1e9, 1e9)
        .describe("Bench program: time of the throttle step")
        .source("typical value: leaves 2 s of steady running before the step");
    BENCH_STEP_HEIGHT = Variable::real("bench_step_height", "1").parameter(0.4).range(-1.0, 1.0)
        .describe("Bench program: throttle step added to the demand from bench_step_time on (0 = no step)")
        .source("paper 1, Figs. 5 and 11 (20 % to 60 %)");
    H_MAX = Variable::real("h_max", "s").parameter(1e-3).range(1e-6, 0.1)
        .describe("Largest internal RK4 step on the bench (independent of the communication step); must be below 2.5 times the bench's fastest time constant")
        .source("typical value: far below the bench time constant J_e / (2 k omega), about 0.7 s");
    TORQUE = Variable::real("torque", "N.m").output(&[SPEED], STEADY)
        .describe("Engine torque T_e = K_th T_full(n)");
    POWER = Variable::real("power", "W").output(&[SPEED], STEADY)
        .describe("Engine power P_e = T_e omega");
    TORQUE_FULL_LOAD = Variable::real("torque_full_load", "N.m").output(&[SPEED], STEADY)
        .describe("Full-load torque T_full(n) at the current speed (eq. 3, with the idle and cut-off treatment)");
    CRANK_SPEED = Variable::real("crank_speed", "rad/s").output(&[SPEED], STEADY)
        .describe("Crank speed omega: the input speed when driven, the integrated state on the bench");
    N = Variable::real("n", "rpm").output(&[SPEED], STEADY)
        .describe("Crank speed n in rpm");
    LOAD_TORQUE = Variable::real("load_torque", "N.m").output(&[], STEADY)
        .describe("Hydraulic brake torque k_brake omega^2 on the bench (0 when driven)");
    THROTTLE_POSITION = Variable::real("throttle_position", "1")
        .output(&[], Initially::On(&[THROTTLE, BENCH, BENCH_STEP_TIME, BENCH_STEP_HEIGHT]))
        .describe("Throttle position K_th after the rate limit");
    T_EMAX = Variable::real("T_emax", "N.m").output(&[], Initially::On(&[P_EMAX, N_P, E_N]))
        .describe("Maximum torque T_emax = T_P (3 - e_n) / 2, at n_T");
    E_T = Variable::real("e_T", "1").output(&[], Initially::On(&[E_N]))
        .describe("Torque elasticity e_T = T_emax / T_e(n_P) = 1.5 - 0.5 e_n (eq. 8)");
    N_T = Variable::real("n_T", "rpm").output(&[], Initially::On(&[N_P, E_N]))
        .describe("Engine speed n_T = e_n n_P of maximum torque");
    N_PMAX = Variable::real("n_Pmax", "rpm").output(&[], Initially::On(&[N_P]))
        .describe("Engine speed n_P of maximum power (the parameter, as an output for a driveline's shift law)");
}

/// Coefficients of `T_full(ω) = a ω² + b ω + c` from P_emax, n_P and e_n (MODELS.md §1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Characteristic {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    /// T_P = P_emax / ω_P, the torque at maximum power.
    pub t_p: f64,
    pub omega_p: f64,
}

impl Characteristic {
    pub fn new(p_emax: f64, n_p: f64, e_n: f64) -> Self {
        let omega_p = n_p * RPM;
        let t_p = p_emax / omega_p;
        let a = -t_p / (2.0 * omega_p * omega_p * (1.0 - e_n));
        let b = -2.0 * a * e_n * omega_p;
        let c = t_p * (3.0 - 4.0 * e_n) / (2.0 * (1.0 - e_n));
        Characteristic {
            a,
            b,
            c,
            t_p,
            omega_p,
        }
    }

    pub fn torque(&self, omega: f64) -> f64 {
        (self.a * omega + self.b) * omega + self.c
    }

    /// The speed above ω_T where the polynomial torque reaches zero:
    /// `T ∝ −x² + 2 e_n x + 3 − 4 e_n` with `x = ω/ω_P`, whatever P_emax is.
    pub fn zero_torque_speed(e_n: f64, omega_p: f64) -> f64 {
        omega_p * (e_n + (e_n * e_n - 4.0 * e_n + 3.0).sqrt())
    }
}

#[derive(Debug, Clone)]
pub struct Engine {
    ch: Characteristic,
    omega_idle: f64,
    /// Where the droop begins, n_max − n_droop.
    omega_droop: f64,
    omega_max: f64,
    bench: bool,
    j_e: f64,
    /// 1 / J_e: each RK4 stage multiplies by it, where a division would sit on the
    /// integration's chain of dependent operations four times per step.
    inv_j_e: f64,
    k_brake: f64,
    rate: f64,
    step_time: f64,
    step_height: f64,
    h_max: f64,
    t_emax: f64,
    e_t: f64,
    n_t: f64,
    n_p: f64,
}

impl Engine {
    /// Full-load torque with the idle ramp and the governor's cut-off.
    pub fn full_load(&self, omega: f64) -> f64 {
        if !(0.0..self.omega_max).contains(&omega) {
            0.0
        } else if omega > self.omega_droop {
            self.ch.torque(self.omega_droop) * (self.omega_max - omega)
                / (self.omega_max - self.omega_droop)
        } else if omega < self.omega_idle {
            // ω_idle > 0 here, since ω >= 0.
            self.ch.torque(self.omega_idle) * omega / self.omega_idle
        } else {
            self.ch.torque(omega)
        }
    }

    fn demand(&self, v: &Values, time: f64) -> f64 {
        let step = if self.bench && time >= self.step_time {
            self.step_height
        } else {
            0.0
        };
        (v[THROTTLE] + step).clamp(0.0, 1.0)
    }

    /// The bench's equilibrium K T_full(ω) = k ω² for a throttle position K: the
    /// highest one, which is where a running engine settles. The balance
    /// f(ω) = K T_full(ω) − k ω² falls with ω above the torque peak and is ≤ 0 at
    /// n_max. So it is found region by region from the top, each by a quadratic.
    pub fn steady_speed(&self, k_th: f64) -> f64 {
        if k_th == 0.0 {
            return 0.0;
        }
        let k = self.k_brake;
        // Droop (ω_d, ω_max): K T_d (ω_max − ω)/Δ = k ω², if f(ω_d) > 0. This is the
        // root of k ω² + s ω − s ω_max = 0 in its cancellation-free form. It is exact for
        // k → 0, where (−s + √(s² + 4ksω_max))/2k loses every digit, and for k = 0 itself.
        let t_d = k_th * self.ch.torque(self.omega_droop);
        if t_d > k * self.omega_droop * self.omega_droop {
            let s = t_d / (self.omega_max - self.omega_droop);
            return 2.0 * s * self.omega_max / (s + (s * s + 4.0 * k * s * self.omega_max).sqrt());
        }
        // Polynomial [ω_i, ω_d]: (K a − k) ω² + K b ω + K c = 0; a < 0 and c >= 0 give
        // one non-negative root.
        let (a, b, c) = (k_th * self.ch.a - k, k_th * self.ch.b, k_th * self.ch.c);
        let omega = (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
        if omega >= self.omega_idle {
            return omega;
        }
        // Idle ramp: K T(ω_i) ω / ω_i = k ω² (k > 0 here: k = 0 ended in the droop).
        k_th * self.ch.torque(self.omega_idle) / (k * self.omega_idle)
    }

    /// The largest |dT_full/dω| over the characteristic, for the RK4 step limit.
    fn steepest_slope(&self) -> f64 {
        let poly = |w: f64| (2.0 * self.ch.a * w + self.ch.b).abs();
        let ramp = if self.omega_idle > 0.0 {
            self.ch.torque(self.omega_idle) / self.omega_idle
        } else {
            0.0
        };
        let droop = self.ch.torque(self.omega_droop) / (self.omega_max - self.omega_droop);
        poly(self.omega_idle)
            .max(poly(self.omega_droop))
            .max(ramp)
            .max(droop)
    }

    /// Advances throttle position (exactly) and, on the bench, the crank speed (RK4)
    /// over `dt` with a constant throttle demand.
    fn advance(&self, v: &mut Values, dt: f64, demand: f64) -> Result<(), ModelError> {
        let k0 = v[THROTTLE_POSITION];
        let rate = self.rate;
        let k_th = |tau: f64| k0 + (demand - k0).clamp(-rate * tau, rate * tau);
        if self.bench {
            let f = |tau: f64, w: f64| {
                (k_th(tau) * self.full_load(w) - self.k_brake * w * w) * self.inv_j_e
            };
            let n = substeps(dt, self.h_max)?;
            let hs = dt / n as f64;
            let mut w = v[CRANK_SPEED];
            for i in 0..n {
                w = rk4_step(f, i as f64 * hs, w, hs);
            }
            // Never clamp a failure away: with the step limit of `new` this cannot
            // happen, and if it does the importer must hear of it.
            if !(w.is_finite() && w >= 0.0) {
                return Err(format!("the bench integration failed: crank speed {w} rad/s").into());
            }
            v[CRANK_SPEED] = w;
        }
        v[THROTTLE_POSITION] = k_th(dt);
        Ok(())
    }
}

impl Model for Engine {
    const INFO: ModelInfo = fmu_export::model_info! {
        identifier: "Engine",
        start_time: 0.0,
        stop_time: 10.0,
        step_size: 0.01,
    };
    const VARIABLES: &'static [Variable] = VARIABLES;
    /// All of the engine's state is in its variables: the throttle position and, on
    /// the bench, the crank speed.
    type State = ();

    fn new(v: &Values, _: &Env) -> Result<Self, ModelError> {
        let ch = Characteristic::new(v[P_EMAX], v[N_P], v[E_N]);
        let (n_idle, n_max, n_droop) = (v[N_IDLE], v[N_MAX], v[N_DROOP]);
        if n_idle >= n_max - n_droop {
            return Err(format!(
                "n_idle = {n_idle} rpm must be below n_max - n_droop = {n_max} - {n_droop} rpm"
            )
            .into());
        }
        let n_zero = Characteristic::zero_torque_speed(v[E_N], ch.omega_p) / RPM;
        if n_max > n_zero {
            return Err(format!(
                "n_max = {n_max} rpm lies beyond {n_zero:.0} rpm, where the full-load torque of \
                 P_emax = {} W, n_P = {} rpm, e_n = {} reaches zero",
                v[P_EMAX], v[N_P], v[E_N]
            )
            .into());
        }
        let e_n = v[E_N];
        let engine = Engine {
            ch,
            omega_idle: n_idle * RPM,
            omega_droop: (n_max - n_droop) * RPM,
            omega_max: n_max * RPM,
            bench: v.get(BENCH),
            j_e: v[J_E],
            inv_j_e: 1.0 / v[J_E],
            k_brake: v[K_BRAKE],
            rate: v[THROTTLE_RATE],
            step_time: v[BENCH_STEP_TIME],
            step_height: v[BENCH_STEP_HEIGHT],
            h_max: v[H_MAX],
            t_emax: ch.t_p * (3.0 - e_n) / 2.0,
            e_t: 1.5 - 0.5 * e_n,
            n_t: e_n * v[N_P],
            n_p: v[N_P],
        };
        if engine.bench {
            // Explicit RK4 is stable for h·λ up to 2.78 on the negative real axis; the
            // bench's stiffest mode is λ = (|dT/dω|max + 2 k ω_max) / J_e.
            let lambda =
                (engine.steepest_slope() + 2.0 * engine.k_brake * engine.omega_max) / engine.j_e;
            if engine.h_max * lambda > 2.5 {
                return Err(format!(
                    "h_max = {} s is too large for J_e = {} kg.m2: the bench's fastest time constant is \
                     {:.3e} s and RK4 needs h_max <= 2.5 times it (lower h_max or raise J_e)",
                    engine.h_max,
                    engine.j_e,
                    1.0 / lambda
                )
                .into());
            }
        }
        Ok(engine)
    }

    fn initialize(&self, v: &mut Values, time: f64) -> Result<(), ModelError> {
        let k_th = self.demand(v, time);
        v[THROTTLE_POSITION] = k_th;
        v[CRANK_SPEED] = if self.bench {
            self.steady_speed(k_th)
        } else {
            v[SPEED]
        };
        Ok(())
    }

    fn outputs(&self, _: &(), v: &mut Values, _time: f64) {
        let w = if self.bench { v[CRANK_SPEED] } else { v[SPEED] };
        let full = self.full_load(w);
        let torque = v[THROTTLE_POSITION] * full;
        v[CRANK_SPEED] = w;
        v[N] = w / RPM;
        v[TORQUE_FULL_LOAD] = full;
        v[TORQUE] = torque;
        v[POWER] = torque * w;
        v[LOAD_TORQUE] = if self.bench {
            self.k_brake * w * w
        } else {
            0.0
        };
        v[T_EMAX] = self.t_emax;
        v[E_T] = self.e_t;
        v[N_T] = self.n_t;
        v[N_PMAX] = self.n_p;
    }

    fn step(&self, _: &mut (), v: &mut Values, time: f64, h: f64) -> Result<(), ModelError> {
        let end = time + h;
        // The programmed step changes the demand inside this interval: split there.
        if self.bench && time < self.step_time && self.step_time < end {
            // Refuse an impossible step before anything changes: `advance` checks each
            // part too, but the first part would already have run. An unsplit step is
            // checked by `advance` before it changes anything.
            substeps(h, self.h_max)?;
            self.advance(v, self.step_time - time, self.demand(v, time))?;
            self.advance(v, end - self.step_time, self.demand(v, self.step_time))?;
        } else {
            self.advance(v, h, self.demand(v, time))?;
        }
        Ok(())
    }
}

fmu_export::export_fmu!(Engine);

#[cfg(test)]
mod tests {
    use super::*;

    fn engine(changes: &[(fmu_export::Var, f64)]) -> (Engine, Values) {
        let mut v = Values::start(VARIABLES);
        for &(var, x) in changes {
            v[var] = x;
        }
        (Engine::new(&v, &Env::default()).unwrap(), v)
    }

    #[test]
    fn characteristic_meets_its_defining_conditions() {
        // The defining conditions of eqs. 5-8, checked on the polynomial itself. In
        // real arithmetic each holds exactly; the bounds are rounding, argued from the
        // sizes of the terms (T_P = P_emax / ω_P; e_n ≤ 0.75 makes every coefficient at
        // most a few T_P in the units below).
        for e_n in [0.1, 0.3, 0.5, 0.75] {
            let ch = Characteristic::new(60e3, 6000.0, e_n);
            let wp = ch.omega_p;
            let wt = e_n * wp;
            let dt = |w: f64| 2.0 * ch.a * w + ch.b;
            let dp = |w: f64| 3.0 * ch.a * w * w + 2.0 * ch.b * w + ch.c;
            // dT/dω(ω_T) = 2a·(e_n ω_P) + b, b = −2a·e_n·ω_P: one product rounded in two
            // association orders, |b| = e_n/(1 − e_n) T_P/ω_P ≤ 3 T_P/ω_P, a few ulps
            // each: ≤ 2e-15 T_P/ω_P; 1e-14 of the slope scale T_P/ω_P.
            assert!(dt(wt).abs() <= 1e-14 * ch.t_p / wp, "dT/dw at w_T");
            // dP/dω(ω_P) = 3aω_P² + 2bω_P + c: terms of up to 6 T_P (e_n = 0.75), each
            // a few roundings: ≤ 2e-14 T_P; 1e-13 T_P.
            assert!(dp(wp).abs() <= 1e-13 * ch.t_p, "dP/dw at w_P");
            // T(ω_P) by Horner from terms of up to 3 T_P, then one product: a few ulps
            // of 3 T_P relative to T_P, ≤ 2e-15; 1e-14 relative.
            assert!(
                (ch.torque(wp) * wp - 60e3).abs() <= 1e-14 * 60e3,
                "P(w_P) = P_emax"
            );
            // e_T, a ratio of two such torques (≤ 2e-15 relative each) of size ≤ 1.45:
            // ≤ 6e-15; 1e-14.
            let e_t = ch.torque(wt) / ch.torque(wp);
            assert!((e_t - (1.5 - 0.5 * e_n)).abs() <= 1e-14, "e_T");
        }
    }

    #[test]
    fn idle_ramp_and_cut_off() {
        let (e, _) = engine(&[]);
        let wi = 800.0 * RPM;
        assert_eq!(e.full_load(0.0), 0.0);
        // Halfway up the ramp: half the torque at idle, up to the roundings of
        // T·ω/ω_i (~1e-14 N.m); 1e-12 N.m.
        assert!((e.full_load(wi / 2.0) - e.ch.torque(wi) / 2.0).abs() < 1e-12);
        // The droop: linear from T(6400 rpm) to zero at 6500 rpm, zero beyond.
        let (wd, wm) = (6400.0 * RPM, 6500.0 * RPM);
        assert_eq!(e.full_load(wd), e.ch.torque(wd));
        // Halfway down: (wd + wm)/2 is rounded by up to half an ulp of 680 rad/s
        // (5.7e-14), which the droop's slope T(wd)/Δ = 8.5 N.m.s makes 4.8e-13 N.m,
        // plus ulps of T: 1e-12 N.m bounds it.
        assert!((e.full_load((wd + wm) / 2.0) - e.ch.torque(wd) / 2.0).abs() < 1e-12);
        assert_eq!(e.full_load(wm), 0.0);
        assert_eq!(e.full_load(wm + 1.0), 0.0);
    }

    #[test]
    fn cross_parameter_errors_name_the_parameters() {
        let mut v = Values::start(VARIABLES);
        v[N_IDLE] = 3000.0;
        v[N_MAX] = 2000.0;
        assert!(Engine::new(&v, &Env::default())
            .unwrap_err()
            .message()
            .contains("n_idle = 3000 rpm"));
        v[N_IDLE] = 800.0;
        v[N_MAX] = 6500.0;
        v[J_E] = 1e-3;
        v[H_MAX] = 0.1;
        assert!(Engine::new(&v, &Env::default())
            .unwrap_err()
            .message()
            .contains("h_max = 0.1 s is too large"));
        v[H_MAX] = 1e-3;
        v[N_IDLE] = 800.0;
        v[N_MAX] = 11000.0;
        assert!(Engine::new(&v, &Env::default())
            .unwrap_err()
            .message()
            .contains("n_max = 11000 rpm"));
    }

    /// Initialises and runs the bench for `t_end` with communication step `h`.
    fn run_bench(changes: &[(fmu_export::Var, f64)], t_end: f64, h: f64) -> (Engine, Values) {
        let (e, mut v) = engine(changes);
        e.initialize(&mut v, 0.0).unwrap();
        e.outputs(&(), &mut v, 0.0);
        let n = (t_end / h).round() as usize;
        for i in 0..n {
            e.step(&mut (), &mut v, i as f64 * h, h).unwrap();
            e.outputs(&(), &mut v, (i + 1) as f64 * h);
        }
        (e, v)
    }

    /// Where a bench balance lies on the characteristic.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    enum Region {
        /// Below n_idle, on the linear ramp to standstill.
        Ramp,
        /// On the polynomial, n_idle ..= n_max - n_droop.
        Polynomial,
        /// In the governor's droop above n_max - n_droop.
        Droop,
    }

    /// The bench balance f(ω) = K T_full(ω) − k ω² = 0 for throttle `k_th`, found without
    /// `steady_speed`'s algebra: by bisection of the residual over (0, ω_max]. f is concave
    /// there: each piece of T_full is concave or linear, the kinks bend down, and −k ω² is
    /// concave. f ≥ 0 near standstill and f(ω_max) = −k ω_max² ≤ 0. So the running
    /// balance is the one edge of {f > 0}, which bisection finds to the last bit. Also
    /// returns the region the boundary signs put it in: f is positive below the root and
    /// negative above it.
    fn balance_by_bisection(e: &Engine, k_th: f64) -> (f64, Region) {
        let f = |w: f64| k_th * e.full_load(w) - e.k_brake * w * w;
        let (mut lo, mut hi) = (0.0_f64, e.omega_max);
        loop {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let region = if f(e.omega_droop) > 0.0 {
            Region::Droop
        } else if e.omega_idle > 0.0 && f(e.omega_idle) < 0.0 {
            Region::Ramp
        } else {
            Region::Polynomial
        };
        (hi, region)
    }

    /// Asserts that `steady_speed(k_th)` is the balance: the bisection root, a zero
    /// of the residual, in the region the boundary signs give; returns it.
    ///
    /// Against the bisection root, 1e-13 relative. `steady_speed`'s closed forms have no
    /// cancellation (a few ulps). The bisection ends where the rounded residual changes
    /// sign, within its rounding noise: a few ulps of K T_full ≤ 100 N.m, about 5e-14 N.m.
    /// Over the slope |f'| at the root (≥ 0.27 N.m.s in every case here) that is 2e-13
    /// rad/s, 1.4e-14 of the slowest balance (13.5 rad/s).
    fn assert_balance(e: &Engine, k_th: f64, what: &str) -> (f64, Region) {
        let w = e.steady_speed(k_th);
        let (root, region) = balance_by_bisection(e, k_th);
        assert!(
            (w - root).abs() <= 1e-13 * root,
            "{what}: steady_speed {w} vs bisection {root}"
        );
        // The residual, relative to T_P: |f'| (at most 5.1 N.m.s, in the droop) times an
        // ulp of ω (1.1e-13 rad/s at 680 rad/s) plus rounding of terms ≤ 100 N.m: below
        // 7e-15 T_P; 1e-13 T_P leaves a margin of 15.
        let residual = k_th * e.full_load(w) - e.k_brake * w * w;
        assert!(
            residual.abs() <= 1e-13 * e.ch.t_p,
            "{what}: residual {residual} N.m at w = {w}"
        );
        let in_region = match region {
            Region::Ramp => w > 0.0 && w < e.omega_idle,
            Region::Polynomial => w > 0.0 && w >= e.omega_idle && w <= e.omega_droop,
            Region::Droop => w > e.omega_droop && w <= e.omega_max,
        };
        assert!(
            in_region,
            "{what}: w = {w} rad/s is not in the {region:?} region"
        );
        (w, region)
    }

    #[test]
    fn bench_settles_in_every_region_of_the_characteristic() {
        // Brakes from "cannot hold it" (k = 0 and the tiny ones: the balance lies in the
        // governor's droop) through the paper's k to "holds it below idle". With k = 2e-2
        // the balance at 60 % is at 300-470 rpm, on the ramp. Each brake runs with e_n at
        // both ends and with the bare polynomial (n_idle = 0). The run starts steady at 20
        // %, steps to 60 % at 2 s, and must end at the balance for 60 %: 1e-12 relative
        // after 40 s. Near the balance the slowest of these runs has tau = J_e / |f'| =
        // 0.73 s (e_n = 0.75), so 38 s damp the step by e^-52. What is left is rounding:
        // RK4's fixed point is the exact balance, each step rounds w by an ulp or so, and
        // the contraction damps old errors.
        let mut regions = std::collections::HashSet::new();
        for k_brake in [0.0, 1e-20, 1e-12, 1e-6, 2.5e-4, 5e-3, 2e-2] {
            for (e_n, n_idle) in [(0.1, 800.0), (0.6, 800.0), (0.75, 0.0)] {
                let c = [(K_BRAKE, k_brake), (E_N, e_n), (N_IDLE, n_idle)];
                let what = format!("k={k_brake} e_n={e_n} n_idle={n_idle}");
                let (e, v) = run_bench(&c, 40.0, 0.01);
                let (w, region) = assert_balance(&e, 0.6, &what);
                regions.insert(region);
                // A brake holds it below n_max (at k = 1e-20 by less than an ulp).
                if k_brake >= 1e-12 {
                    assert!(w < e.omega_max, "{what}: w = {w} is not below n_max");
                }
                let got = v[CRANK_SPEED];
                assert!((got - w).abs() <= 1e-12 * w, "{what}: {got} vs steady {w}");
            }
        }
        assert_eq!(regions.len(), 3, "regions reached: {regions:?}");
    }

    /// Runs a bench whose internal step is `h` exactly, bypassing `new`'s step limit.
    /// `h` is the communication step too, so there is one RK4 step per call. Returns
    /// the crank speed after `t_end`, or `None` if the integration failed.
    fn bench_with_step(changes: &[(fmu_export::Var, f64)], h: f64, t_end: f64) -> Option<f64> {
        let (mut e, mut v) = engine(changes);
        e.h_max = h;
        e.initialize(&mut v, 0.0).ok()?;
        for i in 0..(t_end / h).round() as usize {
            e.step(&mut (), &mut v, i as f64 * h, h).ok()?;
        }
        Some(v[CRANK_SPEED])
    }

    #[test]
    fn the_step_limit_refuses_every_unstable_step() {
        // A stiff bench (J_e at its minimum) whose full-throttle balance lies in the
        // governor's droop, the steepest part of the characteristic: k = 1e-5 holds it
        // about 0.6 rad/s below n_max. The throttle steps 20 % -> 100 % at 2 s.
        let c = [
            (J_E, 1e-3),
            (K_BRAKE, 1e-5),
            (BENCH_STEP_HEIGHT, 0.8),
            (H_MAX, 1e-6),
        ];
        let (e, _) = engine(&c);
        let w = e.steady_speed(1.0);
        let f = |w: f64| (e.full_load(w) - e.k_brake * w * w) / e.j_e;
        // The balance residual, as in assert_balance: the droop's slope (8.5 N.m.s)
        // times an ulp of ω plus rounding, ~1e-14 T_P; 1e-9 T_P rules
        // out a wrong root (which would leave a residual of order T_P).
        assert!(
            f(w).abs() < 1e-9 * e.ch.t_p / e.j_e,
            "the balance: residual {}",
            f(w)
        );
        assert!(
            w > e.omega_droop && w < e.omega_max,
            "the balance is in the droop"
        );
        // The bench's rate there, by a central difference of its right-hand side. The
        // droop is linear, so a difference over 1e-3 rad/s is exact up to rounding.
        // Explicit RK4's stability limit on the negative real axis is h lambda = 2.785.
        let lambda = -(f(w + 1e-3) - f(w - 1e-3)) / 2e-3;
        let h_limit = 2.785 / lambda;
        // Below the limit the run settles at the balance (1e-9 relative: 8 s is more than
        // 10^4 time constants). Above it the same run does not: the error grows by |R(h
        // lambda)| > 1.07 per step until the speed leaves the droop.
        let settled =
            |h: f64| bench_with_step(&c, h, 10.0).is_some_and(|got| (got - w).abs() <= 1e-9 * w);
        assert!(settled(0.9 * h_limit), "0.9 of the limit must be stable");
        assert!(!settled(1.1 * h_limit), "1.1 of the limit must be unstable");
        // `new` as a black box: the largest h_max it accepts, by bisection, is below
        // the limit found by running (it bounds the steepest slope over the whole
        // characteristic, so it may be lower, never higher).
        let accepts = |h: f64| {
            let mut v = Values::start(VARIABLES);
            for &(var, x) in &c {
                v[var] = x;
            }
            v[H_MAX] = h;
            Engine::new(&v, &Env::default()).is_ok()
        };
        let (mut lo, mut hi) = (1e-6, 0.1);
        assert!(accepts(lo) && !accepts(hi));
        for _ in 0..60 {
            let mid = (lo * hi).sqrt();
            if accepts(mid) {
                lo = mid
            } else {
                hi = mid
            }
        }
        assert!(
            lo <= h_limit,
            "new accepts h_max = {lo}, above the limit {h_limit}"
        );
        assert!(settled(lo), "the largest accepted h_max must be stable");
        println!("RK4 limit by running: {h_limit:.4e} s; largest h_max new accepts: {lo:.4e} s");
        let mut bad = Values::start(VARIABLES);
        bad[J_E] = 1e-3;
        bad[H_MAX] = 0.1;
        let msg = Engine::new(&bad, &Env::default()).unwrap_err().to_string();
        assert!(
            msg.contains("h_max = 0.1 s is too large for J_e = 0.001 kg.m2"),
            "{msg}"
        );
    }

    #[test]
    fn a_closed_throttle_stops_the_bench_and_it_stays_stopped() {
        let (e, v) = run_bench(&[(THROTTLE, 0.0), (BENCH_STEP_HEIGHT, 0.5)], 5.0, 0.01);
        assert_eq!(e.steady_speed(0.0), 0.0);
        assert_eq!(
            v[CRANK_SPEED], 0.0,
            "a stopped engine has no torque to start itself"
        );
        assert_eq!(v[THROTTLE_POSITION], 0.5);
    }

    #[test]
    fn bench_steady_state_balances_the_brake() {
        // The default bench (the paper's brake, k = 2.5e-4) at the throttles of
        // paper 1's Fig. 11: every balance lies on the polynomial, above idle and
        // below the droop, and equals the bisection root of the balance.
        let (e, _) = engine(&[]);
        for k_th in [0.2, 0.4, 0.6, 0.8, 1.0] {
            let (w, region) = assert_balance(&e, k_th, &format!("K = {k_th}"));
            assert_eq!(region, Region::Polynomial, "K = {k_th}");
            assert!(
                e.omega_idle < w && w < e.omega_droop,
                "K = {k_th}: w = {w} rad/s"
            );
        }
    }
}
