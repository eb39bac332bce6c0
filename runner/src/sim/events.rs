//! Events: at a time, or when a [`Condition`] on the variables first holds, set inputs
//! (or tunable parameters) or stop the run.
//!
//! The master calls `Events` once per communication step, after the outputs are read. A
//! system without events has none, and its stepping loop tests only that (see `master`). A
//! condition event tests its condition at every communication point. When it starts to hold
//! between two of them, the crossing is located by interpolating the condition's margin
//! ([`super::condition::crossing_time`]) and reported with that time. Its actions take
//! effect at the communication point that detected it: a fixed-step co-simulation can change
//! inputs only there. A condition on held variables only (Integers, Booleans, discrete
//! Reals) jumps rather than crosses. It is reported at the communication point where it
//! holds ([`super::condition::Test::crossing`]). A time event fires at the first
//! communication point at or after its time. Each event fires once; a condition that holds
//! at the start time fires there, before the first step.
//!
//! After actions take effect, the outputs they change directly are read again. Every
//! condition still watched is tested once more at the same point. One that the actions made
//! true fires there (its time is that point), its own actions follow, and so on until
//! nothing more fires. The others start the next step from their margin after the actions.
//!
//! Everything is resolved in [`super::System::start`]: the variables of the conditions (read
//! after every step) and the targets of the actions. Targets must be inputs or tunable
//! parameters (set between steps, FMI 2.0's state stepComplete) that no connection or
//! external input drives already.

use std::collections::HashMap;

use super::buffers::read_slot;
use super::buffers::{Buffers, Kind, Port, Slot};
use super::condition::{Condition, Leaf, State, Test};
use super::names::Names;
use crate::error::{Error, Result};
use crate::input::Interpolation;
use crate::instance::ValueReference;
use crate::instance::{Instance, Stepping};

/// When an event fires.
#[derive(Debug, Clone, PartialEq)]
pub enum Trigger {
    /// At the first communication point at or after this time.
    At(f64),
    /// When the condition first holds.
    When(Condition),
}

/// What an event does.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Sets an input or tunable parameter, from the event's communication point on
    /// (rounded for Integer variables, non-zero is true for Boolean ones).
    Set { name: String, value: f64 },
    /// Ends the run at the event's communication point (a row is recorded there).
    Stop,
}

/// An event of a [`super::System`].
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub name: String,
    pub trigger: Trigger,
    pub actions: Vec<Action>,
}

/// An event that fired.
#[derive(Debug, Clone, PartialEq)]
pub struct Fired {
    pub name: String,
    /// When it happened: the time of a time event, the located crossing of a
    /// condition event.
    pub time: f64,
    /// The communication point where its actions took effect.
    pub at: f64,
    /// It stopped the run.
    pub stop: bool,
}

/// A resolved set action.
#[derive(Debug, Clone, Copy)]
struct SetValue {
    unit: usize,
    kind: Kind,
    vr: ValueReference,
    value: f64,
}

struct Resolved {
    name: String,
    sets: Vec<SetValue>,
    stop: bool,
}

/// A condition event being watched.
struct Watch {
    event: usize,
    test: Test<Slot>,
    last: State,
}

/// The events of a started simulation.
pub(super) struct Events {
    events: Vec<Resolved>,
    /// Unfired condition events.
    watches: Vec<Watch>,
    /// Unfired time events, latest first, so the next one is the last.
    times: Vec<(f64, usize)>,
    /// The time of the next one (infinite when there is none), tested every step.
    next_time: f64,
    fired: Vec<Fired>,
    /// Events detected whose actions are still to apply.
    due: Vec<usize>,
    /// How late a time event may be found and still be due at a communication point:
    /// rounding of the grid (start + k * step), a billionth of a step.
    slack: f64,
}

