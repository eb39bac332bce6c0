//! Write FMI 2.0 and FMI 3.0 Co-Simulation FMUs in plain Rust.
//!
//! A model is a type that implements [`Model`]: a variable table (names, units, ranges,
//! sources, dependencies), construction from parameters, initialisation, outputs and a
//! step. [`export_fmu!`] then generates all 34 `fmi2*` C functions for it. They bring the
//! FMI 2.0 state machine, range checks, logging, FMU state get/set and serialisation, and
//! catch panics at the boundary. Beside them, in the same binary, come the 75 `fmi3*`
//! functions of FMI 3.0 over the same instance code. Both model descriptions come from the
//! same table ([`model_description`], [`model_description3`]). The GUID is a hash of the
//! description, so a stale description cannot be paired with a new binary. A bad table is a
//! build error ([`assert_table`]).
//!
//! # All model state is FMU state
//!
//! An instance's dynamic state is its [`Values`] (one value per variable) and the model's
//! [`Model::State`], which the kit owns. `step` gets the model as `&self`, so the model
//! struct holds only what it derives from parameters. It must be `Sync`, which rules out
//! `Cell` and `RefCell`. An FMU state (`fmi2GetFMUstate`) is then the values, the `State`,
//! the times and the FMI state, nothing else. Restoring one rebuilds nothing unless it was
//! deserialised; then [`Model::new`] rebuilds the model from the restored parameters. The
//! capability flags `canGetAndSetFMUstate` and `canSerializeFMUstate` are true by
//! construction.
//!
//! # Tunable parameters
//!
//! A parameter declared with [`Variable::tunable`] may be set between steps. The kit then
//! rebuilds the model with [`Model::new`] from the new values and keeps the `State`; the
//! next `fmi2DoStep` runs with the new model. If `new` refuses the values, the set is
//! refused with `new`'s message.
//!
//! # Driving a model from Rust
//!
//! [`Direct`] runs a model through the same instance code (state machine, set checks,
//! tunable rebuilds, FMU states) without the C ABI, for the model crates' own tests.

mod description;
mod direct;
mod error;
mod export;
#[doc(hidden)]
pub mod ffi;
mod instance;
pub mod integrate;
mod snapshot;
mod table;
#[cfg(test)]
mod tests;
#[doc(hidden)]
pub mod v3;

pub use description::{guid, model_description, model_description_xml};
pub use direct::{Direct, Saved};
pub use error::{DescriptionError, Error, SnapshotError};
pub use fmi2;
pub use fmi3;
pub use instance::LogLine;
pub use table::{
    assert_table, check_table, table_problem, unit, Initially, Kind, Problem, RangeError, Sourced,
    TableError, Var, Variable, ALL_INPUTS_AND_PARAMETERS, UNITS,
};
pub use v3::{instantiation_token, model_description3, model_description3_xml, TIME_NAME};

use std::path::{Path, PathBuf};

/// Standard acceleration of gravity g₀ (m/s²): 9.80665 exactly, by definition (3rd CGPM,
/// 1901; ISO 80000-3). One definition for every model of the kit.
pub const G0: f64 = 9.80665;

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

/// A model's [`ModelInfo`] from its crate's metadata: the description and version of
/// its `Cargo.toml`, the identifier (also the model name) and the default experiment.
///
/// ```
/// const INFO: fmu_export::ModelInfo = fmu_export::model_info! {
///     identifier: "Engine", start_time: 0.0, stop_time: 10.0, step_size: 0.01,
/// };
/// assert_eq!(INFO.version, env!("CARGO_PKG_VERSION"));
/// ```
#[macro_export]
macro_rules! model_info {
    (
        identifier: $id:literal,
        start_time: $start:expr,
        stop_time: $stop:expr,
        step_size: $step:expr $(,)?
    ) => {
        $crate::ModelInfo {
            model_identifier: $id,
            model_name: $id,
            description: env!("CARGO_PKG_DESCRIPTION"),
            version: env!("CARGO_PKG_VERSION"),
            start_time: $start,
            stop_time: $stop,
            step_size: $step,
        }
    };
}

/// The log categories every exported FMU offers (`<LogCategories>`).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Initialisation, termination, reset and FMU state events",
    ),
    (
        "logStatusDiscard",
        "Messages that come with fmi2Discard (a status that is not available)",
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

/// The values of all variables of one instance, indexed by [`Var`]: a number for
/// every Real, Integer and Boolean, a text for every String.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    numbers: Vec<f64>,
    /// One entry per variable; empty for those that are not Strings.
    strings: Vec<String>,
}

