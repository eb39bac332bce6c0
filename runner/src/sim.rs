//! The co-simulation master: a [`System`] of FMU instances, start values, connections
//! and external inputs, started as a [`Simulation`] that steps them with a fixed
//! communication step (Gauss–Seidel or Jacobi).
//!
//! ```no_run
//! use std::sync::Arc;
//! use runner::sim::{Algorithm, Experiment, System};
//! use runner::{results::Table, Fmu};
//!
//! // e1 runs on the test bench; e2 (bench = false) is driven at e1's crank speed.
//! let engine = Arc::new(Fmu::load("Engine.fmu")?);
//! let mut system = System::new();
//! system.add("e1", engine.clone()).add("e2", engine);
//! system.start_value("e1.throttle", "0.5").start_value("e2.bench", "false");
//! system.connect("e1.crank_speed", "e2.speed");
//! system.input_fn("e2.throttle", |t| if t < 1.0 { 0.2 } else { 0.6 });
//! let mut sim = system.start(&Experiment::new(0.0, 10.0, 1e-3), Algorithm::GaussSeidel)?;
//! let mut table = Table::default();
//! sim.run(&mut table)?;
//! # Ok::<(), runner::Error>(())
//! ```
//!
//! Names are `instance.variable`; a system of one instance also takes plain variable
//! names. Everything is resolved and checked in [`System::start`], before the first
//! FMU call, and a bad name gets the nearest real one as a suggestion.
//!
//! The calling sequence follows FMPy: instantiate, setupExperiment, start values that
//! may be set in state instantiated, enterInitializationMode, the other start values,
//! inputs (connections propagated in the order of the direct-feedthrough graph),
//! exitInitializationMode; a row at the start time; then per communication step: set
//! inputs, doStep, get outputs, and a row at each output interval. Gauss–Seidel steps
//! the instances one after the other in the order of the connection graph, each using
//! the newest outputs of the others; Jacobi steps all of them from the outputs of the
//! previous communication point.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use fmi2::abi::ValueReference;
use fmi2::md::{Causality, Initial, ModelDescription, ScalarVariable, VarType, Variability};

use crate::error::{Error, Result};
use crate::fmu::Fmu;
use crate::input::{CsvInput, Interpolation, Signal};
use crate::instance::{Instance, InstanceOptions, Readable, StepOutcome, Stepping};
use crate::results::Recorder;
use crate::suggest::nearest;
use crate::value::Value;
use crate::xml_name;

/// How the instances of a system are stepped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Algorithm {
    #[default]
    GaussSeidel,
    Jacobi,
}

impl std::str::FromStr for Algorithm {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "gauss-seidel" => Ok(Algorithm::GaussSeidel),
            "jacobi" => Ok(Algorithm::Jacobi),
            _ => Err(Error::BadValue {
                text: s.to_string(),
                reason: "the algorithm is \"gauss-seidel\" or \"jacobi\"".to_string(),
            }),
        }
    }
}

/// The time grid of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    /// The communication step size.
    pub step: f64,
    /// A multiple of `step`; `None` records every step.
    pub output_interval: Option<f64>,
    /// Passed to `fmi2SetupExperiment`.
    pub tolerance: Option<f64>,
}

impl Experiment {
    pub fn new(start: f64, stop: f64, step: f64) -> Experiment {
        Experiment {
            start,
            stop,
            step,
            output_interval: None,
            tolerance: None,
        }
    }

    /// The FMU's `DefaultExperiment`, each value overridable, completed as FMPy 0.3's
    /// `simulate_fmu` does for a Co-Simulation FMU (`fmpy/simulation.py`), so that the
    /// same options give the same grid in both:
    ///
    /// - start: `startTime`, else 0; stop: `stopTime`, else start + 1;
    /// - the communication step (FMPy's `output_interval`): the DefaultExperiment
    ///   `stepSize`, doubled while it makes more than 1000 steps; without a `stepSize`,
    ///   `auto_interval(stop − start)` of `fmpy/util.py` (see [`auto_interval`]).
    ///
    /// (FMPy's own `step_size` option is for its Model Exchange solvers only.)
    pub fn from_default(
        fmu: &Fmu,
        start: Option<f64>,
        stop: Option<f64>,
        step: Option<f64>,
    ) -> Experiment {
        let default = fmu
            .model_description()
            .default_experiment
            .clone()
            .unwrap_or_default();
        let start = start.or(default.start_time).unwrap_or(0.0);
        let stop = stop.or(default.stop_time).unwrap_or(start + 1.0);
        let step = step.unwrap_or_else(|| default_step(start, stop, default.step_size));
        Experiment {
            start,
            stop,
            step,
            output_interval: None,
            tolerance: default.tolerance,
        }
    }
}

/// FMPy's default communication step from `start` to `stop` given the
/// DefaultExperiment `stepSize` (`simulate_fmu`: `while (stop_time - start_time) /
/// output_interval > 1000: output_interval *= 2`, else `auto_interval`).
fn default_step(start: f64, stop: f64, step_size: Option<f64>) -> f64 {
    let total = stop - start;
    match step_size {
        Some(mut h) if h > 0.0 && h.is_finite() => {
            while total / h > 1000.0 {
                h *= 2.0;
            }
            h
        }
        // FMPy would fail on a zero interval (log10(0)); any positive step then
        // makes the one row at the start time.
        _ if total <= 0.0 => 1.0,
        _ => auto_interval(total),
    }
}

