//! The pedal-joint variants of paper 3, section 2, by the paper's method: modified
//! displacement records.
//!
//! The paper: "By deformation displacing variation x, the features of different joints
//! were simulated and numerically compared accelerations." It names three joints and
//! gives no numbers: "stiffer than the initial one", "initially stiff with big
//! relaxation" (its Fig. 11: elastic material) and "congealed" (its Fig. 12: fragile
//! material). Here each variant is a displacement record on the measured record's own
//! instants, analysed as the measured one is (forward differences, then the criteria).
//!
//! # How a variant's record is made
//!
//! The measured point A is first driven: its speed rises to 4.36 m/s over 56-64 ms in
//! Table 1. Then the joint stops it (112.6 mm at 80 ms) and it springs back. A variant keeps
//! the record up to the *arrival* ([`arrival`]): the sample from which the forward-difference
//! speed is highest, 56 ms and 62.5 mm in Table 1. The speed there is taken by the central
//! difference, (97.4 − 43.0) mm / 16 ms = 3.40 m/s (second order). The forward difference
//! 4.36 m/s is the mean speed over the next 8 ms. From there the point moves on against the
//! joint's characteristic per unit mass: a deceleration \[m/s²\] against its deformation
//! \[m\], as the paper's Figs. 11-12 plot acceleration against deformation. So no mass is
//! needed: the barrier model ([`crate::barrier::Impact`]) with 1 kg, whose forces in N are
//! then accelerations in m/s². After unloading to its set the joint stays there. The
//! record's remaining samples are those of that motion.
//!
//! # The joints
//!
//! Every joint stops the same arrival; the levels follow from constraints, the shapes
//! are the inputs (the paper gives none):
//!
//! - initial: linear, fitted to the record. It stops the arrival within the record's stroke
//!   s = x_max − x_a (112.6 − 62.5 = 50.1 mm), so k = (v_a/s)² per kg. It unloads to the
//!   record's last deformation (75.8 mm), so the unloading stiffness is s/(s − 13.3 mm) =
//!   1.36 times k. It predicts the crest at t_a + (π/2) s/v_a = 79.1 ms, against the
//!   record's 80 ms (a check, not an input);
//! - stiffer: twice the initial's stiffness, loading and unloading: a shorter stroke s/√2
//!   and a higher peak √2 v_a²/s (closed form);
//! - initially stiff with big relaxation (elastic): rises to its peak within the first
//!   tenth of the stroke, relaxes to half of it at mid-stroke and recovers to three
//!   quarters at the end. That is a shell that buckles, the snap-through of the paper's
//!   Fig. 2. Unloading is as elastic as the curve allows;
//! - congealed (fragile): fractures at a twentieth of the stroke and drops to 60 % within
//!   the next twentieth. Then it crushes at a force that rises to 120 % of the fracture
//!   force at the end of the stroke (the crushed material compacts). Plastic unloading, 20
//!   times its steepest slope: it springs back 1.2/400 of the stroke, 0.15 mm.
//!
//! The relaxing and fragile joints use the same stroke as the initial one: a redesign that
//! may not intrude further into the foot well. Each has the same energy per kilogram, v_a²/2,
//! over the same stroke, so the same mean deceleration v_a²/(2 s). A peak is at least that,
//! reached only by a constant force. Which joint peaks lowest therefore follows from how flat
//! its curve is. The fragile one's peak is 1.37 times the mean, the relaxing one's 1.51
//! times, the linear one's 2. When it peaks follows from where its curve is highest. The
//! fragile curve's rise to 120 % at the end of its stroke, an input, makes its peak the
//! latest; a flat plateau would put it at the fracture.

use crate::barrier::{Impact, LoadingCurve, Run, Spring, MAX_H_OMEGA};
use crate::record::Record;
use crate::{criteria, pulse, Error};

/// Where the joint takes over a record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    /// The record's sample from which its forward-difference speed is highest.
    pub index: usize,
    pub t: f64,
    pub x: f64,
    /// The speed there \[m/s\], by the central difference.
    pub v: f64,
    /// The deformation from there to the record's largest \[m\].
    pub stroke: f64,
    /// From there to the record's last deformation \[m\].
    pub set: f64,
}

