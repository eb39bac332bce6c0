//! The driveline and the vehicle as plain Rust: three bodies in a chain, joined to each
//! other and to the road by friction contacts that either stick or slip.
//!
//! ```text
//!   road ──ground── vehicle body ──tyre── driven wheels ──gearbox + clutch── engine
//!          (stop)     v, M                   ω_w, J_W                          ω_e, J_e
//! ```
//!
//! - **Engine** (ω_e, inertia J_e): driven by the input torque T_e, loaded by the clutch.
//! - **Driven wheels** (ω_w, inertia J_W = 2 J_w): the gearbox output, the differential
//!   and the two driven wheels, rigidly connected (no shaft compliance).
//! - **Vehicle body** (v, mass M = m + 2 J_w / r_d², the non-driven wheels rolling with
//!   it): rolling resistance, aerodynamic drag, grade, brake.
//!
//! The contacts:
//! - **clutch** (engine ↔ gearbox input): locked, ω_e = Φ(ω_w), or slipping with the
//!   torque ±T_clutch·clutch. The gearbox multiplies torque by its ratio G = ω_e/ω_w
//!   (i_m i_0). It loses 1 − η of the power in the direction it flows (η forward, 1/η on
//!   the overrun), so it never creates energy.
//! - **tyre** (driven wheels ↔ road): gripping (rolling without slip) while the force stays
//!   within the adhesion limit φ·N, else spinning (or skidding). Spinning, μ(s) = φ − (φ −
//!   φ_s)|s| falls linearly from φ at incipient slip to φ_s at full spin, with slip s = (r
//!   ω_w − v)/max(r ω_w, v). A rigid tyre below the limit and a straight falling branch
//!   above it are the model's own simplification (the crate docs compare it with a measured
//!   curve). N is the driven axle's load with Wong's load transfer of the forces at the
//!   ground: N = ψ m g cosθ ∓ (h/L)(F − F_g), − front drive, + rear drive, F_g the rolling
//!   resistance and brake. With F = φ N it is Wong's maximum tractive effort φ m g (ψ + f
//!   h/L) / (1 + φ h/L) on a level road.
//! - **ground** (body ↔ road, forward motion only): moving, with the rolling resistance
//!   f(v) m g cosθ and the brake force. Or stopped, holding the body while the forward push
//!   stays within f_0 m g cosθ + brake force. A backward push is held too: the model does
//!   not drive or roll backwards.
//!
//! A locked contact carries the force the rigid cluster needs. It lets go when that force
//! exceeds the capacity by more than 1e-9 of it, so rounding cannot make it chatter. A
//! slipping contact locks when its slip speed crosses zero and the locked force would be
//! within the capacity; otherwise it slips on the other way. Static and kinetic capacities
//! are equal at the transition (clutch: the same torque; tyre: μ(0) = φ), so the force is
//! continuous and nothing chatters. Every such change, a CVT ratio reaching its limit and
//! every shift-law trigger is located in time by root finding on the RK4 solution. So no
//! result depends on the communication step.
//!
//! Within a mode the equations are smooth. RK4 integrates them in steps of at most `h_max`.
//! It integrates the energy accounts with them (engine work, clutch, gearbox, tyre and road
//! losses, climbing), so the energy balance can be checked to rounding.
//!
//! The inputs are held constant over a call to [`Vehicle::advance`] (the master's
//! zero-order hold). The engine speed is a state: it does not depend on the torque
//! input at the same instant, so an Engine driven by it forms no algebraic loop.

mod forces;
mod gearbox;
mod modes;

pub use forces::V_ROLL;
pub use gearbox::ShiftLaw;

use gearbox::Ratio;

use fmu_export::G0;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// rpm → rad/s.
pub const RPM: f64 = PI / 30.0;

// Read from the variable table, where the crate declares them.
pub use crate::{Inputs, Params};

/// What the gearbox has engaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Drive {
    Neutral,
    /// Step gear 1 … 5.
    Gear(u8),
    Cvt,
}

/// Which branch of the CVT's ratio law holds: at a ratio limit, or holding the engine
/// at its target. A mode like a contact's, switched by located events, so that the
/// equations stay smooth within a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CvtRange {
    /// At i_cvt_max: the engine is below its target.
    AtMax,
    Holding,
    /// At i_cvt_min: the engine is above its target.
    AtMin,
}

/// A friction contact's mode. For the ground "slipping" is "moving".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Contact {
    Locked,
    /// `forward`: the outer body (engine, wheel, body) runs faster than the inner one.
    Slipping {
        forward: bool,
    },
}

