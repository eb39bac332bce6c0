//! The hybrid stepping: event functions, their location by root finding, the mode
//! transitions, and the settling of the contacts after every change.

use super::forces::{Balance, Forces};
use super::gearbox::Gearing;
use super::{y, Contact, CvtRange, Drive, Inputs, ShiftLaw, State, Vehicle, RPM, Y};
use fmu_export::integrate::substeps;

/// A locked contact lets go only when its force exceeds the capacity by this fraction:
/// rounding in the force balance can then never release and re-lock it at once.
pub(super) const STICTION: f64 = 1e-9;

/// Mode changes allowed in one call of [`Vehicle::advance`] before it is called a
/// failure (chattering would be a defect; a hang is worse).
pub(super) const MAX_EVENTS: usize = 10_000;

/// What can end a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Event {
    Clutch,
    Tyre,
    Ground,
    /// A CVT ratio reaching or leaving a limit (a kink in Φ).
    CvtLimit,
    Upshift,
    Downshift,
}

pub(super) const EVENTS: [Event; 6] = [
    Event::Clutch,
    Event::Tyre,
    Event::Ground,
    Event::CvtLimit,
    Event::Upshift,
    Event::Downshift,
];

/// One RK4 substep of `hs` in the balance `b`: from `y0` (forces `f0`, rates `k1`)
/// to `y1` (forces `f1`).
struct Substep<'a> {
    b: &'a Balance,
    y0: &'a Y,
    f0: &'a Forces,
    k1: &'a Y,
    hs: f64,
    y1: &'a Y,
    f1: &'a Forces,
}

/// Which speeds [`Vehicle::snap`] changed.
#[derive(Debug, Clone, Copy)]
struct Moved {
    v: bool,
    omega_w: bool,
    omega_e: bool,
}

impl Moved {
    fn any(self) -> bool {
        self.v || self.omega_w || self.omega_e
    }
}

/// The events of the three friction contacts.
const CONTACTS: [Event; 3] = [Event::Clutch, Event::Tyre, Event::Ground];

/// The mode of the friction contact that event `e` concerns (clutch, tyre or ground).
pub(super) fn contact_mut(st: &mut State, e: Event) -> &mut Contact {
    match e {
        Event::Clutch => &mut st.clutch,
        Event::Tyre => &mut st.tyre,
        _ => &mut st.ground,
    }
}

impl Vehicle {
    /// The value of an event function in the current mode, or None when the event
    /// cannot happen. Every event fires when its value goes from > 0 to <= 0.
    /// Inlined where the event is known, so that only its arm remains.
    #[inline(always)]
    fn watch(&self, st: &State, u: &Inputs, y: &Y, f: &Forces, e: Event) -> Option<f64> {
        let p = &self.p;
        let (v, omega_w, omega_e) = (y[y::V], y[y::OMEGA_W], y[y::OMEGA_E]);
        match e {
            Event::Clutch => {
                let r = f.ratio?;
                Some(match st.clutch {
                    Contact::Locked => self.capacity(u) * (1.0 + STICTION) - f.t_c.abs(),
                    c => c.sign() * (omega_e - r.phi),
                })
            }
            Event::Tyre => Some(match st.tyre {
                Contact::Locked => self.grip_limit(st, f, v) * (1.0 + STICTION) - f.f_t.abs(),
                c => c.sign() * (p.r_d * omega_w - v),
            }),
            Event::Ground => Some(match st.ground {
                Contact::Locked => self.hold_capacity(u) * (1.0 + STICTION) - f.f_g,
                Contact::Slipping { .. } => v,
            }),
            Event::CvtLimit => (st.drive == Drive::Cvt).then(|| self.cvt_margin(st, u, omega_w)),
            Event::Upshift => {
                let k = self.automatic_gear(st)?;
                (usize::from(k) < self.n_gears).then(|| self.upshift_speed(k, u) - v)
            }
            Event::Downshift => {
                let k = self.automatic_gear(st)?;
                (k > 1).then(|| v - self.downshift_speed(k, u))
            }
        }
    }

