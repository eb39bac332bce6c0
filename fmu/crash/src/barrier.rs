//! Lumped-mass frontal impact into a rigid barrier (ECE R33: 13.42 m/s).
//!
//! The front structure is a spring with a piecewise-linear loading curve through the origin
//! and three points (x₁, F₁), (x₂, F₂), (x₃, F₃), continued beyond x₃ with the last slope. A
//! middle segment may fall: a structure that relaxes after an initially stiff phase.
//! Unloading runs from the largest deformation reached, x_m, down a straight line of
//! stiffness k_u to the permanent deformation (plastic set) `x_p = x_m − F(x_m)/k_u`. There
//! the force is zero and the structure leaves the barrier. k_u is at least the steepest
//! loading slope, so the unloading line never lies above the loading curve and the spring
//! cannot give back more than it took.
//!
//! Closed form of the undamped single mass m at v₀ ([`Impact::closed_form`]): the maximum
//! deformation absorbs the kinetic energy, `∫₀^{x_m} F dx = m v₀²/2`, solved segment by
//! segment. The spring gives back `F(x_m)²/(2 k_u)`, so the mass leaves at `v₀ e`. Here
//! `e = √(F(x_m)² / (k_u m v₀²))` is the restitution coefficient. For a linear loading curve
//! `k` this is `√(k/k_u)`, and `x_p = x_m (1 − k/k_u)`.
//!
//! Variants:
//! - damped: a dashpot c in parallel with the spring while the structure is in contact (the
//!   barrier can only push: the force is max(0, F + c v));
//! - two masses: the engine block (m_e) on mounts (stiffness k_mt, damping c_mt) to the
//!   body. A front engine strikes the barrier itself, through its own loading/unloading
//!   spring, once the body's crush has closed the gap in front of it. A rear engine never
//!   does.
//!
//! Positions are displacements since first contact, positive towards the barrier. The body's
//! acceleration a = −(barrier force − mount force)/m is a deceleration (< 0). RK4 (the kit's
//! `rk4_step`) integrates the equations with a fixed step. The step is split where a force
//! has a kink (a loading corner, the largest deformation, the set) and at a crest. A crest,
//! where the speed turns from + to −, is located by cubic Hermite interpolation of the step,
//! so that the unloading line starts there.

use crate::Error;
use fmu_export::integrate::{rk4_step, MAX_SUBSTEPS};
use serde::{Deserialize, Serialize};

/// RK4's largest step times the fastest natural frequency [`Impact::fastest_frequency`]
/// (its phase error (hω)⁴/120 is then at most 1.3e-5 per radian).
pub const MAX_H_OMEGA: f64 = 0.2;

/// ECE Regulation No. 33 frontal impact speed: 48.3 km/h = 13.42 m/s (paper 3, Fig. 4).
pub const ECE_R33_SPEED: f64 = 13.42;

/// The loading curve: F = 0 at the origin, straight lines through three points,
/// continued beyond the last with the last slope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadingCurve {
    pub points: [(f64, f64); 3],
}

impl LoadingCurve {
    /// Needs 0 < x₁ < x₂ < x₃, forces above zero, and F₃ > F₂ (so that the curve keeps
    /// rising beyond x₃ and stops any mass).
    pub fn new(points: [(f64, f64); 3]) -> Result<Self, Error> {
        let [(x1, f1), (x2, f2), (x3, f3)] = points;
        if !(0.0 < x1 && x1 < x2 && x2 < x3) {
            return Err(Error::new(format!(
                "the loading curve needs 0 < x_load1 < x_load2 < x_load3; got {x1}, {x2}, {x3} m"
            )));
        }
        if !(f1 > 0.0 && f2 > 0.0 && f3 > f2) {
            return Err(Error::new(format!(
                "the loading curve needs F_load1, F_load2 > 0 and F_load3 > F_load2 (it must \
                 keep rising beyond x_load3); got {f1}, {f2}, {f3} N"
            )));
        }
        Ok(LoadingCurve { points })
    }

    /// A straight line of stiffness k \[N/m\].
    pub fn linear(k: f64) -> Result<Self, Error> {
        Self::new([(1.0, k), (2.0, 2.0 * k), (3.0, 3.0 * k)])
    }