impl Contact {
    fn sign(self) -> f64 {
        match self {
            Contact::Slipping { forward: false } => -1.0,
            _ => 1.0,
        }
    }
}

/// A gear change in progress: no torque passes the gearbox until `remaining` is over.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shift {
    pub to: Drive,
    pub remaining: f64,
}

/// The integrated quantities.
pub type Y = [f64; 10];

/// Indices into [`Y`].
pub mod y {
    pub const S: usize = 0;
    pub const V: usize = 1;
    pub const OMEGA_W: usize = 2;
    pub const OMEGA_E: usize = 3;
    /// Work of the engine torque ∫ T_e ω_e dt.
    pub const W_ENGINE: usize = 4;
    /// Energy dissipated by clutch slip.
    pub const W_CLUTCH: usize = 5;
    /// Gearbox losses (1 − η).
    pub const W_GEAR: usize = 6;
    /// Tyre slip losses.
    pub const W_TYRE: usize = 7;
    /// Rolling resistance, brake and aerodynamic drag.
    pub const W_ROAD: usize = 8;
    /// Work against gravity m g sinθ s.
    pub const W_GRADE: usize = 9;
}

/// Everything that evolves: the kit keeps, saves and restores it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub y: Y,
    pub drive: Drive,
    /// The CVT's branch (meaningful in [`Drive::Cvt`]).
    pub cvt: CvtRange,
    pub shift: Option<Shift>,
    pub clutch: Contact,
    pub tyre: Contact,
    pub ground: Contact,
    /// What the outputs report, computed at the end of the last step with that
    /// step's inputs (so that no output depends directly on an input): acceleration,
    /// traction force, clutch torque, gearbox ratio i_m, rotating-mass coefficient.
    pub a: f64,
    pub traction: f64,
    pub clutch_torque: f64,
    pub gear_ratio: f64,
    pub delta: f64,
}

impl State {
    pub fn v(&self) -> f64 {
        self.y[y::V]
    }
    pub fn omega_e(&self) -> f64 {
        self.y[y::OMEGA_E]
    }
    pub fn omega_w(&self) -> f64 {
        self.y[y::OMEGA_W]
    }
    pub fn gear_engaged(&self) -> i32 {
        match self.drive {
            Drive::Neutral => 0,
            Drive::Gear(k) => k as i32,
            Drive::Cvt => 1,
        }
    }
}

/// The vehicle: parameters and the constants derived from them (immutable).
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    p: Params,
    /// Present gears: i_1 … i_n.
    n_gears: usize,
    /// m g cosθ and m g sinθ.
    normal: f64,
    climb: f64,
    /// Body mass with the non-driven wheels' rotation.
    m_body: f64,
    /// Inertia of the driven wheels.
    j_driven: f64,
    /// The driven axle's static load ψ m g cosθ and the load transfer κ = ±h_cg / L
    /// (+ front drive: traction unloads the driven axle).
    n0: f64,
    kappa: f64,
    /// Products and quotients of parameters the force balance takes at every
    /// evaluation, formed once in the order it would form them: 1 / η, ½ ρ C_d A and
    /// r_d².
    inv_eta: f64,
    drag_k: f64,
    r_d2: f64,
    /// f_v = 0 and f_0 >= +0: the rolling resistance's speed term is ±0 at every
    /// finite speed and f = f_0 exactly, without the division on the balance's chain.
    constant_rolling: bool,
}

