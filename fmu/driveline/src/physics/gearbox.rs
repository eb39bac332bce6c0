//! The gearbox: step gears and the CVT's ratio branches, the shift laws of paper 1,
//! Fig. 14, and gear changes with their torque interruption.

use super::{Contact, CvtRange, Drive, Inputs, Shift, State, Vehicle, RPM};
use serde::{Deserialize, Serialize};

/// How the gearbox ratio is chosen (paper 1, Fig. 14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ShiftLaw {
    /// 0: the `gear` input.
    Gear,
    /// 1, (a): the maker's shift speeds (vehicle speeds v_12 … v_45).
    Maker,
    /// 2, (b): step shifts at n_P (up at n_P, down below n_T: the engine runs between
    /// T_emax and P_emax) or, with `b_at_n_t`, at n_T (up at n_T).
    Band,
    /// 3, (c): CVT holding the engine at n_T (T_emax).
    CvtTorque,
    /// 4, (d): CVT holding the engine at n_P (P_emax).
    CvtPower,
}

impl ShiftLaw {
    pub fn from_index(i: i32) -> Option<ShiftLaw> {
        [
            ShiftLaw::Gear,
            ShiftLaw::Maker,
            ShiftLaw::Band,
            ShiftLaw::CvtTorque,
            ShiftLaw::CvtPower,
        ]
        .get(usize::try_from(i).ok()?)
        .copied()
    }

    pub(super) fn is_cvt(self) -> bool {
        matches!(self, ShiftLaw::CvtTorque | ShiftLaw::CvtPower)
    }
}

/// The gearbox kinematics at a wheel speed: the clutch's output speed φ = Φ(ω_w), its
/// derivative K = dΦ/dω_w and the torque ratio G = φ/ω_w.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Ratio {
    pub(super) phi: f64,
    pub(super) k: f64,
    pub(super) g: f64,
}

/// What is engaged, as the kinematics take it: everything of [`Ratio`] but the wheel
/// speed, so that a force balance evaluated at many states forms it once.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) enum Gearing {
    #[default]
    Open,
    /// A fixed ratio G: a step gear, or the CVT at a limit.
    Fixed(f64),
    /// The CVT holding the engine at this speed (rad/s): G = target / ω_w.
    Holding(f64),
}

impl Gearing {
    /// The kinematics at the wheel speed `omega_w` (None when nothing is engaged).
    pub(super) fn at(self, omega_w: f64) -> Option<Ratio> {
        match self {
            Gearing::Open => None,
            Gearing::Fixed(g) => Some(Ratio {
                phi: g * omega_w,
                k: g,
                g,
            }),
            // omega_w > target / g_max > 0 in this branch: its event fires before the
            // wheels could slow anywhere near zero.
            Gearing::Holding(target) => Some(Ratio {
                phi: target,
                k: 0.0,
                g: target / omega_w,
            }),
        }
    }
}

impl Vehicle {
    /// The CVT's target engine speed (rad/s).
    pub(super) fn target(&self, u: &Inputs) -> f64 {
        match self.p.shift_law {
            ShiftLaw::CvtTorque => u.n_t * RPM,
            _ => u.n_p * RPM,
        }
    }

    fn gear_g(&self, k: u8) -> f64 {
        self.p.gears[k as usize - 1] * self.p.i_0
    }

    /// The gearbox kinematics of what is engaged, at the wheel speed `omega_w`.
    pub(super) fn ratio(&self, st: &State, u: &Inputs, omega_w: f64) -> Option<Ratio> {
        self.gearing(st, u).at(omega_w)
    }

    /// What is engaged in the state's mode with the inputs `u`.
    pub(super) fn gearing(&self, st: &State, u: &Inputs) -> Gearing {
        match st.drive {
            Drive::Neutral => Gearing::Open,
            Drive::Gear(k) => Gearing::Fixed(self.gear_g(k)),
            Drive::Cvt => {
                let (g_min, g_max) = self.cvt_limits();
                match st.cvt {
                    CvtRange::AtMax => Gearing::Fixed(g_max),
                    CvtRange::AtMin => Gearing::Fixed(g_min),
                    CvtRange::Holding => Gearing::Holding(self.target(u)),
                }
            }
        }
    }

    /// The CVT branch the speeds ask for: the target, unless a ratio limit is in the way.
    pub(super) fn cvt_range(&self, u: &Inputs, omega_w: f64) -> CvtRange {
        let (g_min, g_max) = self.cvt_limits();
        let target = self.target(u);
        if target >= g_max * omega_w {
            CvtRange::AtMax
        } else if target <= g_min * omega_w {
            CvtRange::AtMin
        } else {
            CvtRange::Holding
        }
    }

    /// How far the CVT's branch is from ending (positive while it holds): the event
    /// function of [`Event::CvtLimit`].
    pub(super) fn cvt_margin(&self, st: &State, u: &Inputs, omega_w: f64) -> f64 {
        let (g_min, g_max) = self.cvt_limits();
        let target = self.target(u);
        match st.cvt {
            CvtRange::AtMax => target - g_max * omega_w,
            CvtRange::AtMin => g_min * omega_w - target,
            CvtRange::Holding => (g_max * omega_w - target).min(target - g_min * omega_w),
        }
    }

