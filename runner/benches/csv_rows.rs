//! What writing every row to CSV costs, against formatting alone.
//!
//! The run: `target/fmu/Engine.fmu` on its test bench (two states: crank speed and
//! throttle position) at a 1 ms communication step for 200 000 steps (200 s), a row
//! at every step, through `sim::Simulation`. Two row widths: all the outputs (what
//! `runner simulate` records by default; the bench counts and prints them) and the
//! two states alone, each with the time first.
//!
//! Per row and width, five figures, each the median of interleaved repetitions:
//!
//! - **CSV**: the run into a `results::CsvWriter`, up to and including `finish`. It writes
//!   a file in `target/tmp/`, so the figure includes handing the bytes to the kernel;
//! - **no rows**: the same run into a recorder that drops the rows;
//! - **limit**: the same rows, taken from a run into a `results::Table`, formatted into one
//!   reused buffer with `results::write_number`. These are the bytes the CSV file holds
//!   (checked once): formatting alone, no run and no I/O;
//! - **ryu alone** and **std `{}`**: the same rows formatted by `ryu` without
//!   `write_number`'s tie check, and by Rust's `{}` (`{:e}` outside 1e-5 to 1e16). The
//!   latter is the writer before ryu. Together they show what the limit is made of, and the
//!   figure before.
//!
//! The cost of writing a row is CSV − no rows, and the goal is at most 1.3 times the
//! limit. `cargo xtask bench` runs this after `step_overhead`; `CSV_ROWS_REPS`
//! overrides the number of repetitions (default 7).

// A benchmark binary: a failed set-up should stop it loudly, not be handled.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

mod common;

use std::hint::black_box;
use std::io::Write;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use common::{engine_fmu, repetitions, stats, target_dir, CountRows};
use runner::results::{push_number, CsvWriter, Recorder, Table};
use runner::sim::{Algorithm, Experiment, Record, Simulation, System};
use runner::Fmu;

const STEPS: u64 = 200_000;
const STEP: f64 = 1e-3;

fn start(fmu: &Arc<Fmu>, record: &Record) -> Simulation {
    let mut system = System::new();
    system.add("engine", fmu.clone()).record(record.clone());
    let experiment = Experiment::new(0.0, STEPS as f64 * STEP, STEP);
    system
        .start(&experiment, Algorithm::GaussSeidel)
        .expect("start the Engine")
}

/// Runs to the end into `recorder` (then `done`); returns the ns per row.
fn timed_run<R: Recorder>(
    fmu: &Arc<Fmu>,
    record: &Record,
    mut recorder: R,
    done: impl FnOnce(R),
) -> f64 {
    let mut sim = start(fmu, record);
    let clock = Instant::now();
    let stop = sim.run(&mut recorder).expect("run");
    done(recorder);
    let ns = clock.elapsed().as_nanos() as f64;
    assert!(stop.is_none(), "the run ended early: {stop:?}");
    ns / (STEPS + 1) as f64
}

fn csv(fmu: &Arc<Fmu>, record: &Record, path: &Path) -> f64 {
    let writer = CsvWriter::create(path).expect("create the result file");
    timed_run(fmu, record, writer, |w| {
        w.finish().expect("finish the result file");
    })
}

fn no_rows(fmu: &Arc<Fmu>, record: &Record) -> f64 {
    timed_run(fmu, record, CountRows { rows: 0 }, |r| {
        assert_eq!(r.rows, STEPS + 1);
    })
}

/// Formats every row of `table` with `write` into one reused buffer; returns the ns
/// per row and, if `keep`, all the rows' bytes.
fn format_rows(table: &Table, keep: bool, write: impl Fn(&mut Vec<u8>, f64)) -> (f64, Vec<u8>) {
    let mut all = Vec::new();
    let mut line = Vec::with_capacity(1024);
    let clock = Instant::now();
    for (&time, values) in table.times.iter().zip(table.rows()) {
        line.clear();
        write(&mut line, time);
        for &v in values {
            line.push(b',');
            write(&mut line, v);
        }
        line.push(b'\n');
        black_box(&mut line);
        if keep {
            all.extend_from_slice(&line);
        }
    }
    let ns = clock.elapsed().as_nanos() as f64 / table.times.len() as f64;
    (ns, all)
}

