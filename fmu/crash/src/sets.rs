//! Documented parameter sets: vehicles in the ECE R33 barrier test designed for paper
//! 3's "about 30 g".
//!
//! # Vehicles (paper 3, Fig. 4: "deceleration value about 30 g" at 13.42 m/s)
//!
//! Every vehicle set is a design: a structure's shape (its loading curve, up to one force
//! factor) and the masses. The force factor is chosen so that the barrier impact at
//! 13.42 m/s peaks at [`TARGET_PEAK_G`] = 30 g ([`Set::designed_for`]: a bisection on the
//! factor). Nothing is tuned by hand; what a set shows follows from that rule.
//!
//! - [`VEHICLE`]: 1000 kg on a linear structure, in closed form. The pulse of a mass on a
//!   linear spring peaks at `v₀ √(k/m)`. So 30 g needs `k = m (30 g/v₀)² = 480.6 kN/m`,
//!   which crushes `v₀ √(m/k) = 0.61 m`. The pulse is a quarter sine of ω = √(k/m) up to the
//!   crest (71.7 ms). Then comes a quarter sine of the 100 times stiffer unloading down to
//!   the set (7.2 ms more): 78.9 ms in all, not a half-sine.
//! - [`vehicle_damped`]: the same with a dashpot, ζ = 0.1 of the initial slope.
//! - [`vehicle_front_engine`] and [`vehicle_rear_engine`]: an 800 kg body with a 200 kg
//!   engine block on its mounts; a front engine reaches the barrier after 0.4 m of crush
//!   and then crushes its own structure, a rear engine never does.
//!
//! Designed alike, the front-engine car crushes more than the rear-engine car. Its engine
//! adds a second load path late in the crash, so its body's structure must be softer to stay
//! at 30 g. A force that rises late stores less energy per metre of crush than a linear one
//! ending at the same force. (Paper 3, Figs. 8-9: the front-engine cars deform most.) With
//! one structure for both, the front engine's load path makes it crush less instead
//! (tests/barrier.rs shows both).
//!
//! The pedal-joint variants of paper 3, section 2, are in [`crate::joint`].

use crate::barrier::{EngineBlock, Impact, LoadingCurve, Spring, ECE_R33_SPEED};
use crate::{criteria, Error};
use fmu_export::G0;

/// The peak deceleration the vehicle sets are designed for \[g\]: paper 3, Fig. 4,
/// "deceleration value about 30 g ... a satisfactory result" in the ECE R33 test.
pub const TARGET_PEAK_G: f64 = 30.0;

/// The RK4 step \[s\] and duration \[s\] of the runs that measure a set's pulse: the
/// FMU's default step, and long enough for every set here to leave the barrier.
pub const RUN_STEP: f64 = 1e-4;
pub const RUN_DURATION: f64 = 0.5;

/// A named parameter set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Set {
    pub name: &'static str,
    pub mass: f64,
    pub speed: f64,
    pub points: [(f64, f64); 3],
    pub unload_ratio: f64,
    /// Damping ratio ζ of the initial loading slope: c = 2 ζ √(k₁ m).
    pub zeta: f64,
    pub engine: Option<EngineSet>,
}

/// The engine block of a two-mass set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineSet {
    pub mass: f64,
    /// Natural frequency ω \[rad/s\] and damping ratio ζ of the engine on its mounts with
    /// the body held: k = m_e ω², c = 2 ζ m_e ω.
    pub mount_omega: f64,
    pub mount_zeta: f64,
    /// A front engine: (gap \[m\], F \[N\] at x \[m\] of its linear contact structure).
    pub front: Option<(f64, f64, f64)>,
}

impl Set {
    pub fn impact(&self) -> Result<Impact, Error> {
        let curve = LoadingCurve::new(self.points)?;
        let spring = Spring::new(curve, self.unload_ratio)?;
        let c = 2.0 * self.zeta * (curve.initial_slope() * self.mass).sqrt();
        let engine = match self.engine {
            None => None,
            Some(e) => Some(EngineBlock {
                mass: e.mass,
                k_mount: e.mass * e.mount_omega * e.mount_omega,
                c_mount: 2.0 * e.mount_zeta * e.mass * e.mount_omega,
                contact: match e.front {
                    None => None,
                    Some((gap, f, x)) => Some((
                        gap,
                        Spring::new(LoadingCurve::linear(f / x)?, self.unload_ratio)?,
                    )),
                },
            }),
        };
        Impact::new(self.mass, self.speed, spring, c, engine)
    }

    /// The peak deceleration of the set's impact \[g\] (standard gravity), sampled every
    /// [`RUN_STEP`] over [`RUN_DURATION`].
    pub fn peak_g(&self) -> Result<f64, Error> {
        let run = self.impact()?.run(RUN_STEP, RUN_DURATION)?;
        Ok(criteria::peak(&run.t, &run.a)?.0 / G0)
    }

