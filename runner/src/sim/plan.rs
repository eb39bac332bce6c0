//! The system as the user gives it ([`System`]), and everything [`System::start`] resolves
//! before the first FMU call ([`Plan`]). That is instance and variable names (with the
//! nearest real name as a suggestion), and start values and when the FMU's FMI version lets
//! them be set. Also connections, external inputs and the recorded columns.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use super::buffers::{read_slot, Buffers, Inputs, Kind, Port, Slot, Source};
use super::events::{self, Event, Events};
use super::experiment::{check_grid, Experiment};
use super::graph::has_feedthrough;
use super::names::Names;
use crate::error::{Error, Result};
use crate::fmu::Fmu;
use crate::input::{CsvInput, Interpolation, Signal};
use crate::instance::InstanceOptions;
use crate::model::{Causality, SetState, VarType, Variable};
use crate::value::Value;
use crate::xml_name;

/// Which variables are recorded.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Record {
    /// Every variable of causality output (what FMPy records by default).
    #[default]
    Outputs,
    /// Every variable but Strings (and the independent variable, which is the time
    /// column).
    All,
    Variables(Vec<String>),
}

/// A system under construction. The builder methods only store what they are given;
/// [`System::start`] checks all of it.
#[derive(Default)]
pub struct System {
    pub(super) members: Vec<(String, Arc<Fmu>)>,
    pub(super) starts: Vec<(String, String)>,
    connections: Vec<(String, String)>,
    pub(super) inputs: Vec<(String, Signal)>,
    /// Tables, from a CSV file (its path, for messages) or given directly.
    tables: Vec<(Option<std::path::PathBuf>, CsvInput)>,
    record: Record,
    pub(super) options: InstanceOptions,
    events: Vec<Event>,
}

impl System {
    pub fn new() -> System {
        System::default()
    }

    /// Adds an instance of `fmu` named `name`. The same FMU may be added under
    /// several names.
    pub fn add(&mut self, name: &str, fmu: Arc<Fmu>) -> &mut Self {
        self.members.push((name.to_string(), fmu));
        self
    }

    /// A start value (or parameter), parsed by the variable's type.
    pub fn start_value(&mut self, name: &str, value: &str) -> &mut Self {
        self.starts.push((name.to_string(), value.to_string()));
        self
    }

    /// Connects an output to an input: `connect("a.y", "b.u")`.
    pub fn connect(&mut self, from: &str, to: &str) -> &mut Self {
        self.connections.push((from.to_string(), to.to_string()));
        self
    }

    /// An external input from a closure of time (converted to the input's type:
    /// rounded for Integer, non-zero for Boolean).
    pub fn input_fn(
        &mut self,
        name: &str,
        f: impl FnMut(f64) -> f64 + Send + 'static,
    ) -> &mut Self {
        self.inputs
            .push((name.to_string(), Signal::Function(Box::new(f))));
        self
    }

    /// External inputs from a CSV table: one per column, read between rows as
    /// [`Interpolation::of`] the input says (linear for continuous Reals, held for the
    /// others). `path` is for messages.
    pub fn input_csv(&mut self, path: &Path, table: CsvInput) -> &mut Self {
        self.tables.push((Some(path.to_path_buf()), table));
        self
    }

    /// An external input from a table of times (not decreasing) and values, read
    /// between rows as [`System::input_csv`] reads a column.
    pub fn input_table(&mut self, name: &str, times: Arc<[f64]>, values: Vec<f64>) -> &mut Self {
        self.tables.push((
            None,
            CsvInput {
                names: vec![name.to_string()],
                times,
                columns: vec![values],
            },
        ));
        self
    }

    pub fn record(&mut self, record: Record) -> &mut Self {
        self.record = record;
        self
    }

    pub fn options(&mut self, options: InstanceOptions) -> &mut Self {
        self.options = options;
        self
    }

    /// An event: at a time or when a condition first holds, set inputs or stop (see
    /// [`super::events`]).
    pub fn event(&mut self, event: Event) -> &mut Self {
        self.events.push(event);
        self
    }
}

