//! The force balance in one mode: resistances, the tyre with its load transfer, the
//! reduction of the locked cluster, and the rates the integrator advances.

use super::gearbox::{Gearing, Ratio};
use super::{y, Contact, Inputs, State, Vehicle, Y};
use fmu_export::integrate::OdeState;

/// The reference speed of the rolling resistance's speed term: 160 km/h, as in Wong's
/// f_r = 0.01 (1 + V / 160 km/h).
pub const V_ROLL: f64 = 160.0 / 3.6;

/// The solution of the force balance in one mode.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Forces {
    pub(super) a: f64,
    pub(super) alpha_w: f64,
    pub(super) alpha_e: f64,
    pub(super) ratio: Option<Ratio>,
    /// Clutch torque on the engine (positive: the engine drives).
    pub(super) t_c: f64,
    /// Torque the gearbox delivers to the wheels.
    pub(super) t_wheel: f64,
    /// Tyre force on the body (positive forward).
    pub(super) f_t: f64,
    /// Ground force on the body, positive backward: the rolling resistance and brake
    /// while moving, the holding force while stopped.
    pub(super) f_g: f64,
}

/// The force balance of one mode with the inputs held, made by [`Vehicle::balance`]. What
/// does not depend on the integrated quantities is formed once, by the operations
/// [`Vehicle::forces`] would repeat at every evaluation and in their order. So every
/// evaluation gives the bits of a balance solved from scratch. RK4's stages, the event
/// watch and the root finding evaluate one mode many times. (The default, nothing engaged
/// and no inputs, is a placeholder for one made for a state.)
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Balance {
    /// What is engaged.
    pub(super) gearing: Gearing,
    clutch_locked: bool,
    /// The slipping tyre's direction (±1); None while it grips.
    tyre_slip: Option<f64>,
    ground_locked: bool,
    torque: f64,
    /// The slipping clutch's torque (0 when locked or open) and the engine's net torque.
    t_slip: f64,
    q_e: f64,
    brake: f64,
    /// The locked cluster reduced with η and with 1/η, where it does not depend on the
    /// state: with a fixed ratio (or none) and the tyre gripping, the usual driving.
    cluster: Option<[Cluster; 2]>,
}

/// What [`Vehicle::forces`] solves for at one state before it reduces the cluster.
struct At {
    ratio: Option<Ratio>,
    g: f64,
    k: f64,
    /// The slipping tyre's force, the moving ground's, and the external force on the
    /// body.
    f_slip: f64,
    f_move: f64,
    q_v: f64,
}

impl Balance {
    /// Whether what the outputs report of the forces depends on the wheel speed and not
    /// only on the body's. That report is the accelerations, the tyre force, the clutch
    /// torque, and G and K of the ratio. It does with a slipping tyre, and with the CVT
    /// holding its target. No force depends on the engine speed.
    pub(super) fn reports_wheel_speed(&self) -> bool {
        self.tyre_slip.is_some() || matches!(self.gearing, Gearing::Holding(_))
    }
}

/// The locked cluster reduced from the engine inwards for one gearbox efficiency.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cluster {
    /// Inertia and generalised force at the wheels (with the engine, clutch locked).
    i_w: f64,
    q_w: f64,
    /// Inertia of the body (with the wheels, tyre gripping) and the wheels' share of
    /// its force (0 and unused while the tyre slips).
    i_v: f64,
    q_v_wheels: f64,
}

impl Vehicle {
    pub(super) fn slip(&self, y: &Y) -> f64 {
        let (rw, v) = (self.p.r_d * y[y::OMEGA_W], y[y::V]);
        let top = rw.max(v);
        if top > 0.0 {
            (rw - v) / top
        } else {
            0.0
        }
    }

    pub(super) fn capacity(&self, u: &Inputs) -> f64 {
        u.clutch * self.p.t_clutch
    }

    fn brake_force(&self, u: &Inputs) -> f64 {
        u.brake * self.p.phi * self.normal
    }