/// The arrival of a record: the sample from which the forward-difference speed is
/// highest, which must have a sample on either side and be followed by a larger
/// deformation that the record then leaves again.
pub fn arrival(r: &Record) -> Result<Arrival, Error> {
    let d = pulse::forward_differences(&r.t, &r.x)?;
    let n = r.t.len();
    let index = (0..n - 1).fold(0, |best, i| if d.v[i] > d.v[best] { i } else { best });
    if index == 0 || index + 1 >= n {
        return Err(Error::new(format!(
            "{}: the speed is highest from the record's first sample; a joint needs one \
             before it",
            r.name
        )));
    }
    let v = (r.x[index + 1] - r.x[index - 1]) / (r.t[index + 1] - r.t[index - 1]);
    let x_max = r.x[index..]
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let (x, last) = (r.x[index], r.x[n - 1]);
    if !(v > 0.0 && x_max > x && last < x_max) {
        return Err(Error::new(format!(
            "{}: from its highest speed ({v} m/s at {} s) the record must reach a larger \
             deformation and leave it again",
            r.name, r.t[index]
        )));
    }
    Ok(Arrival {
        index,
        t: r.t[index],
        x,
        v,
        stroke: x_max - x,
        set: (last - x).max(0.0),
    })
}

/// How a joint unloads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unload {
    /// To the record's last deformation (for a linear curve: the ratio s/(s − set)).
    ToTheRecordsSet,
    /// With this ratio to the steepest loading slope.
    Ratio(f64),
}

/// A joint's characteristic: its loading curve and its unloading. The curve's shape is
/// three points (deformation as a fraction of the stroke, deceleration as a fraction of
/// the level). It is scaled so that it stops the arrival within the stroke, then
/// multiplied by `stiffness`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    pub name: &'static str,
    pub shape: [(f64, f64); 3],
    pub stiffness: f64,
    pub unload: Unload,
}

const LINEAR: [(f64, f64); 3] = [(1.0 / 3.0, 1.0 / 3.0), (2.0 / 3.0, 2.0 / 3.0), (1.0, 1.0)];

/// Linear, fitted to the record (see the module documentation).
pub const INITIAL: Joint = Joint {
    name: "initial joint (linear, fitted)",
    shape: LINEAR,
    stiffness: 1.0,
    unload: Unload::ToTheRecordsSet,
};

/// Twice as stiff as [`INITIAL`].
pub const STIFFER: Joint = Joint {
    name: "stiffer joint",
    stiffness: 2.0,
    ..INITIAL
};

/// Initially stiff with big relaxation, elastic (typical shape: the peak within a
/// tenth of the stroke, half of it at mid-stroke, three quarters at the end).
pub const RELAXING: Joint = Joint {
    name: "initially stiff joint with big relaxation",
    shape: [(0.1, 1.0), (0.5, 0.5), (1.0, 0.75)],
    stiffness: 1.0,
    unload: Unload::Ratio(1.0),
};

/// Congealed, fragile (typical shape: fracture at a twentieth of the stroke, 60 % a
/// twentieth later, compacting to 120 % at the end; unloading 20 times its steepest
/// slope, nearly plastic).
pub const FRAGILE: Joint = Joint {
    name: "congealed (fragile) joint",
    shape: [(0.05, 1.0), (0.1, 0.6), (1.0, 1.2)],
    stiffness: 1.0,
    unload: Unload::Ratio(20.0),
};

/// The paper's three variants and the initial joint they are compared with.
pub const ALL: [Joint; 4] = [INITIAL, STIFFER, RELAXING, FRAGILE];

impl Joint {
    /// The loading curve per unit mass \[m, m/s²\] for an arrival: the shape with its
    /// deformations times the stroke and its decelerations times the level λ at which
    /// ∫₀ˢ a dδ = v_a²/2, all times `stiffness`.
    pub fn curve(&self, a: &Arrival) -> Result<LoadingCurve, Error> {
        let s = a.stroke;
        let unit = LoadingCurve::new(self.shape.map(|(x, f)| (x * s, f)))?;
        let level = 0.5 * a.v * a.v / unit.energy(s);
        LoadingCurve::new(self.shape.map(|(x, f)| (x * s, f * level * self.stiffness)))
    }