    /// The corners (x, F), the origin first.
    fn corners(&self) -> [(f64, f64); 4] {
        let [p1, p2, p3] = self.points;
        [(0.0, 0.0), p1, p2, p3]
    }

    /// The segment that holds x (x ≥ 0): its start (x_s, F_s) and its slope. Beyond x₃
    /// the last segment continues.
    fn segment(&self, x: f64) -> (f64, f64, f64) {
        let c = self.corners();
        let i = (0..3).rev().find(|&i| x >= c[i].0).unwrap_or(0);
        let (from, to) = if x >= c[3].0 { (2, 3) } else { (i, i + 1) };
        let slope = (c[to].1 - c[from].1) / (c[to].0 - c[from].0);
        let start = if x >= c[3].0 { c[3] } else { c[i] };
        (start.0, start.1, slope)
    }

    /// F(x) \[N\]; 0 for x ≤ 0.
    pub fn force(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let (xs, fs, k) = self.segment(x);
        fs + k * (x - xs)
    }

    /// ∫₀ˣ F dx \[J\].
    pub fn energy(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let c = self.corners();
        let mut e = 0.0;
        for w in c.windows(2) {
            if x <= w[1].0 {
                return e + Self::trapezoid(w[0], self.force(x), x);
            }
            e += Self::trapezoid(w[0], w[1].1, w[1].0);
        }
        e + Self::trapezoid(c[3], self.force(x), x)
    }

    fn trapezoid((xs, fs): (f64, f64), f: f64, x: f64) -> f64 {
        0.5 * (fs + f) * (x - xs)
    }

    /// The deformation at which the curve has absorbed `e` \[J\] (the inverse of
    /// [`Self::energy`]).
    pub fn deformation_at_energy(&self, e: f64) -> f64 {
        if e <= 0.0 {
            return 0.0;
        }
        let c = self.corners();
        // The corner after which the energy is reached (the last corner at most).
        let i = (1..4)
            .rev()
            .find(|&i| self.energy(c[i].0) <= e)
            .unwrap_or(0);
        let (xs, fs) = c[i];
        let (_, _, k) = self.segment(xs);
        let rest = e - self.energy(xs);
        // F_s d + k d²/2 = rest, in the form without cancellation (k may be 0 or < 0;
        // the constructor keeps F > 0 along the curve, so the root is real).
        xs + 2.0 * rest / (fs + (fs * fs + 2.0 * k * rest).max(0.0).sqrt())
    }

    /// The steepest slope of the curve \[N/m\].
    pub fn max_slope(&self) -> f64 {
        let c = self.corners();
        c.windows(2)
            .map(|w| (w[1].1 - w[0].1) / (w[1].0 - w[0].0))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The initial slope F₁/x₁ \[N/m\].
    pub fn initial_slope(&self) -> f64 {
        self.points[0].1 / self.points[0].0
    }

    /// The largest force on [0, x] \[N\].
    pub fn max_force_up_to(&self, x: f64) -> f64 {
        self.points
            .iter()
            .filter(|p| p.0 <= x)
            .map(|p| p.1)
            .fold(self.force(x), f64::max)
    }
}

/// A structure that loads along its curve and unloads elastically with stiffness
/// `k_unload` from the largest deformation it has reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    pub loading: LoadingCurve,
    pub k_unload: f64,
}

impl Spring {
    /// `unload_ratio` ≥ 1: the unloading stiffness as a multiple of the steepest
    /// loading slope (1: as elastic as the curve allows; large: fully plastic).
    pub fn new(loading: LoadingCurve, unload_ratio: f64) -> Result<Self, Error> {
        if !(unload_ratio.is_finite() && unload_ratio >= 1.0) {
            return Err(Error::new(format!(
                "unload_ratio = {unload_ratio} must be at least 1 (the unloading stiffness \
                 may not be below the steepest loading slope)"
            )));
        }
        Ok(Spring {
            loading,
            k_unload: unload_ratio * loading.max_slope(),
        })
    }