    /// The largest forward push the stopped ground holds: rolling resistance at rest
    /// and the brake.
    pub(super) fn hold_capacity(&self, u: &Inputs) -> f64 {
        self.p.f_0 * self.normal + self.brake_force(u)
    }

    /// Rolling resistance and the brake force `brake` while moving.
    fn moving_resistance(&self, brake: f64, v: f64) -> f64 {
        let f = if self.constant_rolling && v.is_finite() {
            self.p.f_0
        } else {
            self.p.f_0 + self.p.f_v * v / V_ROLL
        };
        f * self.normal + brake
    }

    fn drag(&self, v: f64) -> f64 {
        self.drag_k * v * v
    }

    /// The driven axle's load as N = base − transfer · F, F the tyre force on the body.
    /// This is Wong's normal load. The forces at the ground are the tyre's F and the
    /// ground's F_g (rolling resistance and brake while moving). They balance the inertia,
    /// the drag and the grade at the centre of gravity (drag at h_a = h_cg, as in Wong's
    /// maximum tractive effort). So N = ψ m g cosθ − κ (F − F_g). Stopped, the body is held
    /// and F − F_g = drag + climb, whatever F is. `f_move`: the moving ground's resistance
    /// at `v` (unused when it is locked).
    fn axle_load(&self, ground_locked: bool, f_move: f64, v: f64) -> (f64, f64) {
        if ground_locked {
            (self.n0 - self.kappa * (self.drag(v) + self.climb), 0.0)
        } else {
            (self.n0 + self.kappa * f_move, self.kappa)
        }
    }

    /// The tyre force μ N in the direction `s` (±1) with N's dependence on it solved
    /// for. φ |κ| < 1 keeps the denominator positive; a lifted axle carries nothing.
    fn tyre_force(&self, ground_locked: bool, f_move: f64, v: f64, mu: f64, s: f64) -> f64 {
        let (base, transfer) = self.axle_load(ground_locked, f_move, v);
        s * mu * base.max(0.0) / (1.0 + s * mu * transfer)
    }

    /// The largest tyre force in the direction of the tyre's force before it slips.
    /// It comes from the forces `f` solved at the state's speed `v` in its mode, whose
    /// ground force is the moving resistance while the body moves.
    pub(super) fn grip_limit(&self, st: &State, f: &Forces, v: f64) -> f64 {
        let s = if f.f_t >= 0.0 { 1.0 } else { -1.0 };
        let ground_locked = st.ground == Contact::Locked;
        self.tyre_force(ground_locked, f.f_g, v, self.p.phi, s)
            .abs()
    }

    /// A torque `t` on the gearbox input as the wheels get it through the ratio G =
    /// `g`, with the efficiency in the direction it flows.
    fn to_wheel(&self, g: f64, t: f64) -> f64 {
        g * t * if t >= 0.0 { self.p.eta } else { self.inv_eta }
    }

    /// The generalised force on the wheels from the slipping contacts: the clutch's
    /// torque through the gearbox and the tyre's force.
    fn wheel_force(&self, g: f64, t_slip: f64, f_slip: f64) -> f64 {
        self.to_wheel(g, t_slip) - self.p.r_d * f_slip
    }

    /// The locked cluster reduced from the engine inwards, with the efficiency `eff`
    /// assumed for the locked clutch's torque and the wheel force `q_w`.
    fn reduce(&self, b: &Balance, g: f64, k: f64, eff: f64, q_w: f64) -> Cluster {
        let p = &self.p;
        let (i_w, q_w) = if b.clutch_locked {
            (self.j_driven + g * eff * k * p.j_e, q_w + g * eff * b.q_e)
        } else {
            (self.j_driven, q_w)
        };
        let (i_v, q_v_wheels) = if b.tyre_slip.is_none() {
            (self.m_body + i_w / self.r_d2, q_w / p.r_d)
        } else {
            (self.m_body, 0.0)
        };
        Cluster {
            i_w,
            q_w,
            i_v,
            q_v_wheels,
        }
    }

