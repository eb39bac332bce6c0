//! A sweep's outcomes in memory while it runs: for each point whether it ran and why
//! not, and the fields it returned. The fields are cells of one flat list (field
//! number and value), not a map per point. When the sweep ends they become the rows
//! the script gets ([`Rows`], by column): each point's values with its fields.

use std::collections::{BTreeMap, HashMap};

use serde_json::Value;

use crate::call::RhaiResultOf;
use crate::records::Outcome;
use crate::rows::{Cell, Rows, RowsBuilder};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    Missing,
    Ok,
    Failed,
}

/// The cell of a value a point returned, as `rhai::serde` would make it a value.
fn json_cell(v: Value) -> Result<Cell, String> {
    Ok(match v {
        Value::Null => Cell::Unit,
        Value::Bool(b) => Cell::Bool(b),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => Cell::Int(i),
            // Above i64::MAX: a float, as rhai::serde makes it.
            (None, Some(u)) => Cell::Float(u as f64),
            (None, None) => Cell::Float(n.as_f64().unwrap_or(f64::NAN)),
        },
        other => Cell::Other(rhai::serde::to_dynamic(other).map_err(|e| e.to_string())?),
    })
}

/// The outcomes of a sweep's points, by index.
#[derive(Debug)]
pub struct Table {
    status: Vec<Status>,
    /// Where each point's cells are in `cells`: start and count.
    spans: Vec<(u32, u32)>,
    /// Field number and value of every field returned, point after point.
    cells: Vec<(u32, Cell)>,
    /// The field names, by number, in the order they first came.
    names: Vec<String>,
    numbers: HashMap<String, u32>,
    errors: BTreeMap<usize, String>,
    done: usize,
}

impl Table {
    /// A table of `points` points, none with an outcome yet.
    pub fn new(points: usize) -> Table {
        Table {
            status: vec![Status::Missing; points],
            spans: vec![(0, 0); points],
            cells: Vec::new(),
            names: Vec::new(),
            numbers: HashMap::new(),
            errors: BTreeMap::new(),
            done: 0,
        }
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.status.len()
    }

    pub fn is_empty(&self) -> bool {
        self.status.is_empty()
    }

    /// The number of points with an outcome.
    pub fn done(&self) -> usize {
        self.done
    }

    /// Whether point `index` has an outcome.
    pub fn has(&self, index: usize) -> bool {
        self.status[index] != Status::Missing
    }

    /// Whether point `index` has an outcome, and it failed.
    pub fn failed_at(&self, index: usize) -> bool {
        self.status[index] == Status::Failed
    }

    /// Forgets the outcome of point `index` (its cells stay in the list, unused).
    pub fn clear(&mut self, index: usize) {
        if self.status[index] != Status::Missing {
            self.done -= 1;
        }
        self.status[index] = Status::Missing;
        self.spans[index] = (0, 0);
        self.errors.remove(&index);
    }

    fn number(&mut self, name: &str) -> u32 {
        if let Some(&n) = self.numbers.get(name) {
            return n;
        }
        let n = self.names.len() as u32;
        self.names.push(name.to_string());
        self.numbers.insert(name.to_string(), n);
        n
    }

    /// Sets the outcome of point `index` (replacing one it had): what it returned, a
    /// map's fields each a cell, anything else the field `value`.
    pub fn set(&mut self, index: usize, outcome: Outcome) -> Result<(), String> {
        self.clear(index);
        let start = u32::try_from(self.cells.len())
            .map_err(|_| "a sweep's points returned more than 2^32 fields in all".to_string())?;
        match outcome.result {
            Some(Value::Object(fields)) => {
                for (k, v) in fields {
                    let n = self.number(&k);
                    self.cells.push((n, json_cell(v)?));
                }
            }
            Some(v) => {
                let n = self.number("value");
                self.cells.push((n, json_cell(v)?));
            }
            None => {}
        }
        self.spans[index] = (start, self.cells.len() as u32 - start);
        self.status[index] = if outcome.ok {
            Status::Ok
        } else {
            Status::Failed
        };
        if let Some(e) = outcome.error {
            self.errors.insert(index, e);
        }
        self.done += 1;
        Ok(())
    }

    /// The failed points: index and error, in index order.
    pub fn failures(&self) -> impl Iterator<Item = (usize, &str)> {
        self.status
            .iter()
            .enumerate()
            .filter(|(_, s)| **s == Status::Failed)
            .map(|(i, _)| (i, self.errors.get(&i).map_or("", String::as_str)))
    }