/// Resolves the events of a system: variables of conditions get read slots, targets
/// of actions are checked.
pub(super) fn resolve(
    events: Vec<Event>,
    names: &Names,
    outputs: &mut [Buffers],
    driven: &HashMap<Port, String>,
    step: f64,
) -> Result<Option<Events>> {
    if events.is_empty() {
        return Ok(None);
    }
    let mut resolved = Vec::new();
    let mut watches = Vec::new();
    let mut times = Vec::new();
    for (k, event) in events.into_iter().enumerate() {
        let in_event = |e: Error| Error::Setup(format!("event \"{}\": {e}", event.name));
        let mut sets = Vec::new();
        let mut stop = false;
        for action in &event.actions {
            match action {
                Action::Stop => stop = true,
                Action::Set { name, value } => {
                    let set = resolve_set(names, driven, name, *value).map_err(in_event)?;
                    sets.push(set);
                }
            }
        }
        match &event.trigger {
            Trigger::At(t) if t.is_finite() => times.push((*t, k)),
            Trigger::At(t) => {
                return Err(in_event(Error::Setup(format!(
                    "the time {t} is not a finite number"
                ))))
            }
            Trigger::When(c) => {
                let test = c
                    .compile(&mut |name: &str| {
                        let port = names.resolve(name)?;
                        let var = names.variable(port);
                        names.usable(port)?;
                        let kind = Kind::of(var.var_type).ok_or_else(|| Error::BadValue {
                            text: name.to_string(),
                            reason: "a condition cannot use a String variable".into(),
                        })?;
                        Ok(Leaf {
                            at: read_slot(outputs, port, var, kind),
                            held: Interpolation::of(var) == Interpolation::Hold,
                        })
                    })
                    .map_err(in_event)?;
                watches.push(Watch {
                    event: k,
                    test,
                    last: State {
                        holds: false,
                        margin: f64::NAN,
                    },
                });
            }
        }
        resolved.push(Resolved {
            name: event.name,
            sets,
            stop,
        });
    }
    // Latest first; equal times keep the order they were given in (stable sort, then
    // reversed, would swap them: sort by time descending, then index descending).
    times.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
    Ok(Some(Events {
        events: resolved,
        watches,
        next_time: next_time(&times),
        times,
        fired: Vec::new(),
        due: Vec::new(),
        slack: 1e-9 * step,
    }))
}

/// The time of the next of `times` (latest first).
fn next_time(times: &[(f64, usize)]) -> f64 {
    times.last().map_or(f64::INFINITY, |&(time, _)| time)
}

fn resolve_set(
    names: &Names,
    driven: &HashMap<Port, String>,
    name: &str,
    value: f64,
) -> Result<SetValue> {
    let (port, var, kind) = names.settable(name, "an event")?;
    let bad = |reason: String| Error::BadValue {
        text: name.to_string(),
        reason,
    };
    if let Some(by) = driven.get(&port) {
        return Err(bad(format!(
            "it is driven by {by}, which would overwrite the event's value at the next step"
        )));
    }
    if !value.is_finite() {
        return Err(bad(format!("the value {value} is not a finite number")));
    }
    Ok(SetValue {
        unit: port.unit,
        kind,
        vr: var.value_reference,
        value,
    })
}

impl Events {
    /// The events that fired so far, in order.
    pub(super) fn fired(&self) -> &[Fired] {
        &self.fired
    }

    /// At the start time, after initialization: conditions that hold already and time
    /// events at or before it fire. Returns true if one of them stops the run.
    pub(super) fn start(
        &mut self,
        t: f64,
        outputs: &mut [Buffers],
        instances: &mut [Instance<Stepping>],
    ) -> Result<bool> {
        self.detect(t, t, outputs);
        self.settle(t, outputs, instances)
    }

    /// After the step from `t0` to `t1`, the outputs read: tests the conditions and
    /// the time events, fires what is due. Returns true if an event stops the run.
    /// (Inlined into the master's out-of-line call: one call per step.)
    #[inline(always)]
    pub(super) fn after_step(
        &mut self,
        t0: f64,
        t1: f64,
        outputs: &mut [Buffers],
        instances: &mut [Instance<Stepping>],
    ) -> Result<bool> {
        if !self.detect(t0, t1, outputs) {
            return Ok(false);
        }
        self.settle(t1, outputs, instances)
    }

    /// Applies what is due at `t`, then tests the watched conditions again on the
    /// outputs after the actions, until nothing more fires (each event fires once, so
    /// this ends). True if an event stops the run.
    #[cold]
    fn settle(
        &mut self,
        t: f64,
        outputs: &mut [Buffers],
        instances: &mut [Instance<Stepping>],
    ) -> Result<bool> {
        let mut stop = false;
        while !self.due.is_empty() {
            stop |= self.apply_due(outputs, instances)?;
            self.detect(t, t, outputs);
        }
        Ok(stop)
    }

    /// Records what fired between `t0` and `t1` in `self.fired`; true if anything did.
    /// The step of every run, where nothing fires, only tests: it evaluates each
    /// watch and keeps its state, and looks at the next time event; recording what
    /// fired is [`Events::fire`], out of the step's way.
    #[inline(always)]
    fn detect(&mut self, t0: f64, t1: f64, outputs: &[Buffers]) -> bool {
        let load = |s: Slot| outputs[s.unit].get(s.kind, s.index);
        let mut fires = false;
        for w in &mut self.watches {
            let now = w.test.eval(t1, &load);
            if now.holds {
                fires = true;
                break;
            }
            w.last = now;
        }
        let time_due = self.next_time <= t1 + self.slack;
        if fires || time_due {
            self.fire(t0, t1, outputs);
        }
        !self.due.is_empty()
    }