    /// The force balance of the state's mode with the inputs `u`. Inlined: settle
    /// keeps it in place, where a call's result was copied.
    #[inline(always)]
    pub(super) fn balance(&self, st: &State, u: &Inputs) -> Balance {
        let gearing = self.gearing(st, u);
        let engaged = gearing != Gearing::Open;
        let t_slip = match (engaged, st.clutch) {
            (true, c @ Contact::Slipping { .. }) => c.sign() * self.capacity(u),
            _ => 0.0,
        };
        let tyre_slip = match st.tyre {
            Contact::Slipping { .. } => Some(st.tyre.sign()),
            Contact::Locked => None,
        };
        let mut b = Balance {
            gearing,
            clutch_locked: engaged && st.clutch == Contact::Locked,
            tyre_slip,
            ground_locked: st.ground == Contact::Locked,
            torque: u.torque,
            t_slip,
            q_e: u.torque - t_slip,
            brake: self.brake_force(u),
            cluster: None,
        };
        // G and K as `forces` takes them from the ratio; a gripping tyre exerts no
        // slip force.
        let fixed = match gearing {
            Gearing::Open => Some(0.0),
            Gearing::Fixed(g) => Some(g),
            Gearing::Holding(_) => None,
        };
        if let (Some(g), None) = (fixed, tyre_slip) {
            let q_w = self.wheel_force(g, t_slip, 0.0);
            b.cluster = Some([
                self.reduce(&b, g, g, self.p.eta, q_w),
                self.reduce(&b, g, g, self.inv_eta, q_w),
            ]);
        }
        b
    }

    /// The force balance in a mode: accelerations and contact forces.
    pub(super) fn solve(&self, st: &State, u: &Inputs, y: &Y) -> Forces {
        self.forces(&self.balance(st, u), y)
    }

    /// The balance `b` solved at `y`: accelerations and contact forces.
    pub(super) fn forces(&self, b: &Balance, y: &Y) -> Forces {
        let p = &self.p;
        let v = y[y::V];
        let ratio = b.gearing.at(y[y::OMEGA_W]);
        let f_move = if b.ground_locked {
            0.0
        } else {
            self.moving_resistance(b.brake, v)
        };
        let f_slip = match b.tyre_slip {
            Some(s) => {
                let mu = p.phi - (p.phi - p.phi_s) * self.slip(y).abs();
                self.tyre_force(b.ground_locked, f_move, v, mu, s)
            }
            None => 0.0,
        };
        // External generalised forces on the body, with the forces of the slipping
        // contacts (those on the engine and the wheels are the cluster's).
        let at = At {
            ratio,
            g: ratio.map_or(0.0, |r| r.g),
            k: ratio.map_or(0.0, |r| r.k),
            f_slip,
            f_move,
            q_v: f_slip - self.drag(v) - self.climb - f_move,
        };
        let forward = self.attempt(b, &at, 0, p.eta);
        // The sign of the locked clutch torque does not depend on the efficiency
        // assumed (its numerator is the same), so one retry settles it.
        if b.clutch_locked && forward.t_c < 0.0 {
            self.attempt(b, &at, 1, self.inv_eta)
        } else {
            forward
        }
    }

    /// The locked cluster reduced from the engine inwards and solved, with the
    /// efficiency `eff` (`which`: η 0, 1/η 1) assumed for the locked clutch's torque.
    #[inline(always)]
    fn attempt(&self, b: &Balance, at: &At, which: usize, eff: f64) -> Forces {
        let p = &self.p;
        let (g, k) = (at.g, at.k);
        let tyre_locked = b.tyre_slip.is_none();
        let c = match &b.cluster {
            Some(c) => c[which],
            None => self.reduce(b, g, k, eff, self.wheel_force(g, b.t_slip, at.f_slip)),
        };
        let (i_w, q_w, i_v) = (c.i_w, c.q_w, c.i_v);
        let q_v = if tyre_locked {
            at.q_v + c.q_v_wheels
        } else {
            at.q_v
        };
        let a = if b.ground_locked { 0.0 } else { q_v / i_v };
        let f_g = if b.ground_locked { q_v } else { at.f_move };
        let alpha_w = if tyre_locked { a / p.r_d } else { q_w / i_w };
        let f_t = if tyre_locked {
            (q_w - i_w * alpha_w) / p.r_d
        } else {
            at.f_slip
        };
        let alpha_e = if b.clutch_locked {
            k * alpha_w
        } else {
            b.q_e / p.j_e
        };
        let t_c = if b.clutch_locked {
            b.q_e - p.j_e * alpha_e
        } else {
            b.t_slip
        };
        Forces {
            a,
            alpha_w,
            alpha_e,
            ratio: at.ratio,
            t_c,
            t_wheel: self.to_wheel(g, t_c),
            f_t,
            f_g,
        }
    }