/// FMPy's `fmpy.util.auto_interval(t)`: "a nice interval that divides t into 500 -
/// 1000 steps": `h = 10^(round(log10 t) − 3)`, then scaled by 5, 4, 2, 1/5, 1/4 or 1/2
/// by the number of samples `t / h` (numpy rounds half to even).
pub fn auto_interval(t: f64) -> f64 {
    let h = 10f64.powf(t.log10().round_ties_even() - 3.0);
    let n = t / h;
    if n >= 2500.0 {
        h * 5.0
    } else if n >= 2000.0 {
        h * 4.0
    } else if n >= 1000.0 {
        h * 2.0
    } else if n <= 200.0 {
        h / 5.0
    } else if n <= 250.0 {
        h / 4.0
    } else if n <= 500.0 {
        h / 2.0
    } else {
        h
    }
}

/// Which variables are recorded.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Record {
    /// Every variable of causality output (what FMPy records by default).
    #[default]
    Outputs,
    /// Every variable but Strings.
    All,
    Variables(Vec<String>),
}

/// A system under construction. The builder methods only store what they are given;
/// [`System::start`] checks all of it.
#[derive(Default)]
pub struct System {
    members: Vec<(String, Arc<Fmu>)>,
    starts: Vec<(String, String)>,
    connections: Vec<(String, String)>,
    inputs: Vec<(String, Signal)>,
    csv_inputs: Vec<(std::path::PathBuf, CsvInput)>,
    record: Record,
    options: InstanceOptions,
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

    /// External inputs from a CSV table: one per column, linear interpolation for
    /// Real inputs, hold for Integer and Boolean inputs. `path` is for messages.
    pub fn input_csv(&mut self, path: &Path, table: CsvInput) -> &mut Self {
        self.csv_inputs.push((path.to_path_buf(), table));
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

    /// Checks everything, instantiates and initializes the instances, and returns the
    /// simulation at the start time, its first row computed.
    pub fn start(self, experiment: &Experiment, algorithm: Algorithm) -> Result<Simulation> {
        let plan = Plan::new(self, experiment)?;
        Simulation::start(plan, experiment, algorithm)
    }
}

/// A variable of one instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Port {
    unit: usize,
    /// The index into the instance's `<ModelVariables>`.
    var: usize,
}

/// The three kinds of fmi2Get/fmi2Set calls that carry numbers. Enumerations are
/// Integers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Kind {
    Real,
    Integer,
    Boolean,
}

impl Kind {
    fn of(ty: VarType) -> Option<Kind> {
        match ty {
            VarType::Real => Some(Kind::Real),
            VarType::Integer | VarType::Enumeration => Some(Kind::Integer),
            VarType::Boolean => Some(Kind::Boolean),
            VarType::String => None,
        }
    }
}

/// A value in one of the per-instance buffers.
#[derive(Debug, Clone, Copy)]
struct Slot {
    unit: usize,
    kind: Kind,
    index: usize,
}

/// Value references and values of one instance, one vector per kind, so that reading
/// or writing all of them is at most three FMI calls.
#[derive(Debug, Default)]
struct Buffers {
    real: (Vec<ValueReference>, Vec<f64>),
    integer: (Vec<ValueReference>, Vec<i32>),
    boolean: (Vec<ValueReference>, Vec<i32>),
    /// Where each value reference already is, so that a variable is read once.
    index: HashMap<(Kind, ValueReference), usize>,
}

impl Buffers {
    fn slot(&mut self, kind: Kind, vr: ValueReference) -> usize {
        if let Some(&i) = self.index.get(&(kind, vr)) {
            return i;
        }
        let i = match kind {
            Kind::Real => push(&mut self.real, vr, 0.0),
            Kind::Integer => push(&mut self.integer, vr, 0),
            Kind::Boolean => push(&mut self.boolean, vr, 0),
        };
        self.index.insert((kind, vr), i);
        i
    }

    #[inline]
    fn get(&self, kind: Kind, index: usize) -> f64 {
        match kind {
            Kind::Real => self.real.1[index],
            Kind::Integer => f64::from(self.integer.1[index]),
            Kind::Boolean => f64::from(self.boolean.1[index]),
        }
    }

    #[inline]
    fn put(&mut self, kind: Kind, index: usize, v: f64) {
        match kind {
            Kind::Real => self.real.1[index] = v,
            // `as` saturates, and an i32 carried in an f64 comes back exactly.
            Kind::Integer => self.integer.1[index] = v.round() as i32,
            Kind::Boolean => self.boolean.1[index] = i32::from(v != 0.0),
        }
    }

    /// Inlined into the step loop, with the getters: the call would cost more than
    /// the checks.
    #[inline(always)]
    fn read<S: Readable>(&mut self, instance: &mut Instance<S>) -> Result<()> {
        if !self.real.0.is_empty() {
            instance.get_real(&self.real.0, &mut self.real.1)?;
        }
        if !self.integer.0.is_empty() {
            instance.get_integer(&self.integer.0, &mut self.integer.1)?;
        }
        if !self.boolean.0.is_empty() {
            instance.get_boolean(&self.boolean.0, &mut self.boolean.1)?;
        }
        Ok(())
    }

