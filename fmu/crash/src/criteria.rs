//! Criteria of a crash pulse, for any series: a measured record, a filtered channel, a
//! simulated run.
//!
//! A sampled pulse is read as the piecewise-linear interpolant of its samples. Every
//! integral criterion is computed exactly on that interpolant; segments that change sign
//! are split at the zero crossing. HIC windows start and end on sample instants, as in
//! the standard practice of ISO/TR 12350 and NHTSA's software; on a smooth pulse the
//! sampled maximum differs from the continuous one by O(dt²).
//!
//! - peak: the largest |a| and the first time it occurs;
//! - Δv = ∫ a dt, signed (the velocity change over the series);
//! - the 3 ms clip: the highest level that |a| reaches or exceeds for a cumulative 3 ms
//!   (49 CFR 571.208: "except for intervals whose cumulative duration is not more than
//!   3 milliseconds"); 0 when the series lasts less than 3 ms;
//! - GSI, the Gadd Severity Index: ∫ |a|^2.5 dt, a in g, t in s (Gadd 1966);
//! - HIC = max over t₁ < t₂ with t₂ − t₁ ≤ W of (t₂ − t₁) [∫ |a| dt / (t₂ − t₁)]^2.5,
//!   a in g, t in s; HIC15 with W = 15 ms, HIC36 with W = 36 ms (49 CFR 571.208 S6.2);
//! - one sign: the acceleration never takes both signs (zeros aside), paper 3's design
//!   criterion for the pedal joint;
//! - deformation: the maximum and its time, the permanent (final) deformation and the
//!   time from which it holds, and the restitution coefficient.
//!
//! The accumulators [`Pulse`] and [`Deformation`] take one sample at a time and hold the
//! criteria of everything they have seen, so an FMU can output running criteria; the
//! functions [`pulse`] and [`deformation`] feed a whole series through them. The
//! single criteria [`peak`], [`delta_v`] and [`gsi`] are one pass over the series each.
//! [`clip`] is one pass with the incremental level search. [`hic`] costs W/Δt
//! operations per sample, one per window ending on it (360 for HIC36 at 10 kHz).

use crate::Error;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// HIC15's longest window \[s\].
pub const HIC15_WINDOW: f64 = 0.015;
/// HIC36's longest window \[s\].
pub const HIC36_WINDOW: f64 = 0.036;
/// The cumulative duration of the 3 ms clip \[s\].
pub const CLIP_DURATION: f64 = 0.003;

/// A window counts as "at most W long" up to this relative slack. Sample times are sums or
/// products of decimal steps: 0.015 s is 150 steps of 1e-4 s, which in binary comes out
/// 1.7e-16 s long. A window 1e-9 W too long is W for any measurement.
const WINDOW_SLACK: f64 = 1e-9;

/// The largest HIC over windows up to a given length, and the window that gives it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Hic {
    pub value: f64,
    pub t1: f64,
    pub t2: f64,
}

/// The acceleration criteria of a pulse. `a_peak_g` and `clip3ms_g` in g, `delta_v` in
/// m/s, times in s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulseCriteria {
    pub a_peak_g: f64,
    pub t_peak: f64,
    pub clip3ms_g: f64,
    pub gsi: f64,
    pub hic15: Hic,
    pub hic36: Hic,
    pub delta_v: f64,
    pub one_sign: bool,
}

/// The deformation criteria of a displacement series x(t) with its speed v(t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeformationCriteria {
    pub x_max: f64,
    pub t_x_max: f64,
    /// The deformation at the end of the series.
    pub x_perm: f64,
    /// The first time from which x stays equal to `x_perm` (the last sample's time when
    /// the series is still moving at its end).
    pub t_x_perm: f64,
    /// Rebound over approach: −(lowest speed after the maximum) / (highest speed up to
    /// it); the classical coefficient k for a mass that strikes a barrier at v₀ and
    /// leaves at −k v₀. 0 while nothing rebounds or when nothing approached.
    pub restitution: f64,
}

fn finite(what: &str, value: f64) -> Result<f64, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::new(format!(
            "{what} = {value} is not a finite number"
        )))
    }
}

