//! The row of recorded values: which buffer values make each column, and how a due
//! row is filled from the instances' output buffers at the cost of a few slice copies
//! (or none).

use super::buffers::{feeds_an_input, Buffers, Inputs, Kind, Slot};

/// The recorded values at the last row's time, and where they come from.
pub(super) struct Row {
    columns: Vec<String>,
    /// The columns that are the elements of one array: (its name, first column,
    /// number of elements), for recorders that write an array as one column.
    arrays: Vec<(String, usize, usize)>,
    /// Where the row's values come from, as runs of consecutive buffer values.
    runs: Vec<Run>,
    /// The instance whose Real output buffer starts with the recorded columns, in
    /// order, and feeds no input (one FMU recording its outputs, the usual case; the
    /// buffer may go on with values that events read). A due row is then that
    /// buffer, and `fill` swaps it with `values` rather than copying it: the
    /// swapped-in stale buffer is overwritten by the next `fmi2GetReal` (of the whole
    /// buffer) before anything reads it.
    buffer_unit: Option<usize>,
    /// The row: its first `columns.len()` values (as long as the buffer it swaps
    /// with, where it does).
    values: Vec<f64>,
}

impl Row {
    /// `slots[i]` is where column `i` comes from.
    pub(super) fn new(
        columns: Vec<String>,
        arrays: Vec<(String, usize, usize)>,
        slots: &[Slot],
        outputs: &[Buffers],
        inputs: &[Inputs],
    ) -> Row {
        let runs = Run::of(slots);
        let buffer_unit = row_is_buffer(&runs, outputs, inputs);
        let len = buffer_unit.map_or(columns.len(), |unit| outputs[unit].real.1.len());
        Row {
            values: vec![0.0; len],
            columns,
            arrays,
            runs,
            buffer_unit,
        }
    }

    pub(super) fn columns(&self) -> &[String] {
        &self.columns
    }

    pub(super) fn arrays(&self) -> &[(String, usize, usize)] {
        &self.arrays
    }

    pub(super) fn values(&self) -> &[f64] {
        &self.values[..self.columns.len()]
    }

    /// Takes the current values of the output buffers.
    #[inline(always)]
    pub(super) fn fill(&mut self, outputs: &mut [Buffers]) {
        match self.buffer_unit {
            Some(unit) => std::mem::swap(&mut self.values, &mut outputs[unit].real.1),
            None => self.copy(outputs),
        }
    }

    /// The row as slice copies, one per run; inlined into the step loop, where a
    /// call would cost as much as a short run.
    #[inline(always)]
    fn copy(&mut self, outputs: &[Buffers]) {
        for run in &self.runs {
            let row = &mut self.values[run.column..run.column + run.len];
            let buffers = &outputs[run.unit];
            let from = run.index..run.index + run.len;
            match run.kind {
                Kind::Real => row.copy_from_slice(&buffers.real.1[from]),
                Kind::Integer => {
                    for (value, &x) in row.iter_mut().zip(&buffers.integer.1[from]) {
                        *value = f64::from(x);
                    }
                }
                Kind::Boolean => {
                    for (value, &x) in row.iter_mut().zip(&buffers.boolean.1[from]) {
                        *value = f64::from(x);
                    }
                }
                Kind::Int64 => {
                    for (value, &x) in row.iter_mut().zip(&buffers.int64.1[from]) {
                        *value = x as f64;
                    }
                }
                Kind::RealArray => row.copy_from_slice(&buffers.real_arrays.1[from]),
            }
        }
    }
}

/// Recorded columns `column..column + len` are the values `index..index + len` of
/// one kind of one instance's output buffers. Outputs recorded in the order of the
/// model description are one run per instance and kind, so a row is a few slice
/// copies instead of a lookup per value.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Run {
    column: usize,
    unit: usize,
    kind: Kind,
    index: usize,
    len: usize,
}

impl Run {
    fn of(slots: &[Slot]) -> Vec<Run> {
        let mut runs: Vec<Run> = Vec::new();
        for (column, slot) in slots.iter().enumerate() {
            match runs.last_mut() {
                Some(run)
                    if run.unit == slot.unit
                        && run.kind == slot.kind
                        && run.index + run.len == slot.index =>
                {
                    run.len += 1
                }
                _ => runs.push(Run {
                    column,
                    unit: slot.unit,
                    kind: slot.kind,
                    index: slot.index,
                    len: 1,
                }),
            }
        }
        runs
    }
}

/// See `Row::buffer_unit`.
fn row_is_buffer(runs: &[Run], outputs: &[Buffers], inputs: &[Inputs]) -> Option<usize> {
    let [run] = runs else { return None };
    let starts_buffer =
        run.kind == Kind::Real && run.index == 0 && run.len <= outputs[run.unit].real.1.len();
    (starts_buffer && !feeds_an_input(inputs, run.unit)).then_some(run.unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_runs_merge_consecutive_values() {
        let slot = |unit, kind, index| Slot { unit, kind, index };
        let run = |column, unit, kind, index, len| Run {
            column,
            unit,
            kind,
            index,
            len,
        };
        let slots = [
            slot(0, Kind::Real, 0),
            slot(0, Kind::Real, 1),
            slot(0, Kind::Integer, 2),
            slot(0, Kind::Integer, 3),
            slot(1, Kind::Real, 0),
            slot(0, Kind::Real, 1),
            slot(0, Kind::Real, 5),
            slot(0, Kind::Real, 6),
        ];
        assert_eq!(
            Run::of(&slots),
            [
                run(0, 0, Kind::Real, 0, 2),
                run(2, 0, Kind::Integer, 2, 2),
                run(4, 1, Kind::Real, 0, 1),
                run(5, 0, Kind::Real, 1, 1),
                run(6, 0, Kind::Real, 5, 2),
            ]
        );
        assert!(Run::of(&[]).is_empty());
    }
}
