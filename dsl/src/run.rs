//! `sys.run()` and its result: the recorded series in memory, the events that fired,
//! and the questions a script asks of them — a value at a time (interpolated), the
//! first time a condition holds, min/max/final, whole series — and its CSV file.

use std::sync::Arc;

use fmi2::md::{VarType, Variability};
use rhai::{Array, Dynamic, Engine, Map};
use runner::results::{CsvWriter, Recorder};
use runner::sim::condition::{crossing_time, State};
use runner::sim::{Condition, Fired};

use crate::context::{fail, number, outside_points, Context, Rr};
use crate::report::relative;
use crate::system::SystemSpec;

/// The rows of a run, kept in memory: one flat row-major vector.
#[derive(Default)]
struct Series {
    columns: Vec<String>,
    times: Vec<f64>,
    values: Vec<f64>,
}

impl Recorder for Series {
    fn header(&mut self, names: &[String]) -> runner::Result<()> {
        self.columns = names.to_vec();
        Ok(())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> runner::Result<()> {
        self.times.push(time);
        self.values.extend_from_slice(values);
        Ok(())
    }
}

struct RunData {
    columns: Vec<String>,
    /// Integer and Boolean variables (and discrete Reals) are held between rows.
    discrete: Vec<bool>,
    /// The instance name of a system of one (whose columns are plain variable names).
    single: Option<String>,
    times: Vec<f64>,
    values: Vec<f64>,
    fired: Vec<Fired>,
}

/// A finished run (the script's `Run`); cheap to copy.
#[derive(Clone)]
pub struct RunResult(Arc<RunData>);

/// Runs `spec` with the extra start values to its stop time (or a stop event).
pub fn run(ctx: &Context, spec: &SystemSpec, extra: &[(String, String)]) -> Rr<RunResult> {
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
    let rows = ((experiment.stop - experiment.start) / experiment.step).ceil() as usize + 2;
    let mut series = Series::default();
    series.times.reserve(rows.min(1 << 24));
    let end = sim
        .run(&mut series)
        .map_err(|e| fail(format!("the run failed at t={}: {e}", sim.time())))?;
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
    }
    let discrete = series
        .columns
        .iter()
        .map(|c| {
            spec.variable(c).is_some_and(|v| {
                v.var_type() != Some(VarType::Real) || v.variability() == Variability::Discrete
            })
        })
        .collect();
    Ok(RunResult(Arc::new(RunData {
        discrete,
        single: match spec.members.as_slice() {
            [(name, _)] => Some(name.clone()),
            _ => None,
        },
        columns: series.columns,
        times: series.times,
        values: series.values,
        fired: sim.fired().to_vec(),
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
    fn width(&self) -> usize {
        self.columns.len()
    }

    fn value(&self, row: usize, column: usize) -> f64 {
        self.values[row * self.width() + column]
    }

    /// The column of `name`; in a system of one, `instance.variable` works too.
    fn column(&self, name: &str) -> Rr<usize> {
        if let Some(i) = self.columns.iter().position(|c| c == name) {
            return Ok(i);
        }
        if let (Some(single), Some((instance, var))) = (&self.single, name.split_once('.')) {
            if instance == single {
                if let Some(i) = self.columns.iter().position(|c| c == var) {
                    return Ok(i);
                }
            }
        }
        let suggestion = runner::suggest::nearest(name, self.columns.iter().map(String::as_str))
            .map(|s| format!("did you mean \"{s}\"? "))
            .unwrap_or_default();
        Err(fail(format!(
            "the run recorded no variable \"{name}\"; {suggestion}(recorded: {}; choose what is recorded with sys.record([...]))",
            self.columns.join(", ")
        )))
    }

    /// The value of column `c` at time `t`: linear between rows, held for discrete
    /// variables.
    fn at(&self, c: usize, t: f64) -> Rr<f64> {
        let (first, last) = (self.times[0], self.times[self.times.len() - 1]);
        // Rounding of the grid: a billionth of the run's length.
        let slack = 1e-9 * (last - first).abs().max(1e-300);
        if !(t >= first - slack && t <= last + slack) {
            return Err(fail(format!(
                "t={t} is outside the run, which goes from {first} to {last}"
            )));
        }
        let after = self.times.partition_point(|&ti| ti <= t);
        if after == 0 {
            return Ok(self.value(0, c));
        }
        let i = after - 1;
        if after == self.times.len() || self.discrete[c] {
            return Ok(self.value(i, c));
        }
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let w = (t - t0) / (t1 - t0);
        Ok(self.value(i, c) + w * (self.value(i + 1, c) - self.value(i, c)))
    }

    /// The first time `condition` holds, the crossing interpolated between rows.
    fn first(&self, condition: &Condition) -> Rr<Option<f64>> {
        let test = condition.compile(&mut |name: &str| {
            self.column(name)
                .map_err(|e| runner::Error::Setup(e.to_string()))
        });
        let test = test.map_err(|e| fail(e.to_string()))?;
        let mut last: Option<(f64, State)> = None;
        for (row, &t) in self.times.iter().enumerate() {
            let state = test.eval(t, &|c: usize| self.value(row, c));
            if state.holds {
                return Ok(Some(match last {
                    Some((t0, s0)) => crossing_time(t0, s0, t, state),
                    None => t,
                }));
            }
            last = Some((t, state));
        }
        Ok(None)
    }

    fn column_values(&self, c: usize) -> impl Iterator<Item = f64> + '_ {
        (0..self.times.len()).map(move |row| self.value(row, c))
    }
}

impl RunResult {
    /// The value of `name` at time `t`.
    pub fn at(&self, name: &str, t: f64) -> Rr<f64> {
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
    engine
        .register_type_with_name::<RunResult>("Run")
        .register_fn(
            "at",
            |r: &mut RunResult, name: &str, t: Dynamic| -> Rr<f64> {
                r.at(name, number(&t, "the time")?)
            },
        )
        .register_fn("first", |r: &mut RunResult, c: Condition| -> Rr<Dynamic> {
            Ok(r.0.first(&c)?.map_or(Dynamic::UNIT, Dynamic::from_float))
        })
        .register_fn("min", |r: &mut RunResult, name: &str| -> Rr<f64> {
            let c = r.0.column(name)?;
            Ok(r.0.column_values(c).fold(f64::INFINITY, f64::min))
        })
        .register_fn("max", |r: &mut RunResult, name: &str| -> Rr<f64> {
            let c = r.0.column(name)?;
            Ok(r.0.column_values(c).fold(f64::NEG_INFINITY, f64::max))
        })
        .register_fn("final", |r: &mut RunResult, name: &str| -> Rr<f64> {
            let c = r.0.column(name)?;
            Ok(r.0.value(r.0.times.len() - 1, c))
        })
        .register_fn("series", |r: &mut RunResult, name: &str| -> Rr<Array> {
            let c = r.0.column(name)?;
            Ok(r.0.column_values(c).map(Dynamic::from_float).collect())
        })
        .register_get("times", |r: &mut RunResult| -> Array {
            r.0.times.iter().map(|&t| Dynamic::from_float(t)).collect()
        })
        .register_get("end_time", |r: &mut RunResult| {
            r.0.times[r.0.times.len() - 1]
        })
        .register_get("columns", |r: &mut RunResult| -> Array {
            r.0.columns.iter().map(|c| c.clone().into()).collect()
        })
        .register_get("events", |r: &mut RunResult| -> Array {
            r.0.fired.iter().map(|f| fired_map(f).into()).collect()
        })
        .register_get("stopped", |r: &mut RunResult| {
            r.0.fired.iter().any(|f| f.stop)
        })
        .register_fn("to_string", |r: &mut RunResult| {
            format!(
                "Run({} rows of {} from t={} to t={})",
                r.0.times.len(),
                r.0.columns.join(", "),
                r.0.times[0],
                r.0.times[r.0.times.len() - 1]
            )
        });
    let c = ctx.clone();
    engine.register_fn(
        "write_csv",
        move |r: &mut RunResult, file: &str| -> Rr<String> {
            outside_points("write_csv")?;
            c.claim("file", file)?;
            let path = c.sandbox.writable(file).map_err(fail)?;
            let err = |e: runner::Error| fail(e.to_string());
            let mut w = CsvWriter::create(&path).map_err(err)?;
            w.header(&r.0.columns).map_err(err)?;
            let width = r.0.width();
            for (row, &t) in r.0.times.iter().enumerate() {
                w.row(t, &r.0.values[row * width..(row + 1) * width])
                    .map_err(err)?;
            }
            let path = w.finish().map_err(err)?;
            let rel = relative(&path, &c.sandbox.results).display().to_string();
            c.report().files.push(rel.clone());
            Ok(rel)
        },
    );
}