    /// The force at deformation x after the largest deformation `x_max`.
    pub fn force(&self, x: f64, x_max: f64) -> f64 {
        if x >= x_max {
            self.loading.force(x)
        } else {
            (self.loading.force(x_max) - self.k_unload * (x_max - x)).max(0.0)
        }
    }

    /// The permanent deformation after unloading from `x_max`.
    pub fn set(&self, x_max: f64) -> f64 {
        (x_max - self.loading.force(x_max) / self.k_unload).max(0.0)
    }

    /// The work done on the structure \[J\] when it stands at x after `x_max`: what
    /// loading absorbed minus what unloading has given back.
    pub fn work(&self, x: f64, x_max: f64) -> f64 {
        if x >= x_max {
            return self.loading.energy(x);
        }
        let f_max = self.loading.force(x_max);
        let x = x.max(self.set(x_max));
        self.loading.energy(x_max) - 0.5 * (f_max + self.force(x, x_max)) * (x_max - x)
    }
}

/// The engine block of the two-mass variant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineBlock {
    pub mass: f64,
    /// Mount stiffness \[N/m\] and damping \[N·s/m\] between engine and body.
    pub k_mount: f64,
    pub c_mount: f64,
    /// A front engine: the body crush at which the engine reaches the barrier, and the
    /// structure it then crushes. `None`: a rear engine.
    pub contact: Option<(f64, Spring)>,
}

/// One impact configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impact {
    /// The body mass \[kg\] (without the engine block of the two-mass variant).
    pub mass: f64,
    /// The impact speed \[m/s\].
    pub speed: f64,
    pub front: Spring,
    /// Dashpot of the front structure \[N·s/m\].
    pub damping: f64,
    pub engine: Option<EngineBlock>,
}

/// The state of an impact: positions since contact, speeds, the largest deformations
/// so far, and the energy dissipated by the dampers (and by the structure losing
/// contact while still loaded), for the energy balance.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    pub t: f64,
    pub x: f64,
    pub v: f64,
    pub x_max: f64,
    pub xe: f64,
    pub ve: f64,
    pub xe_max: f64,
    pub dissipated: f64,
}

/// The energy balance of a state \[J\]: `kinetic + mount + structure + dissipated` is the
/// initial kinetic energy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    pub kinetic: f64,
    pub mount: f64,
    /// Work done on the front structure and the engine's structure (elastic and plastic).
    pub structure: f64,
    pub dissipated: f64,
}

impl Energy {
    pub fn total(&self) -> f64 {
        self.kinetic + self.mount + self.structure + self.dissipated
    }
}

/// The closed form of the undamped single-mass impact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedForm {
    pub x_max: f64,
    pub x_perm: f64,
    /// The largest deceleration \[m/s²\] (the largest force on the way to x_max over m).
    pub a_peak: f64,
    pub restitution: f64,
    /// The energy left in the structure (plastic work) \[J\].
    pub absorbed: f64,
}

/// Derivatives of (x, v, xe, ve, dissipated).
type Rate = [f64; 5];

impl Impact {
    /// Checks the configuration: masses, speed and damping.
    pub fn new(
        mass: f64,
        speed: f64,
        front: Spring,
        damping: f64,
        engine: Option<EngineBlock>,
    ) -> Result<Self, Error> {
        if !(mass > 0.0 && speed > 0.0 && damping >= 0.0) {
            return Err(Error::new(format!(
                "the impact needs m > 0, v0 > 0, damping >= 0; got {mass} kg, {speed} m/s, \
                 {damping} N.s/m"
            )));
        }
        if let Some(e) = engine {
            if !(e.mass > 0.0 && e.k_mount > 0.0 && e.c_mount >= 0.0) {
                return Err(Error::new(format!(
                    "the engine block needs m_engine > 0, a mount stiffness > 0 and damping >= 0; \
                     got {} kg, {} N/m, {} N.s/m",
                    e.mass, e.k_mount, e.c_mount
                )));
            }
        }
        Ok(Impact {
            mass,
            speed,
            front,
            damping,
            engine,
        })
    }

    /// The state at first contact, at time t0.
    pub fn initial(&self, t0: f64) -> State {
        State {
            t: t0,
            v: self.speed,
            ve: self.speed,
            ..State::default()
        }
    }