    fn write<S>(&self, instance: &mut Instance<S>) -> Result<()> {
        if !self.real.0.is_empty() {
            instance.set_real(&self.real.0, &self.real.1)?;
        }
        if !self.integer.0.is_empty() {
            instance.set_integer(&self.integer.0, &self.integer.1)?;
        }
        if !self.boolean.0.is_empty() {
            instance.set_boolean(&self.boolean.0, &self.boolean.1)?;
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
enum Source {
    Output(Slot),
    External(usize),
}

/// The inputs of one instance: the values to write and where each comes from.
#[derive(Debug, Default)]
struct Inputs {
    buffers: Buffers,
    /// (kind, index into `buffers`, source)
    sources: Vec<(Kind, usize, Source)>,
}

impl Inputs {
    #[inline]
    fn fill(&mut self, outputs: &[Buffers], signals: &mut [Signal], t: f64) {
        for &(kind, index, source) in &self.sources {
            let v = match source {
                Source::Output(s) => outputs[s.unit].get(s.kind, s.index),
                Source::External(k) => signals[k].at(t),
            };
            self.buffers.put(kind, index, v);
        }
    }
}

/// Everything [`System::start`] resolved, before any FMU call.
struct Plan {
    members: Vec<(String, Arc<Fmu>)>,
    /// Per unit: (variable, value, settable in state instantiated).
    starts: Vec<Vec<(usize, Value, bool)>>,
    outputs: Vec<Buffers>,
    inputs: Vec<Inputs>,
    signals: Vec<Signal>,
    columns: Vec<String>,
    column_slots: Vec<Slot>,
    /// Connection graph edges between units, and those into an input that some output
    /// of the receiving instance depends on directly.
    edges: Vec<(usize, usize)>,
    feedthrough: Vec<(usize, usize)>,
    options: InstanceOptions,
    /// The number of communication steps.
    steps: u64,
}

impl Plan {
    fn new(system: System, experiment: &Experiment) -> Result<Plan> {
        let System {
            members,
            starts,
            connections,
            inputs,
            csv_inputs,
            record,
            options,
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
            column_slots: Vec::new(),
            edges: Vec::new(),
            feedthrough: Vec::new(),
            options,
            members: Vec::new(),
            steps: check_grid(&members, experiment)?.0,
        };

        for (name, text) in &starts {
            let port = names.resolve(name)?;
            let var = names.variable(port);
            let value = Value::parse(text, var_type(var)).map_err(|e| Error::BadValue {
                text: format!("{name}={text}"),
                reason: format!("{} is a {}: {e}", name, var_type(var)),
            })?;
            let in_instantiated = settable_in_instantiated(var);
            if !in_instantiated && !settable_in_initialization_mode(var) {
                return Err(Error::BadValue {
                    text: format!("{name}={text}"),
                    reason: format!(
                        "{name} (causality {}, variability {}, initial {}) cannot be set: FMI 2.0 allows it neither after instantiation nor in initialization mode",
                        xml_name(var.causality()),
                        xml_name(var.variability()),
                        var.initial().map_or("none".to_string(), xml_name)
                    ),
                });
            }
            plan.starts[port.unit].push((port.var, value, in_instantiated));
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
            if sv.causality() != Causality::Output {
                return Err(bad(format!(
                    "{from} is not an output (its causality is {})",
                    xml_name(sv.causality())
                )));
            }
            if dv.causality() != Causality::Input {
                return Err(bad(format!(
                    "{to} is not an input (its causality is {})",
                    xml_name(dv.causality())
                )));
            }
            let (skind, dkind) = (Kind::of(var_type(sv)), Kind::of(var_type(dv)));
            if skind != dkind || skind.is_none() {
                return Err(bad(format!(
                    "{from} is {} and {to} is {}: a connection needs two Real, Integer or Boolean variables of the same type",
                    var_type(sv),
                    var_type(dv)
                )));
            }
            if src.unit == dst.unit {
                return Err(bad("an instance cannot be connected to itself".into()));
            }
            if let Some(other) = driven.insert(dst, text.clone()) {
                return Err(bad(format!("{to} is already driven by {other}")));
            }
            let kind = skind.expect("checked above");
            let slot = plan.read_slot(src, names.variable(src), kind);
            plan.add_input(dst, dv, kind, Source::Output(slot));
            plan.edges.push((src.unit, dst.unit));
            if has_feedthrough(members[dst.unit].1.model_description(), dst.var) {
                plan.feedthrough.push((src.unit, dst.unit));
            }
        }

        // (name, signal, the CSV file it comes from)
        let mut external: Vec<_> = inputs.into_iter().map(|(n, s)| (n, s, None)).collect();
        for (path, table) in csv_inputs {
            for (name, values) in table.names.into_iter().zip(table.columns) {
                // Continuous Reals are interpolated; discrete inputs and tunable
                // parameters hold their value until the next row (as FMPy does).
                let continuous = names.resolve(&name).is_ok_and(|p| {
                    let v = names.variable(p);
                    Kind::of(var_type(v)) == Some(Kind::Real)
                        && v.variability() == fmi2::md::Variability::Continuous
                });
                let signal = Signal::Table {
                    times: table.times.clone(),
                    values,
                    interpolation: if continuous {
                        Interpolation::Linear
                    } else {
                        Interpolation::Hold
                    },
                };
                external.push((name, signal, Some(path.clone())));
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

        let recorded: Vec<Port> = match &record {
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
                    Kind::of(var_type(v)).is_some()
                        && (record == Record::All || v.causality() == Causality::Output)
                })
                .collect(),
        };
        for port in recorded {
            let var = names.variable(port);
            let Some(kind) = Kind::of(var_type(var)) else {
                return Err(Error::BadValue {
                    text: names.display(port),
                    reason: "String variables cannot be recorded".into(),
                });
            };
            let slot = plan.read_slot(port, var, kind);
            plan.columns.push(names.display(port));
            plan.column_slots.push(slot);
        }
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
        let port = names.resolve(name)?;
        let var = names.variable(port);
        let bad = |reason: String| Error::BadValue {
            text: name.to_string(),
            reason,
        };
        // FMI 2.0 lets a master set inputs and tunable parameters between steps (as
        // FMPy does for input-file columns of either).
        let tunable = var.causality() == Causality::Parameter
            && var.variability() == fmi2::md::Variability::Tunable;
        if var.causality() != Causality::Input && !tunable {
            return Err(bad(format!(
                "an external input must drive an input or a tunable parameter, not a variable of causality {} and variability {}",
                xml_name(var.causality()),
                xml_name(var.variability())
            )));
        }
        let Some(kind) = Kind::of(var_type(var)) else {
            return Err(bad("String inputs are not supported".into()));
        };
        if let Some(other) = driven.insert(port, "an external input".into()) {
            return Err(bad(format!(
                "the input is driven twice: by {other} and by an external input"
            )));
        }
        self.signals.push(signal);
        self.add_input(port, var, kind, Source::External(self.signals.len() - 1));
        Ok(())
    }

    fn read_slot(&mut self, port: Port, var: &ScalarVariable, kind: Kind) -> Slot {
        let index = self.outputs[port.unit].slot(kind, var.value_reference);
        Slot {
            unit: port.unit,
            kind,
            index,
        }
    }

    fn add_input(&mut self, port: Port, var: &ScalarVariable, kind: Kind, source: Source) {
        let inputs = &mut self.inputs[port.unit];
        let index = inputs.buffers.slot(kind, var.value_reference);
        inputs.sources.push((kind, index, source));
    }
}

/// Looks names up in the system's instances.
struct Names<'a> {
    members: &'a [(String, Arc<Fmu>)],
}

impl Names<'_> {
    fn variable(&self, p: Port) -> &ScalarVariable {
        &self.members[p.unit].1.model_description().variables()[p.var]
    }

    /// `instance.variable`, or the plain name in a system of one instance.
    fn display(&self, p: Port) -> String {
        let var = &self.variable(p).name;
        if self.members.len() == 1 {
            var.clone()
        } else {
            format!("{}.{var}", self.members[p.unit].0)
        }
    }

    fn resolve(&self, name: &str) -> Result<Port> {
        let find = |unit: usize, var_name: &str| {
            let md = self.members[unit].1.model_description();
            md.variables()
                .iter()
                .position(|v| v.name == var_name)
                .map(|var| Port { unit, var })
        };
        if self.members.len() == 1 {
            if let Some(p) = find(0, name) {
                return Ok(p);
            }
        }
        if let Some((instance, var_name)) = name.split_once('.') {
            if let Some(unit) = self.members.iter().position(|(n, _)| n == instance) {
                if let Some(p) = find(unit, var_name) {
                    return Ok(p);
                }
            }
        }
        let all: Vec<String> = (0..self.members.len())
            .flat_map(|unit| {
                let md = self.members[unit].1.model_description();
                (0..md.variables().len()).map(move |var| Port { unit, var })
            })
            .map(|p| self.display(p))
            .collect();
        Err(Error::UnknownVariable {
            owner: match self.members {
                [(_, fmu)] => format!("the FMU {}", fmu.path().display()),
                _ => "the system".to_string(),
            },
            name: name.to_string(),
            suggestion: nearest(name, all.iter().map(String::as_str)),
        })
    }
}

fn var_type(v: &ScalarVariable) -> VarType {
    // ModelDescription::from_xml refuses variables without a type element.
    v.var_type().unwrap_or(VarType::Real)
}

/// FMPy's rule for start values set right after instantiation.
fn settable_in_instantiated(v: &ScalarVariable) -> bool {
    v.causality() == Causality::Input
        || (v.variability() != Variability::Constant
            && matches!(v.initial(), Some(Initial::Exact | Initial::Approx)))
}

/// FMPy's rule for start values set in initialization mode.
fn settable_in_initialization_mode(v: &ScalarVariable) -> bool {
    v.causality() == Causality::Input
        || (v.causality() != Causality::Parameter && v.variability() == Variability::Tunable)
        || (v.variability() != Variability::Constant && v.initial() == Some(Initial::Exact))
}

/// Whether some output of `md` depends directly on the variable at index `var`
/// (0-based). No outputs, no feedthrough. A missing `dependencies` attribute means
/// "depends on everything", and so does a description whose outputs are not listed in
/// `<ModelStructure><Outputs>` or with an unreadable list.
fn has_feedthrough(md: &ModelDescription, var: usize) -> bool {
    if !md
        .variables()
        .iter()
        .any(|v| v.causality() == Causality::Output)
    {
        return false;
    }
    let outputs = md.outputs();
    if outputs.is_empty() {
        return true;
    }
    let index = var as u32 + 1;
    outputs.iter().any(|o| match o.dependency_indices() {
        None | Some(Err(_)) => true,
        Some(Ok(deps)) => deps.contains(&index),
    })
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

/// The number of communication steps, and whether the last one is shorter.
fn check_grid(members: &[(String, Arc<Fmu>)], e: &Experiment) -> Result<(u64, bool)> {
    let bad = |reason: String| Err(Error::Setup(reason));
    if !(e.start.is_finite() && e.stop.is_finite() && e.stop >= e.start) {
        return bad(format!(
            "the stop time {} must be at or after the start time {}",
            e.stop, e.start
        ));
    }
    if !(e.step.is_finite() && e.step > 0.0) {
        return bad(format!(
            "the step size {} must be a positive number",
            e.step
        ));
    }
    let ratio = (e.stop - e.start) / e.step;
    if ratio > 1e12 {
        return bad(format!(
            "the step size {} makes {ratio} steps from {} to {}; that is more than 10^12",
            e.step, e.start, e.stop
        ));
    }
    let whole = ratio.round();
    if (ratio - whole).abs() <= 1e-9 * ratio.max(1.0) {
        return Ok((whole as u64, false));
    }
    if let Some((name, fmu)) = members
        .iter()
        .find(|(_, f)| !f.co_simulation().variable_step())
    {
        return bad(format!(
            "the step size {} does not divide the interval from {} to {} ({ratio} steps), and instance \"{name}\" ({}) cannot shorten the last step: its canHandleVariableCommunicationStepSize is not true. Choose a step size that divides the interval",
            e.step,
            e.start,
            e.stop,
            fmu.path().display()
        ));
    }
    Ok((ratio.floor() as u64 + 1, true))
}

/// How many steps make one output interval.
fn steps_per_output(e: &Experiment) -> Result<u64> {
    let Some(interval) = e.output_interval else {
        return Ok(1);
    };
    let k = interval / e.step;
    let whole = k.round();
    if !(whole >= 1.0 && (k - whole).abs() <= 1e-9 * k) {
        return Err(Error::Setup(format!(
            "the output interval {interval} must be a whole multiple of the step size {}",
            e.step
        )));
    }
    Ok(whole as u64)
}

/// Orders nodes `0..n` so that each comes after its predecessors along `edges`
/// (Kahn's algorithm); ties go to the lower index, and a cycle is broken at its
/// lowest-index node. The flag says whether a cycle had to be broken: the graph is
/// acyclic exactly when repeatedly taking nodes without unplaced predecessors takes
/// them all.
pub fn topological_order(n: usize, edges: &[(usize, usize)]) -> (Vec<usize>, bool) {
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut cyclic = false;
    while order.len() < n {
        let ready = (0..n)
            .find(|&v| !placed[v] && !edges.iter().any(|&(a, b)| b == v && a != v && !placed[a]));
        // No node is free of unplaced predecessors: break the cycle.
        let v = ready.unwrap_or_else(|| {
            cyclic = true;
            (0..n).find(|&v| !placed[v]).expect("order.len() < n")
        });
        placed[v] = true;
        order.push(v);
    }
    (order, cyclic)
}

/// The Gauss–Seidel order: the strongly connected components of the connection
/// graph in topological order; inside a component (a loop of connections), the
/// direct-feedthrough edges decide, so an instance whose outputs react at once to its
/// inputs steps after the instances that feed it.
pub fn gauss_seidel_order(
    n: usize,
    edges: &[(usize, usize)],
    feedthrough: &[(usize, usize)],
) -> Vec<usize> {
    // Reachability by repeated relaxation: systems have a handful of instances.
    let mut reach = vec![vec![false; n]; n];
    for &(a, b) in edges {
        reach[a][b] = true;
    }
    for k in 0..n {
        let via = reach[k].clone();
        for row in reach.iter_mut().filter(|row| row[k]) {
            for (r, &v) in row.iter_mut().zip(&via) {
                *r |= v;
            }
        }
    }
    let component: Vec<usize> = (0..n)
        .map(|i| {
            (0..n)
                .find(|&j| j == i || (reach[i][j] && reach[j][i]))
                .expect("i itself")
        })
        .collect();
    let between: Vec<(usize, usize)> = edges
        .iter()
        .map(|&(a, b)| (component[a], component[b]))
        .filter(|(a, b)| a != b)
        .collect();
    let mut order = Vec::with_capacity(n);
    for c in topological_order(n, &between)
        .0
        .into_iter()
        .filter(|&c| component[c] == c)
    {
        let members: Vec<usize> = (0..n).filter(|&i| component[i] == c).collect();
        let local = |i: usize| members.iter().position(|&m| m == i);
        let inner: Vec<(usize, usize)> = feedthrough
            .iter()
            .filter_map(|&(a, b)| Some((local(a)?, local(b)?)))
            .collect();
        order.extend(
            topological_order(members.len(), &inner)
                .0
                .into_iter()
                .map(|i| members[i]),
        );
    }
    order
}

/// Why a run ended before its stop time.
#[derive(Debug, Clone, PartialEq)]
pub struct Stop {
    pub instance: String,
    /// The communication point from which the step was discarded.
    pub time: f64,
    /// The FMU asked to end the simulation (`fmi2Terminated`).
    pub terminated: bool,
    pub last_successful_time: Option<f64>,
    /// The instance's last log line, if any.
    pub reason: String,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "instance \"{}\" discarded the step from t={}{}",
            self.instance,
            self.time,
            if self.terminated {
                " and asked to terminate"
            } else {
                ""
            }
        )?;
        if !self.reason.is_empty() {
            write!(f, ": {}", self.reason)?;
        }
        Ok(())
    }
}

