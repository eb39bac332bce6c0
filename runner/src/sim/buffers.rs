//! The value buffers of each instance: what the master reads from it and writes to
//! it, one vector per kind, so that a whole exchange is at most three FMI calls.

use std::collections::HashMap;

use crate::error::Result;
use crate::input::Signal;
use crate::instance::{Instance, Readable, ValueReference};
use crate::model::{VarType, Variable};

/// A slot for `var` of `port`'s instance among its output buffers' reads (the one
/// it has if it is read already).
pub(super) fn read_slot(outputs: &mut [Buffers], port: Port, var: &Variable, kind: Kind) -> Slot {
    Slot {
        unit: port.unit,
        kind,
        index: outputs[port.unit].slot(kind, var.value_reference),
    }
}

/// A variable of one instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct Port {
    pub(super) unit: usize,
    /// The index into the instance's `<ModelVariables>`.
    pub(super) var: usize,
}

/// The kinds of get/set calls that carry numbers: FMI 2.0 has the first three (its
/// enumerations are Integers), FMI 3.0 adds Int64 (its enumerations).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum Kind {
    Real,
    Integer,
    Boolean,
    Int64,
    /// The elements of FMI 3.0 Float64 arrays of fixed size (recorded only).
    RealArray,
}

impl Kind {
    pub(super) fn of(ty: VarType) -> Option<Kind> {
        match ty {
            VarType::Float64 => Some(Kind::Real),
            VarType::Int32 => Some(Kind::Integer),
            VarType::Int64 => Some(Kind::Int64),
            VarType::Boolean => Some(Kind::Boolean),
            VarType::String | VarType::Unsupported => None,
        }
    }
}

/// A value in one of the per-instance buffers.
#[derive(Debug, Clone, Copy)]
pub(super) struct Slot {
    pub(super) unit: usize,
    pub(super) kind: Kind,
    pub(super) index: usize,
}

/// Value references and values of one instance, one vector per kind, so that reading
/// or writing all of them is at most one FMI call per kind.
#[derive(Debug, Default)]
pub(super) struct Buffers {
    pub(super) real: (Vec<ValueReference>, Vec<f64>),
    pub(super) integer: (Vec<ValueReference>, Vec<i32>),
    pub(super) boolean: (Vec<ValueReference>, Vec<i32>),
    pub(super) int64: (Vec<ValueReference>, Vec<i64>),
    /// Float64 arrays: each value reference once, the elements of all of them one
    /// after the other (read in one call, as FMI 3.0 allows).
    pub(super) real_arrays: (Vec<ValueReference>, Vec<f64>),
    /// Where each value reference already is, so that a variable is read once.
    pub(super) index: HashMap<(Kind, ValueReference), usize>,
    /// Whether the buffers hold Reals only (the usual FMU): then a read or write is
    /// one test and one call, however many kinds there are.
    only_real: bool,
}

impl Buffers {
    pub(super) fn slot(&mut self, kind: Kind, vr: ValueReference) -> usize {
        if let Some(&i) = self.index.get(&(kind, vr)) {
            return i;
        }
        let i = match kind {
            Kind::Real => push(&mut self.real, vr, 0.0),
            Kind::Integer => push(&mut self.integer, vr, 0),
            Kind::Boolean => push(&mut self.boolean, vr, 0),
            Kind::Int64 => push(&mut self.int64, vr, 0),
            Kind::RealArray => return self.array_slot(vr, 1),
        };
        self.index.insert((kind, vr), i);
        self.update_only_real();
        i
    }

    /// The index of the first of the `n` elements of the Float64 array `vr`.
    pub(super) fn array_slot(&mut self, vr: ValueReference, n: usize) -> usize {
        if let Some(&i) = self.index.get(&(Kind::RealArray, vr)) {
            return i;
        }
        let i = self.real_arrays.1.len();
        self.real_arrays.0.push(vr);
        self.real_arrays.1.resize(i + n, 0.0);
        self.index.insert((Kind::RealArray, vr), i);
        self.update_only_real();
        i
    }

    fn update_only_real(&mut self) {
        self.only_real = self.integer.0.is_empty()
            && self.boolean.0.is_empty()
            && self.int64.0.is_empty()
            && self.real_arrays.0.is_empty();
    }

    #[inline]
    pub(super) fn get(&self, kind: Kind, index: usize) -> f64 {
        match kind {
            Kind::Real => self.real.1[index],
            Kind::Integer => f64::from(self.integer.1[index]),
            Kind::Boolean => f64::from(self.boolean.1[index]),
            // Exact up to 2^53, as a number in a row or a condition is an f64.
            Kind::Int64 => self.int64.1[index] as f64,
            Kind::RealArray => self.real_arrays.1[index],
        }
    }