/// The exponent of the Gadd Severity Index and of HIC's mean acceleration (both from
/// the slope of the Wayne State tolerance curve).
const GSI_EXPONENT: f64 = 2.5;

/// ∫₀ᵈ (p + (q − p) s/d) ds, the trapezoid: a segment's part of Δv.
fn trapezoid(p: f64, q: f64, d: f64) -> f64 {
    0.5 * d * (p + q)
}

/// The segments (duration, value at the start, value at the end) of a series.
fn segments<'a>(t: &'a [f64], a: &'a [f64]) -> impl Iterator<Item = (f64, f64, f64)> + 'a {
    t.windows(2)
        .zip(a.windows(2))
        .map(|(t, a)| (t[1] - t[0], a[0], a[1]))
}

/// ∫₀ᵈ |p + (q − p) s/d|ⁿ ds: exact, split at a zero crossing.
fn abs_power_integral(p: f64, q: f64, d: f64, n: f64) -> f64 {
    if p * q < 0.0 {
        let s0 = d * p / (p - q);
        power_ramp(p.abs(), 0.0, s0, n) + power_ramp(0.0, q.abs(), d - s0, n)
    } else {
        power_ramp(p.abs(), q.abs(), d, n)
    }
}

/// ∫₀ᵈ (u + (w − u) s/d)ⁿ ds for u, w ≥ 0, which is d (hiⁿ⁺¹ − loⁿ⁺¹) / ((n + 1)(hi − lo)).
/// Where the ramp is nearly flat that difference cancels; there the midpoint value is
/// used. Its error n(n − 1)/24 ((hi − lo)/hi)² is below 2e-11 at the switch. So is the
/// cancellation error (2.2e-16 / 1e-5) just above it.
fn power_ramp(u: f64, w: f64, d: f64, n: f64) -> f64 {
    let (lo, hi) = if u < w { (u, w) } else { (w, u) };
    if hi - lo <= 1e-5 * hi {
        d * (0.5 * (u + w)).powf(n)
    } else {
        d * (hi.powf(n + 1.0) - lo.powf(n + 1.0)) / ((n + 1.0) * (hi - lo))
    }
}

/// HIC over several longest windows at once, from the running integral C(t) = ∫|a| dt
/// (a in g): each new sample closes the windows that end on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct HicSearch {
    /// (longest window, best so far).
    windows: Vec<(f64, Hic)>,
    /// (t, C(t)) of the samples that can still start a window.
    history: VecDeque<(f64, f64)>,
}

impl HicSearch {
    fn new(windows: &[f64]) -> Self {
        HicSearch {
            windows: windows.iter().map(|&w| (w, Hic::default())).collect(),
            history: VecDeque::new(),
        }
    }

    fn push(&mut self, t: f64, c: f64) {
        let longest = self.windows.iter().map(|w| w.0).fold(0.0, f64::max);
        while let Some(&(t1, _)) = self.history.front() {
            if t - t1 > longest * (1.0 + WINDOW_SLACK) {
                self.history.pop_front();
            } else {
                break;
            }
        }
        for &(t1, c1) in &self.history {
            let (d, area) = (t - t1, c - c1);
            if area <= 0.0 {
                continue;
            }
            let value = area.powf(GSI_EXPONENT) / d.powf(GSI_EXPONENT - 1.0);
            for (w, best) in &mut self.windows {
                if d <= *w * (1.0 + WINDOW_SLACK) && value > best.value {
                    *best = Hic { value, t1, t2: t };
                }
            }
        }
        self.history.push_back((t, c));
    }
}

/// A change of the measure M(c) = measure{t : |a(t)| ≥ c} at level `at` as c rises past it.
/// Its slope −dM/dc grows by `slope`: a piece of |a| that starts there, or ends with a
/// negative `slope`. M drops by `drop`: a flat piece that ends there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Event {
    at: f64,
    slope: f64,
    drop: f64,
}