    /// The set with every force of the body's loading curve multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Set {
        Set {
            points: self.points.map(|(x, f)| (x, f * factor)),
            ..*self
        }
    }

    /// The set with its body's loading curve scaled so that the impact peaks at
    /// `target_g` \[g\]: bisection on the factor (the peak rises with it), to 1e-12.
    /// Refused when no factor reaches the target: a front engine whose own impact
    /// already exceeds it.
    pub fn designed_for(&self, target_g: f64) -> Result<Set, Error> {
        let peak = |f: f64| self.scaled(f).peak_g();
        let refuse = |what: &str| {
            Error::new(format!(
                "{}: no stiffness of the body's structure gives {target_g} g ({what})",
                self.name
            ))
        };
        let (mut lo, mut hi) = (1.0, 1.0);
        for _ in 0..64 {
            if peak(lo)? <= target_g {
                break;
            }
            lo /= 2.0;
        }
        for _ in 0..64 {
            if peak(hi)? >= target_g {
                break;
            }
            hi *= 2.0;
        }
        if peak(lo)? > target_g {
            return Err(refuse("even a 2^-64 times softer one peaks higher"));
        }
        if peak(hi)? < target_g {
            return Err(refuse("even a 2^64 times stiffer one peaks lower"));
        }
        while hi / lo - 1.0 > 1e-12 {
            let mid = (lo * hi).sqrt();
            if peak(mid)? < target_g {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(self.scaled((lo * hi).sqrt()))
    }
}

/// Points of a straight line of stiffness k \[N/m\] through x = 0.2, 0.4, 0.6 m.
const fn line(k: f64) -> [(f64, f64); 3] {
    [(0.2, 0.2 * k), (0.4, 0.4 * k), (0.6, 0.6 * k)]
}

/// The linear stiffness \[N/m\] that stops 1000 kg from 13.42 m/s at 30 g:
/// m (30 g/v₀)², 480.6 kN/m.
const VEHICLE_STIFFNESS: f64 =
    1000.0 * (TARGET_PEAK_G * G0 / ECE_R33_SPEED) * (TARGET_PEAK_G * G0 / ECE_R33_SPEED);

/// Unloading 100 times stiffer than loading: restitution √(1/100) = 0.1 on a linear
/// structure, the coefficient of medium- and high-speed collisions ("approximately
/// 0.1", SAE 931842; restitution falls with impact speed in NHTSA's barrier tests,
/// Monson and Germane, SAE 1999-01-0097).
pub const UNLOAD_RATIO: f64 = 100.0;

/// 1000 kg (typical value: a mid-class car, paper 3 section 1.2) on the linear
/// structure of 30 g: 30.00 g, x_max 0.61 m, e = 0.1.
pub const VEHICLE: Set = Set {
    name: "vehicle",
    mass: 1000.0,
    speed: ECE_R33_SPEED,
    points: line(VEHICLE_STIFFNESS),
    unload_ratio: UNLOAD_RATIO,
    zeta: 0.0,
    engine: None,
};

/// The damped vehicle: [`VEHICLE`] with a dashpot of ζ = 0.1 (typical value: a
/// lightly damped structure, which starts its pulse with the jump c v₀/m), designed for
/// 30 g (it needs a softer spring than the undamped car).
pub fn vehicle_damped() -> Result<Set, Error> {
    Set {
        name: "vehicle, damped",
        zeta: 0.1,
        ..VEHICLE
    }
    .designed_for(TARGET_PEAK_G)
}

/// Engine mounts: 10 Hz with the body held (typical value: engine mounts are tuned to
/// some 8-15 Hz, above the body's ride and below its structural modes), damping ratio
/// 0.2 (typical value of rubber mounts).
pub const MOUNT_OMEGA: f64 = 2.0 * std::f64::consts::PI * 10.0;
pub const MOUNT_ZETA: f64 = 0.2;

/// The front engine's contact: it reaches the barrier after 0.4 m of body crush. Typical
/// value: bumper, crash boxes and radiator lie in front of a transverse engine in a compact
/// car, some 0.3-0.5 m. Then it crushes a linear structure of 200 kN/m, 20 kN at 0.1 m.
/// Typical value: the radiator, fan and cross member between engine and barrier are softer
/// than the body's front. The engine-position finding holds for any contact from 50 to
/// 500 kN/m and gaps from 0.2 to 0.5 m (tests/barrier.rs).
pub const FRONT_ENGINE_CONTACT: (f64, f64, f64) = (0.4, 20e3, 0.1);

/// The engine block of the two-mass sets, 200 kg (typical value: 20 % of a 1000 kg car,
/// a cast-iron 1.3-1.6 l four-cylinder with its gearbox), in front.
pub const FRONT_ENGINE: EngineSet = EngineSet {
    mass: 200.0,
    mount_omega: MOUNT_OMEGA,
    mount_zeta: MOUNT_ZETA,
    front: Some(FRONT_ENGINE_CONTACT),
};

/// The two-mass car's shape: an 800 kg body on a linear structure with the 200 kg
/// engine of [`FRONT_ENGINE`], before its design for 30 g.
const TWO_MASS: Set = Set {
    name: "two masses",
    mass: 800.0,
    engine: Some(FRONT_ENGINE),
    ..VEHICLE
};

/// Two masses, front engine, designed for 30 g.
pub fn vehicle_front_engine() -> Result<Set, Error> {
    Set {
        name: "vehicle, front engine",
        ..TWO_MASS
    }
    .designed_for(TARGET_PEAK_G)
}

/// Two masses, rear engine (it never reaches the barrier), designed for 30 g.
pub fn vehicle_rear_engine() -> Result<Set, Error> {
    Set {
        name: "vehicle, rear engine",
        engine: Some(EngineSet {
            front: None,
            ..FRONT_ENGINE
        }),
        ..TWO_MASS
    }
    .designed_for(TARGET_PEAK_G)
}