    fn total_mass(&self) -> f64 {
        self.mass + self.engine.map_or(0.0, |e| e.mass)
    }

    /// The barrier force on the body and the power the contact dissipates: the spring
    /// and the dashpot while the structure is in contact (x at or above its set), and
    /// never a pull.
    fn front_force(&self, x: f64, v: f64, x_max: f64) -> (f64, f64) {
        if x < self.front.set(x_max) {
            return (0.0, 0.0);
        }
        let spring = self.front.force(x, x_max);
        let f = (spring + self.damping * v).max(0.0);
        (f, (f - spring) * v)
    }

    fn rates(&self, s: &State, y: &Rate) -> Rate {
        let [x, v, xe, ve, _] = *y;
        let (f_front, loss) = self.front_force(x, v, s.x_max);
        let Some(e) = self.engine else {
            return [v, -f_front / self.mass, 0.0, 0.0, loss];
        };
        let mount = e.k_mount * (xe - x) + e.c_mount * (ve - v);
        let f_engine = e.contact.map_or(0.0, |(gap, spring)| {
            let d = xe - gap;
            if d > 0.0 {
                spring.force(d, s.xe_max)
            } else {
                0.0
            }
        });
        [
            v,
            (mount - f_front) / self.mass,
            ve,
            -(mount + f_engine) / e.mass,
            loss + e.c_mount * (ve - v) * (ve - v),
        ]
    }

    /// The body's acceleration \[m/s²\] in a state.
    pub fn acceleration(&self, s: &State) -> f64 {
        self.rates(s, &[s.x, s.v, s.xe, s.ve, s.dissipated])[1]
    }

    /// The deformation of the front structure: the body position while in contact, the
    /// permanent set once it has left.
    pub fn deformation(&self, s: &State) -> f64 {
        s.x.max(self.front.set(s.x_max))
    }

    /// One RK4 step of h \[s\] (the forces' history, x_max and xe_max, held at the
    /// step's start), with the largest deformations updated: where the speed turns
    /// inside the step, the crest of its cubic Hermite interpolant.
    fn rk4(&self, s: &State, h: f64) -> State {
        let y0: Rate = [s.x, s.v, s.xe, s.ve, s.dissipated];
        let y = rk4_step(|_, y: Rate| self.rates(s, &y), s.t, y0, h);
        let crest = |x0: f64, v0: f64, x1: f64, v1: f64| {
            let path = Hermite::new(x0, v0, x1, v1, h);
            path.crest().map_or(x1, |tau| path.at(tau).max(x1))
        };
        let mut next = *s;
        next.x_max = s.x_max.max(crest(s.x, s.v, y[0], y[1]));
        if let Some((gap, _)) = self.engine.and_then(|e| e.contact) {
            next.xe_max = s.xe_max.max(crest(s.xe - gap, s.ve, y[2] - gap, y[3]));
        }
        [next.x, next.v, next.xe, next.ve, next.dissipated] = y;
        next.t = s.t + h;
        next
    }

    /// The positions of a state where a force changes its slope. For the body these are the
    /// loading curve's corners, the largest deformation (unloading and reloading turn there) and
    /// the set (where contact ends). For a front engine they are the same about its gap.
    fn kinks(&self, s: &State) -> ([f64; 5], [f64; 3]) {
        let [(x1, _), (x2, _), (x3, _)] = self.front.loading.points;
        let body = [x1, x2, x3, s.x_max, self.front.set(s.x_max)];
        let engine = match self.engine.and_then(|e| e.contact) {
            Some((gap, spring)) => [gap, gap + s.xe_max, gap + spring.set(s.xe_max)],
            None => [f64::NAN; 3],
        };
        (body, engine)
    }