    /// [`Events::detect`] where something fires. Every watch is tested again, on the
    /// same values, so those that did not hold keep the state they had. Those that
    /// hold fire with their crossing times, and so do the time events due.
    #[cold]
    #[inline(never)]
    fn fire(&mut self, t0: f64, t1: f64, outputs: &[Buffers]) {
        let load = |s: Slot| outputs[s.unit].get(s.kind, s.index);
        let mut k = 0;
        while k < self.watches.len() {
            let w = &mut self.watches[k];
            let now = w.test.eval(t1, &load);
            if now.holds {
                let time = if t1 > t0 {
                    w.test.crossing(t0, w.last, t1, now)
                } else {
                    t1
                };
                let event = w.event;
                self.watches.remove(k);
                self.due.push(event);
                self.fired.push(Fired {
                    name: self.events[event].name.clone(),
                    time,
                    at: t1,
                    stop: self.events[event].stop,
                });
                continue;
            }
            w.last = now;
            k += 1;
        }
        // A time event is due at the first point not before it, up to the slack.
        while let Some(&(time, event)) = self.times.last() {
            if time > t1 + self.slack {
                break;
            }
            self.times.pop();
            self.next_time = next_time(&self.times);
            self.due.push(event);
            self.fired.push(Fired {
                name: self.events[event].name.clone(),
                time,
                at: t1,
                stop: self.events[event].stop,
            });
        }
    }

    /// Applies the actions of the events just detected, in the order they were
    /// detected. Then reads again the outputs of every instance that got a new value,
    /// as outputs may depend on it directly. True if one of them stops the run.
    #[cold]
    fn apply_due(
        &mut self,
        outputs: &mut [Buffers],
        instances: &mut [Instance<Stepping>],
    ) -> Result<bool> {
        let mut stop = false;
        let mut touched = vec![false; instances.len()];
        for k in std::mem::take(&mut self.due) {
            let event = &self.events[k];
            for set in &event.sets {
                let instance = &mut instances[set.unit];
                let vr = [set.vr];
                match set.kind {
                    Kind::Real => instance.set_real(&vr, &[set.value])?,
                    // `as` saturates; the value was checked finite.
                    Kind::Integer => instance.set_integer(&vr, &[set.value.round() as i32])?,
                    Kind::Boolean => instance.set_boolean(&vr, &[i32::from(set.value != 0.0)])?,
                    Kind::Int64 => instance.set_int64(&vr, &[set.value.round() as i64])?,
                    // `resolve_set` refuses arrays (`Names::settable`).
                    Kind::RealArray => {
                        return Err(Error::Setup("an event cannot set an array".into()))
                    }
                }
                touched[set.unit] = true;
            }
            stop |= event.stop;
        }
        for (unit, _) in touched.iter().enumerate().filter(|(_, t)| **t) {
            outputs[unit].read(&mut instances[unit])?;
        }
        Ok(stop)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_events_come_out_in_order() {
        let mut events = Events {
            events: ["a", "b", "c"]
                .iter()
                .map(|n| Resolved {
                    name: n.to_string(),
                    sets: Vec::new(),
                    stop: false,
                })
                .collect(),
            watches: Vec::new(),
            times: vec![(0.3, 0), (0.1, 1), (0.1, 2)],
            next_time: 0.1,
            fired: Vec::new(),
            due: Vec::new(),
            slack: 1e-9 * 0.1,
        };
        events
            .times
            .sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
        assert!(!events.detect(0.0, 0.0, &[]));
        // 0.1 on a grid of 0.1 steps, computed as 0 + 1 * 0.1: due at the first point.
        assert!(events.detect(0.0, 0.1, &[]));
        events.due.clear();
        assert!(!events.detect(0.1, 0.2, &[]));
        // 0.30000000000000004 is 0.3 up to rounding.
        assert!(events.detect(0.2, 0.1 + 0.2, &[]));
        let order: Vec<(&str, f64)> = events
            .fired()
            .iter()
            .map(|f| (f.name.as_str(), f.at))
            .collect();
        assert_eq!(order, [("b", 0.1), ("c", 0.1), ("a", 0.1 + 0.2)]);
    }
}
