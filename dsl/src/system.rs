//! `system()`: FMU instances, start values, connections, inputs, events and the time
//! grid, as a script builds them; `sys.run()` turns the description into a
//! [`runner::sim::System`] and runs it in Rust (`run`).
//!
//! A `System` is a value: `let b = a;` copies it, and `sys.run(#{...})` runs a copy
//! with extra start values, leaving `sys` as it was — the way sweep functions vary
//! one system in parallel.
//!
//! Every variable name is checked against the instances added so far, where the
//! script gives it: `set`, `connect`, `record`, `input`, `input_csv`, the actions and
//! conditions of `at` and `when`, the start values of `run`. So a typo is reported at
//! its own line. `run` checks the whole system again.

use std::path::PathBuf;
use std::sync::Arc;

use rhai::{Array, Dynamic, Engine, Map};
use runner::input::CsvInput;
use runner::model::{VarType, Variable};
use runner::sim::{Action, Algorithm, Event, Experiment, Record, Trigger};
use runner::Fmu;

use crate::call::{describe_type, fail, number, RhaiResultOf};
use crate::context::Context;
use crate::expr::Condition;

/// A system under construction (the script's `System`).
#[derive(Clone, Default)]
pub struct SystemSpec {
    pub(crate) members: Vec<(String, Arc<Fmu>)>,
    starts: Vec<(String, String)>,
    connections: Vec<(String, String)>,
    /// (input, times, values)
    inputs: Vec<(String, Arc<[f64]>, Vec<f64>)>,
    csv_inputs: Vec<(PathBuf, CsvInput)>,
    record: Option<Vec<String>>,
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step_size: Option<f64>,
    output_interval: Option<f64>,
    algorithm: Algorithm,
    events: Vec<Event>,
}

impl SystemSpec {
    /// The variable `name` (`instance.variable`, or plain in a system of one).
    pub(crate) fn variable(&self, name: &str) -> Option<&Variable> {
        runner::sim::find_variable(&self.members, name).ok()
    }

    /// Refuses a name that is no variable of the instances added so far.
    fn known(&self, name: &str) -> RhaiResultOf<()> {
        self.check(|members| runner::sim::find_variable(members, name).map(|_| ()))
    }

    /// Refuses a start value the runner would refuse (name, type, when it may be set).
    pub(crate) fn settable(&self, name: &str, text: &str) -> RhaiResultOf<()> {
        self.check(|members| runner::sim::check_start(members, name, text))
    }

    fn check(
        &self,
        test: impl FnOnce(&[(String, Arc<Fmu>)]) -> runner::Result<()>,
    ) -> RhaiResultOf<()> {
        if self.members.is_empty() {
            return Err(fail(
                "the system has no instances yet: add them first, with sys.add(\"name\", \"Engine\")",
            ));
        }
        test(&self.members).map_err(|e| fail(e.to_string()))
    }