impl Vehicle {
    /// Checks what the table's ranges cannot and derives the constants.
    pub fn new(p: Params) -> Result<Vehicle, String> {
        let n_gears = p.gears.iter().take_while(|&&i| i > 0.0).count();
        if let Some(k) = (n_gears..5).find(|&k| p.gears[k] != 0.0) {
            return Err(format!(
                "i_{} = {} but i_{} = 0: the gears must be i_1 ... i_n without gaps (0 = absent)",
                k + 1,
                p.gears[k],
                n_gears + 1
            ));
        }
        if n_gears == 0 && !p.shift_law.is_cvt() {
            return Err(format!(
                "i_1 = 0: shift_law = {} needs a step gearbox (at least i_1 > 0)",
                p.shift_law as i32
            ));
        }
        for k in 1..n_gears {
            if p.gears[k] >= p.gears[k - 1] {
                return Err(format!(
                    "i_{} = {} must be below i_{} = {}: the gears go from the lowest ratio up",
                    k + 1,
                    p.gears[k],
                    k,
                    p.gears[k - 1]
                ));
            }
        }
        if p.shift_law == ShiftLaw::Maker {
            for k in 0..n_gears.saturating_sub(1) {
                let name = |k: usize| format!("v_{}{}", k + 1, k + 2);
                if p.v_shift[k] <= 0.0 {
                    return Err(format!(
                        "{} = {} m/s: shift_law = 1 needs a positive shift speed for every gear change",
                        name(k),
                        p.v_shift[k]
                    ));
                }
                if k > 0 && p.v_shift[k] <= p.v_shift[k - 1] {
                    return Err(format!(
                        "{} = {} m/s must be above {} = {} m/s",
                        name(k),
                        p.v_shift[k],
                        name(k - 1),
                        p.v_shift[k - 1]
                    ));
                }
            }
        }
        if p.i_cvt_min >= p.i_cvt_max {
            return Err(format!(
                "the CVT range is empty: i_cvt_min = {} must be below i_cvt_max = {}",
                p.i_cvt_min, p.i_cvt_max
            ));
        }
        if p.n_e0 > p.n_e_max {
            return Err(format!(
                "n_e0 = {} rpm is above n_e_max = {} rpm: no engine starts faster than it may run",
                p.n_e0, p.n_e_max
            ));
        }
        if p.phi_s > p.phi {
            return Err(format!(
                "phi_s = {} must not exceed phi = {}: sliding adhesion is at most the peak",
                p.phi_s, p.phi
            ));
        }
        let kappa = if p.front_drive { 1.0 } else { -1.0 } * p.h_cg / p.wheelbase;
        if p.phi * kappa.abs() >= 1.0 {
            return Err(format!(
                "phi * h_cg / wheelbase = {} * {} / {} must be below 1: the driven axle would lift",
                p.phi, p.h_cg, p.wheelbase
            ));
        }
        let theta = p.grade.atan();
        let normal = p.m * G0 * theta.cos();
        Ok(Vehicle {
            n_gears,
            normal,
            climb: p.m * G0 * theta.sin(),
            m_body: p.m + 2.0 * p.j_w / (p.r_d * p.r_d),
            j_driven: 2.0 * p.j_w,
            n0: p.axle_load * normal,
            kappa,
            inv_eta: 1.0 / p.eta,
            drag_k: 0.5 * p.rho * p.c_d * p.area,
            r_d2: p.r_d * p.r_d,
            constant_rolling: p.f_v == 0.0 && p.f_0.is_sign_positive(),
            p,
        })
    }

    /// The rotating-mass coefficient of the locked driveline in the engaged ratio
    /// (forward power flow): δ = 1 + (4 J_w + η J_e (i_m i_0)²) / (m r_d²).
    pub fn delta(&self, st: &State, u: &Inputs) -> f64 {
        self.delta_in(st, self.ratio(st, u, st.omega_w()))
    }

    /// [`Self::delta`] with the gearbox kinematics at the state given.
    fn delta_in(&self, st: &State, ratio: Option<Ratio>) -> f64 {
        let p = &self.p;
        let engine = match ratio {
            Some(r) if st.clutch == Contact::Locked => p.eta * p.j_e * r.g * r.k,
            _ => 0.0,
        };
        1.0 + (4.0 * p.j_w + engine) / (p.m * p.r_d * p.r_d)
    }

    /// The gearbox ratio i_m of the engaged gear or CVT (0 when nothing is engaged).
    pub fn gear_ratio(&self, st: &State, u: &Inputs) -> f64 {
        self.gear_ratio_in(self.ratio(st, u, st.omega_w()))
    }

    fn gear_ratio_in(&self, ratio: Option<Ratio>) -> f64 {
        ratio.map_or(0.0, |r| r.g / self.p.i_0)
    }

    /// The tyre slip (r ω_w − v) / max(r ω_w, v): 0 while the tyre grips.
    pub fn wheel_slip(&self, st: &State) -> f64 {
        match st.tyre {
            Contact::Locked => 0.0,
            Contact::Slipping { .. } => self.slip(&st.y),
        }
    }

    /// Kinetic energy of body, wheels and engine.
    pub fn kinetic_energy(&self, st: &State) -> f64 {
        0.5 * (self.m_body * st.v().powi(2)
            + self.j_driven * st.omega_w().powi(2)
            + self.p.j_e * st.omega_e().powi(2))
    }
}