    /// The time derivatives of [`Y`] in the balance `b`.
    fn rates(&self, b: &Balance, y: &Y) -> Y {
        self.rates_of(b, y, &self.forces(b, y))
    }

    /// The time derivatives of [`Y`] from the force balance `f` already solved at `y`
    /// in the balance `b`.
    pub(super) fn rates_of(&self, b: &Balance, y: &Y, f: &Forces) -> Y {
        let (v, omega_w, omega_e) = (y[y::V], y[y::OMEGA_W], y[y::OMEGA_E]);
        let phi = f.ratio.map_or(0.0, |r| r.phi);
        let mut d: Y = [0.0; 10];
        d[y::S] = v;
        d[y::V] = f.a;
        d[y::OMEGA_W] = f.alpha_w;
        d[y::OMEGA_E] = f.alpha_e;
        d[y::W_ENGINE] = b.torque * omega_e;
        if f.ratio.is_some() {
            d[y::W_CLUTCH] = f.t_c * (omega_e - phi);
            d[y::W_GEAR] = f.t_c * phi - f.t_wheel * omega_w;
        }
        d[y::W_TYRE] = f.f_t * (self.p.r_d * omega_w - v);
        let rolling = if b.ground_locked { 0.0 } else { f.f_g };
        d[y::W_ROAD] = (rolling + self.drag(v)) * v;
        d[y::W_GRADE] = self.climb * v;
        d
    }

    /// One RK4 step of the mode's equations (the inputs are held, so time does not
    /// appear): the reference [`Self::rk4_from`] must equal.
    #[cfg(test)]
    pub(super) fn rk4(&self, b: &Balance, y0: &Y, h: f64) -> Y {
        fmu_export::integrate::rk4_step(|_, y: Y| self.rates(b, &y), 0.0, *y0, h)
    }

    /// [`Self::rk4`] with its first stage, the rates at `y0`, given: a substep starts
    /// where the force balance was just solved, so it need not be solved again. The
    /// same operations in the same order as `rk4_step`, so the result is the same.
    pub(super) fn rk4_from(&self, b: &Balance, y0: &Y, k1: &Y, h: f64) -> Y {
        let (x, k1) = (*y0, *k1);
        let k2 = self.rates(b, &x.axpy(h / 2.0, k1));
        let k3 = self.rates(b, &x.axpy(h / 2.0, k2));
        let k4 = self.rates(b, &x.axpy(h, k3));
        x.axpy(h / 6.0, k1)
            .axpy(h / 3.0, k2)
            .axpy(h / 3.0, k3)
            .axpy(h / 6.0, k4)
    }
}

#[cfg(test)]
mod tests {
    use super::super::Inputs;
    use super::Forces;
    use fmu_export::Values;

    fn bits(f: &Forces) -> Vec<u64> {
        let r = f.ratio.map_or([0.0; 3], |r| [r.phi, r.k, r.g]);
        [f.a, f.alpha_w, f.alpha_e, f.t_c, f.t_wheel, f.f_t, f.f_g]
            .iter()
            .chain(&r)
            .map(|x| x.to_bits())
            .chain([u64::from(f.ratio.is_some())])
            .collect()
    }

