//! The force balance in one mode: resistances, the tyre with its load transfer, the
//! reduction of the locked cluster, and the rates the integrator advances.

use super::gearbox::Ratio;
use super::{y, Contact, Inputs, State, Vehicle, Y};
use fmu_export::integrate::OdeState;

/// The reference speed of the rolling resistance's speed term: 160 km/h, as in Wong's
/// f_r = 0.01 (1 + V / 160 km/h).
pub const V_ROLL: f64 = 160.0 / 3.6;

/// The solution of the force balance in one mode.
#[derive(Debug, Clone, Copy, PartialEq)]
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

    /// Rolling resistance and brake while moving.
    fn moving_resistance(&self, u: &Inputs, v: f64) -> f64 {
        let f = self.p.f_0 + self.p.f_v * v / V_ROLL;
        f * self.normal + self.brake_force(u)
    }

    fn drag(&self, v: f64) -> f64 {
        self.drag_k * v * v
    }

    /// The driven axle's load as N = base − transfer · F, F the tyre force on the body.
    /// Wong's normal load: the forces at the ground (the tyre's F and the ground's F_g,
    /// rolling resistance and brake while moving) balance the inertia, the drag and the
    /// grade at the centre of gravity (drag at h_a = h_cg, as in Wong's maximum
    /// tractive effort), so N = ψ m g cosθ − κ (F − F_g). Stopped, the body is held and
    /// F − F_g = drag + climb, whatever F is.
    fn axle_load(&self, st: &State, u: &Inputs, v: f64) -> (f64, f64) {
        if st.ground == Contact::Locked {
            (self.n0 - self.kappa * (self.drag(v) + self.climb), 0.0)
        } else {
            (
                self.n0 + self.kappa * self.moving_resistance(u, v),
                self.kappa,
            )
        }
    }

    /// The tyre force μ N in the direction `s` (±1) with N's dependence on it solved
    /// for. φ |κ| < 1 keeps the denominator positive; a lifted axle carries nothing.
    fn tyre_force(&self, st: &State, u: &Inputs, v: f64, mu: f64, s: f64) -> f64 {
        let (base, transfer) = self.axle_load(st, u, v);
        s * mu * base.max(0.0) / (1.0 + s * mu * transfer)
    }

    /// The largest tyre force in the direction of `f` before the tyre slips.
    pub(super) fn grip_limit(&self, st: &State, u: &Inputs, v: f64, f: f64) -> f64 {
        let s = if f >= 0.0 { 1.0 } else { -1.0 };
        self.tyre_force(st, u, v, self.p.phi, s).abs()
    }

    /// The force balance in a mode: accelerations and contact forces.
    pub(super) fn solve(&self, st: &State, u: &Inputs, y: &Y) -> Forces {
        let p = &self.p;
        let (v, omega_w) = (y[y::V], y[y::OMEGA_W]);
        let ratio = self.ratio(st, u, omega_w);
        let clutch_locked = ratio.is_some() && st.clutch == Contact::Locked;
        let tyre_locked = st.tyre == Contact::Locked;
        let ground_locked = st.ground == Contact::Locked;
        let g = ratio.map_or(0.0, |r| r.g);
        let k = ratio.map_or(0.0, |r| r.k);
        let to_wheel = |t: f64| g * t * if t >= 0.0 { p.eta } else { self.inv_eta };

        let t_slip = match (ratio, st.clutch) {
            (Some(_), c @ Contact::Slipping { .. }) => c.sign() * self.capacity(u),
            _ => 0.0,
        };
        let f_slip = match st.tyre {
            Contact::Slipping { .. } => {
                let s = st.tyre.sign();
                let mu = p.phi - (p.phi - p.phi_s) * self.slip(y).abs();
                self.tyre_force(st, u, v, mu, s)
            }
            Contact::Locked => 0.0,
        };
        let f_move = if ground_locked {
            0.0
        } else {
            self.moving_resistance(u, v)
        };
        // External generalised forces on engine, wheels and body, with the forces of
        // the slipping contacts.
        let q_e = u.torque - t_slip;
        let q_w = to_wheel(t_slip) - p.r_d * f_slip;
        let q_v = f_slip - self.drag(v) - self.climb - f_move;

        // Reduce the locked cluster from the engine inwards; `eff` is the gearbox's
        // efficiency in the direction the locked clutch's torque turns out to have.
        let attempt = |eff: f64| {
            let (i_w, q_w) = if clutch_locked {
                (self.j_driven + g * eff * k * p.j_e, q_w + g * eff * q_e)
            } else {
                (self.j_driven, q_w)
            };
            let (i_v, q_v) = if tyre_locked {
                (self.m_body + i_w / self.r_d2, q_v + q_w / p.r_d)
            } else {
                (self.m_body, q_v)
            };
            let a = if ground_locked { 0.0 } else { q_v / i_v };
            let f_g = if ground_locked { q_v } else { f_move };
            let alpha_w = if tyre_locked { a / p.r_d } else { q_w / i_w };
            let f_t = if tyre_locked {
                (q_w - i_w * alpha_w) / p.r_d
            } else {
                f_slip
            };
            let alpha_e = if clutch_locked {
                k * alpha_w
            } else {
                q_e / p.j_e
            };
            let t_c = if clutch_locked {
                q_e - p.j_e * alpha_e
            } else {
                t_slip
            };
            Forces {
                a,
                alpha_w,
                alpha_e,
                ratio,
                t_c,
                t_wheel: to_wheel(t_c),
                f_t,
                f_g,
            }
        };
        let forward = attempt(p.eta);
        // The sign of the locked clutch torque does not depend on the efficiency
        // assumed (its numerator is the same), so one retry settles it.
        if clutch_locked && forward.t_c < 0.0 {
            attempt(self.inv_eta)
        } else {
            forward
        }
    }

    /// The time derivatives of [`Y`].
    fn rates(&self, st: &State, u: &Inputs, y: &Y) -> Y {
        self.rates_of(st, u, y, &self.solve(st, u, y))
    }

    /// The time derivatives of [`Y`] from the force balance `f` already solved at `y`
    /// in the current mode.
    pub(super) fn rates_of(&self, st: &State, u: &Inputs, y: &Y, f: &Forces) -> Y {
        let (v, omega_w, omega_e) = (y[y::V], y[y::OMEGA_W], y[y::OMEGA_E]);
        let phi = f.ratio.map_or(0.0, |r| r.phi);
        let mut d: Y = [0.0; 10];
        d[y::S] = v;
        d[y::V] = f.a;
        d[y::OMEGA_W] = f.alpha_w;
        d[y::OMEGA_E] = f.alpha_e;
        d[y::W_ENGINE] = u.torque * omega_e;
        if f.ratio.is_some() {
            d[y::W_CLUTCH] = f.t_c * (omega_e - phi);
            d[y::W_GEAR] = f.t_c * phi - f.t_wheel * omega_w;
        }
        d[y::W_TYRE] = f.f_t * (self.p.r_d * omega_w - v);
        let rolling = if st.ground == Contact::Locked {
            0.0
        } else {
            f.f_g
        };
        d[y::W_ROAD] = (rolling + self.drag(v)) * v;
        d[y::W_GRADE] = self.climb * v;
        d
    }

    /// One RK4 step of the mode's equations (the inputs are held, so time does not
    /// appear): the reference [`Self::rk4_from`] must equal.
    #[cfg(test)]
    pub(super) fn rk4(&self, st: &State, u: &Inputs, y0: &Y, h: f64) -> Y {
        fmu_export::integrate::rk4_step(|_, y: Y| self.rates(st, u, &y), 0.0, *y0, h)
    }

    /// [`Self::rk4`] with its first stage, the rates at `y0`, given: a substep starts
    /// where the force balance was just solved, so it need not be solved again. The
    /// same operations in the same order as `rk4_step`, so the result is the same.
    pub(super) fn rk4_from(&self, st: &State, u: &Inputs, y0: &Y, k1: &Y, h: f64) -> Y {
        let (x, k1) = (*y0, *k1);
        let k2 = self.rates(st, u, &x.axpy(h / 2.0, k1));
        let k3 = self.rates(st, u, &x.axpy(h / 2.0, k2));
        let k4 = self.rates(st, u, &x.axpy(h, k3));
        x.axpy(h / 6.0, k1)
            .axpy(h / 3.0, k2)
            .axpy(h / 3.0, k3)
            .axpy(h / 6.0, k4)
    }
}

