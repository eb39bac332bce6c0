//! `sys.run()` and its result: the recorded series in memory, the events that fired,
//! and its CSV file. A script asks it for a value at a time (interpolated), the first
//! time a condition holds, min/max/final, or whole series.

use std::sync::Arc;

use rhai::{Array, Dynamic, Engine, Map};
use runner::input::Interpolation;
use runner::results::{CsvWriter, Recorder, Table};
use runner::sim::condition::State;
use runner::sim::{Fired, Leaf};

use crate::call::{fail, number, outside_points, RhaiResultOf};
use crate::context::Context;
use crate::expr::Condition;
use crate::limits::MAX_RUN_VALUES;
use crate::report::relative;
use crate::system::SystemSpec;

struct RunData {
    table: Table,
    /// How each column goes between rows ([`Interpolation::of`] its variable).
    interpolation: Vec<Interpolation>,
    /// The instance name of a system of one (whose columns are plain variable names).
    single: Option<String>,
    fired: Vec<Fired>,
    /// Why an FMU ended the run before its stop time (fmi2Terminated), if one did.
    terminated: Option<String>,
}

/// A finished run (the script's `Run`); cheap to copy.
#[derive(Clone)]
pub struct RunResult(Arc<RunData>);

/// Runs `spec` with the extra start values to its stop time (or a stop event).
pub fn run(
    ctx: &Context,
    spec: &SystemSpec,
    extra: &[(String, String)],
) -> RhaiResultOf<RunResult> {
    let (mut system, experiment) = spec.build(extra)?;
    if ctx.options.fmu_log {
        system.options(runner::InstanceOptions {
            logging_on: false,
            echo: true,
        });
    }
    let err = |e: runner::Error| fail(e.to_string());
    let mut sim = system.start(&experiment, spec.algorithm()).map_err(err)?;
    for w in sim.warnings() {
        note(ctx, w.clone());
    }
    // The rows are kept in memory: refuse a run that would not fit before it starts.
    let rows = sim.planned_rows();
    let width = sim.columns().len() as u64 + 1;
    if rows.saturating_mul(width) > MAX_RUN_VALUES as u64 {
        return Err(fail(format!(
            "the run of {} would record {rows} rows of {width} numbers (time and {} variables), more than the {MAX_RUN_VALUES} numbers a run may keep in memory; record fewer variables (sys.record([...])) or fewer rows (sys.output_interval, sys.step_size, sys.stop_time)",
            spec.describe(),
            width - 1
        )));
    }
    let mut table = Table::default();
    table.names = sim.columns().to_vec();
    table.reserve(rows as usize);
    let end = sim
        .run(&mut table)
        .map_err(|e| fail(format!("the run failed at t={}: {e}", sim.time())))?;
    let mut terminated = None;
    if let Some(stop) = end {
        if !stop.terminated {
            return Err(fail(format!(
                "the run stopped at t={}: {stop}; a fixed-step master cannot repeat the step",
                sim.time()
            )));
        }
        note(
            ctx,
            format!("a run ended early at t={}: {stop}", sim.time()),
        );
        terminated = Some(stop.to_string());
    }
    let interpolation = table
        .names
        .iter()
        .map(|c| {
            spec.variable(c)
                .map_or(Interpolation::Linear, Interpolation::of)
        })
        .collect();
    Ok(RunResult(Arc::new(RunData {
        interpolation,
        single: match spec.members.as_slice() {
            [(name, _)] => Some(name.clone()),
            _ => None,
        },
        table,
        fired: sim.fired().to_vec(),
        terminated,
    })))
}

/// A note for the report, once per text (a sweep repeats them).
fn note(ctx: &Context, text: String) {
    let mut report = ctx.report();
    if !report.notes.contains(&text) {
        report.notes.push(text);
    }
}

impl RunData {
    /// Why the run ended before its stop time: the event that stopped it, or the
    /// FMU that ended it; empty if it ran to its stop time.
    fn stop_reason(&self) -> String {
        match (self.fired.iter().find(|f| f.stop), &self.terminated) {
            (Some(f), _) => format!("the event \"{}\" at t={}", f.name, f.at),
            (None, Some(why)) => why.clone(),
            (None, None) => String::new(),
        }
    }

    fn times(&self) -> &[f64] {
        &self.table.times
    }

    fn last(&self) -> usize {
        self.table.len() - 1
    }

    /// The column of `name`; in a system of one, `instance.variable` works too.
    fn column(&self, name: &str) -> RhaiResultOf<usize> {
        let columns = &self.table.names;
        if let Some(i) = columns.iter().position(|c| c == name) {
            return Ok(i);
        }
        if let (Some(single), Some((instance, var))) = (&self.single, name.split_once('.')) {
            if instance == single {
                if let Some(i) = columns.iter().position(|c| c == var) {
                    return Ok(i);
                }
            }
        }
        let suggestion = runner::suggest::nearest(name, columns.iter().map(String::as_str))
            .map(|s| format!("did you mean \"{s}\"? "))
            .unwrap_or_default();
        Err(fail(format!(
            "the run recorded no variable \"{name}\"; {suggestion}(recorded: {}; choose what is recorded with sys.record([...]))",
            columns.join(", ")
        )))
    }

    /// The value of column `c` at time `t`: linear between rows, held for discrete
    /// variables (as the runner reads an input table).
    fn at(&self, c: usize, t: f64) -> RhaiResultOf<f64> {
        let times = self.times();
        let (first, last) = (times[0], times[self.last()]);
        // Rounding of the grid: a billionth of the run's length.
        let slack = 1e-9 * (last - first).abs().max(1e-300);
        if !(t >= first - slack && t <= last + slack) {
            return Err(fail(format!(
                "t={t} is outside the run, which goes from {first} to {last}"
            )));
        }
        Ok(self.interpolation[c].at(times, t, |i| self.table.value(i, c)))
    }