impl Values {
    /// The start values of a table; calculated variables start as NaN so that using
    /// one before the model computed it cannot go unnoticed.
    pub fn start(table: &[Variable]) -> Values {
        Values {
            numbers: table.iter().map(|v| v.start.unwrap_or(f64::NAN)).collect(),
            strings: table
                .iter()
                .map(|v| v.start_str.unwrap_or_default().to_string())
                .collect(),
        }
    }

    /// A Real, Integer or Boolean variable as the type it is read into:
    /// `let on: bool = v.get(FLAG)`. (A Real reads as `v[X]` too.)
    pub fn get<T: Scalar>(&self, v: Var) -> T {
        T::from_number(self.numbers[v.0])
    }

    /// Writes a Real, Integer or Boolean variable: `v.set(FLAG, true)`.
    pub fn set<T: Scalar>(&mut self, v: Var, x: T) {
        self.numbers[v.0] = x.to_number();
    }

    /// A String variable.
    pub fn string(&self, v: Var) -> &str {
        &self.strings[v.0]
    }

    pub fn set_string(&mut self, v: Var, text: &str) {
        text.clone_into(&mut self.strings[v.0]);
    }

    pub(crate) fn numbers(&self) -> &[f64] {
        &self.numbers
    }

    pub(crate) fn strings(&self) -> &[String] {
        &self.strings
    }

    pub(crate) fn from_parts(numbers: Vec<f64>, strings: Vec<String>) -> Values {
        Values { numbers, strings }
    }
}

impl std::ops::Index<Var> for Values {
    type Output = f64;
    fn index(&self, v: Var) -> &f64 {
        &self.numbers[v.0]
    }
}

impl std::ops::IndexMut<Var> for Values {
    fn index_mut(&mut self, v: Var) -> &mut f64 {
        &mut self.numbers[v.0]
    }
}

/// A Real, Integer or Boolean value as a model reads and writes it. The kit stores all
/// three in an `f64`, exactly: an Integer is whole and a Boolean 0 or 1 (the set
/// checks of the kit see to it).
pub trait Scalar: Copy {
    fn from_number(x: f64) -> Self;
    fn to_number(self) -> f64;
}

impl Scalar for f64 {
    fn from_number(x: f64) -> f64 {
        x
    }
    fn to_number(self) -> f64 {
        self
    }
}

impl Scalar for i32 {
    fn from_number(x: f64) -> i32 {
        x as i32
    }
    fn to_number(self) -> f64 {
        f64::from(self)
    }
}

impl Scalar for bool {
    fn from_number(x: f64) -> bool {
        x != 0.0
    }
    fn to_number(self) -> f64 {
        f64::from(u8::from(self))
    }
}

/// The type of a field of a [`table_struct!`]: every [`Scalar`], and a model's enum
/// coded as an Integer (`None` for a code that names no variant).
pub trait FromValue: Sized {
    fn from_value(x: f64) -> Option<Self>;
}

impl<T: Scalar> FromValue for T {
    fn from_value(x: f64) -> Option<T> {
        Some(T::from_number(x))
    }
}

/// One field of a [`table_struct!`]: an error naming the variable if its value is not
/// one of the type's.
#[doc(hidden)]
pub fn read_value<T: FromValue>(
    values: &Values,
    table: &[Variable],
    var: Var,
) -> Result<T, ModelError> {
    let x = values[var];
    T::from_value(x).ok_or_else(|| {
        let name = table.get(var.0).map_or("?", |v| v.name);
        ModelError::new(format!(
            "{name} = {x} is not one of the values the model knows"
        ))
    })
}

/// What a model may know of its surroundings: the FMU's `resources/` folder.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Env {
    resources: Option<PathBuf>,
}

impl Env {
    pub fn new(resources: Option<PathBuf>) -> Env {
        Env { resources }
    }

    /// The unpacked FMU's `resources/` folder, from `fmuResourceLocation`.
    pub fn resources(&self) -> Option<&Path> {
        self.resources.as_deref()
    }