/// The cumulative clip: the highest level c with M(c) = measure{t : |a(t)| ≥ c} ≥ D.
///
/// M only grows as samples come in, so the level only rises, and a piece of |a| that lies at
/// or below it never counts again. The search therefore keeps only what lies above the level.
/// That is M just above it, its slope there, and the levels above at which the slope or M
/// change (the ends of the pieces above), sorted. Raising the level walks up through those
/// events, each passed once. The cost is O(log k + k) per sample for k events (the
/// insertion). k counts the pieces the level cuts and those wholly above it; the latter's
/// measure adds up to at most D: 30 pieces on a 0.1 ms grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ClipSearch {
    duration: f64,
    level: f64,
    /// M just above the level.
    above: f64,
    /// −dM/dc just above the level.
    slope: f64,
    /// The events above the level, the lowest last.
    events: Vec<Event>,
}

impl ClipSearch {
    fn new(duration: f64) -> Self {
        ClipSearch {
            duration,
            level: 0.0,
            above: 0.0,
            slope: 0.0,
            events: Vec::new(),
        }
    }

    fn event(&mut self, e: Event) {
        let i = self.events.partition_point(|o| o.at > e.at);
        self.events.insert(i, e);
    }

    /// Adds the piece on which |a| runs linearly between `u` and `w` over `d`.
    fn add(&mut self, u: f64, w: f64, d: f64) {
        let (lo, hi) = (u.min(w), u.max(w));
        let level = self.level;
        if hi <= level || d <= 0.0 {
            return;
        }
        if lo == hi {
            self.above += d;
            self.event(Event {
                at: hi,
                slope: 0.0,
                drop: d,
            });
            return;
        }
        let slope = d / (hi - lo);
        if lo > level {
            self.above += d;
            self.event(Event {
                at: lo,
                slope,
                drop: 0.0,
            });
        } else {
            self.above += slope * (hi - level);
            self.slope += slope;
        }
        self.event(Event {
            at: hi,
            slope: -slope,
            drop: 0.0,
        });
    }

    /// Adds the segment from signed value `p` to `q` over `d`.
    fn push(&mut self, p: f64, q: f64, d: f64) {
        if p * q < 0.0 {
            let s0 = d * p / (p - q);
            self.add(p.abs(), 0.0, s0);
            self.add(0.0, q.abs(), d - s0);
        } else {
            self.add(p.abs(), q.abs(), d);
        }
        self.raise();
    }

    /// Raises the level to the highest c with M(c) ≥ D. Between events M falls
    /// linearly: M(c) = above − slope (c − level).
    fn raise(&mut self) {
        let dur = self.duration;
        while self.above >= dur {
            let Some(&next) = self.events.last() else {
                break;
            };
            let at_next = self.above - self.slope * (next.at - self.level);
            if at_next < dur {
                // slope > 0 here, since above ≥ D > at_next.
                self.level += (self.above - dur) / self.slope;
                self.above = dur;
                break;
            }
            self.level = next.at;
            self.above = at_next;
            while let Some(e) = self.events.last().filter(|e| e.at == next.at) {
                self.slope += e.slope;
                self.above -= e.drop;
                self.events.pop();
            }
        }
    }
}

/// The acceleration criteria of everything pushed so far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pulse {
    g: f64,
    last: Option<(f64, f64)>,
    peak: f64,
    t_peak: f64,
    delta_v: f64,
    gsi: f64,
    /// ∫ |a| dt in g·s, for HIC.
    area: f64,
    hic: HicSearch,
    clip: ClipSearch,
    positive: bool,
    negative: bool,
}

impl Pulse {
    /// `g` \[m/s²\] converts to g: the criteria defined in g (GSI, HIC, the g outputs).
    pub fn new(g: f64) -> Result<Self, Error> {
        if !(g.is_finite() && g > 0.0) {
            return Err(Error::new(format!(
                "g = {g} m/s2 must be a positive number"
            )));
        }
        Ok(Pulse {
            g,
            last: None,
            peak: 0.0,
            t_peak: f64::NAN,
            delta_v: 0.0,
            gsi: 0.0,
            area: 0.0,
            hic: HicSearch::new(&[HIC15_WINDOW, HIC36_WINDOW]),
            clip: ClipSearch::new(CLIP_DURATION),
            positive: false,
            negative: false,
        })
    }