/// The limit: the rows as the CSV file holds them.
fn limit(table: &Table, keep: bool) -> (f64, Vec<u8>) {
    format_rows(table, keep, push_number)
}

/// ryu's shortest text as it comes ("1.0" for 1, ties rounded to even).
fn ryu_alone(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(ryu::Buffer::new().format(v).as_bytes());
}

/// What the result files wrote before ryu (the reference of results.rs's tests).
fn std_format(out: &mut Vec<u8>, v: f64) {
    let a = v.abs();
    let written = if a == 0.0 || (1e-5..1e16).contains(&a) || !v.is_finite() {
        write!(out, "{v}")
    } else {
        write!(out, "{v:e}")
    };
    written.expect("a Vec takes every byte");
}

fn main() {
    let fmu = Arc::new(Fmu::load(engine_fmu()).expect("load Engine.fmu"));
    let reps = repetitions("CSV_ROWS_REPS", 7);
    let dir = target_dir().join("tmp");
    std::fs::create_dir_all(&dir).expect("create target/tmp");
    let dir = tempfile::tempdir_in(&dir).expect("a folder in target/tmp");
    let path = dir.path().join("rows.csv");
    println!(
        "Engine.fmu on its test bench (2 states), {STEPS} steps of {STEP} s, a row per step to CSV"
    );
    println!("{reps} repetitions, variants interleaved; median ns per row [min - max]");
    let widths = [
        Record::Outputs,
        Record::Variables(vec!["crank_speed".into(), "throttle_position".into()]),
    ];
    for record in &widths {
        let mut table = Table::default();
        start(&fmu, record).run(&mut table).expect("run");
        let n = table.names.len();
        let what = match record {
            Record::Outputs => format!("the {n} outputs"),
            _ => format!("the {n} states"),
        };
        // The file holds exactly the bytes the limit formats, after its header.
        let (_, bytes) = limit(&table, true);
        csv(&fmu, record, &path);
        let file = std::fs::read(&path).expect("read the result file");
        let body = &file[file.iter().position(|&b| b == b'\n').expect("a header") + 1..];
        assert!(body == bytes, "the CSV rows differ from the formatted rows");

        let mut figures: [Vec<f64>; 5] = Default::default();
        for _ in 0..reps {
            figures[0].push(csv(&fmu, record, &path));
            figures[1].push(no_rows(&fmu, record));
            figures[2].push(limit(&table, false).0);
            figures[3].push(format_rows(&table, false, ryu_alone).0);
            figures[4].push(format_rows(&table, false, std_format).0);
        }
        println!(
            "\nrows of {} numbers (the time and {what}), {} bytes per row:",
            table.names.len() + 1,
            bytes.len() / table.times.len()
        );
        let mut medians = [0.0; 5];
        let names = [
            "CSV",
            "no rows",
            "limit: formatting",
            "  ryu alone",
            "  std {} (before)",
        ];
        for (k, name) in names.iter().enumerate() {
            let (median, min, max) = stats(figures[k].clone());
            medians[k] = median;
            println!("  {name:<20} {median:>8.1} ns/row  [{min:.1} - {max:.1}]");
        }
        let writing = medians[0] - medians[1];
        println!(
            "  writing a row (CSV - no rows) {writing:.1} ns = {:.2} x the limit   (goal <= 1.3)",
            writing / medians[2]
        );
        println!(
            "  the limit = {:.2} x ryu alone; std {{}} = {:.2} x the limit",
            medians[2] / medians[3],
            medians[4] / medians[2]
        );
    }
}