/// Everything [`System::start`] resolved, before any FMU call.
pub(super) struct Plan {
    pub(super) members: Vec<(String, Arc<Fmu>)>,
    /// Per unit: (variable, value, settable in state instantiated).
    pub(super) starts: Vec<Vec<(usize, Value, bool)>>,
    pub(super) outputs: Vec<Buffers>,
    pub(super) inputs: Vec<Inputs>,
    pub(super) signals: Vec<Signal>,
    pub(super) columns: Vec<String>,
    /// The recorded arrays: (name, first column, number of elements).
    pub(super) arrays: Vec<(String, usize, usize)>,
    pub(super) column_slots: Vec<Slot>,
    /// Connection graph edges between units, and those into an input that some output
    /// of the receiving instance depends on directly.
    pub(super) edges: Vec<(usize, usize)>,
    pub(super) feedthrough: Vec<(usize, usize)>,
    pub(super) options: InstanceOptions,
    /// The number of communication steps.
    pub(super) steps: u64,
    pub(super) events: Option<Events>,
    /// Notes for the user, such as outputs left out of the default recording.
    pub(super) warnings: Vec<String>,
}

impl Plan {
    pub(super) fn new(system: System, experiment: &Experiment) -> Result<Plan> {
        let System {
            members,
            starts,
            connections,
            inputs,
            tables,
            record,
            options,
            events,
        } = system;
        check_members(&members)?;
        let names = Names { members: &members };
        let n = members.len();
        let mut plan = Plan {
            starts: (0..n).map(|_| Vec::new()).collect(),
            outputs: (0..n).map(|_| Buffers::default()).collect(),
            inputs: (0..n).map(|_| Inputs::default()).collect(),
            signals: Vec::new(),
            columns: Vec::new(),
            arrays: Vec::new(),
            column_slots: Vec::new(),
            edges: Vec::new(),
            feedthrough: Vec::new(),
            options,
            members: Vec::new(),
            steps: check_grid(&members, experiment)?.0,
            events: None,
            warnings: Vec::new(),
        };

        for (name, text) in &starts {
            let (port, value, in_instantiated) = start_of(&names, name, text)?;
            plan.starts[port.unit].push((port.var, value, in_instantiated));
        }

        // The recorded variables take the first read slots of their buffers, in column
        // order, before connections and events add theirs. Where one FMU's outputs are
        // recorded, its Real buffer starts with the row. A due row is then that buffer
        // (`Row::fill`), however many more values the events read.
        let mut recorded: Vec<Port> = match &record {
            Record::Variables(list) => list
                .iter()
                .map(|n| names.resolve(n))
                .collect::<Result<_>>()?,
            Record::Outputs | Record::All => (0..n)
                .flat_map(|unit| {
                    let md = members[unit].1.model_description();
                    (0..md.variables().len()).map(move |var| Port { unit, var })
                })
                .filter(|&p| {
                    let v = names.variable(p);
                    // Arrays and types the runner does not read are left out of
                    // "all", and so is the independent variable (FMI 3.0 lists it):
                    // it is the time column; as an output they are refused below,
                    // by name.
                    match record {
                        Record::All => {
                            Kind::of(v.var_type).is_some()
                                && (!v.is_array() || recordable_array(v).is_some())
                                && v.causality != Causality::Independent
                        }
                        _ => v.causality == Causality::Output && v.var_type != VarType::String,
                    }
                })
                .collect(),
        };
        if record == Record::Outputs {
            // FMPy records every output. Those of a type or shape the runner cannot
            // read are left out of the default with a note, not refused. Asked for
            // by name, they are refused below, with why.
            let (kept, left): (Vec<Port>, Vec<Port>) = recorded.into_iter().partition(|&p| {
                recordable_array(names.variable(p)).is_some() || names.usable(p).is_ok()
            });
            if !left.is_empty() {
                let left: Vec<String> = left.iter().map(|&p| names.display(p)).collect();
                plan.warnings.push(format!(
                    "not recorded: {} (the runner records Float64, Int32, Int64 and Boolean scalars and Float64 arrays of fixed size)",
                    left.join(", ")
                ));
            }
            recorded = kept;
        }
        for port in recorded {
            let var = names.variable(port);
            if let Some(n) = recordable_array(var) {
                // One column per element, `name[1]`, `name[2]`, … (a CSV writes
                // them as one, as FMPy does).
                let index = plan.outputs[port.unit].array_slot(var.value_reference, n);
                let name = names.display(port);
                plan.arrays.push((name.clone(), plan.columns.len(), n));
                for i in 0..n {
                    plan.columns.push(format!("{name}[{}]", i + 1));
                    plan.column_slots.push(Slot {
                        unit: port.unit,
                        kind: Kind::RealArray,
                        index: index + i,
                    });
                }
                continue;
            }
            names.usable(port)?;
            let Some(kind) = Kind::of(var.var_type) else {
                return Err(Error::BadValue {
                    text: names.display(port),
                    reason: "String variables cannot be recorded".into(),
                });
            };
            let slot = plan.read_slot(port, var, kind);
            plan.columns.push(names.display(port));
            plan.column_slots.push(slot);
        }

        let mut driven: HashMap<Port, String> = HashMap::new();
        for (from, to) in &connections {
            let text = format!("{from} -> {to}");
            let bad = |reason: String| Error::Connection {
                connection: text.clone(),
                reason,
            };
            let (src, dst) = (names.resolve(from)?, names.resolve(to)?);
            let (sv, dv) = (names.variable(src), names.variable(dst));
            if sv.causality != Causality::Output {
                return Err(bad(format!(
                    "{from} is not an output (its causality is {})",
                    xml_name(sv.causality)
                )));
            }
            if dv.causality != Causality::Input {
                return Err(bad(format!(
                    "{to} is not an input (its causality is {})",
                    xml_name(dv.causality)
                )));
            }
            names.usable(src)?;
            names.usable(dst)?;
            let kind = match (Kind::of(sv.var_type), Kind::of(dv.var_type)) {
                (Some(s), Some(d)) if s == d => s,
                _ => {
                    return Err(bad(format!(
                        "{from} is {} and {to} is {}: a connection needs two Real, Integer or Boolean variables of the same type",
                        sv.type_name,
                        dv.type_name
                    )))
                }
            };
            if src.unit == dst.unit {
                return Err(bad("an instance cannot be connected to itself".into()));
            }
            if let Some(other) = driven.insert(dst, text.clone()) {
                return Err(bad(format!("{to} is already driven by {other}")));
            }
            let slot = plan.read_slot(src, names.variable(src), kind);
            plan.add_input(dst, dv, kind, Source::Output(slot));
            plan.edges.push((src.unit, dst.unit));
            if has_feedthrough(members[dst.unit].1.model_description(), dst.var) {
                plan.feedthrough.push((src.unit, dst.unit));
            }
        }

        // (name, signal, the CSV file it comes from)
        let mut external: Vec<_> = inputs.into_iter().map(|(n, s)| (n, s, None)).collect();
        for (path, table) in tables {
            let (times, what) = (&table.times, table.names.join(", "));
            if times.is_empty() || table.columns.iter().any(|c| c.len() != times.len()) {
                return Err(Error::Setup(format!(
                    "the input table of {what} needs at least one row and as many values as times"
                )));
            }
            if !times.windows(2).all(|w| w[1] >= w[0]) {
                return Err(Error::Setup(format!(
                    "the input table of {what}: its times must not decrease"
                )));
            }
            for (name, values) in table.names.into_iter().zip(table.columns) {
                // A name that does not resolve is refused in add_external.
                let interpolation = names.resolve(&name).map_or(Interpolation::Hold, |p| {
                    Interpolation::of(names.variable(p))
                });
                let signal = Signal::Table {
                    times: table.times.clone(),
                    values,
                    interpolation,
                };
                external.push((name, signal, path.clone()));
            }
        }
        for (name, signal, csv) in external {
            plan.add_external(&names, &name, signal, &mut driven)
                .map_err(|e| match csv {
                    Some(path) => Error::Parse {
                        path,
                        line: 1,
                        reason: format!("column \"{name}\": {e}"),
                    },
                    None => e,
                })?;
        }

        plan.events = events::resolve(events, &names, &mut plan.outputs, &driven, experiment.step)?;
        plan.members = members;
        Ok(plan)
    }