    /// Adds the sample a(t) \[m/s²\]; t must come after the previous sample's.
    pub fn push(&mut self, t: f64, a: f64) -> Result<(), Error> {
        finite("t", t)?;
        finite(&format!("a at t = {t} s"), a)?;
        let ag = a / self.g;
        if let Some((t0, a0)) = self.last {
            if t <= t0 {
                return Err(Error::new(format!(
                    "t = {t} s does not come after the previous sample at {t0} s"
                )));
            }
            let (d, a0g) = (t - t0, a0 / self.g);
            self.delta_v += trapezoid(a0, a, d);
            self.gsi += abs_power_integral(a0g, ag, d, GSI_EXPONENT);
            self.area += abs_power_integral(a0g, ag, d, 1.0);
            self.clip.push(a0g, ag, d);
        } else {
            self.t_peak = t;
        }
        if a.abs() > self.peak {
            self.peak = a.abs();
            self.t_peak = t;
        }
        self.positive |= a > 0.0;
        self.negative |= a < 0.0;
        self.hic.push(t, self.area);
        self.last = Some((t, a));
        Ok(())
    }

    /// The criteria so far (all zero, and `t_peak` NaN, before the first sample).
    pub fn criteria(&self) -> PulseCriteria {
        PulseCriteria {
            a_peak_g: self.peak / self.g,
            t_peak: self.t_peak,
            clip3ms_g: self.clip.level,
            gsi: self.gsi,
            hic15: self.hic.windows[0].1,
            hic36: self.hic.windows[1].1,
            delta_v: self.delta_v,
            one_sign: !(self.positive && self.negative),
        }
    }
}

/// The deformation criteria of everything pushed so far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Deformation {
    last: Option<(f64, f64)>,
    x_max: f64,
    t_x_max: f64,
    t_settled: f64,
    /// Highest speed up to the maximum; lowest and highest speed since it.
    approach: f64,
    since_min: f64,
    since_max: f64,
}

impl Default for Deformation {
    fn default() -> Self {
        Deformation {
            last: None,
            x_max: f64::NEG_INFINITY,
            t_x_max: f64::NAN,
            t_settled: f64::NAN,
            approach: f64::NEG_INFINITY,
            since_min: f64::INFINITY,
            since_max: f64::NEG_INFINITY,
        }
    }
}

impl Deformation {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the sample x(t) \[m\] with speed v(t) \[m/s\].
    pub fn push(&mut self, t: f64, x: f64, v: f64) -> Result<(), Error> {
        finite("t", t)?;
        finite(&format!("x at t = {t} s"), x)?;
        finite(&format!("v at t = {t} s"), v)?;
        match self.last {
            Some((t0, _)) if t <= t0 => {
                return Err(Error::new(format!(
                    "t = {t} s does not come after the previous sample at {t0} s"
                )))
            }
            Some((_, x0)) if x == x0 => {}
            _ => self.t_settled = t,
        }
        if x > self.x_max {
            // The samples since the old maximum now lie before the new one.
            self.approach = self.approach.max(self.since_max).max(v);
            self.since_min = f64::INFINITY;
            self.since_max = f64::NEG_INFINITY;
            self.x_max = x;
            self.t_x_max = t;
        } else {
            self.since_min = self.since_min.min(v);
            self.since_max = self.since_max.max(v);
        }
        self.last = Some((t, x));
        Ok(())
    }

    /// The criteria so far (NaN before the first sample).
    pub fn criteria(&self) -> DeformationCriteria {
        let restitution = if self.approach > 0.0 && self.since_min < 0.0 {
            -self.since_min / self.approach
        } else {
            0.0
        };
        DeformationCriteria {
            x_max: if self.last.is_some() {
                self.x_max
            } else {
                f64::NAN
            },
            t_x_max: self.t_x_max,
            x_perm: self.last.map_or(f64::NAN, |l| l.1),
            t_x_perm: self.t_settled,
            restitution,
        }
    }
}

