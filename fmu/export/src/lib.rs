//! Write an FMI 2.0 Co-Simulation FMU in plain Rust.
//!
//! A model is a type that implements [`Model`]: a variable table (names, units,
//! ranges, sources, dependencies), construction from parameters, initialisation,
//! outputs and a step. [`export_fmu!`] then generates all 34 `fmi2*` C functions for
//! it, with the FMI 2.0 state machine, range checks, logging, FMU state get/set and
//! serialisation, and panics caught at the boundary. The `modelDescription.xml` comes
//! from the same table ([`model_description`]), and its GUID is a hash of it, so a
//! stale description cannot be paired with a new binary.
//!
//! All dynamic state of an instance lives in its [`Values`] (one `f64` per variable):
//! a model struct holds only what it derives from parameters, so an FMU state is the
//! values, the time and the FMI state, and restoring one rebuilds the model with
//! [`Model::new`].

mod description;
#[doc(hidden)]
pub mod ffi;
mod instance;
mod snapshot;
mod table;

pub use description::{guid, model_description, model_description_xml};
pub use fmi2;
pub use table::{check_table, unit, Kind, Var, Variable, UNITS};

/// What the model description says about the FMU besides its variables.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    /// `modelIdentifier`: the name of the shared library and of the `.fmu`.
    pub model_identifier: &'static str,
    pub model_name: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    /// `<DefaultExperiment>`: what `fmpy simulate X.fmu` runs without options.
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// The log categories every exported FMU offers (`<LogCategories>`).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Initialisation, termination, reset and FMU state events",
    ),
    (
        "logStatusError",
        "Messages that come with fmi2Error (always logged)",
    ),
    (
        "logStatusFatal",
        "Messages that come with fmi2Fatal (always logged)",
    ),
    ("logCalls", "Every fmi2 function call"),
];

/// The values of all variables of one instance, indexed by [`Var`].
#[derive(Debug, Clone, PartialEq)]
pub struct Values(pub Vec<f64>);

impl Values {
    /// The start values of a table; calculated variables start as NaN so that using
    /// one before the model computed it cannot go unnoticed.
    pub fn start(table: &[Variable]) -> Values {
        Values(table.iter().map(|v| v.start.unwrap_or(f64::NAN)).collect())
    }

    pub fn bool(&self, v: Var) -> bool {
        self.0[v.0] != 0.0
    }
}

impl std::ops::Index<Var> for Values {
    type Output = f64;
    fn index(&self, v: Var) -> &f64 {
        &self.0[v.0]
    }
}

impl std::ops::IndexMut<Var> for Values {
    fn index_mut(&mut self, v: Var) -> &mut f64 {
        &mut self.0[v.0]
    }
}

/// A vehicle model, written once as plain Rust.
///
/// The exporter guarantees that every parameter and input is within its table range
/// when these functions run; cross-parameter conditions are the model's to check in
/// [`Model::new`], with a message naming the parameters.
pub trait Model: Sized + 'static {
    const INFO: ModelInfo;
    /// The variable table, usually declared with [`variables!`].
    const VARIABLES: &'static [Variable];

    /// Derives the model's constants from its parameters. Must depend on parameters
    /// only: it is also how a restored FMU state rebuilds the model.
    fn new(values: &Values) -> Result<Self, String>;

    /// Sets the states at the end of initialisation (from parameters and inputs).
    fn initialize(&mut self, values: &mut Values, time: f64) -> Result<(), String>;

    /// Computes the outputs from states, inputs and parameters; called after
    /// initialisation, after every step and when an input changed.
    fn outputs(&self, values: &mut Values, time: f64);

    /// Advances the states from `time` to `time + h`.
    fn step(&mut self, values: &mut Values, time: f64, h: f64) -> Result<(), String>;
}