    /// A file in `resources/`; an error if the importer gave no resource location.
    pub fn resource(&self, name: &str) -> Result<PathBuf, ModelError> {
        self.resources
            .as_ref()
            .map(|r| r.join(name))
            .ok_or_else(|| {
                ModelError::new(format!(
                    "the resource \"{name}\" is needed, but the importer gave no resource location"
                ))
            })
    }

    /// From the `fmuResourceLocation` argument of `fmi2Instantiate`: a `file:` URI
    /// (`file:///p`, `file:/p` or `file://localhost/p`, percent-encoded). Anything
    /// else gives no folder.
    pub fn from_uri(uri: Option<&str>) -> Env {
        let path = uri.and_then(|u| {
            let rest = u
                .strip_prefix("file://localhost/")
                .or_else(|| u.strip_prefix("file:///"))
                .or_else(|| u.strip_prefix("file:/"))?;
            percent_decode(&format!("/{}", rest.trim_start_matches('/')))
        });
        Env {
            resources: path.map(|p| PathBuf::from(native_path(p, cfg!(windows)))),
        }
    }
}

impl Env {
    /// From the `resourcePath` argument of FMI 3.0's instantiate functions: a native
    /// path, as a rule with a trailing separator (which is dropped). A `file:` URI,
    /// which FMI 2.0 passed and some importers still pass, is read as one; an empty
    /// path gives no folder.
    pub fn from_path(path: Option<&str>) -> Env {
        match path {
            Some(p) if p.starts_with("file:") => Env::from_uri(Some(p)),
            Some(p) => {
                let p = trim_separators(p, cfg!(windows));
                Env {
                    resources: (!p.is_empty()).then(|| PathBuf::from(p)),
                }
            }
            None => Env::default(),
        }
    }
}

/// A native path without its trailing separators (`/`, and `\` on Windows), but
/// never shorter than a root: `/` stays `/`, `C:\` stays `C:\`.
fn trim_separators(path: &str, windows: bool) -> &str {
    let is_sep = |c: char| c == '/' || (windows && c == '\\');
    let trimmed = path.trim_end_matches(is_sep);
    let root = trimmed.is_empty() || (windows && trimmed.len() == 2 && trimmed.ends_with(':'));
    if root && trimmed.len() < path.len() {
        &path[..trimmed.len() + 1]
    } else {
        trimmed
    }
}

/// A file URI's decoded path as the platform names it: on Windows the path of
/// `file:///C:/x` is `C:/x`, not `/C:/x` (as FMPy and every Windows tool write it).
fn native_path(path: String, windows: bool) -> String {
    let b = path.as_bytes();
    let drive = b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':';
    if windows && drive {
        path[1..].to_string()
    } else {
        path
    }
}

/// `%XX` escapes of a URI path; `None` if one is malformed or the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Why a model refused to be built, initialised or stepped: a message naming the
/// variables concerned (`format!(…).into()` makes one). From [`Model::step`] it may
/// instead say that the model ends within the step ([`ModelError::ended`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ModelError {
    message: String,
    ended_at: Option<f64>,
}

impl ModelError {
    pub fn new(message: impl Into<String>) -> ModelError {
        ModelError {
            message: message.into(),
            ended_at: None,
        }
    }

    /// The model's validity ends at `at`, within the step (the end of a record, a
    /// finite horizon), and `step` has advanced the state to `at`. The kit answers
    /// the step with fmi2Discard, then fmi2Terminated = true and
    /// fmi2LastSuccessfulTime = `at`, the way FMI 2.0 (section 4.2.3) has a slave
    /// end a simulation: the importer ends the run there, with its results.
    pub fn ended(at: f64, why: impl Into<String>) -> ModelError {
        ModelError {
            message: why.into(),
            ended_at: Some(at),
        }
    }

    pub fn message(&self) -> &str {
        &self.message
    }

    /// Where the model ends, for an error made by [`ModelError::ended`].
    pub fn ended_at(&self) -> Option<f64> {
        self.ended_at
    }
}

impl From<String> for ModelError {
    fn from(s: String) -> ModelError {
        ModelError::new(s)
    }
}

impl From<&str> for ModelError {
    fn from(s: &str) -> ModelError {
        ModelError::new(s)
    }
}

impl From<RangeError> for ModelError {
    fn from(e: RangeError) -> ModelError {
        ModelError::new(e.to_string())
    }
}