/// What one [`Simulation::step`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// Advanced one communication step; no row is due.
    Stepped,
    /// Advanced, and a row is due at [`Simulation::time`]: see [`Simulation::row`].
    Record,
    /// The run is over: the stop time was reached (`None`) or an FMU discarded a step.
    Ended(Option<Stop>),
}

/// What one [`Simulation::advance`] did: [`Progress`] without the `Stop`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Advance {
    Stepped,
    /// A row is due; it is not filled yet.
    Row,
    /// `Simulation::ended` says why.
    Ended,
}

/// A started system; call [`Simulation::step`] in a loop, or [`Simulation::run`].
pub struct Simulation {
    instances: Vec<Instance<Stepping>>,
    outputs: Vec<Buffers>,
    inputs: Vec<Inputs>,
    signals: Vec<Signal>,
    order: Vec<usize>,
    algorithm: Algorithm,
    columns: Vec<String>,
    /// Where the row's values come from, as runs of consecutive buffer values.
    column_runs: Vec<Run>,
    /// The instance whose Real output buffer holds exactly the recorded columns, in
    /// order, and feeds no input (one FMU recording its outputs, the usual case). A
    /// due row is then that buffer, and `fill_row` swaps it with `row` rather than
    /// copying it: the swapped-in stale buffer is overwritten by the next
    /// `fmi2GetReal` before anything reads it.
    row_is_buffer: Option<usize>,
    row: Vec<f64>,
    start: f64,
    stop: f64,
    step: f64,
    steps: u64,
    steps_per_output: u64,
    /// Steps left until the next row is due (a countdown rather than
    /// `taken % steps_per_output`: no division per step).
    until_row: u64,
    taken: u64,
    time: f64,
    ended: Option<Option<Stop>>,
    warnings: Vec<String>,
}