    /// The rows of the sweep over `points` (every point has an outcome): a point's
    /// values, then what it returned (a map's fields, else `value`), then `ok` and,
    /// for a failed point, `error`. A point's values are as its record holds them: a
    /// value JSON does not keep (NaN, a char) as read back. They are not checked
    /// against the rows' size limit, so that they can be saved first.
    pub fn into_rows(mut self, points: &Rows) -> RhaiResultOf<Rows> {
        let mut rows = RowsBuilder::unchecked("sweep");
        for i in 0..points.len() {
            for (k, cell) in points.fields(i) {
                let cell = match cell {
                    Cell::Float(x) if !x.is_finite() => Cell::Unit,
                    // A point's numbers, bools and () are cells of their own: of
                    // the rest, JSON gives back only a string as it is.
                    Cell::Other(v) if !v.is_string() => {
                        Cell::of(rhai::serde::to_dynamic(crate::call::to_json(&v)?)?)
                    }
                    cell => cell,
                };
                rows.set(k, cell);
            }
            let (start, count) = self.spans[i];
            for (n, cell) in &self.cells[start as usize..(start + count) as usize] {
                rows.set(&self.names[*n as usize], cell.clone());
            }
            rows.set("ok", Cell::Bool(self.status[i] == Status::Ok));
            if let Some(e) = self.errors.remove(&i) {
                rows.set("error", Cell::Other(e.into()));
            }
            rows.end_row()?;
        }
        Ok(rows.finish())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rhai::{Array, Dynamic, Map};
    use serde_json::json;

    fn point(x: Dynamic) -> Dynamic {
        let mut m = Map::new();
        m.insert("x".into(), x);
        m.into()
    }

    #[test]
    fn rows_are_the_points_with_their_fields_as_records_make_them() {
        let mut t = Table::new(4);
        let ok = |v: Value| Outcome::new(Ok(v), 0.1);
        t.set(
            0,
            ok(json!({ "y": 2.5, "n": 3, "big": u64::MAX, "s": "a", "none": null })),
        )
        .unwrap();
        t.set(1, Outcome::new(Err("boom".into()), 0.1)).unwrap();
        t.set(2, ok(json!([1, 2]))).unwrap();
        // A later outcome of a point replaces the earlier one.
        t.set(3, Outcome::new(Err("first try".into()), 0.1))
            .unwrap();
        t.set(3, ok(json!({ "y": -1.0 }))).unwrap();
        assert_eq!((t.done(), t.len()), (4, 4));
        assert_eq!(t.failures().collect::<Vec<_>>(), [(1, "boom")]);
        let points: Array = vec![
            point(Dynamic::from_float(0.5)),
            point(Dynamic::from_int(7)),
            point(Dynamic::from_float(f64::NAN)),
            point(Dynamic::from_char('c')),
        ];
        // The rows as the records' JSON makes them through rhai::serde, field by field.
        let via_json = |p: &Dynamic, outcome: Value, ok: bool, error: Option<&str>| {
            let mut row: Map = rhai::serde::to_dynamic(crate::call::to_json(p).unwrap())
                .unwrap()
                .cast();
            match outcome {
                Value::Object(fields) => {
                    for (k, v) in fields {
                        row.insert(k.as_str().into(), rhai::serde::to_dynamic(v).unwrap());
                    }
                }
                Value::Null => {}
                v => {
                    row.insert("value".into(), rhai::serde::to_dynamic(v).unwrap());
                }
            }
            row.insert("ok".into(), ok.into());
            if let Some(e) = error {
                row.insert("error".into(), e.into());
            }
            format!("{row:?}")
        };
        let expected = [
            via_json(
                &points[0],
                json!({ "y": 2.5, "n": 3, "big": u64::MAX, "s": "a", "none": null }),
                true,
                None,
            ),
            via_json(&points[1], Value::Null, false, Some("boom")),
            via_json(&points[2], json!([1, 2]), true, None),
            via_json(&points[3], json!({ "y": -1.0 }), true, None),
        ];
        let rows = t
            .into_rows(&Rows::from_maps("test", &points).unwrap())
            .unwrap();
        let got: Vec<String> = (0..rows.len())
            .map(|i| format!("{:?}", rows.row(i)))
            .collect();
        assert_eq!(got, expected);
        // And the kinds: an integer stays one, u64::MAX is a float, NaN is ().
        let r0 = rows.row(0);
        assert!(r0["n"].is_int() && r0["big"].is_float() && r0["none"].is_unit());
        assert!(rows.row(2)["x"].is_unit(), "NaN is null in JSON");
        assert!(rows.row(3)["x"].is_string(), "a char is a string in JSON");
    }
}