    fn check_inputs(&self, u: &Inputs) -> Result<(), String> {
        if u.gear < 0 {
            return Err(format!(
                "gear = {}: the lever is 0 (neutral) or a gear from 1 up; the model has no reverse",
                u.gear
            ));
        }
        if self.p.shift_law == ShiftLaw::Band && u.n_t >= u.n_p {
            return Err(format!(
                "n_T = {} rpm must be below n_P = {} rpm for shift_law = 2",
                u.n_t, u.n_p
            ));
        }
        Ok(())
    }

    /// The state at the start time.
    pub fn initial(&self, u: &Inputs) -> Result<State, String> {
        self.check_inputs(u)?;
        let p = &self.p;
        let omega_w = p.v_0 / p.r_d;
        let mut start: Y = [0.0; 10];
        start[y::V] = p.v_0;
        start[y::OMEGA_W] = omega_w;
        start[y::OMEGA_E] = p.n_e0 * RPM;
        let mut st = State {
            y: start,
            drive: Drive::Neutral,
            cvt: CvtRange::AtMax,
            shift: None,
            clutch: Contact::Slipping { forward: true },
            tyre: Contact::Locked,
            ground: if p.v_0 > 0.0 {
                Contact::Slipping { forward: true }
            } else {
                Contact::Locked
            },
            a: 0.0,
            traction: 0.0,
            clutch_torque: 0.0,
            gear_ratio: 0.0,
            delta: 1.0,
        };
        st.drive = self.requested(&st, u)?.unwrap_or(Drive::Neutral);
        st.cvt = self.cvt_range(u, omega_w);
        // A moving car in gear with the clutch engaged starts with it locked, if the
        // engine can turn that fast.
        if let Some(r) = self.ratio(&st, u, omega_w) {
            if p.v_0 > 0.0 && u.clutch > 0.0 {
                if r.phi > p.n_e_max * RPM {
                    return Err(format!(
                        "v_0 = {} m/s in gear {} turns the engine at {:.0} rpm, above n_e_max = {} rpm: \
                         start in a higher gear, slower, or with the clutch open",
                        p.v_0,
                        st.gear_engaged(),
                        r.phi / RPM,
                        p.n_e_max
                    ));
                }
                st.y[y::OMEGA_E] = r.phi;
            }
        }
        self.reconnect(&mut st, u);
        let (mut b, mut f) = (Balance::default(), Forces::default());
        self.settle(&mut st, u, &mut 0, &mut b, &mut f)?;
        self.report(&mut st, &f);
        Ok(st)
    }

    /// Advances the state from `time` over `h` with the inputs held.
    pub fn advance(&self, st: &mut State, u: &Inputs, h: f64) -> Result<(), String> {
        self.check_inputs(u)?;
        // The RK4 grid: equal substeps of at most h_max, as many as the kit allows in one
        // step. A step too long for h_max is refused before anything changes. The grid
        // splits further at every located event and at the end of a shift.
        let h_sub = h / substeps(h, self.p.h_max).map_err(|e| e.message().to_string())? as f64;
        let mut events = 0;
        if let Some(drive) = self.requested(st, u)? {
            if drive != self.destination(st) {
                self.start_shift(st, u, drive);
            }
        }
        // New inputs (clutch, torque, brake) may overload a locked contact. From here
        // on `b` is the balance of the current mode and `f0` its forces at st.y: each
        // is a pure function of the mode, the inputs and the state, so it is carried
        // rather than solved again.
        let (mut b, mut f0) = (Balance::default(), Forces::default());
        self.settle(st, u, &mut events, &mut b, &mut f0)?;
        let mut done = 0.0;
        loop {
            let remaining = h - done;
            // What the equal substeps leave at the end is rounding: take it now.
            let mut hs = if remaining - h_sub <= 1e-9 * h_sub {
                remaining
            } else {
                h_sub
            };
            if let Some(s) = st.shift {
                hs = hs.min(s.remaining);
            }
            let last = hs == remaining;
            let y0 = st.y;
            let k1 = self.rates_of(&b, &y0, &f0);
            let y1 = self.rk4_from(&b, &y0, &k1, hs);
            let f1 = self.forces(&b, &y1);
            let substep = Substep {
                b: &b,
                y0: &y0,
                f0: &f0,
                k1: &k1,
                hs,
                y1: &y1,
                f1: &f1,
            };
            let Some((tau, event)) = self.first_event(st, u, &substep) else {
                st.y = y1;
                let moved = self.snap(st, b.gearing);
                done += hs;
                // Unless a shift ended (and settled the new mode), the mode is the same.
                // Snapping moves speeds by rounding, so the forces there are solved again.
                // The exception is the step's end when they moved nothing the report reads;
                // then `f0` is that much of the forces.
                if !self.tick(st, u, hs, &mut events, &mut b, &mut f0)? {
                    let reported = last && !moved.v && !(moved.omega_w && b.reports_wheel_speed());
                    f0 = if !moved.any() || reported {
                        f1
                    } else {
                        self.forces(&b, &st.y)
                    };
                }
                if last {
                    break;
                }
                continue;
            };
            st.y = self.rk4_from(&b, &y0, &k1, tau);
            done += tau;
            self.tick(st, u, tau, &mut events, &mut b, &mut f0)?;
            self.transition(st, u, event);
            self.settle(st, u, &mut events, &mut b, &mut f0)?;
            if done >= h {
                break;
            }
        }
        self.report(st, &f0);
        Ok(())
    }