impl Simulation {
    fn start(plan: Plan, e: &Experiment, algorithm: Algorithm) -> Result<Simulation> {
        let steps_per_output = steps_per_output(e)?;
        let Plan {
            members,
            starts,
            mut outputs,
            mut inputs,
            mut signals,
            columns,
            column_slots,
            edges,
            feedthrough,
            options,
            steps,
        } = plan;
        let n = members.len();
        let mut warnings = Vec::new();
        let (init_order, algebraic_loop) = topological_order(n, &feedthrough);
        if algebraic_loop {
            warnings.push(
                "the connections form an algebraic loop (a cycle of direct feedthrough); it is broken by using the previous values"
                    .to_string(),
            );
        }

        let mut initializing = Vec::with_capacity(n);
        for ((name, fmu), starts) in members.iter().zip(&starts) {
            let mut instance = Instance::instantiate(fmu, name, options)?;
            instance.setup_experiment(e.tolerance, e.start, Some(e.stop))?;
            apply_starts(&mut instance, fmu, starts, true)?;
            let mut instance = instance.enter_initialization_mode()?;
            apply_starts(&mut instance, fmu, starts, false)?;
            initializing.push(instance);
        }
        // Inputs in the order of direct feedthrough, so that an output computed from
        // an input already reflects it when it is passed on.
        for &j in &init_order {
            for &(_, _, source) in &inputs[j].sources {
                if let Source::Output(s) = source {
                    outputs[s.unit].read(&mut initializing[s.unit])?;
                }
            }
            inputs[j].fill(&outputs, &mut signals, e.start);
            inputs[j].buffers.write(&mut initializing[j])?;
        }
        let mut instances = Vec::with_capacity(n);
        for instance in initializing {
            instances.push(instance.exit_initialization_mode()?);
        }
        for (buffers, instance) in outputs.iter_mut().zip(&mut instances) {
            buffers.read(instance)?;
        }
        let order = match algorithm {
            Algorithm::GaussSeidel => gauss_seidel_order(n, &edges, &feedthrough),
            Algorithm::Jacobi => (0..n).collect(),
        };
        let column_runs = Run::of(&column_slots);
        let row_is_buffer = row_is_buffer(&column_runs, &outputs, &inputs);
        let mut sim = Simulation {
            instances,
            outputs,
            inputs,
            signals,
            order,
            algorithm,
            row: vec![0.0; columns.len()],
            columns,
            row_is_buffer,
            column_runs,
            start: e.start,
            stop: e.stop,
            step: e.step,
            steps,
            steps_per_output,
            until_row: steps_per_output,
            taken: 0,
            time: e.start,
            ended: None,
            warnings,
        };
        sim.fill_row();
        Ok(sim)
    }