    /// The CVT's overall ratio range (i_cvt_min i_0, i_cvt_max i_0).
    pub(super) fn cvt_limits(&self) -> (f64, f64) {
        (self.p.i_cvt_min * self.p.i_0, self.p.i_cvt_max * self.p.i_0)
    }

    /// The engaged step gear when an automatic step law (1 or 2) is in charge.
    pub(super) fn automatic_gear(&self, st: &State) -> Option<u8> {
        match (self.p.shift_law, st.drive, st.shift) {
            (ShiftLaw::Maker | ShiftLaw::Band, Drive::Gear(k), None) => Some(k),
            _ => None,
        }
    }

    /// Vehicle speed at which law (a) or (b) leaves gear k for k + 1. The laws act on
    /// the vehicle speed, for (b) through the engine speed the gear gives without
    /// wheel slip (G v / r_d, at n_P or n_T): a spinning wheel does not shift.
    pub(super) fn upshift_speed(&self, k: u8, u: &Inputs) -> f64 {
        let n_up = if self.p.b_at_n_t { u.n_t } else { u.n_p };
        match self.p.shift_law {
            ShiftLaw::Maker => self.p.v_shift[k as usize - 1],
            _ => n_up * RPM * self.p.r_d / self.gear_g(k),
        }
    }

    /// Vehicle speed below which the law goes from gear k down to k − 1. That is where the
    /// lower gear would turn the engine as fast as an upshift into k leaves it: the
    /// hysteresis that stops hunting. For law (b) the speed must also be below n_T in gear
    /// k; for the shifts at n_T that is the hysteresis speed itself.
    pub(super) fn downshift_speed(&self, k: u8, u: &Inputs) -> f64 {
        let step = self.gear_g(k) / self.gear_g(k - 1);
        let back = self.upshift_speed(k - 1, u) * step;
        match self.p.shift_law {
            ShiftLaw::Maker => back,
            _ => back.min(u.n_t * RPM * self.p.r_d / self.gear_g(k)),
        }
    }

    /// The gear an automatic step law picks at a vehicle speed (at the start, and when
    /// the driver selects drive from neutral).
    fn automatic_choice(&self, u: &Inputs, v: f64) -> u8 {
        let mut k = 1u8;
        while usize::from(k) < self.n_gears && v >= self.upshift_speed(k, u) {
            k += 1;
        }
        k
    }

    /// The drive the inputs and the law ask for now (None: leave it to the law).
    /// Inlined: it runs at every step.
    #[inline(always)]
    pub(super) fn requested(&self, st: &State, u: &Inputs) -> Result<Option<Drive>, String> {
        if u.gear == 0 {
            return Ok(Some(Drive::Neutral));
        }
        Ok(match self.p.shift_law {
            ShiftLaw::Gear => {
                // gear >= 1 here (check_inputs refused a negative one).
                let k = u8::try_from(u.gear)
                    .ok()
                    .filter(|&k| usize::from(k) <= self.n_gears)
                    .ok_or_else(|| {
                        format!(
                            "gear = {} selects i_{} = 0: the gearbox has {} gears",
                            u.gear, u.gear, self.n_gears
                        )
                    })?;
                Some(Drive::Gear(k))
            }
            ShiftLaw::Maker | ShiftLaw::Band => match self.destination(st) {
                Drive::Neutral => Some(Drive::Gear(self.automatic_choice(u, st.v()))),
                _ => None,
            },
            ShiftLaw::CvtTorque | ShiftLaw::CvtPower => Some(Drive::Cvt),
        })
    }

    /// Where the gearbox is going: the shift's target, else what is engaged.
    pub(super) fn destination(&self, st: &State) -> Drive {
        st.shift.map_or(st.drive, |s| s.to)
    }

    /// Starts a gear change: the gearbox is in neutral for t_shift, then `to` engages.
    /// To neutral, into the CVT's drive, and with t_shift = 0 it is immediate.
    pub(super) fn start_shift(&self, st: &mut State, u: &Inputs, to: Drive) {
        if let Some(s) = &mut st.shift {
            s.to = to;
            return;
        }
        if to == Drive::Cvt {
            st.cvt = self.cvt_range(u, st.omega_w());
        }
        if to == Drive::Neutral || to == Drive::Cvt || self.p.t_shift == 0.0 {
            st.drive = to;
        } else {
            st.drive = Drive::Neutral;
            st.shift = Some(Shift {
                to,
                remaining: self.p.t_shift,
            });
        }
        self.reconnect(st, u);
    }

    /// After the drive changed: the clutch slips in the direction of its new slip speed
    /// (or is tried locked when the speeds match exactly).
    pub(super) fn reconnect(&self, st: &mut State, u: &Inputs) {
        if let Some(r) = self.ratio(st, u, st.omega_w()) {
            let slip = st.omega_e() - r.phi;
            st.clutch = if slip == 0.0 {
                Contact::Locked
            } else {
                Contact::Slipping {
                    forward: slip > 0.0,
                }
            };
        }
    }
}
