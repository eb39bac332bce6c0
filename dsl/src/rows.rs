//! Rows of named values, as `grid`, the sampling designs and sweeps give them to a
//! script. They are held by column (a number in 8 bytes, a bool in 1, anything else a
//! cell), not a map per row: a million rows take megabytes, not half a gigabyte.
//! A row a script reads (`rows[i]`, `for r in rows`) is a map made when it is read.
//!
//! Rows are read-only: assigning into one is an error, never a change that is lost.
//! Rhai's data-size limits do not look inside a custom type, so [`RowsBuilder`] keeps
//! [`MAX_ROWS_CELLS`] itself.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use rhai::{
    Array, Dynamic, Engine, EvalAltResult, FnPtr, ImmutableString, Map, NativeCallContext, Position,
};

use serde_json::Value;

use crate::call::{describe_type, fail, RhaiResultOf};
use crate::limits::{MAX_LIVE_ROWS_CELLS, MAX_ROWS_CELLS};

/// A value of a row, as compact as its kind allows.
#[derive(Debug, Clone)]
pub enum Cell {
    Unit,
    Int(i64),
    Float(f64),
    Bool(bool),
    /// Anything else: a string, an array, a map.
    Other(Dynamic),
}

impl Cell {
    /// The cell of a value; [`Cell::to_dynamic`] gives it back.
    pub fn of(value: Dynamic) -> Cell {
        let value = value.flatten();
        if let Ok(x) = value.as_float() {
            Cell::Float(x)
        } else if let Ok(i) = value.as_int() {
            Cell::Int(i)
        } else if let Ok(b) = value.as_bool() {
            Cell::Bool(b)
        } else if value.is_unit() {
            Cell::Unit
        } else {
            Cell::Other(value)
        }
    }

    pub fn to_dynamic(&self) -> Dynamic {
        match self {
            Cell::Unit => Dynamic::UNIT,
            Cell::Int(i) => Dynamic::from_int(*i),
            Cell::Float(x) => Dynamic::from_float(*x),
            Cell::Bool(b) => Dynamic::from_bool(*b),
            Cell::Other(v) => v.clone(),
        }
    }
}

/// The items of the arrays and maps inside `value`, at every depth.
fn nested_items(value: &Dynamic) -> usize {
    if let Some(a) = value.read_lock::<Array>() {
        a.iter().map(|v| 1 + nested_items(v)).sum()
    } else if let Some(m) = value.read_lock::<Map>() {
        m.values().map(|v| 1 + nested_items(v)).sum()
    } else {
        0
    }
}

/// A column's values: numbers and bools unboxed, anything else as cells.
#[derive(Debug, Clone)]
enum Values {
    Float(Vec<f64>),
    Int(Vec<i64>),
    Bool(Vec<bool>),
    Cells(Vec<Cell>),
}

impl Values {
    /// No values yet, of the kind that holds `cell`.
    fn for_cell(cell: &Cell) -> Values {
        match cell {
            Cell::Float(_) => Values::Float(Vec::new()),
            Cell::Int(_) => Values::Int(Vec::new()),
            Cell::Bool(_) => Values::Bool(Vec::new()),
            Cell::Unit | Cell::Other(_) => Values::Cells(Vec::new()),
        }
    }

    fn len(&self) -> usize {
        match self {
            Values::Float(v) => v.len(),
            Values::Int(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::Cells(v) => v.len(),
        }
    }

    fn get(&self, i: usize) -> Cell {
        match self {
            Values::Float(v) => Cell::Float(v[i]),
            Values::Int(v) => Cell::Int(v[i]),
            Values::Bool(v) => Cell::Bool(v[i]),
            Values::Cells(v) => v[i].clone(),
        }
    }

    /// What stands in a row without the field.
    fn filler(&self) -> Cell {
        match self {
            Values::Float(_) => Cell::Float(0.0),
            Values::Int(_) => Cell::Int(0),
            Values::Bool(_) => Cell::Bool(false),
            Values::Cells(_) => Cell::Unit,
        }
    }

    /// Appends `cell`; a cell of another kind turns the column into cells.
    fn push(&mut self, cell: Cell) {
        let fits = matches!(
            (&*self, &cell),
            (Values::Float(_), Cell::Float(_))
                | (Values::Int(_), Cell::Int(_))
                | (Values::Bool(_), Cell::Bool(_))
                | (Values::Cells(_), _)
        );
        if !fits {
            *self = Values::Cells((0..self.len()).map(|i| self.get(i)).collect());
        }
        match (self, cell) {
            (Values::Float(v), Cell::Float(x)) => v.push(x),
            (Values::Int(v), Cell::Int(x)) => v.push(x),
            (Values::Bool(v), Cell::Bool(x)) => v.push(x),
            (Values::Cells(v), c) => v.push(c),
            // Made to fit above.
            _ => {}
        }
    }

    fn pop(&mut self) {
        match self {
            Values::Float(v) => drop(v.pop()),
            Values::Int(v) => drop(v.pop()),
            Values::Bool(v) => drop(v.pop()),
            Values::Cells(v) => drop(v.pop()),
        }
    }
}

/// One field of every row.
#[derive(Debug, Clone)]
struct Column {
    name: ImmutableString,
    values: Values,
    /// Which rows have the field; `None` while all of them do.
    present: Option<Vec<bool>>,
}

impl Column {
    fn len(&self) -> usize {
        self.values.len()
    }