    /// The recorded variables' names, in column order (without "time").
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The recorded values at the last row's time (refreshed when a step returns
    /// [`Progress::Record`]).
    pub fn row(&self) -> &[f64] {
        &self.row
    }

    /// Notes about the system, such as an algebraic loop.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The instances, in the order they were added.
    pub fn instances(&self) -> &[Instance<Stepping>] {
        &self.instances
    }

    pub fn is_ended(&self) -> bool {
        self.ended.is_some()
    }

    /// One communication step of every instance.
    pub fn step(&mut self) -> Result<Progress> {
        Ok(match self.advance()? {
            Advance::Stepped => Progress::Stepped,
            Advance::Row => {
                self.fill_row();
                Progress::Record
            }
            Advance::Ended => Progress::Ended(self.stop_reason()),
        })
    }

    /// Records the current row, then steps to the end; returns why it ended.
    pub fn run(&mut self, recorder: &mut dyn Recorder) -> Result<Option<Stop>> {
        recorder.header(&self.columns)?;
        recorder.row(self.time, &self.row)?;
        loop {
            match self.advance()? {
                Advance::Stepped => {}
                Advance::Row => {
                    self.fill_row();
                    recorder.row(self.time, &self.row)?;
                }
                Advance::Ended => return Ok(self.stop_reason()),
            }
        }
    }