    fn add_external(
        &mut self,
        names: &Names,
        name: &str,
        signal: Signal,
        driven: &mut HashMap<Port, String>,
    ) -> Result<()> {
        let (port, var, kind) = names.settable(name, "an external input")?;
        if let Some(other) = driven.insert(port, "an external input".into()) {
            return Err(Error::BadValue {
                text: name.to_string(),
                reason: format!("the input is driven twice: by {other} and by an external input"),
            });
        }
        self.signals.push(signal);
        self.add_input(port, var, kind, Source::External(self.signals.len() - 1));
        Ok(())
    }

    pub(super) fn read_slot(&mut self, port: Port, var: &Variable, kind: Kind) -> Slot {
        read_slot(&mut self.outputs, port, var, kind)
    }

    fn add_input(&mut self, port: Port, var: &Variable, kind: Kind, source: Source) {
        let inputs = &mut self.inputs[port.unit];
        let index = inputs.buffers.slot(kind, var.value_reference);
        inputs.push(kind, index, source);
    }
}

/// A start value `name=text`: the variable, the value parsed by its type, and whether
/// it is set in state instantiated (else in initialization mode).
fn start_of(names: &Names, name: &str, text: &str) -> Result<(Port, Value, bool)> {
    let port = names.resolve(name)?;
    let var = names.variable(port);
    names.usable(port)?;
    let value = Value::parse(text, var.var_type).map_err(|e| Error::BadValue {
        text: format!("{name}={text}"),
        reason: format!("{} is a {}: {e}", name, var.type_name),
    })?;
    // As early as the standard allows: guesses and exact values right after
    // instantiation, inputs in initialization mode.
    let in_instantiated = var.settable_in(SetState::Instantiated);
    if !in_instantiated && !var.settable_in(SetState::InitializationMode) {
        return Err(Error::BadValue {
            text: format!("{name}={text}"),
            reason: format!(
                "{name} (causality {}, variability {}, initial {}) cannot be set: {} allows it neither after instantiation nor in initialization mode",
                xml_name(var.causality),
                xml_name(var.variability),
                var.initial.map_or("none".to_string(), xml_name),
                names.members[port.unit].1.version().standard()
            ),
        });
    }
    Ok((port, value, in_instantiated))
}