    fn push(&mut self, cell: Option<Cell>) {
        let before = self.len();
        match cell {
            Some(cell) => {
                self.values.push(cell);
                if let Some(p) = &mut self.present {
                    p.push(true);
                }
            }
            None => {
                self.values.push(self.values.filler());
                self.present
                    .get_or_insert_with(|| vec![true; before])
                    .push(false);
            }
        }
    }

    fn pop(&mut self) {
        self.values.pop();
        if let Some(p) = &mut self.present {
            p.pop();
        }
    }

    fn cell(&self, row: usize) -> Option<Cell> {
        self.present
            .as_ref()
            .is_none_or(|p| p[row])
            .then(|| self.values.get(row))
    }
}

#[derive(Debug, Default)]
struct Held {
    len: usize,
    /// The items of the arrays and maps in its cells.
    nested: usize,
    /// Sorted by name, as a map's keys are.
    columns: Vec<Column>,
    /// What it added to [`LIVE`], and takes back when dropped.
    counted: usize,
}

/// The values of every [`Held`] alive in this process, against
/// [`MAX_LIVE_ROWS_CELLS`].
static LIVE: AtomicUsize = AtomicUsize::new(0);

impl Held {
    /// The values it counts against the limits.
    fn cells(&self) -> usize {
        self.len
            .saturating_mul(self.columns.len())
            .saturating_add(self.nested)
    }
}

impl Drop for Held {
    fn drop(&mut self) {
        LIVE.fetch_sub(self.counted, Ordering::Relaxed);
    }
}

/// Why rows of `cells` values more would pass [`MAX_LIVE_ROWS_CELLS`], if they would.
fn live_error(what: &str, cells: usize) -> Option<String> {
    let live = LIVE.load(Ordering::Relaxed);
    (live.saturating_add(cells) > MAX_LIVE_ROWS_CELLS).then(|| {
        format!(
            "{what}: {cells} values more would pass the {MAX_LIVE_ROWS_CELLS} values that all the rows of a run may hold together (MAX_LIVE_ROWS_CELLS; {live} are held)"
        )
    })
}

/// Rows held by column; cloning one shares its columns.
#[derive(Debug, Clone, Default)]
pub struct Rows(Arc<Held>);

/// Refuses `rows` rows of `fields` fields whose arrays and maps hold `nested` items
/// when they pass [`MAX_ROWS_CELLS`].
pub fn check_size(what: &str, rows: usize, fields: usize, nested: usize) -> RhaiResultOf<()> {
    check_within(what, rows, fields, nested, MAX_ROWS_CELLS)
}

fn check_within(
    what: &str,
    rows: usize,
    fields: usize,
    nested: usize,
    limit: usize,
) -> RhaiResultOf<()> {
    match size_error(what, rows, fields, nested, limit) {
        None => Ok(()),
        Some(e) => Err(fail(e)),
    }
}

fn size_error(
    what: &str,
    rows: usize,
    fields: usize,
    nested: usize,
    limit: usize,
) -> Option<String> {
    let cells = rows.checked_mul(fields).and_then(|c| c.checked_add(nested));
    if cells.is_some_and(|c| c <= limit) {
        return None;
    }
    let inside = match nested {
        0 => String::new(),
        n => format!(" (and {n} items of arrays and maps in them)"),
    };
    Some(format!(
        "{what}: {rows} rows of {fields} fields{inside} are more than the {limit} values a script's rows may hold (MAX_ROWS_CELLS)"
    ))
}

/// Makes rows one at a time.
pub struct RowsBuilder {
    what: String,
    len: usize,
    columns: Vec<Column>,
    numbers: HashMap<String, usize>,
    nested: usize,
    /// [`MAX_ROWS_CELLS`]; smaller in tests.
    limit: usize,
}

impl RowsBuilder {
    /// No rows yet; `what` names the script function in a size error.
    pub fn new(what: &str) -> RowsBuilder {
        RowsBuilder {
            what: what.to_string(),
            len: 0,
            columns: Vec::new(),
            numbers: HashMap::new(),
            nested: 0,
            limit: MAX_ROWS_CELLS,
        }
    }