    /// [`Simulation::step`] without building a [`Progress`] or the row: `run` calls
    /// it in its loop, so the hot path moves a one-byte [`Advance`] instead of an
    /// `Option<Stop>`, and everything rare is out of line.
    #[inline(always)]
    fn advance(&mut self) -> Result<Advance> {
        if self.taken == self.steps || self.ended.is_some() {
            return Ok(self.end());
        }
        let t = self.time;
        let next = if self.taken + 1 == self.steps {
            self.stop
        } else {
            self.start + (self.taken + 1) as f64 * self.step
        };
        let h = next - t;
        match self.algorithm {
            Algorithm::GaussSeidel => {
                for k in 0..self.order.len() {
                    let j = self.order[k];
                    self.set_inputs(j, t)?;
                    if !self.do_step(j, t, h)? {
                        return Ok(Advance::Ended);
                    }
                    self.outputs[j].read(&mut self.instances[j])?;
                }
            }
            Algorithm::Jacobi => {
                for j in 0..self.instances.len() {
                    self.set_inputs(j, t)?;
                }
                for j in 0..self.instances.len() {
                    if !self.do_step(j, t, h)? {
                        return Ok(Advance::Ended);
                    }
                }
                for (buffers, instance) in self.outputs.iter_mut().zip(&mut self.instances) {
                    buffers.read(instance)?;
                }
            }
        }
        self.taken += 1;
        self.time = next;
        self.until_row -= 1;
        if self.until_row == 0 || self.taken == self.steps {
            if self.until_row == 0 {
                self.until_row = self.steps_per_output;
            }
            return Ok(Advance::Row);
        }
        Ok(Advance::Stepped)
    }

    /// The run is over: the stop time was reached now, or it ended before.
    #[cold]
    fn end(&mut self) -> Advance {
        if self.ended.is_none() {
            self.ended = Some(None);
        }
        Advance::Ended
    }

    /// Why the run ended, once [`Simulation::advance`] said it did.
    #[cold]
    fn stop_reason(&self) -> Option<Stop> {
        self.ended.clone().expect("set when the run ended")
    }

    /// The check is inlined into `step`; the work, if any, is not.
    #[inline(always)]
    fn set_inputs(&mut self, j: usize, t: f64) -> Result<()> {
        if self.inputs[j].sources.is_empty() {
            return Ok(());
        }
        self.write_inputs(j, t)
    }

    #[inline(never)]
    fn write_inputs(&mut self, j: usize, t: f64) -> Result<()> {
        let inputs = &mut self.inputs[j];
        inputs.fill(&self.outputs, &mut self.signals, t);
        inputs.buffers.write(&mut self.instances[j])
    }

    /// `fmi2DoStep` of instance `j`; false if it discarded the step, and then
    /// `self.ended` says why. (A bool rather than an `Option<Stop>`, which the hot
    /// path would move around at every step.)
    #[inline(always)]
    fn do_step(&mut self, j: usize, t: f64, h: f64) -> Result<bool> {
        match self.instances[j].do_step(t, h)? {
            StepOutcome::Complete => Ok(true),
            StepOutcome::Discarded {
                terminated,
                last_successful_time,
            } => {
                self.discarded(j, t, terminated, last_successful_time);
                Ok(false)
            }
        }
    }

    #[cold]
    fn discarded(&mut self, j: usize, t: f64, terminated: bool, last_successful_time: Option<f64>) {
        let instance = &self.instances[j];
        self.ended = Some(Some(Stop {
            instance: instance.name().to_string(),
            time: t,
            terminated,
            last_successful_time,
            reason: instance
                .log()
                .last()
                .map(|l| l.message.clone())
                .unwrap_or_default(),
        }));
    }

    #[inline(always)]
    fn fill_row(&mut self) {
        match self.row_is_buffer {
            Some(unit) => std::mem::swap(&mut self.row, &mut self.outputs[unit].real.1),
            None => self.copy_row(),
        }
    }