    /// Where inside a step from s0 to s1 (over h) the first kink is crossed or a
    /// crest is reached. At a crest the speed turns from + to −; after it the force
    /// follows the unloading line instead of the loading curve.
    fn first_kink(&self, s0: &State, s1: &State, h: f64) -> Option<f64> {
        let (body, engine) = self.kinks(s0);
        let paths = [
            (Hermite::new(s0.x, s0.v, s1.x, s1.v, h), &body[..]),
            (Hermite::new(s0.xe, s0.ve, s1.xe, s1.ve, h), &engine[..]),
        ];
        let mut first: Option<f64> = None;
        let mut event = |tau: f64| first = Some(first.map_or(tau, |f| f.min(tau)));
        for (path, levels) in &paths {
            for &c in levels.iter() {
                if (path.x0 - c) * (path.x1 - c) < 0.0 {
                    event(path.crossing(c));
                }
            }
        }
        if let Some(tau) = paths[0].0.crest() {
            event(tau * h);
        }
        // The engine's crest matters only while it crushes its structure.
        if let Some((gap, _)) = self.engine.and_then(|e| e.contact) {
            if s0.xe.max(s1.xe) > gap {
                if let Some(tau) = paths[1].0.crest() {
                    event(tau * h);
                }
            }
        }
        first
    }

    /// Advances by h \[s\]: RK4, with the step split where it would cross a kink of the forces or
    /// reach a crest. RK4 across a kink loses its order: at a loading corner of slope change Δk
    /// the local energy error is of order Δk (v h)². Past a crest inside a step the force would
    /// follow the loading curve instead of the unloading line until the step ends. A kink or
    /// crest found within a millionth of the step's ends is left inside it: its error is then of
    /// that millionth squared.
    pub fn step(&self, s: &mut State, h: f64) {
        let mut left = h;
        // Each split passes one kink or crest; there are at most 10 of them.
        for _ in 0..20 {
            let trial = self.rk4(s, left);
            match self.first_kink(s, &trial, left) {
                Some(tau) if tau > 1e-6 * left && tau < (1.0 - 1e-6) * left => {
                    *s = self.rk4(s, tau);
                    left -= tau;
                }
                _ => {
                    *s = trial;
                    return;
                }
            }
        }
        *s = self.rk4(s, left);
    }

    /// The energy balance of a state.
    pub fn energy(&self, s: &State) -> Energy {
        let mut e = Energy {
            kinetic: 0.5 * self.mass * s.v * s.v,
            mount: 0.0,
            structure: self.front.work(s.x, s.x_max),
            dissipated: s.dissipated,
        };
        if let Some(b) = self.engine {
            e.kinetic += 0.5 * b.mass * s.ve * s.ve;
            e.mount = 0.5 * b.k_mount * (s.xe - s.x).powi(2);
            if let Some((gap, spring)) = b.contact {
                e.structure += spring.work(s.xe - gap, s.xe_max);
            }
        }
        e
    }

    /// The fastest natural frequency or decay rate of the equations \[rad/s\], which
    /// bounds the RK4 step: the stiffest spring (unloading) and the dashpots, on the
    /// body and, through the mount, the reduced mass of body and engine.
    pub fn fastest_frequency(&self) -> f64 {
        let m = self.mass;
        let mut w = (self.front.k_unload / m).sqrt().max(self.damping / m);
        if let Some(e) = self.engine {
            let inv = 1.0 / m + 1.0 / e.mass;
            w = w.max((e.k_mount * inv).sqrt()).max(e.c_mount * inv);
            if let Some((_, spring)) = e.contact {
                w = w.max((spring.k_unload / e.mass).sqrt());
            }
        }
        w
    }

    /// The initial kinetic energy \[J\].
    pub fn initial_energy(&self) -> f64 {
        0.5 * self.total_mass() * self.speed * self.speed
    }

    /// The closed form, for the undamped single mass (`None` for the other variants).
    pub fn closed_form(&self) -> Option<ClosedForm> {
        if self.damping != 0.0 || self.engine.is_some() {
            return None;
        }
        let e0 = self.initial_energy();
        let curve = &self.front.loading;
        let x_max = curve.deformation_at_energy(e0);
        let f_max = curve.force(x_max);
        let returned = f_max * f_max / (2.0 * self.front.k_unload);
        Some(ClosedForm {
            x_max,
            x_perm: self.front.set(x_max),
            a_peak: curve.max_force_up_to(x_max) / self.mass,
            restitution: (returned / e0).sqrt(),
            absorbed: e0 - returned,
        })
    }
}