    /// No rows yet, and no limit while they are made: for values in memory already (a
    /// sweep's outcomes), whose rows [`Rows::size_error`] checks once they are saved.
    pub fn unchecked(what: &str) -> RowsBuilder {
        RowsBuilder {
            limit: usize::MAX,
            ..RowsBuilder::new(what)
        }
    }

    /// Sets field `name` of the row being made, replacing a value set before.
    pub fn set(&mut self, name: &str, cell: Cell) {
        if let Cell::Other(v) = &cell {
            self.nested += nested_items(v);
        }
        let row = self.len;
        if let Some(&n) = self.numbers.get(name) {
            let column = &mut self.columns[n];
            if column.len() > row {
                column.pop();
            }
            column.push(Some(cell));
            return;
        }
        let mut column = Column {
            name: name.into(),
            values: Values::for_cell(&cell),
            present: None,
        };
        for _ in 0..row {
            column.push(None);
        }
        column.push(Some(cell));
        self.numbers.insert(name.to_string(), self.columns.len());
        self.columns.push(column);
    }

    /// Ends the row being made: the fields not set are missing from it.
    pub fn end_row(&mut self) -> RhaiResultOf<()> {
        for column in &mut self.columns {
            if column.len() == self.len {
                column.push(None);
            }
        }
        self.len += 1;
        check_within(
            &self.what,
            self.len,
            self.columns.len(),
            self.nested,
            self.limit,
        )?;
        let cells = self.len * self.columns.len() + self.nested;
        match live_error(&self.what, cells) {
            Some(e) if self.limit != usize::MAX => Err(fail(e)),
            _ => Ok(()),
        }
    }

    pub fn finish(mut self) -> Rows {
        self.columns
            .sort_by(|a, b| a.name.as_str().cmp(b.name.as_str()));
        let mut held = Held {
            len: self.len,
            nested: self.nested,
            columns: self.columns,
            counted: 0,
        };
        held.counted = held.cells();
        LIVE.fetch_add(held.counted, Ordering::Relaxed);
        Rows(Arc::new(held))
    }
}

impl Rows {
    /// The rows of an array of maps; `what` names the script function in an error.
    pub fn from_maps(what: &str, maps: &Array) -> RhaiResultOf<Rows> {
        let mut rows = RowsBuilder::new(what);
        for (i, item) in maps.iter().enumerate() {
            let map = item.read_lock::<Map>().ok_or_else(|| {
                fail(format!(
                    "{what}: row {i} is {}; rows are maps",
                    describe_type(item)
                ))
            })?;
            for (k, v) in map.iter() {
                rows.set(k, Cell::of(v.clone()));
            }
            drop(map);
            rows.end_row()?;
        }
        Ok(rows.finish())
    }

    /// The rows of `value`: rows, or an array of maps.
    pub fn of(what: &str, value: &Dynamic) -> RhaiResultOf<Rows> {
        if let Some(rows) = value.read_lock::<Rows>() {
            return Ok(rows.clone());
        }
        match value.read_lock::<Array>() {
            Some(maps) => Rows::from_maps(what, &maps),
            None => Err(fail(format!(
                "{what}: rows are an array of maps or the rows of grid(), sample() or sweep(), not {}",
                describe_type(value)
            ))),
        }
    }

    pub fn len(&self) -> usize {
        self.0.len
    }

    /// Why the rows are more than [`MAX_ROWS_CELLS`], or with the other rows alive
    /// more than [`MAX_LIVE_ROWS_CELLS`], if they are.
    pub fn size_error(&self, what: &str) -> Option<String> {
        let held = &self.0;
        size_error(
            what,
            held.len,
            held.columns.len(),
            held.nested,
            MAX_ROWS_CELLS,
        )
        .or_else(|| live_error(what, 0))
    }

    pub fn is_empty(&self) -> bool {
        self.0.len == 0
    }

    /// The field names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.0.columns.iter().map(|c| c.name.as_str())
    }

    fn column_named(&self, name: &str) -> Option<&Column> {
        let columns = &self.0.columns;
        columns
            .binary_search_by(|c| c.name.as_str().cmp(name))
            .ok()
            .map(|i| &columns[i])
    }

    /// Field `name` of row `row`, if the row has it.
    pub fn get(&self, row: usize, name: &str) -> Option<Dynamic> {
        self.column_named(name)?.cell(row).map(|c| c.to_dynamic())
    }