/// A vehicle model, written once as plain Rust.
///
/// The exporter guarantees that every parameter and input is within its table range
/// when these functions run; cross-parameter conditions are the model's to check in
/// [`Model::new`], with a message naming the parameters.
pub trait Model: Sized + Send + Sync + 'static {
    const INFO: ModelInfo;
    /// The variable table, usually declared with [`variables!`].
    const VARIABLES: &'static [Variable];

    /// Everything that evolves besides the variable values: discrete modes, timers,
    /// delay lines. The kit keeps it, saves and restores it with FMU states and
    /// serialises it (postcard). `()` for a model whose state is all in its values.
    type State: Clone
        + std::fmt::Debug
        + serde::Serialize
        + serde::de::DeserializeOwned
        + Send
        + Sync
        + 'static;

    /// Derives the model's constants from its parameters (and resources): a pure
    /// function of the parameter values, since it is also how a tunable change and a
    /// deserialised FMU state rebuild the model.
    fn new(values: &Values, env: &Env) -> Result<Self, ModelError>;

    /// The initial state, at the end of initialisation (from parameters and inputs);
    /// may also write initial values of outputs and locals into `values`.
    fn initialize(&self, values: &mut Values, time: f64) -> Result<Self::State, ModelError>;

    /// Computes the outputs from the state, inputs and parameters; called after
    /// initialisation, after every step and when an input changed.
    fn outputs(&self, state: &Self::State, values: &mut Values, time: f64);

    /// Checks a restored FMU state against the model (which, for a deserialised state,
    /// was rebuilt from the state's parameters by [`Model::new`]). It is for a model
    /// whose `new` reads more than its parameters, e.g. a user's data file named by a
    /// String parameter: it refuses a state saved with data that has since changed.
    /// The default accepts every state.
    fn check_state(&self, state: &Self::State) -> Result<(), ModelError> {
        let _ = state;
        Ok(())
    }

    /// Advances the state from `time` to `time + h`. A model that cannot go that
    /// far (its record or horizon ends within the step) advances to its end and
    /// returns [`ModelError::ended`].
    fn step(
        &self,
        state: &mut Self::State,
        values: &mut Values,
        time: f64,
        h: f64,
    ) -> Result<(), ModelError>;
}

#[cfg(test)]
mod env_tests {
    use super::*;

    #[test]
    fn resource_uris() {
        let p = |u: &str| {
            Env::from_uri(Some(u))
                .resources()
                .map(|p| p.to_string_lossy().into_owned())
        };
        assert_eq!(
            p("file:///tmp/a%20b/resources").as_deref(),
            Some("/tmp/a b/resources")
        );
        assert_eq!(p("file:/tmp/r").as_deref(), Some("/tmp/r"));
        assert_eq!(p("file://localhost/tmp/r").as_deref(), Some("/tmp/r"));
        assert_eq!(p("http://example.com/r"), None);
        // Windows' form, as FMPy passes it there (pathlib's as_uri).
        assert_eq!(
            native_path("/C:/Users/a b/resources".into(), true),
            "C:/Users/a b/resources"
        );
        assert_eq!(native_path("/C:/x".into(), false), "/C:/x");
        assert_eq!(native_path("/tmp/r".into(), true), "/tmp/r");
        assert_eq!(p("file:///bad%zz"), None);
        // FMI 3.0's native paths.
        let q = |u: &str| {
            Env::from_path(Some(u))
                .resources()
                .map(|p| p.to_string_lossy().into_owned())
        };
        assert_eq!(q("/tmp/x/resources/").as_deref(), Some("/tmp/x/resources"));
        assert_eq!(
            q("/tmp/a b/resources").as_deref(),
            Some("/tmp/a b/resources")
        );
        assert_eq!(q("file:///tmp/r/").as_deref(), Some("/tmp/r/"));
        assert_eq!(q(""), None);
        assert_eq!(Env::from_path(None).resources(), None);
        assert_eq!(trim_separators("/", false), "/");
        assert_eq!(trim_separators("C:\\x\\res\\", true), "C:\\x\\res");
        assert_eq!(trim_separators("C:\\", true), "C:\\");
        assert_eq!(trim_separators("C:/x/res/", true), "C:/x/res");
        // A backslash is a file name character on Linux and macOS.
        assert_eq!(trim_separators("/x\\", false), "/x\\");
        assert_eq!(Env::from_uri(None).resources(), None);
        let e = Env::new(None).resource("table1.csv").unwrap_err();
        assert!(e.message().contains("\"table1.csv\""), "{e}");
    }
}
