//! Rows (a sweep's, or an array of maps) as tables on the terminal and as CSV files in
//! the results folder, and CSV files read back as rows.

use std::path::Path;
use std::sync::Arc;

use rhai::{Array, Dynamic, Engine, Map};

use crate::call::{fail, outside_points, RhaiResultOf};
use crate::context::Context;
use crate::report::{format_g, relative};
use crate::rows::Rows;

/// Which columns a table has.
pub enum Columns {
    /// Every key of the rows, in order of first appearance (a map's keys are sorted),
    /// `ok` and `error` last.
    Auto,
    Given(Vec<String>),
}

impl Columns {
    fn of(list: Option<Array>) -> RhaiResultOf<Columns> {
        let Some(list) = list else {
            return Ok(Columns::Auto);
        };
        let names = list
            .into_iter()
            .map(|v| {
                v.into_immutable_string()
                    .map(|s| s.to_string())
                    .map_err(|t| fail(format!("column names are strings, not {t}")))
            })
            .collect::<RhaiResultOf<Vec<_>>>()?;
        Ok(Columns::Given(names))
    }

    fn resolve(&self, rows: &Rows) -> Vec<String> {
        match self {
            Columns::Given(names) => names.clone(),
            Columns::Auto => {
                // Row by row, each row's keys in their (sorted) order.
                let all = rows.names().count();
                let mut names: Vec<String> = Vec::new();
                for i in 0..rows.len() {
                    if names.len() == all {
                        break;
                    }
                    for (k, _) in rows.fields(i) {
                        if !names.iter().any(|n| n == k.as_str()) {
                            names.push(k.to_string());
                        }
                    }
                }
                let last = |n: &String| matches!(n.as_str(), "ok" | "error");
                let (mut front, back): (Vec<String>, Vec<String>) =
                    names.into_iter().partition(|n| !last(n));
                front.extend(back);
                front
            }
        }
    }
}

/// A value in a CSV cell: numbers in their shortest round-trip form, nothing for a
/// missing value.
fn cell(v: Option<&Dynamic>) -> String {
    let Some(v) = v else { return String::new() };
    if let Ok(x) = v.as_float() {
        let mut out = Vec::new();
        let _ = runner::results::write_number(&mut out, x);
        return String::from_utf8_lossy(&out).into_owned();
    }
    if v.is_unit() {
        return String::new();
    }
    v.to_string()
}

/// A value on the terminal: floats to 6 significant digits.
fn short(v: Option<&Dynamic>) -> String {
    match v.map(|v| v.as_float()) {
        Some(Ok(x)) => format_g(x),
        _ => cell(v),
    }
}

/// Writes rows as CSV (header first).
pub fn write_rows_csv(path: &Path, rows: &Rows, columns: &Columns) -> RhaiResultOf<()> {
    let names = columns.resolve(rows);
    let err = |e: csv::Error| fail(format!("{}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(&names).map_err(err)?;
    for i in 0..rows.len() {
        w.write_record(names.iter().map(|n| cell(rows.get(i, n).as_ref())))
            .map_err(err)?;
    }
    w.flush()
        .map_err(|e| fail(format!("{}: {e}", path.display())))
}

/// The rows as an aligned text table.
pub fn render(rows: &Rows, columns: &Columns) -> String {
    let names = columns.resolve(rows);
    let cells: Vec<Vec<String>> = (0..rows.len())
        .map(|i| {
            names
                .iter()
                .map(|n| short(rows.get(i, n).as_ref()))
                .collect()
        })
        .collect();
    let mut widths: Vec<usize> = names.iter().map(|n| n.chars().count()).collect();
    for row in &cells {
        for (w, c) in widths.iter_mut().zip(row) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect::<Vec<_>>()
            .join("  ")
    };
    let mut out = line(&names);
    out.push('\n');
    out.push_str(
        &widths
            .iter()
            .map(|w| "-".repeat(*w))
            .collect::<Vec<_>>()
            .join("  "),
    );
    for row in &cells {
        out.push('\n');
        out.push_str(&line(row));
    }
    out
}

fn read_csv(ctx: &Context, file: &str) -> RhaiResultOf<Array> {
    let path = ctx.sandbox.readable(file).map_err(fail)?;
    let err = |e: csv::Error| fail(format!("{file}: {e}"));
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(&path)
        .map_err(err)?;
    let header: Vec<String> = r
        .headers()
        .map_err(err)?
        .iter()
        .map(str::to_string)
        .collect();
    let mut rows = Array::new();
    for record in r.records() {
        let record = record.map_err(err)?;
        let mut row = Map::new();
        for (name, text) in header.iter().zip(record.iter()) {
            let value = match text.parse::<f64>() {
                Ok(v) => Dynamic::from_float(v),
                Err(_) => text.to_string().into(),
            };
            row.insert(name.as_str().into(), value);
        }
        rows.push(row.into());
    }
    Ok(rows)
}

pub fn register(engine: &mut Engine, ctx: &Arc<Context>) {
    let echo = ctx.options.echo;
    let print = move |rows: Dynamic, columns: Option<Array>| -> RhaiResultOf<()> {
        let text = render(&Rows::of("table", &rows)?, &Columns::of(columns)?);
        if echo {
            println!("{text}");
        }
        Ok(())
    };
    engine
        .register_fn("table", move |rows: Dynamic| print(rows, None))
        .register_fn("table", move |rows: Dynamic, columns: Array| {
            print(rows, Some(columns))
        });
    let write = |ctx: &Context,
                 file: &str,
                 rows: Dynamic,
                 columns: Option<Array>|
     -> RhaiResultOf<String> {
        outside_points("write_csv")?;
        let rows = Rows::of("write_csv", &rows)?;
        ctx.claim("file", file)?;
        let path = ctx.sandbox.writable(file).map_err(fail)?;
        write_rows_csv(&path, &rows, &Columns::of(columns)?)?;
        let rel = relative(&path, &ctx.sandbox.results).display().to_string();
        ctx.report().files.push(rel.clone());
        Ok(rel)
    };
    let c = ctx.clone();
    engine.register_fn("write_csv", move |file: &str, rows: Dynamic| {
        write(&c, file, rows, None)
    });
    let c = ctx.clone();
    engine.register_fn(
        "write_csv",
        move |file: &str, rows: Dynamic, columns: Array| write(&c, file, rows, Some(columns)),
    );
    let c = ctx.clone();
    engine.register_fn("read_csv", move |file: &str| read_csv(&c, file));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_align_and_order_columns() {
        let mut a = Map::new();
        a.insert("ok".into(), true.into());
        a.insert("x".into(), Dynamic::from_float(1.5));
        let mut b = Map::new();
        b.insert("ok".into(), false.into());
        b.insert("error".into(), "boom".into());
        b.insert("x".into(), Dynamic::from_float(10.0));
        let rows = Rows::from_maps("table", &vec![a.into(), b.into()]).unwrap();
        let text = render(&rows, &Columns::Auto);
        assert_eq!(
            text,
            "  x     ok  error\n---  -----  -----\n1.5   true       \n 10  false   boom"
        );
    }
}