    /// The fields of row `row`, in name order.
    pub fn fields(&self, row: usize) -> impl Iterator<Item = (&ImmutableString, Cell)> {
        self.0
            .columns
            .iter()
            .filter_map(move |c| c.cell(row).map(|cell| (&c.name, cell)))
    }

    /// Row `row` as a map.
    pub fn row(&self, row: usize) -> Map {
        self.fields(row)
            .map(|(k, cell)| (k.as_str().into(), cell.to_dynamic()))
            .collect()
    }

    /// Every row as a map.
    pub fn to_maps(&self) -> Array {
        (0..self.len()).map(|i| self.row(i).into()).collect()
    }

    /// The rows at `indices`, in their order.
    fn select(&self, what: &str, indices: impl IntoIterator<Item = usize>) -> RhaiResultOf<Rows> {
        let mut rows = RowsBuilder::new(what);
        self.copy_into(&mut rows, indices)?;
        Ok(rows.finish())
    }

    /// Appends the rows at `indices` to `rows`.
    fn copy_into(
        &self,
        rows: &mut RowsBuilder,
        indices: impl IntoIterator<Item = usize>,
    ) -> RhaiResultOf<()> {
        for i in indices {
            for (k, cell) in self.fields(i) {
                rows.set(k, cell);
            }
            rows.end_row()?;
        }
        Ok(())
    }

    /// The index of `index` (negative: from the end), as an array's.
    fn index(&self, index: i64) -> RhaiResultOf<usize> {
        let len = self.len();
        let at = if index < 0 {
            i64::try_from(len).ok().map(|n| n + index)
        } else {
            Some(index)
        };
        match at.and_then(|i| usize::try_from(i).ok()) {
            Some(i) if i < len => Ok(i),
            _ => Err(Box::new(EvalAltResult::ErrorArrayBounds(
                len,
                index,
                Position::NONE,
            ))),
        }
    }

    /// `len` rows from `start` (negative: from the end), as an array's `extract`.
    fn extract(&self, start: i64, len: i64) -> RhaiResultOf<Rows> {
        let n = self.len();
        let from = if start < 0 {
            n.saturating_sub(usize::try_from(start.unsigned_abs()).unwrap_or(usize::MAX))
        } else {
            usize::try_from(start).unwrap_or(usize::MAX).min(n)
        };
        let count = usize::try_from(len.max(0))
            .unwrap_or(usize::MAX)
            .min(n - from);
        self.select("extract", from..from + count)
    }

    /// Field `key` of every row; `()` where a failed sweep point has none.
    pub fn column(&self, key: &str) -> RhaiResultOf<Array> {
        let column = self.column_named(key);
        let ok = self.column_named("ok");
        (0..self.len())
            .map(|i| {
                if let Some(cell) = column.and_then(|c| c.cell(i)) {
                    return Ok(cell.to_dynamic());
                }
                // A failed sweep point keeps its place, without a value.
                if matches!(ok.and_then(|c| c.cell(i)), Some(Cell::Bool(false))) {
                    return Ok(Dynamic::UNIT);
                }
                Err(no_field(i, key, self.fields(i).map(|(k, _)| k.as_str())))
            })
            .collect()
    }
}

/// `column(maps, key)` of an array of maps, read in place.
fn column_of_maps(maps: &Array, key: &str) -> RhaiResultOf<Array> {
    maps.iter()
        .enumerate()
        .map(|(i, item)| {
            let map = item.read_lock::<Map>().ok_or_else(|| {
                fail(format!(
                    "column: row {i} is {}; rows are maps",
                    describe_type(item)
                ))
            })?;
            if let Some(v) = map.get(key) {
                return Ok(v.clone());
            }
            // A failed sweep point keeps its place, without a value.
            if map.get("ok").and_then(|ok| ok.as_bool().ok()) == Some(false) {
                return Ok(Dynamic::UNIT);
            }
            Err(no_field(i, key, map.keys().map(|k| k.as_str())))
        })
        .collect()
}

/// Row `i` has no field `key`, of the fields `keys`.
fn no_field<'a>(i: usize, key: &str, keys: impl Iterator<Item = &'a str>) -> Box<EvalAltResult> {
    let keys: Vec<&str> = keys.collect();
    let hint = runner::suggest::nearest(key, keys.iter().copied())
        .map(|s| format!("; did you mean \"{s}\"?"))
        .unwrap_or_default();
    fail(format!(
        "column: row {i} has no field \"{key}\"{hint} (it has: {})",
        keys.join(", ")
    ))
}

/// The rows of `rows`, as maps, one at a time.
pub struct RowsIter {
    rows: Rows,
    next: usize,
}

