//! The errors of the kit. Each becomes an fmi2 status and a log line at the C ABI
//! ([`Error::status`]); none crosses it as a string with a marker.

use crate::{Kind, ModelError, RangeError};
use fmi2::abi::Status;
use fmi2::md::{Causality, Variability};
use fmi2::rules::CsState;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    #[error("illegal call sequence: not allowed in state {0:?}")]
    IllegalCall(CsState),
    /// The same, from an fmi3 function: the state in FMI 3.0's words.
    #[error("illegal call sequence: not allowed in {}", state_text(true, *.0))]
    IllegalCall3(CsState),
    #[error("unknown value reference {vr}: {model} has value references 0 to {last}")]
    UnknownReference {
        vr: u32,
        model: &'static str,
        last: usize,
    },
    #[error("value reference {vr} is \"{name}\", a {kind:?} variable: use {}, not {function}", accessors(function, *kind))]
    WrongKind {
        vr: u32,
        name: &'static str,
        kind: Kind,
        function: &'static str,
    },
    #[error("\"{name}\" (causality {causality:?}, variability {variability:?}) cannot be set in {}", state_text(*.fmi3, *.state))]
    NotSettable {
        name: &'static str,
        causality: Causality,
        variability: Variability,
        state: CsState,
        /// Asked by an fmi3 function: the state is named in FMI 3.0's words.
        fmi3: bool,
    },
    #[error(transparent)]
    Range(#[from] RangeError),
    #[error("{0} is NULL")]
    Null(&'static str),
    #[error("{what} is NULL but its length is {len}")]
    NullArray { what: &'static str, len: usize },
    #[error("{0} is not UTF-8")]
    NotUtf8(&'static str),
    #[error("unknown log category \"{name}\"; this FMU has {known}")]
    UnknownCategory { name: String, known: String },
    /// A bad argument: a time, a step size, a status kind.
    #[error("{0}")]
    Argument(String),
    #[error("{0}")]
    Model(#[from] ModelError),
    #[error("the new parameter values are refused: {0}")]
    Retune(ModelError),
    #[error("step from t = {t} with h = {h} failed: {source}")]
    StepFailed { t: f64, h: f64, source: ModelError },
    /// The model ended within a step ([`ModelError::ended`]): fmi2Discard, and the
    /// instance is terminated at `at`.
    #[error("{why}: the FMU ends at t = {at}, within the step from t = {t} with h = {h}")]
    Ended {
        t: f64,
        h: f64,
        at: f64,
        why: String,
    },
    #[error("{0:#x} is not an FMU state of this instance (or was freed)")]
    UnknownState(usize),
    #[error(transparent)]
    Snapshot(#[from] SnapshotError),
    #[error(
        "size = {given}, but the serialized state has {needed} bytes (fmi2SerializedFMUstateSize)"
    )]
    SizeMismatch { given: usize, needed: usize },
    #[error("not supported: {0}")]
    NotOffered(&'static str),
    /// FMI 3.0's `time` (causality independent) is read, never set.
    #[error("value reference {0} is \"time\", the independent variable: it advances with the steps and cannot be set")]
    Independent(u32),
    #[error("{0}")]
    StatusNotAvailable(&'static str),
}

/// A state as the messages of a version name it: FMI 2.0's (`state StepComplete`) or
/// FMI 3.0's (`Step Mode`; where a model ended, Step Mode waiting for fmi3Terminate).
fn state_text(fmi3: bool, s: CsState) -> String {
    if !fmi3 {
        return format!("state {s:?}");
    }
    match s {
        CsState::Instantiated => "Instantiated",
        CsState::InitializationMode => "Initialization Mode",
        CsState::StepComplete | CsState::StepInProgress | CsState::StepCanceled => "Step Mode",
        CsState::StepFailed => "Step Mode after the model ended (only fmi3Terminate steps on)",
        CsState::Terminated => "Terminated",
        CsState::Error => "the error state (after a failed step; fmi3Reset or fmi3FreeInstance)",
        CsState::Fatal => "state Fatal (only fmi3FreeInstance)",
    }
    .to_string()
}

/// The functions that read and write a variable of `kind`, in the FMI version of
/// `function` (FMI 3.0 names types by size: Float64, Int32).
fn accessors(function: &str, kind: Kind) -> &'static str {
    match (function.starts_with("fmi3"), kind) {
        (false, Kind::Real) => "fmi2GetReal/fmi2SetReal",
        (false, Kind::Integer) => "fmi2GetInteger/fmi2SetInteger",
        (false, Kind::Boolean) => "fmi2GetBoolean/fmi2SetBoolean",
        (false, Kind::String) => "fmi2GetString/fmi2SetString",
        (true, Kind::Real) => "fmi3GetFloat64/fmi3SetFloat64",
        (true, Kind::Integer) => "fmi3GetInt32/fmi3SetInt32",
        (true, Kind::Boolean) => "fmi3GetBoolean/fmi3SetBoolean",
        (true, Kind::String) => "fmi3GetString/fmi3SetString",
    }
}

/// Why a model description cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    #[error("{model}: {source}")]
    Table {
        model: &'static str,
        source: crate::TableError,
    },
    #[error("the model description cannot be written as XML: {0}")]
    Xml(#[from] fmi2::md::Error),
    #[error("{model}: a variable is named \"{name}\", the name of FMI 3.0's independent variable")]
    ReservedName {
        model: &'static str,
        name: &'static str,
    },
    #[error("the FMI 3.0 model description cannot be written as XML: {0}")]
    Xml3(#[from] fmi3::md::Error),
}

impl Error {
    /// The fmi2 status a function returns with this error: fmi2Discard where the
    /// standard says so (a status the slave cannot return, FMI 2.0 section 2.1.3; a
    /// step the slave ends the simulation in, section 4.2.3), else fmi2Error.
    pub fn status(&self) -> Status {
        match self {
            Error::StatusNotAvailable(_) | Error::Ended { .. } => Status::DISCARD,
            _ => Status::ERROR,
        }
    }
}

/// A serialized FMU state that cannot be restored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SnapshotError {
    #[error("corrupt serialized FMU state ({len} bytes): {what}")]
    Corrupt { len: usize, what: String },
    #[error("serialized FMU state belongs to the FMU with GUID {theirs}, not {ours}")]
    ForeignGuid { theirs: String, ours: String },
    #[error("FMU state: {0}")]
    Inconsistent(String),
}