/// A run sampled at every step: the series the criteria take.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub t: Vec<f64>,
    /// The front structure's deformation \[m\].
    pub x: Vec<f64>,
    /// The body's speed \[m/s\] and acceleration \[m/s²\].
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub states: Vec<State>,
}

impl Impact {
    /// Runs the impact from t = 0 for `duration` \[s\] in RK4 steps of `h` \[s\].
    pub fn run(&self, h: f64, duration: f64) -> Result<Run, Error> {
        let n = (duration / h).round();
        if !(h > 0.0 && duration > 0.0 && n <= MAX_SUBSTEPS as f64) {
            return Err(Error::new(format!(
                "a run needs a step h > 0 and a duration > 0 of at most {MAX_SUBSTEPS:e} steps; got h = {h} s, \
                 duration = {duration} s"
            )));
        }
        let mut s = self.initial(0.0);
        let mut run = Run {
            t: Vec::new(),
            x: Vec::new(),
            v: Vec::new(),
            a: Vec::new(),
            states: Vec::new(),
        };
        for i in 0..=n as usize {
            if i > 0 {
                self.step(&mut s, h);
                // The time as a product, not a sum, so that it does not drift.
                s.t = i as f64 * h;
            }
            run.t.push(s.t);
            run.x.push(self.deformation(&s));
            run.v.push(s.v);
            run.a.push(self.acceleration(&s));
            run.states.push(s);
        }
        Ok(run)
    }
}

/// The cubic Hermite interpolant of a position over a step: x0, v0 at its start,
/// x1, v1 at its end h later.
#[derive(Debug, Clone, Copy)]
struct Hermite {
    x0: f64,
    p: f64,
    x1: f64,
    q: f64,
    h: f64,
}

impl Hermite {
    fn new(x0: f64, v0: f64, x1: f64, v1: f64, h: f64) -> Self {
        Hermite {
            x0,
            p: h * v0,
            x1,
            q: h * v1,
            h,
        }
    }

    /// x at τ ∈ [0, 1] of the step.
    fn at(&self, tau: f64) -> f64 {
        let (t2, t3) = (tau * tau, tau * tau * tau);
        (2.0 * t3 - 3.0 * t2 + 1.0) * self.x0
            + (t3 - 2.0 * t2 + tau) * self.p
            + (-2.0 * t3 + 3.0 * t2) * self.x1
            + (t3 - t2) * self.q
    }

    /// Where in the step (τ ∈ (0, 1]) a speed that turns from + to − reaches zero:
    /// the root of the derivative, a quadratic in τ; `None` if the speed does not turn.
    fn crest(&self) -> Option<f64> {
        let (x0, x1, p, q) = (self.x0, self.x1, self.p, self.q);
        if !(p > 0.0 && q <= 0.0) {
            return None;
        }
        // dx/dτ = A τ² + B τ + C is positive at 0 and not positive at 1: a root in (0, 1].
        let a = 6.0 * (x0 - x1) + 3.0 * (p + q);
        let b = 6.0 * (x1 - x0) - 4.0 * p - 2.0 * q;
        let c = p;
        let tau = if a.abs() < 1e-300 {
            -c / b
        } else {
            let disc = (b * b - 4.0 * a * c).max(0.0).sqrt();
            [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)]
                .into_iter()
                .filter(|r| *r > 0.0 && *r <= 1.0)
                .fold(f64::NAN, f64::min)
        };
        (tau > 0.0 && tau <= 1.0).then_some(tau)
    }

    /// The first time \[s\] after the step's start at which the interpolant crosses c,
    /// for x0 and x1 on either side of it: the first sign change among 16
    /// sub-intervals, then bisection.
    fn crossing(&self, c: f64) -> f64 {
        let f = |tau: f64| self.at(tau) - c;
        let mut lo = 0.0;
        let mut hi = 1.0;
        for i in 1..=16 {
            let tau = i as f64 / 16.0;
            if f(tau) * f(0.0) <= 0.0 {
                lo = (i - 1) as f64 / 16.0;
                hi = tau;
                break;
            }
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid) * f(lo) <= 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi) * self.h
    }
}