    fn copy_row(&mut self) {
        for run in &self.column_runs {
            let row = &mut self.row[run.column..run.column + run.len];
            let buffers = &self.outputs[run.unit];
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

/// See `Simulation::row_is_buffer`.
fn row_is_buffer(runs: &[Run], outputs: &[Buffers], inputs: &[Inputs]) -> Option<usize> {
    let [run] = runs else { return None };
    let feeds_an_input = inputs.iter().any(|i| {
        i.sources
            .iter()
            .any(|&(_, _, source)| matches!(source, Source::Output(s) if s.unit == run.unit))
    });
    let whole_buffer =
        run.kind == Kind::Real && run.index == 0 && run.len == outputs[run.unit].real.1.len();
    (whole_buffer && !feeds_an_input).then_some(run.unit)
}

fn apply_starts<S>(
    instance: &mut Instance<S>,
    fmu: &Fmu,
    starts: &[(usize, Value, bool)],
    instantiated: bool,
) -> Result<()> {
    for (var, value, in_instantiated) in starts {
        if *in_instantiated != instantiated {
            continue;
        }
        let vr = [fmu.model_description().variables()[*var].value_reference];
        match value {
            Value::Real(v) => instance.set_real(&vr, &[*v])?,
            Value::Integer(v) => instance.set_integer(&vr, &[*v])?,
            Value::Boolean(v) => instance.set_boolean(&vr, &[i32::from(*v)])?,
            Value::String(v) => instance.set_string(&vr, &[v.as_str()])?,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topological_orders() {
        assert_eq!(topological_order(3, &[]), (vec![0, 1, 2], false));
        assert_eq!(
            topological_order(3, &[(2, 0), (1, 0)]),
            (vec![1, 2, 0], false)
        );
        assert_eq!(
            topological_order(3, &[(0, 1), (1, 0), (2, 0)]),
            (vec![2, 0, 1], true)
        );
        assert!(topological_order(2, &[(0, 1), (1, 0)]).1);
        assert!(!topological_order(3, &[(0, 1), (1, 2), (0, 2)]).1);
        // A cycle behind an acyclic part is still found.
        assert_eq!(
            topological_order(4, &[(0, 1), (1, 2), (2, 3), (3, 2)]),
            (vec![0, 1, 2, 3], true)
        );
    }

    #[test]
    fn gauss_seidel_respects_feedthrough_inside_loops() {
        // 0 = engine, 1 = driveline, 2 = driver feeding the engine. The engine's
        // torque reacts directly to the driveline speed; the driveline has states.
        let edges = [(0, 1), (1, 0), (2, 0)];
        let feedthrough = [(1, 0), (2, 0)];
        assert_eq!(gauss_seidel_order(3, &edges, &feedthrough), [2, 1, 0]);
        // Without feedthrough information the loop keeps the declaration order.
        assert_eq!(gauss_seidel_order(3, &edges, &[]), [2, 0, 1]);
        // A chain.
        assert_eq!(gauss_seidel_order(3, &[(2, 1), (1, 0)], &[]), [2, 1, 0]);
    }

    fn md(structure: &str) -> ModelDescription {
        ModelDescription::from_xml(&format!(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="p" valueReference="1" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
    {structure}"#
        ))
        .unwrap()
    }

    #[test]
    fn feedthrough_follows_the_dependencies() {
        let y = r#"<ScalarVariable name="y" valueReference="2" causality="output"><Real/></ScalarVariable>
  </ModelVariables>"#;
        let with = |outputs: &str| {
            md(&format!(
                "{y}<ModelStructure><Outputs>{outputs}</Outputs></ModelStructure></fmiModelDescription>"
            ))
        };
        // An FMU without outputs has nothing to feed through (a sink, a logger).
        let sink = md("</ModelVariables></fmiModelDescription>");
        assert!(!has_feedthrough(&sink, 0));
        assert!(!has_feedthrough(
            &with(r#"<Unknown index="3" dependencies=""/>"#),
            0
        ));
        let on_u = with(r#"<Unknown index="3" dependencies="1"/>"#);
        assert!(has_feedthrough(&on_u, 0));
        assert!(!has_feedthrough(&on_u, 1));
        // No dependencies attribute, or outputs not listed: on everything.
        assert!(has_feedthrough(&with(r#"<Unknown index="3"/>"#), 0));
        let unlisted = md(&format!("{y}</fmiModelDescription>"));
        assert!(has_feedthrough(&unlisted, 0));
    }

    #[test]
    fn default_steps_are_fmpys() {
        // fmpy.util.auto_interval, worked by hand: 10^(round(log10 t) − 3), scaled.
        assert_eq!(auto_interval(1.0), 0.002);
        assert_eq!(auto_interval(5.0), 0.005);
        assert_eq!(auto_interval(30.0), 0.05);
        assert_eq!(auto_interval(100.0), 0.2);
        // The DefaultExperiment stepSize, doubled while there are more than 1000 steps.
        assert_eq!(default_step(0.0, 10.0, Some(0.01)), 0.01);
        assert_eq!(default_step(0.0, 30.0, Some(0.01)), 0.04);
        assert_eq!(default_step(10.0, 40.0, Some(0.01)), 0.04);
        assert_eq!(default_step(0.0, 300.0, Some(0.1)), 0.4);
        assert_eq!(default_step(0.0, 30.0, None), 0.05);
    }

    #[test]
    fn a_simulation_can_move_to_another_thread() {
        fn assert_send<T: Send>() {}
        assert_send::<Simulation>();
    }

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

    #[test]
    fn algorithm_names() {
        assert_eq!("jacobi".parse::<Algorithm>().unwrap(), Algorithm::Jacobi);
        assert!("gauss"
            .parse::<Algorithm>()
            .unwrap_err()
            .to_string()
            .contains("gauss-seidel"));
    }

    #[test]
    fn output_interval_must_be_a_multiple() {
        let mut e = Experiment::new(0.0, 1.0, 0.1);
        assert_eq!(steps_per_output(&e).unwrap(), 1);
        e.output_interval = Some(0.3);
        assert_eq!(steps_per_output(&e).unwrap(), 3);
        e.output_interval = Some(0.25);
        assert!(steps_per_output(&e)
            .unwrap_err()
            .to_string()
            .contains("multiple"));
        assert_eq!(check_grid(&[], &e).unwrap(), (10, false));
        let e = Experiment::new(0.0, 1.0, 0.3);
        assert_eq!(
            check_grid(&[], &e).unwrap(),
            (4, true),
            "no members: nobody refuses"
        );
        assert!(check_grid(&[], &Experiment::new(1.0, 0.0, 0.1)).is_err());
        assert!(check_grid(&[], &Experiment::new(0.0, 1.0, 0.0)).is_err());
    }
}