    #[inline]
    pub(super) fn put(&mut self, kind: Kind, index: usize, v: f64) {
        match kind {
            Kind::Real => self.real.1[index] = v,
            // `as` saturates, and an i32 carried in an f64 comes back exactly.
            Kind::Integer => self.integer.1[index] = v.round() as i32,
            Kind::Boolean => self.boolean.1[index] = i32::from(v != 0.0),
            Kind::Int64 => self.int64.1[index] = v.round() as i64,
            Kind::RealArray => self.real_arrays.1[index] = v,
        }
    }

    /// Inlined into the step loop, with the getters: the call would cost more than
    /// the checks.
    #[inline(always)]
    pub(super) fn read<S: Readable>(&mut self, instance: &mut Instance<S>) -> Result<()> {
        if self.only_real {
            return instance.get_real(&self.real.0, &mut self.real.1);
        }
        if !self.real.0.is_empty() {
            instance.get_real(&self.real.0, &mut self.real.1)?;
        }
        if !self.integer.0.is_empty() {
            instance.get_integer(&self.integer.0, &mut self.integer.1)?;
        }
        if !self.boolean.0.is_empty() {
            instance.get_boolean(&self.boolean.0, &mut self.boolean.1)?;
        }
        if !self.int64.0.is_empty() {
            instance.get_int64(&self.int64.0, &mut self.int64.1)?;
        }
        if !self.real_arrays.0.is_empty() {
            instance.get_real_arrays(&self.real_arrays.0, &mut self.real_arrays.1)?;
        }
        Ok(())
    }

    /// Inlined into the master's one out-of-line call per instance that writes
    /// inputs, with `Inputs::fill`.
    #[inline(always)]
    pub(super) fn write<S>(&self, instance: &mut Instance<S>) -> Result<()> {
        if self.only_real {
            return instance.set_real(&self.real.0, &self.real.1);
        }
        if !self.real.0.is_empty() {
            instance.set_real(&self.real.0, &self.real.1)?;
        }
        if !self.integer.0.is_empty() {
            instance.set_integer(&self.integer.0, &self.integer.1)?;
        }
        if !self.boolean.0.is_empty() {
            instance.set_boolean(&self.boolean.0, &self.boolean.1)?;
        }
        if !self.int64.0.is_empty() {
            instance.set_int64(&self.int64.0, &self.int64.1)?;
        }
        Ok(())
    }
}

fn push<T>(buffer: &mut (Vec<ValueReference>, Vec<T>), vr: ValueReference, zero: T) -> usize {
    buffer.0.push(vr);
    buffer.1.push(zero);
    buffer.0.len() - 1
}

/// Where an input's value comes from.
#[derive(Debug, Clone, Copy)]
pub(super) enum Source {
    Output(Slot),
    External(usize),
}

/// Whether an output of `unit` is an input of some instance (itself included).
pub(super) fn feeds_an_input(inputs: &[Inputs], unit: usize) -> bool {
    inputs.iter().any(|i| {
        i.sources
            .iter()
            .any(|&(_, _, source)| matches!(source, Source::Output(s) if s.unit == unit))
    })
}

/// The inputs of one instance: the values to write and where each comes from.
#[derive(Debug, Default)]
pub(super) struct Inputs {
    pub(super) buffers: Buffers,
    /// (kind, index into `buffers`, source)
    pub(super) sources: Vec<(Kind, usize, Source)>,
    /// The same sources as (unit, index into its Reals, index into `buffers.real`),
    /// when every one is a Real output feeding a Real input (the usual system): then
    /// a fill is plain copies, without the per-kind dispatch.
    real_links: Option<Vec<(usize, usize, usize)>>,
}

impl Inputs {
    pub(super) fn push(&mut self, kind: Kind, index: usize, source: Source) {
        self.sources.push((kind, index, source));
        self.real_links = self
            .sources
            .iter()
            .map(|&(kind, index, source)| match source {
                Source::Output(s) if kind == Kind::Real && s.kind == Kind::Real => {
                    Some((s.unit, s.index, index))
                }
                _ => None,
            })
            .collect();
    }

    #[inline(always)]
    pub(super) fn fill(&mut self, outputs: &[Buffers], signals: &mut [Signal], t: f64) {
        if let Some(links) = &self.real_links {
            let real = &mut self.buffers.real.1;
            for &(unit, from, to) in links {
                real[to] = outputs[unit].real.1[from];
            }
            return;
        }
        for &(kind, index, source) in &self.sources {
            let v = match source {
                // Exact, as an i64 beyond 2^53 would not survive the f64 below.
                Source::Output(s) if kind == Kind::Int64 && s.kind == Kind::Int64 => {
                    self.buffers.int64.1[index] = outputs[s.unit].int64.1[s.index];
                    continue;
                }
                Source::Output(s) => outputs[s.unit].get(s.kind, s.index),
                Source::External(k) => signals[k].at(t),
            };
            self.buffers.put(kind, index, v);
        }
    }
}