/// The variable `name` among `members` (`instance.variable`, or the plain name in a
/// system of one instance), as [`System::start`] resolves it: an unknown name is an
/// error that suggests the nearest real one. For builders that check names as they
/// are given.
pub fn find_variable<'a>(members: &'a [(String, Arc<Fmu>)], name: &str) -> Result<&'a Variable> {
    let port = Names { members }.resolve(name)?;
    Ok(&members[port.unit].1.model_description().variables()[port.var])
}

/// Checks the start value `name=text` among `members` as [`System::start`] will: the
/// name, the value's type, and that the FMU's FMI version lets a start value be set
/// for it.
pub fn check_start(members: &[(String, Arc<Fmu>)], name: &str, text: &str) -> Result<()> {
    start_of(&Names { members }, name, text).map(|_| ())
}

/// The number of elements of `v` if the master can record it as an array: a Float64
/// array of fixed dimensions.
fn recordable_array(v: &Variable) -> Option<usize> {
    (v.var_type == VarType::Float64)
        .then(|| v.elements())
        .flatten()
}

fn check_members(members: &[(String, Arc<Fmu>)]) -> Result<()> {
    if members.is_empty() {
        return Err(Error::Setup("the system has no instances".into()));
    }
    for (i, (name, fmu)) in members.iter().enumerate() {
        if name.is_empty() || name.contains('.') {
            return Err(Error::BadValue {
                text: name.clone(),
                reason: "an instance name must be non-empty and contain no '.'".into(),
            });
        }
        if members[..i].iter().any(|(other, _)| other == name) {
            return Err(Error::BadValue {
                text: name.clone(),
                reason: "two instances have this name".into(),
            });
        }
        let once = fmu
            .co_simulation()
            .can_be_instantiated_only_once_per_process
            == Some(true);
        if once
            && members[..i]
                .iter()
                .any(|(_, f)| Arc::ptr_eq(f, fmu) || f.path() == fmu.path())
        {
            return Err(Error::BadValue {
                text: name.clone(),
                reason: format!(
                    "{} can be instantiated only once per process (canBeInstantiatedOnlyOncePerProcess)",
                    fmu.path().display()
                ),
            });
        }
    }
    Ok(())
}