impl Iterator for RowsIter {
    type Item = Map;

    fn next(&mut self) -> Option<Map> {
        let i = self.next;
        (i < self.rows.len()).then(|| {
            self.next += 1;
            self.rows.row(i)
        })
    }
}

impl IntoIterator for Rows {
    type Item = Map;
    type IntoIter = RowsIter;

    fn into_iter(self) -> RowsIter {
        RowsIter {
            rows: self,
            next: 0,
        }
    }
}

/// A Rhai value as JSON (numbers, strings, bools, arrays and maps of them), rows
/// inside it as arrays of maps.
pub fn to_json(value: &Dynamic) -> RhaiResultOf<Value> {
    crate::call::to_json(value).or_else(|e| match plain(value) {
        Some(v) => crate::call::to_json(&v),
        None => Err(e),
    })
}

/// `value` with every set of rows in it as the array of its maps; `None` if it holds
/// none.
fn plain(value: &Dynamic) -> Option<Dynamic> {
    if let Some(rows) = value.read_lock::<Rows>() {
        return Some(rows.to_maps().into());
    }
    if let Some(items) = value.read_lock::<Array>() {
        let mut changed = false;
        let items: Array = items
            .iter()
            .map(|v| {
                plain(v).map_or_else(
                    || v.clone(),
                    |p| {
                        changed = true;
                        p
                    },
                )
            })
            .collect();
        return changed.then(|| items.into());
    }
    if let Some(map) = value.read_lock::<Map>() {
        let mut changed = false;
        let map: Map = map
            .iter()
            .map(|(k, v)| {
                let v = plain(v).map_or_else(
                    || v.clone(),
                    |p| {
                        changed = true;
                        p
                    },
                );
                (k.clone(), v)
            })
            .collect();
        return changed.then(|| map.into());
    }
    None
}

/// `f(row)` for a row, as an array's `filter`, `map`, `all` and `some` call it.
fn call(ncc: &NativeCallContext, f: &FnPtr, rows: &Rows, i: usize) -> RhaiResultOf<Dynamic> {
    f.call_within_context(ncc, (rows.row(i),))
}

/// Whether `f` holds for row `i`: a result that is not `true` does not.
fn holds(ncc: &NativeCallContext, f: &FnPtr, rows: &Rows, i: usize) -> RhaiResultOf<bool> {
    Ok(call(ncc, f, rows, i)?.as_bool().unwrap_or(false))
}