    /// Counts down a shift in progress and engages its gear when it is over; true
    /// then, with the new mode settled into `b` and `f` (see [`Vehicle::settle`]).
    #[inline(always)]
    fn tick(
        &self,
        st: &mut State,
        u: &Inputs,
        dt: f64,
        events: &mut usize,
        b: &mut Balance,
        f: &mut Forces,
    ) -> Result<bool, String> {
        if let Some(mut s) = st.shift {
            s.remaining -= dt;
            if s.remaining <= 0.0 {
                st.shift = None;
                st.drive = s.to;
                self.reconnect(st, u);
                self.settle(st, u, events, b, f)?;
                return Ok(true);
            }
            st.shift = Some(s);
        }
        Ok(false)
    }

    /// The earliest event in a substep and its time, located by root finding. Out of
    /// line and with its events written out: each `watch` then compiles to the
    /// event's arm, and nothing the other events would take is formed.
    #[inline(never)]
    fn first_event(&self, st: &State, u: &Inputs, s: &Substep) -> Option<(f64, Event)> {
        let [clutch, tyre, ground, cvt, up, down] = EVENTS;
        let mut first: Option<(f64, Event)> = None;
        self.fired(st, u, s, clutch, &mut first);
        self.fired(st, u, s, tyre, &mut first);
        self.fired(st, u, s, ground, &mut first);
        self.fired(st, u, s, cvt, &mut first);
        self.fired(st, u, s, up, &mut first);
        self.fired(st, u, s, down, &mut first);
        first
    }

    /// Whether event `e` fires in the substep `s`, and then whether it is the first
    /// so far. An event fires where its function goes from > 0 at the start to <= 0
    /// at the end. Whether it can happen depends on the mode alone, the same at both
    /// ends; the start is looked at only where the end is <= 0, the rare case.
    #[inline(always)]
    fn fired(
        &self,
        st: &State,
        u: &Inputs,
        s: &Substep,
        e: Event,
        first: &mut Option<(f64, Event)>,
    ) {
        let Some(g1) = self.watch(st, u, s.y1, s.f1, e).filter(|&g| g <= 0.0) else {
            return;
        };
        let Some(g0) = self.watch(st, u, s.y0, s.f0, e).filter(|&g| g > 0.0) else {
            return;
        };
        let tau = self.locate(st, u, s.b, s.y0, s.k1, s.hs, e, g0, g1);
        if first.is_none_or(|(t, _)| tau < t) {
            *first = Some((tau, e));
        }
    }