    /// The first time `condition` holds, the crossing interpolated between rows (for a
    /// condition on held variables only, the row where it holds).
    fn first(&self, condition: &Condition) -> RhaiResultOf<Option<f64>> {
        let test = condition.condition.compile(&mut |name: &str| {
            let at = self
                .column(name)
                .map_err(|e| runner::Error::Setup(e.to_string()))?;
            Ok(Leaf {
                at,
                held: self.interpolation[at] == Interpolation::Hold,
            })
        });
        let test = test.map_err(|e| fail(e.to_string()))?;
        let mut last: Option<(f64, State)> = None;
        for (row, &t) in self.times().iter().enumerate() {
            let state = test.eval(t, &|c: usize| self.table.value(row, c));
            if state.holds {
                return Ok(Some(match last {
                    Some((t0, s0)) => test.crossing(t0, s0, t, state),
                    None => t,
                }));
            }
            last = Some((t, state));
        }
        Ok(None)
    }
}

impl RunResult {
    /// The value of `name` at time `t`.
    pub fn at(&self, name: &str, t: f64) -> RhaiResultOf<f64> {
        let c = self.0.column(name)?;
        self.0.at(c, t)
    }
}

fn fired_map(f: &Fired) -> Map {
    let mut m = Map::new();
    m.insert("name".into(), f.name.clone().into());
    m.insert("time".into(), f.time.into());
    m.insert("at".into(), f.at.into());
    m.insert("stop".into(), f.stop.into());
    m
}

pub fn register(engine: &mut Engine, ctx: &Arc<Context>) {
    // `sys.run()`, a method of the system that returns a run.
    let c = ctx.clone();
    engine.register_fn(
        "run",
        move |s: &mut SystemSpec| -> RhaiResultOf<RunResult> { run(&c, s, &[]) },
    );
    let c = ctx.clone();
    engine.register_fn(
        "run",
        move |s: &mut SystemSpec, starts: Map| -> RhaiResultOf<RunResult> {
            let starts = crate::system::assignments(&starts)?;
            for (name, text) in &starts {
                s.settable(name, text)?;
            }
            run(&c, s, &starts)
        },
    );
    engine
        .register_type_with_name::<RunResult>("Run")
        .register_fn(
            "at",
            |r: &mut RunResult, name: &str, t: Dynamic| -> RhaiResultOf<f64> {
                r.at(name, number(&t, "the time")?)
            },
        )
        .register_fn(
            "first",
            |r: &mut RunResult, c: Condition| -> RhaiResultOf<Dynamic> {
                Ok(r.0.first(&c)?.map_or(Dynamic::UNIT, Dynamic::from_float))
            },
        )
        .register_fn(
            "min",
            |r: &mut RunResult, name: &str| -> RhaiResultOf<f64> {
                let c = r.0.column(name)?;
                Ok(r.0.table.column_values(c).fold(f64::INFINITY, f64::min))
            },
        )
        .register_fn(
            "max",
            |r: &mut RunResult, name: &str| -> RhaiResultOf<f64> {
                let c = r.0.column(name)?;
                Ok(r.0.table.column_values(c).fold(f64::NEG_INFINITY, f64::max))
            },
        )
        .register_fn(
            "final",
            |r: &mut RunResult, name: &str| -> RhaiResultOf<f64> {
                let c = r.0.column(name)?;
                Ok(r.0.table.value(r.0.last(), c))
            },
        )
        .register_fn(
            "series",
            |r: &mut RunResult, name: &str| -> RhaiResultOf<Array> {
                let c = r.0.column(name)?;
                Ok(r.0
                    .table
                    .column_values(c)
                    .map(Dynamic::from_float)
                    .collect())
            },
        )
        .register_get("times", |r: &mut RunResult| -> Array {
            r.0.times()
                .iter()
                .map(|&t| Dynamic::from_float(t))
                .collect()
        })
        .register_get("end_time", |r: &mut RunResult| r.0.times()[r.0.last()])
        .register_get("columns", |r: &mut RunResult| -> Array {
            r.0.table.names.iter().map(|c| c.clone().into()).collect()
        })
        .register_get("events", |r: &mut RunResult| -> Array {
            r.0.fired.iter().map(|f| fired_map(f).into()).collect()
        })
        .register_get("stopped", |r: &mut RunResult| !r.0.stop_reason().is_empty())
        .register_get("stop_reason", |r: &mut RunResult| r.0.stop_reason())
        .register_fn("to_string", |r: &mut RunResult| {
            format!(
                "Run({} rows of {} from t={} to t={})",
                r.0.table.len(),
                r.0.table.names.join(", "),
                r.0.times()[0],
                r.0.times()[r.0.last()]
            )
        });
    let c = ctx.clone();
    engine.register_fn(
        "write_csv",
        move |r: &mut RunResult, file: &str| -> RhaiResultOf<String> {
            outside_points("write_csv")?;
            c.claim("file", file)?;
            let path = c.sandbox.writable(file).map_err(fail)?;
            let err = |e: runner::Error| fail(e.to_string());
            let mut w = CsvWriter::create(&path).map_err(err)?;
            w.header(&r.0.table.names).map_err(err)?;
            for (&t, row) in r.0.times().iter().zip(r.0.table.rows()) {
                w.row(t, row).map_err(err)?;
            }
            let path = w.finish().map_err(err)?;
            let rel = relative(&path, &c.sandbox.results).display().to_string();
            c.report().files.push(rel.clone());
            Ok(rel)
        },
    );
}