/// Checks that the series have one length, at least `min` samples, finite values and
/// increasing times.
pub fn check_series(t: &[f64], series: &[(&str, &[f64])], min: usize) -> Result<(), Error> {
    for (name, s) in series {
        if s.len() != t.len() {
            return Err(Error::new(format!(
                "{name} has {} samples and t has {}",
                s.len(),
                t.len()
            )));
        }
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            return Err(Error::new(format!("{name}[{i}] = {} is not finite", s[i])));
        }
    }
    if t.len() < min {
        return Err(Error::new(format!(
            "the series has {} samples, at least {min} are needed",
            t.len()
        )));
    }
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(Error::new(format!("t[{i}] = {} is not finite", t[i])));
    }
    if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
        return Err(Error::new(format!(
            "t[{i}] = {} s does not come after t[{}] = {} s",
            t[i],
            i - 1,
            t[i - 1]
        )));
    }
    Ok(())
}

/// All acceleration criteria of a(t) \[m/s²\], with g \[m/s²\] for those in g.
pub fn pulse(t: &[f64], a: &[f64], g: f64) -> Result<PulseCriteria, Error> {
    check_series(t, &[("a", a)], 1)?;
    let mut p = Pulse::new(g)?;
    for (&t, &a) in t.iter().zip(a) {
        p.push(t, a)?;
    }
    Ok(p.criteria())
}

/// The deformation criteria of x(t) \[m\] with its speed v(t) \[m/s\].
pub fn deformation(t: &[f64], x: &[f64], v: &[f64]) -> Result<DeformationCriteria, Error> {
    check_series(t, &[("x", x), ("v", v)], 1)?;
    let mut d = Deformation::new();
    for i in 0..t.len() {
        d.push(t[i], x[i], v[i])?;
    }
    Ok(d.criteria())
}

/// The largest |a| and the first time it occurs (in the unit of `a`): one pass.
pub fn peak(t: &[f64], a: &[f64]) -> Result<(f64, f64), Error> {
    check_series(t, &[("a", a)], 1)?;
    let mut best = (a[0].abs(), t[0]);
    for (&t, &a) in t.iter().zip(a).skip(1) {
        if a.abs() > best.0 {
            best = (a.abs(), t);
        }
    }
    Ok(best)
}

/// Δv = ∫ a dt (in the unit of `a` times s): the trapezoid sum, one pass.
pub fn delta_v(t: &[f64], a: &[f64]) -> Result<f64, Error> {
    check_series(t, &[("a", a)], 1)?;
    Ok(segments(t, a).map(|(d, p, q)| trapezoid(p, q, d)).sum())
}

/// The Gadd Severity Index ∫ |a|^2.5 dt of a(t) given in g: one pass.
pub fn gsi(t: &[f64], a_g: &[f64]) -> Result<f64, Error> {
    check_series(t, &[("a", a_g)], 1)?;
    Ok(segments(t, a_g)
        .map(|(d, p, q)| abs_power_integral(p, q, d, GSI_EXPONENT))
        .sum())
}

/// The cumulative clip of a(t): the highest level |a| reaches or exceeds for a total of
/// `duration` \[s\] (in the unit of `a`).
pub fn clip(t: &[f64], a: &[f64], duration: f64) -> Result<f64, Error> {
    check_series(t, &[("a", a)], 1)?;
    if !(duration.is_finite() && duration > 0.0) {
        return Err(Error::new(format!(
            "clip duration {duration} s must be positive"
        )));
    }
    let mut c = ClipSearch::new(duration);
    for (d, p, q) in segments(t, a) {
        c.push(p, q, d);
    }
    Ok(c.level)
}

/// HIC of a(t) given in g over windows up to `window` \[s\] (0.015 for HIC15, 0.036 for
/// HIC36).
pub fn hic(t: &[f64], a_g: &[f64], window: f64) -> Result<Hic, Error> {
    check_series(t, &[("a", a_g)], 1)?;
    if !(window.is_finite() && window > 0.0) {
        return Err(Error::new(format!(
            "HIC window {window} s must be positive"
        )));
    }
    let mut h = HicSearch::new(&[window]);
    let mut area = 0.0;
    h.push(t[0], area);
    for ((d, p, q), &t) in segments(t, a_g).zip(&t[1..]) {
        area += abs_power_integral(p, q, d, 1.0);
        h.push(t, area);
    }
    Ok(h.windows[0].1)
}