    /// The time in (0, hs] at which event `e` fires: Illinois iteration on the RK4
    /// solution from `y0` (rates `k1` there), which is smooth in the step length.
    /// (Out of line: events are rare, and the watch of every substep stays small.)
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn locate(
        &self,
        st: &State,
        u: &Inputs,
        b: &Balance,
        y0: &Y,
        k1: &Y,
        hs: f64,
        e: Event,
        g0: f64,
        g1: f64,
    ) -> f64 {
        // Normalise so that the value is positive before the event.
        let sign = if g0 > 0.0 { 1.0 } else { -1.0 };
        let value = |tau: f64| {
            let yt = self.rk4_from(b, y0, k1, tau);
            let ft = self.forces(b, &yt);
            sign * self.watch(st, u, &yt, &ft, e).unwrap_or(0.0)
        };
        let (mut lo, mut f_lo, mut hi, mut f_hi) = (0.0, sign * g0, hs, sign * g1);
        let mut side = 0;
        // 1e-12 s: far below any time scale of the model, and the event's value there
        // is within rounding of zero.
        for _ in 0..200 {
            if hi - lo <= 1e-12 || f_hi == 0.0 {
                break;
            }
            let mut c = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
            if !(c > lo && c < hi) {
                c = 0.5 * (lo + hi);
            }
            let f_c = value(c);
            if f_c > 0.0 {
                lo = c;
                f_lo = f_c;
                if side == -1 {
                    f_hi /= 2.0;
                }
                side = -1;
            } else {
                hi = c;
                f_hi = f_c;
                if side == 1 {
                    f_lo /= 2.0;
                }
                side = 1;
            }
        }
        hi
    }

    /// Applies a located event.
    fn transition(&self, st: &mut State, u: &Inputs, e: Event) {
        let f = self.solve(st, u, &st.y);
        match e {
            Event::Clutch | Event::Tyre | Event::Ground => {
                // A released contact slips the way its force pushes (the ground only
                // lets the body go forwards).
                let forward = match e {
                    Event::Clutch => f.t_c > 0.0,
                    Event::Tyre => f.f_t > 0.0,
                    _ => true,
                };
                let c = contact_mut(st, e);
                *c = match *c {
                    Contact::Locked => Contact::Slipping { forward },
                    Contact::Slipping { .. } => Contact::Locked,
                };
            }
            Event::CvtLimit => {
                // From a limit the CVT takes up the target; holding it, it stops at the
                // limit that was reached (the nearer one).
                st.cvt = match st.cvt {
                    CvtRange::AtMax | CvtRange::AtMin => CvtRange::Holding,
                    CvtRange::Holding => {
                        let (g_min, g_max) = self.cvt_limits();
                        let (target, omega_w) = (self.target(u), st.omega_w());
                        if g_max * omega_w - target <= target - g_min * omega_w {
                            CvtRange::AtMax
                        } else {
                            CvtRange::AtMin
                        }
                    }
                };
            }
            Event::Upshift | Event::Downshift => {
                if let Drive::Gear(k) = st.drive {
                    let to = if e == Event::Upshift { k + 1 } else { k - 1 };
                    self.start_shift(st, u, Drive::Gear(to));
                }
            }
        }
        self.snap(st, self.gearing(st, u));
    }

    /// Makes the speeds of locked contacts match exactly (from the road outwards): the
    /// located events leave a slip of rounding size, removed here. `gearing` is what
    /// is engaged in the state's mode. Returns which speeds changed.
    fn snap(&self, st: &mut State, gearing: Gearing) -> Moved {
        let speeds = |st: &State| [y::V, y::OMEGA_W, y::OMEGA_E].map(|i| st.y[i].to_bits());
        let before = speeds(st);
        if st.ground == Contact::Locked {
            st.y[y::V] = 0.0;
        }
        if st.tyre == Contact::Locked {
            st.y[y::OMEGA_W] = st.v() / self.p.r_d;
        }
        if st.clutch == Contact::Locked {
            if let Some(r) = gearing.at(st.omega_w()) {
                st.y[y::OMEGA_E] = r.phi;
            }
        }
        let after = speeds(st);
        Moved {
            v: after[0] != before[0],
            omega_w: after[1] != before[1],
            omega_e: after[2] != before[2],
        }
    }