#[cfg(test)]
mod tests {
    use super::super::Inputs;
    use fmu_export::Values;

    #[test]
    fn rk4_from_the_solved_balance_is_the_kit_rk4_to_the_bit() {
        // The Florida from standstill, shift law (a).
        let mut v = Values::start(crate::VARIABLES);
        v[crate::V_0] = 0.0;
        v[crate::SHIFT_LAW] = 1.0;
        let vehicle = super::Vehicle::new(crate::Params::read(&v).unwrap()).unwrap();
        let u = Inputs {
            torque: 95.0,
            clutch: 0.7,
            gear: 2,
            brake: 0.0,
            n_t: 3000.0,
            n_p: 6000.0,
        };
        let mut st = vehicle.initial(&u).unwrap();
        // Gripping and slipping modes alike: a launch that spins the wheels.
        for _ in 0..400 {
            let y0 = st.y;
            let f0 = vehicle.solve(&st, &u, &y0);
            let k1 = vehicle.rates_of(&st, &u, &y0, &f0);
            for h in [1e-3, 3.7e-4] {
                let a = vehicle.rk4(&st, &u, &y0, h);
                let b = vehicle.rk4_from(&st, &u, &y0, &k1, h);
                assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
            }
            vehicle.advance(&mut st, &u, 1e-2).unwrap();
        }
    }
}