    #[test]
    fn rk4_from_the_balance_formed_once_is_the_kit_rk4_to_the_bit() {
        // The Florida from standstill with shift law (a), and on the CVT holding n_P
        // until it brakes to a stop: gripping and slipping tyre and clutch, neutral,
        // fixed and holding ratios, moving and stopped.
        for (law, brake) in [(1.0, 0.0), (4.0, 0.8)] {
            let mut v = Values::start(crate::VARIABLES);
            v[crate::V_0] = 0.0;
            v[crate::SHIFT_LAW] = law;
            let vehicle = super::Vehicle::new(crate::Params::read(&v).unwrap()).unwrap();
            let mut u = Inputs {
                torque: 95.0,
                clutch: 0.7,
                gear: 2,
                brake: 0.0,
                n_t: 3000.0,
                n_p: 6000.0,
            };
            let mut st = vehicle.initial(&u).unwrap();
            for i in 0..800 {
                if i == 400 {
                    (u.torque, u.brake) = (0.0, brake);
                }
                let b = vehicle.balance(&st, &u);
                let y0 = st.y;
                let f0 = vehicle.forces(&b, &y0);
                // The cluster formed once is the one reduced at each evaluation.
                let each = super::Balance { cluster: None, ..b };
                assert_eq!(bits(&vehicle.forces(&each, &y0)), bits(&f0), "step {i}");
                let k1 = vehicle.rates_of(&b, &y0, &f0);
                for h in [1e-3, 3.7e-4] {
                    let a = vehicle.rk4(&b, &y0, h);
                    let b = vehicle.rk4_from(&b, &y0, &k1, h);
                    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
                }
                vehicle.advance(&mut st, &u, 1e-2).unwrap();
            }
        }
    }

    #[test]
    fn the_reported_forces_are_those_solved_at_the_end_of_the_step() {
        // advance() reports from the forces before the end state's speeds were
        // snapped when the snap moved nothing they depend on: what it reports must
        // be what a balance solved at the end state gives, in every mode. Launches
        // that spin the wheels (law a), the CVT holding n_P, locked driving with a
        // torque that changes at every step, and braking to a stop.
        // (shift law, v_0, the torque, clutch and brake at step i)
        type Inputs3 = fn(usize) -> (f64, f64, f64);
        let cases: [(f64, f64, Inputs3); 3] = [
            (1.0, 0.0, |i| {
                (110.0 + (i % 7) as f64, (i as f64 / 1500.0).min(1.0), 0.0)
            }),
            (4.0, 0.0, |i| (90.0, 1.0, if i > 6000 { 0.7 } else { 0.0 })),
            (0.0, 25.0, |i| {
                let t = i as f64 * 1e-3;
                (
                    60.0 + 20.0 * (3.0 * t).sin(),
                    1.0,
                    if t > 6.0 { 0.9 } else { 0.0 },
                )
            }),
        ];
        for (law, v_0, inputs) in cases {
            let mut v = Values::start(crate::VARIABLES);
            v[crate::V_0] = v_0;
            v[crate::SHIFT_LAW] = law;
            let vehicle = super::Vehicle::new(crate::Params::read(&v).unwrap()).unwrap();
            let mut u = Inputs {
                torque: 0.0,
                clutch: 0.0,
                gear: if law == 0.0 { 3 } else { 1 },
                brake: 0.0,
                n_t: 3000.0,
                n_p: 6000.0,
            };
            let mut st = vehicle.initial(&u).unwrap();
            for i in 0..9000 {
                (u.torque, u.clutch, u.brake) = inputs(i);
                vehicle.advance(&mut st, &u, 1e-3).unwrap();
                let f = vehicle.solve(&st, &u, &st.y);
                let torque = if f.ratio.is_some() { f.t_c } else { 0.0 };
                let fresh = [f.a, f.f_t, torque]
                    .map(f64::to_bits)
                    .into_iter()
                    .chain([vehicle.gear_ratio(&st, &u), vehicle.delta(&st, &u)].map(f64::to_bits));
                let reported = [st.a, st.traction, st.clutch_torque, st.gear_ratio, st.delta];
                assert!(
                    fresh.eq(reported.map(f64::to_bits)),
                    "law {law}, step {i}: reported {reported:?}, solved {f:?}"
                );
            }
        }
    }
}