fn equal(ncc: &NativeCallContext, a: &Rows, b: &Rows) -> RhaiResultOf<bool> {
    if a.len() != b.len() {
        return Ok(false);
    }
    for i in 0..a.len() {
        if !ncc.call_native_fn::<bool>("==", (a.row(i), b.row(i)))? {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Registers the type, its array-like functions and `column`.
pub fn register(engine: &mut Engine) {
    engine
        .register_type_with_name::<Rows>("Rows")
        .register_iterator::<Rows>()
        .register_fn("len", |r: &mut Rows| r.len() as i64)
        .register_fn("is_empty", |r: &mut Rows| r.is_empty())
        .register_indexer_get(|r: &mut Rows, index: i64| -> RhaiResultOf<Map> {
            Ok(r.row(r.index(index)?))
        })
        // Without a setter, Rhai would change a copy of the row and drop it. Rhai
        // also calls it after a method that only reads (`rows[0].keys()`): the
        // same row back is no change.
        .register_indexer_set(
            |r: &mut Rows, index: i64, value: Dynamic| -> RhaiResultOf<()> {
                let row = Dynamic::from_map(r.row(r.index(index)?));
                // Debug text compares NaN equal to itself and 1 unequal to 1.0.
                if format!("{value:?}") == format!("{row:?}") {
                    return Ok(());
                }
                Err(fail(format!(
                    "rows[{index}] cannot be changed: rows are read-only; make changed rows with rows.map(|r| r + #{{ ... }}), or an array of maps with rows.to_array()"
                )))
            },
        )
        .register_fn("to_array", |r: &mut Rows| r.to_maps())
        .register_fn("+", |a: Rows, b: Rows| -> RhaiResultOf<Rows> {
            let mut rows = RowsBuilder::new("+");
            a.copy_into(&mut rows, 0..a.len())?;
            b.copy_into(&mut rows, 0..b.len())?;
            Ok(rows.finish())
        })
        .register_fn("==", |ncc: NativeCallContext, a: &mut Rows, b: Rows| {
            equal(&ncc, a, &b)
        })
        .register_fn("!=", |ncc: NativeCallContext, a: &mut Rows, b: Rows| {
            equal(&ncc, a, &b).map(|e| !e)
        })
        // Rhai answers false for == of two types it has no function for.
        .register_fn("==", |ncc: NativeCallContext, a: &mut Rows, b: Array| {
            ncc.call_native_fn::<bool>("==", (a.to_maps(), b))
        })
        .register_fn("!=", |ncc: NativeCallContext, a: &mut Rows, b: Array| {
            ncc.call_native_fn::<bool>("!=", (a.to_maps(), b))
        })
        .register_fn("==", |ncc: NativeCallContext, a: &mut Array, b: Rows| {
            ncc.call_native_fn::<bool>("==", (a.clone(), b.to_maps()))
        })
        .register_fn("!=", |ncc: NativeCallContext, a: &mut Array, b: Rows| {
            ncc.call_native_fn::<bool>("!=", (a.clone(), b.to_maps()))
        })
        .register_fn(
            "filter",
            |ncc: NativeCallContext, r: &mut Rows, f: FnPtr| -> RhaiResultOf<Rows> {
                let mut keep = Vec::new();
                for i in 0..r.len() {
                    if holds(&ncc, &f, r, i)? {
                        keep.push(i);
                    }
                }
                r.select("filter", keep)
            },
        )
        .register_fn(
            "map",
            |ncc: NativeCallContext, r: &mut Rows, f: FnPtr| -> RhaiResultOf<Array> {
                (0..r.len()).map(|i| call(&ncc, &f, r, i)).collect()
            },
        )
        .register_fn(
            "all",
            |ncc: NativeCallContext, r: &mut Rows, f: FnPtr| -> RhaiResultOf<bool> {
                for i in 0..r.len() {
                    if !holds(&ncc, &f, r, i)? {
                        return Ok(false);
                    }
                }
                Ok(true)
            },
        )
        .register_fn(
            "some",
            |ncc: NativeCallContext, r: &mut Rows, f: FnPtr| -> RhaiResultOf<bool> {
                for i in 0..r.len() {
                    if holds(&ncc, &f, r, i)? {
                        return Ok(true);
                    }
                }
                Ok(false)
            },
        )
        .register_fn("extract", |r: &mut Rows, start: i64, len: i64| {
            r.extract(start, len)
        })
        .register_fn("extract", |r: &mut Rows, start: i64| r.extract(start, i64::MAX))
        // The rows by reference: a million rows are not copied to read one field.
        .register_fn("column", |r: &mut Rows, key: &str| r.column(key))
        .register_fn("column", |r: &mut Array, key: &str| column_of_maps(r, key))
        // Printed as the array of their maps is.
        .register_fn("to_string", |ncc: NativeCallContext, r: &mut Rows| {
            ncc.call_native_fn::<ImmutableString>("to_string", (r.to_maps(),))
        })
        .register_fn("to_debug", |ncc: NativeCallContext, r: &mut Rows| {
            ncc.call_native_fn::<ImmutableString>("to_debug", (r.to_maps(),))
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(fields: &[(&str, Dynamic)]) -> Dynamic {
        let m: Map = fields
            .iter()
            .map(|(k, v)| ((*k).into(), v.clone()))
            .collect();
        m.into()
    }

    /// Rows of every kind of value, some fields missing from some rows.
    fn mixed() -> Array {
        let list: Array = vec![Dynamic::from_int(1), "a".into()];
        vec![
            map(&[
                ("x", Dynamic::from_float(0.5)),
                ("n", Dynamic::from_int(3)),
                ("ok", true.into()),
                ("list", list.into()),
                ("mixed", Dynamic::from_int(1)),
            ]),
            map(&[
                ("ok", false.into()),
                ("error", "boom".into()),
                ("mixed", Dynamic::from_float(2.5)),
                ("c", Dynamic::from_char('c')),
                ("none", Dynamic::UNIT),
            ]),
            map(&[
                ("x", Dynamic::from_float(f64::NAN)),
                ("n", Dynamic::from_int(-4)),
                ("ok", true.into()),
                ("mixed", "s".into()),
            ]),
            map(&[]),
        ]
    }

    fn debug(maps: &Array) -> Vec<String> {
        maps.iter().map(|m| format!("{m:?}")).collect()
    }

    #[test]
    fn maps_come_back_as_they_went_in() {
        let maps = mixed();
        let rows = Rows::from_maps("test", &maps).unwrap();
        assert_eq!(rows.len(), 4);
        assert_eq!(debug(&rows.to_maps()), debug(&maps));
        // The kinds too, which the text above does not all show.
        let (r0, r1, r2) = (rows.row(0), rows.row(1), rows.row(2));
        assert!(r0["n"].is_int() && r0["mixed"].is_int() && r0["x"].is_float());
        assert!(r1["mixed"].is_float() && r1["c"].is_char() && r1["none"].is_unit());
        assert!(r2["x"].as_float().unwrap().is_nan() && r2["mixed"].is_string());
        assert!(rows.row(3).is_empty());
        assert_eq!(
            rows.names().collect::<Vec<_>>(),
            ["c", "error", "list", "mixed", "n", "none", "ok", "x"]
        );
    }

    #[test]
    fn numbers_and_bools_are_columns_of_their_own_kind() {
        let rows = Rows::from_maps("test", &mixed()).unwrap();
        let kind = |name: &str| match &rows.column_named(name).unwrap().values {
            Values::Float(_) => "float",
            Values::Int(_) => "int",
            Values::Bool(_) => "bool",
            Values::Cells(_) => "cells",
        };
        assert_eq!(
            ["x", "n", "ok", "mixed", "error", "list"].map(kind),
            ["float", "int", "bool", "cells", "cells", "cells"]
        );
        // A field that every row has needs no record of which rows have it.
        let all: Array = (0..3)
            .map(|i| map(&[("x", Dynamic::from_float(i as f64))]))
            .collect();
        let rows = Rows::from_maps("test", &all).unwrap();
        assert!(rows.column_named("x").unwrap().present.is_none());
    }

    #[test]
    fn a_missing_field_is_missing_and_a_failed_point_has_unit_in_its_column() {
        let rows = Rows::from_maps("test", &mixed()).unwrap();
        assert!(rows.get(1, "x").is_none() && rows.get(0, "x").is_some());
        // Row 1 failed (ok false): () in its place. Row 3 did not fail: an error.
        let maps: Array = mixed().into_iter().take(3).collect();
        let three = Rows::from_maps("test", &maps).unwrap();
        let n = three.column("n").unwrap();
        assert_eq!(format!("{n:?}"), "[3, (), -4]");
        let e = rows.column("n").unwrap_err().to_string();
        assert!(e.contains("column: row 3 has no field \"n\""), "{e}");
    }

    #[test]
    fn a_later_value_of_a_field_in_a_row_replaces_the_earlier() {
        let mut b = RowsBuilder::new("test");
        b.set("v", Cell::Float(1.0));
        b.end_row().unwrap();
        b.set("v", Cell::Float(2.0));
        b.set("v", Cell::Int(3));
        b.end_row().unwrap();
        let rows = b.finish();
        assert_eq!(format!("{:?}", rows.column("v").unwrap()), "[1.0, 3]");
    }

    #[test]
    fn the_size_limit_counts_cells_and_what_arrays_hold() {
        let m = MAX_ROWS_CELLS;
        assert!(check_size("grid", m / 4, 4, 0).is_ok());
        let e = check_size("grid", m / 4, 4, 1).unwrap_err().to_string();
        assert!(
            e.contains("grid:") && e.contains(&m.to_string()) && e.contains("MAX_ROWS_CELLS"),
            "{e}"
        );
        assert!(check_size("grid", usize::MAX, 2, 0).is_err(), "overflow");
        // The builder keeps it row by row: 2 rows of 2 fields and an array of 2.
        let mut b = RowsBuilder::new("sample");
        b.limit = 6;
        b.set("a", Cell::Float(1.0));
        b.set("b", Cell::Other(vec![Dynamic::UNIT, Dynamic::UNIT].into()));
        b.end_row().unwrap();
        b.set("a", Cell::Float(1.0));
        b.end_row().unwrap();
        b.set("a", Cell::Float(1.0));
        let e = b.end_row().unwrap_err().to_string();
        assert!(e.contains("sample: 3 rows of 2 fields (and 2 items"), "{e}");
    }

    #[test]
    fn rows_made_unchecked_say_when_they_are_over_the_limit() {
        let mut b = RowsBuilder::unchecked("sweep");
        b.set("a", Cell::Float(1.0));
        b.end_row().unwrap();
        let small = b.finish();
        assert_eq!(small.size_error("sweep s"), None);
        // Too many rows to make in a test: the count alone, with two empty columns.
        let column = small.0.columns[0].clone();
        let big = Rows(Arc::new(Held {
            len: MAX_ROWS_CELLS / 2 + 1,
            nested: 0,
            columns: vec![column.clone(), column],
            counted: 0,
        }));
        let e = big.size_error("sweep s").unwrap();
        let expected = format!(
            "sweep s: {} rows of 2 fields are more than the {MAX_ROWS_CELLS} values",
            MAX_ROWS_CELLS / 2 + 1
        );
        assert!(e.starts_with(&expected), "{e}");
    }

    /// The same script on an array of maps and on the rows of it: Rhai's own array
    /// functions are what the rows' must agree with.
    #[test]
    fn rows_answer_as_the_array_of_their_maps() {
        let script = r#"
            let out = [];
            out.push(rows.len());
            out.push(rows.is_empty());
            out.push(rows[1]);
            out.push(rows[-1]);
            out.push(to_debug(rows.filter(|r| r.ok)));
            out.push(rows.filter(|r| r.ok).len());
            out.push(rows.map(|r| r.len()));
            out.push(rows.all(|r| r.ok));
            out.push(rows.all(|r| r.len() >= 0));
            out.push(rows.some(|r| !r.ok));
            out.push(rows.some(|r| r.len() > 9));
            out.push(to_debug(rows.extract(1, 2)));
            out.push(to_debug(rows.extract(-2)));
            out.push(to_debug(rows.extract(9)));
            out.push(to_debug(rows + rows));
            out.push(rows == rows);
            out.push(rows != rows);
            out.push(column(rows, "ok"));
            let seen = [];
            for r in rows { seen.push(r); }
            out.push(seen);
            out.push(to_debug(rows));
            // Methods that only read, on a row and on a field of it.
            out.push(rows[0].keys());
            out.push(rows[0].list.len());
            out.push(rows == rows.map(|r| r));
            out.push(rows.map(|r| r) == rows);
            out.push(rows != rows.map(|r| r));
            out.push(rows == []);
            out
        "#;
        let maps: Array = mixed()
            .into_iter()
            .take(3)
            .map(|m| {
                let mut m = m.cast::<Map>();
                // NaN is not equal to itself: rows == rows would be false.
                m.remove("x");
                m.into()
            })
            .collect();
        let run = |rows: Dynamic| {
            let mut engine = Engine::new();
            register(&mut engine);
            let mut scope = rhai::Scope::new();
            scope.push("rows", rows);
            let out: Array = engine.eval_with_scope(&mut scope, script).unwrap();
            debug(&out)
        };
        let rows = Rows::from_maps("test", &maps).unwrap();
        assert_eq!(run(Dynamic::from(rows)), run(maps.into()));
    }

    #[test]
    fn rows_are_recorded_as_the_array_of_their_maps() {
        let rows = Rows::from_maps("test", &mixed()[..1].to_vec()).unwrap();
        let mut outer = Map::new();
        outer.insert("rows".into(), Dynamic::from(rows.clone()));
        outer.insert("n".into(), Dynamic::from_int(2));
        let json = to_json(&outer.into()).unwrap();
        assert_eq!(
            json,
            serde_json::json!({ "n": 2, "rows": [{ "x": 0.5, "n": 3, "ok": true, "list": [1, "a"], "mixed": 1 }] })
        );
        assert_eq!(
            to_json(&Dynamic::from(rows)).unwrap(),
            crate::call::to_json(&mixed()[..1].to_vec().into()).unwrap()
        );
    }

    #[test]
    fn all_the_rows_alive_have_a_limit_together() {
        assert!(live_error("t", 0).is_none());
        let e = live_error("grid", MAX_LIVE_ROWS_CELLS + 1).unwrap();
        assert!(
            e.starts_with("grid: ") && e.contains("MAX_LIVE_ROWS_CELLS"),
            "{e}"
        );
        // Rows count while alive: 4 rows of 8 fields and the list's 2 items. (Other
        // tests make rows at the same time: only what these add is certain.)
        let rows = Rows::from_maps("test", &mixed()).unwrap();
        assert_eq!((rows.0.cells(), rows.0.counted), (4 * 8 + 2, 4 * 8 + 2));
        assert!(LIVE.load(Ordering::Relaxed) >= rows.0.counted);
    }

    #[test]
    fn writing_into_rows_is_an_error_not_a_lost_change() {
        let rows = Rows::from_maps("test", &mixed()).unwrap();
        let mut engine = Engine::new();
        register(&mut engine);
        for script in [
            "rows[0].n = 5;",
            "rows[0] = #{ n: 5 };",
            "rows[-2].n += 1;",
            "rows[0].list.push(1);",
            "rows[0].n = 3.0;",
        ] {
            let mut scope = rhai::Scope::new();
            scope.push("rows", rows.clone());
            let e = engine.run_with_scope(&mut scope, script).unwrap_err();
            assert!(
                e.to_string().contains("rows are read-only"),
                "{script}: {e}"
            );
        }
        let mut scope = rhai::Scope::new();
        scope.push("rows", rows.clone());
        let e = engine.run_with_scope(&mut scope, "rows[4]").unwrap_err();
        assert!(e.to_string().contains("out of bounds"), "{e}");
    }
}