    /// Brings the mode in line with the forces. Every contact whose two sides run at the
    /// same speed is taken as locked: locked, or slipping with zero slip after a release or
    /// a re-engagement. Then the most overloaded of them, relative to its capacity, is
    /// released in the direction of its force, until none is overloaded. Finally an
    /// automatic law whose trigger is already past shifts, and the contacts are decided
    /// again for the new gear. Leaves the force balance of the settled mode in `b` and its
    /// forces at the settled state in `f`.
    pub(super) fn settle(
        &self,
        st: &mut State,
        u: &Inputs,
        events: &mut usize,
        b: &mut Balance,
        f: &mut Forces,
    ) -> Result<(), String> {
        // New inputs (a changed target) may have ended the CVT's branch.
        if st.drive == Drive::Cvt && self.cvt_margin(st, u, st.omega_w()) < 0.0 {
            st.cvt = self.cvt_range(u, st.omega_w());
        }
        // The events are written out, as in `first_event`.
        let [clutch, tyre, ground] = CONTACTS;
        loop {
            self.lock_if_matched(st, u, clutch);
            self.lock_if_matched(st, u, tyre);
            self.lock_if_matched(st, u, ground);
            self.snap(st, self.gearing(st, u));
            loop {
                *events += 1;
                if *events > MAX_EVENTS {
                    return Err(format!(
                        "more than {MAX_EVENTS} mode changes in one step at v = {} m/s: the contacts chatter",
                        st.v()
                    ));
                }
                *b = self.balance(st, u);
                *f = self.forces(b, &st.y);
                let mut worst: Option<(f64, Event)> = None;
                self.overloaded(st, u, f, clutch, &mut worst);
                self.overloaded(st, u, f, tyre, &mut worst);
                self.overloaded(st, u, f, ground, &mut worst);
                match worst {
                    Some((_, e)) => self.transition(st, u, e),
                    None => break,
                }
            }
            let due = |e| self.watch(st, u, &st.y, f, e).is_some_and(|g| g <= 0.0);
            let e = if due(Event::Upshift) {
                Event::Upshift
            } else if due(Event::Downshift) {
                Event::Downshift
            } else {
                return Ok(());
            };
            self.transition(st, u, e);
        }
    }

    /// Takes the contact of event `e` as locked if its two sides run at the same speed.
    #[inline(always)]
    fn lock_if_matched(&self, st: &mut State, u: &Inputs, e: Event) {
        if self.speeds_match(st, u, e) {
            *contact_mut(st, e) = Contact::Locked;
        }
    }

    /// Whether the locked contact of event `e` is overloaded with the forces `f`, and
    /// then whether it is the most overloaded so far (relative to its capacity).
    #[inline(always)]
    fn overloaded(
        &self,
        st: &mut State,
        u: &Inputs,
        f: &Forces,
        e: Event,
        worst: &mut Option<(f64, Event)>,
    ) {
        if *contact_mut(st, e) != Contact::Locked {
            return;
        }
        let Some(g) = self.watch(st, u, &st.y, f, e).filter(|&g| g < 0.0) else {
            return;
        };
        let capacity = match e {
            Event::Clutch => self.capacity(u),
            Event::Tyre => self.grip_limit(st, f, st.v()),
            _ => self.hold_capacity(u),
        };
        let relative = g / capacity.max(f64::MIN_POSITIVE);
        if worst.is_none_or(|(w, _)| relative < w) {
            *worst = Some((relative, e));
        }
    }

    /// Whether the two sides of a contact run at the same speed (to rounding), so that
    /// it may stick. A locked contact's speeds were snapped equal.
    fn speeds_match(&self, st: &State, u: &Inputs, e: Event) -> bool {
        let (v, omega_w, omega_e) = (st.v(), st.omega_w(), st.omega_e());
        let (outer, inner) = match e {
            Event::Clutch => match self.ratio(st, u, omega_w) {
                Some(r) => (omega_e, r.phi),
                None => return false,
            },
            Event::Tyre => (self.p.r_d * omega_w, v),
            _ => (v, 0.0),
        };
        // Rounding of a snapped speed: 1e-12 of the speeds involved.
        (outer - inner).abs() <= 1e-12 * (outer.abs() + inner.abs())
    }

    /// Stores what the outputs report from the end of a step; `f` is the force balance
    /// there, in the state's mode.
    fn report(&self, st: &mut State, f: &Forces) {
        st.a = f.a;
        st.traction = f.f_t;
        st.clutch_torque = if f.ratio.is_some() { f.t_c } else { 0.0 };
        st.gear_ratio = self.gear_ratio_in(f.ratio);
        st.delta = self.delta_in(st, f.ratio);
    }
}