    /// The per-unit-mass impact of the arrival on the joint: 1 kg at the arrival speed.
    pub fn impact(&self, a: &Arrival) -> Result<Impact, Error> {
        let curve = self.curve(a)?;
        let ratio = match self.unload {
            Unload::Ratio(r) => r,
            Unload::ToTheRecordsSet => {
                if a.set >= a.stroke {
                    return Err(Error::new(format!(
                        "{}: the record ends at its largest deformation; nothing to unload to",
                        self.name
                    )));
                }
                a.stroke / (a.stroke - a.set)
            }
        };
        Impact::new(1.0, a.v, Spring::new(curve, ratio)?, 0.0, None)
    }
}

/// A joint variant of a record.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    pub name: &'static str,
    /// Where the joint took over the measured record.
    pub arrival: Arrival,
    /// The modified displacement record, on the measured record's instants.
    pub record: Record,
    /// The joint's motion from the arrival (t from 0 there), at 10 kHz or finer: its
    /// deformation, and the point's speed and acceleration (per unit mass).
    pub run: Run,
}

/// The joint's run is sampled at least this often \[s\] (the criteria's 10 kHz).
const RUN_INTERVAL: f64 = 1e-4;

/// The record with the joint taking over at the arrival. The record must be sampled
/// uniformly: the run takes a whole number of RK4 steps per interval, of at most
/// 0.1 ms and at most [`MAX_H_OMEGA`] over the joint's fastest frequency.
pub fn variant(r: &Record, joint: &Joint) -> Result<Variant, Error> {
    let a = arrival(r)?;
    let dt = pulse::uniform_interval(&r.t)?;
    let impact = joint.impact(&a)?;
    let h_max = RUN_INTERVAL.min(MAX_H_OMEGA / impact.fastest_frequency());
    let per_sample = (dt / h_max).ceil();
    let h = dt / per_sample;
    let n = r.t.len();
    let samples = n - 1 - a.index;
    let run = impact.run(h, samples as f64 * dt)?;
    let mut record = r.clone();
    record.name = format!("{}, {}", r.name, joint.name);
    for k in 1..=samples {
        record.x[a.index + k] = a.x + run.x[k * per_sample as usize];
    }
    Ok(Variant {
        name: joint.name,
        arrival: a,
        record,
        run,
    })
}

/// The criteria of a record's joint phase, the paper's way: the forward differences of the
/// whole record, then the criteria of its samples from the arrival's (`from`) on. Before it
/// the record is the measured one, the same for every variant. g \[m/s²\] is for those in g.
pub fn joint_phase(
    r: &Record,
    from: usize,
    g: f64,
) -> Result<(criteria::PulseCriteria, criteria::DeformationCriteria), Error> {
    let i = from.min(r.t.len() - 1);
    let d = pulse::forward_differences(&r.t, &r.x)?;
    Ok((
        criteria::pulse(&r.t[i..], &d.a[i..], g)?,
        criteria::deformation(&r.t[i..], &d.x[i..], &d.v[i..])?,
    ))
}

/// A variant compared by the criteria two ways: the paper's, on its record's samples
/// from the arrival on ([`joint_phase`]), and the joint's own pulse from the arrival,
/// sampled at 10 kHz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    pub record: criteria::PulseCriteria,
    pub record_deformation: criteria::DeformationCriteria,
    pub joint: criteria::PulseCriteria,
}

/// The criteria of a variant, g \[m/s²\] for those in g.
pub fn compare(v: &Variant, g: f64) -> Result<Comparison, Error> {
    let (record, record_deformation) = joint_phase(&v.record, v.arrival.index, g)?;
    Ok(Comparison {
        record,
        record_deformation,
        joint: criteria::pulse(&v.run.t, &v.run.a, g)?,
    })
}