    /// The instances, for messages: `engine (Engine.fmu), car (Driveline.fmu)`.
    pub(crate) fn describe(&self) -> String {
        self.members
            .iter()
            .map(|(name, fmu)| {
                let file = fmu.path().file_name().map_or_else(
                    || fmu.path().display().to_string(),
                    |f| f.to_string_lossy().into_owned(),
                );
                format!("{name} ({file})")
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The runner's system and time grid, with `extra` start values after the
    /// system's own.
    pub(crate) fn build(
        &self,
        extra: &[(String, String)],
    ) -> RhaiResultOf<(runner::sim::System, Experiment)> {
        let Some((_, first)) = self.members.first() else {
            return Err(fail(
                "the system has no instances: add one with sys.add(\"name\", \"Engine\")",
            ));
        };
        let mut system = runner::sim::System::new();
        for (name, fmu) in &self.members {
            system.add(name, fmu.clone());
        }
        for (name, value) in self.starts.iter().chain(extra) {
            system.start_value(name, value);
        }
        for (from, to) in &self.connections {
            system.connect(from, to);
        }
        for (name, times, values) in &self.inputs {
            system.input_table(name, times.clone(), values.clone());
        }
        for (path, table) in &self.csv_inputs {
            system.input_csv(path, table.clone());
        }
        system.record(match &self.record {
            Some(names) => Record::Variables(names.clone()),
            None => Record::Outputs,
        });
        for event in &self.events {
            system.event(event.clone());
        }
        // The grid as `runner simulate` makes it (an output interval alone is the
        // step). Its defaults come from the first instance, as `runner simulate` takes
        // them from its one FMU: the others' DefaultExperiments are not consulted.
        let experiment = Experiment::from_options(
            first,
            self.start_time,
            self.stop_time,
            self.step_size,
            self.output_interval,
        );
        Ok((system, experiment))
    }

    pub(crate) fn algorithm(&self) -> Algorithm {
        self.algorithm
    }

    fn event(
        &mut self,
        name: Option<&str>,
        trigger: Trigger,
        actions: &Dynamic,
    ) -> RhaiResultOf<()> {
        let actions = actions_of(actions)?;
        for action in &actions {
            if let Action::Set { name, .. } = action {
                self.known(name)?;
            }
        }
        if let Trigger::When(c) = &trigger {
            for name in c.variables() {
                self.known(name)?;
            }
        }
        let name = match name {
            Some(n) => n.to_string(),
            None => match &trigger {
                Trigger::At(t) => format!("at t={t}"),
                Trigger::When(c) => format!("when {c}"),
            },
        };
        self.events.push(Event {
            name,
            trigger,
            actions,
        });
        Ok(())
    }
}

/// The start value of `var` in its model description, as a script value: a float for
/// a Real, an integer for an Integer or Enumeration, a bool, or a string.
fn start_value(var: &Variable) -> Option<Dynamic> {
    let text = var.start.clone()?;
    match var.var_type {
        VarType::Float64 => text.parse::<f64>().ok().map(Dynamic::from_float),
        VarType::Int32 | VarType::Int64 => text.parse::<i64>().ok().map(Dynamic::from_int),
        VarType::Boolean => text.parse::<bool>().ok().map(Dynamic::from_bool),
        VarType::String => Some(text.into()),
        VarType::Unsupported => None,
    }
}

/// A start value as the runner parses it: the text of a number, bool or string.
pub(crate) fn value_text(value: &Dynamic, name: &str) -> RhaiResultOf<String> {
    if let Ok(v) = value.as_float() {
        if !v.is_finite() {
            return Err(fail(format!("the value of {name} must be finite, not {v}")));
        }
        // Rust's shortest round-trip form; whole numbers print without a fraction,
        // so they parse for Integer variables too.
        return Ok(format!("{v}"));
    }
    if let Ok(v) = value.as_int() {
        return Ok(v.to_string());
    }
    if let Ok(v) = value.as_bool() {
        return Ok(v.to_string());
    }
    if value.is_string() {
        return Ok(value.to_string());
    }
    Err(fail(format!(
        "the value of {name} must be a number, bool or string, not {}",
        describe_type(value)
    )))
}

/// The start values of a map `#{ "engine.P_emax": 50e3, ... }`.
pub(crate) fn assignments(map: &Map) -> RhaiResultOf<Vec<(String, String)>> {
    map.iter()
        .map(|(k, v)| Ok((k.to_string(), value_text(v, k)?)))
        .collect()
}

fn actions_of(value: &Dynamic) -> RhaiResultOf<Vec<Action>> {
    if let Some(a) = value.clone().try_cast::<Action>() {
        return Ok(vec![a]);
    }
    if let Some(list) = value.clone().try_cast::<Array>() {
        return list
            .into_iter()
            .map(|a| {
                let what = describe_type(&a);
                a.try_cast::<Action>().ok_or_else(|| {
                    fail(format!(
                        "an event's actions are set(name, value) or stop(), not {what}"
                    ))
                })
            })
            .collect();
    }
    Err(fail(format!(
        "an event's action is set(name, value), stop() or an array of them, not {}",
        describe_type(value)
    )))
}

fn numbers(list: &Array, what: &str) -> RhaiResultOf<Vec<f64>> {
    list.iter().map(|v| number(v, what)).collect()
}

fn opt_number(v: &Dynamic, what: &str) -> RhaiResultOf<Option<f64>> {
    if v.is_unit() {
        Ok(None)
    } else {
        number(v, what).map(Some)
    }
}

fn show(v: Option<f64>) -> Dynamic {
    v.map_or(Dynamic::UNIT, Dynamic::from_float)
}

pub fn register(engine: &mut Engine, ctx: &Arc<Context>) {
    engine
        .register_type_with_name::<SystemSpec>("System")
        .register_type_with_name::<Action>("Action")
        .register_fn("system", SystemSpec::default)
        .register_fn(
            "set",
            |name: &str, value: Dynamic| -> RhaiResultOf<Action> {
                Ok(Action::Set {
                    name: name.to_string(),
                    value: match value.as_bool() {
                        Ok(b) => f64::from(u8::from(b)),
                        Err(_) => number(&value, "the value an event sets")?,
                    },
                })
            },
        )
        .register_fn("stop", || Action::Stop)
        .register_fn("to_string", |a: &mut Action| match a {
            Action::Set { name, value } => format!("set({name}, {value})"),
            Action::Stop => "stop()".to_string(),
        });

    let c = ctx.clone();
    engine.register_fn(
        "fmu_default",
        move |fmu: &str, name: &str| -> RhaiResultOf<Dynamic> {
            let fmu = c.fmu(fmu)?;
            let var = fmu.variable(name).map_err(|e| fail(e.to_string()))?;
            start_value(var).ok_or_else(|| {
                fail(format!(
                    "{name} of {} has no start value in its model description",
                    fmu.path().display()
                ))
            })
        },
    );

    let c = ctx.clone();
    engine.register_fn(
        "add",
        move |s: &mut SystemSpec, name: &str, fmu: &str| -> RhaiResultOf<()> {
            let fmu = c.fmu(fmu)?;
            s.members.push((name.to_string(), fmu));
            Ok(())
        },
    );
    engine
        .register_fn(
            "set",
            |s: &mut SystemSpec, name: &str, value: Dynamic| -> RhaiResultOf<()> {
                let text = value_text(&value, name)?;
                s.settable(name, &text)?;
                s.starts.push((name.to_string(), text));
                Ok(())
            },
        )
        .register_fn(
            "connect",
            |s: &mut SystemSpec, from: &str, to: &str| -> RhaiResultOf<()> {
                s.known(from)?;
                s.known(to)?;
                s.connections.push((from.to_string(), to.to_string()));
                Ok(())
            },
        )
        .register_fn(
            "record",
            |s: &mut SystemSpec, names: Array| -> RhaiResultOf<()> {
                let names = names
                    .into_iter()
                    .map(|n| {
                        n.into_immutable_string()
                            .map(|n| n.to_string())
                            .map_err(|t| fail(format!("record() takes variable names, not {t}")))
                    })
                    .collect::<RhaiResultOf<Vec<_>>>()?;
                for n in &names {
                    s.known(n)?;
                }
                s.record = Some(names);
                Ok(())
            },
        )
        .register_fn(
            "input",
            |s: &mut SystemSpec, name: &str, times: Array, values: Array| -> RhaiResultOf<()> {
                let times = numbers(&times, "an input time")?;
                let values = numbers(&values, "an input value")?;
                if times.is_empty() || times.len() != values.len() {
                    return Err(fail(format!(
                        "input {name}: {} times and {} values; give as many of each, at least one",
                        times.len(),
                        values.len()
                    )));
                }
                if !times.windows(2).all(|w| w[1] >= w[0]) {
                    return Err(fail(format!("input {name}: the times must not decrease")));
                }
                s.known(name)?;
                s.inputs.push((name.to_string(), times.into(), values));
                Ok(())
            },
        );
    let c = ctx.clone();
    engine.register_fn(
        "input_csv",
        move |s: &mut SystemSpec, file: &str| -> RhaiResultOf<()> {
            let path = c.sandbox.readable(file).map_err(fail)?;
            let table = CsvInput::read(&path).map_err(|e| fail(e.to_string()))?;
            for name in &table.names {
                s.known(name)
                    .map_err(|e| fail(format!("{file}: column \"{name}\": {e}")))?;
            }
            s.csv_inputs.push((path, table));
            Ok(())
        },
    );

    // The time grid and the algorithm, as properties.
    macro_rules! grid_property {
        ($name:literal, $field:ident) => {
            engine
                .register_get($name, |s: &mut SystemSpec| show(s.$field))
                .register_set(
                    $name,
                    |s: &mut SystemSpec, v: Dynamic| -> RhaiResultOf<()> {
                        s.$field = opt_number(&v, $name)?;
                        Ok(())
                    },
                );
        };
    }
    grid_property!("start_time", start_time);
    grid_property!("stop_time", stop_time);
    grid_property!("step_size", step_size);
    grid_property!("output_interval", output_interval);
    engine
        .register_get("algorithm", |s: &mut SystemSpec| match s.algorithm {
            Algorithm::GaussSeidel => "gauss-seidel".to_string(),
            Algorithm::Jacobi => "jacobi".to_string(),
        })
        .register_set(
            "algorithm",
            |s: &mut SystemSpec, v: &str| -> RhaiResultOf<()> {
                s.algorithm = v.parse().map_err(|e: runner::Error| fail(e.to_string()))?;
                Ok(())
            },
        )
        .register_get("instances", |s: &mut SystemSpec| -> Array {
            s.members.iter().map(|(n, _)| n.clone().into()).collect()
        });

    // Events.
    engine
        .register_fn(
            "at",
            |s: &mut SystemSpec, t: Dynamic, actions: Dynamic| -> RhaiResultOf<()> {
                let t = number(&t, "the event time")?;
                s.event(None, Trigger::At(t), &actions)
            },
        )
        .register_fn(
            "at",
            |s: &mut SystemSpec, name: &str, t: Dynamic, actions: Dynamic| -> RhaiResultOf<()> {
                let t = number(&t, "the event time")?;
                s.event(Some(name), Trigger::At(t), &actions)
            },
        )
        .register_fn(
            "when",
            |s: &mut SystemSpec, c: Condition, actions: Dynamic| -> RhaiResultOf<()> {
                s.event(None, Trigger::When(c.condition), &actions)
            },
        )
        .register_fn(
            "when",
            |s: &mut SystemSpec, name: &str, c: Condition, actions: Dynamic| -> RhaiResultOf<()> {
                s.event(Some(name), Trigger::When(c.condition), &actions)
            },
        );
}
