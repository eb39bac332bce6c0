//! FMI 2.0 and FMI 3.0 Co-Simulation importer and master.
//!
//! - [`Fmu::load`] unpacks a `.fmu` into a content-addressed cache ([`fmu::unpack`]). It
//!   reads its `modelDescription.xml` into the version-neutral [`model`] and resolves the
//!   functions of its binary. The cache is the user's own, created with mode 0700
//!   ([`cache::cache_root`]: `$FMU_RUNNER_CACHE`, else `$XDG_CACHE_HOME/fmu-runner`, else
//!   `~/.cache/fmu-runner`; on macOS `~/Library/Caches/fmu-runner`, on Windows
//!   `%LOCALAPPDATA%\fmu-runner`). A cache folder that is a symbolic link, another user's,
//!   or writable by others is refused, since the runner executes the binaries it finds
//!   there. [`cache`] lists and cleans it; an entry that a process has loaded is never
//!   removed.
//! - [`python`]: an FMU exported by PythonFMU, whose binary needs the Python C API,
//!   gets the libpython of the `python3` on `PATH`, loaded before its binary.
//! - A version is a module. [`fmi2`] is the raw FMI 2.0 C ABI, for driving an FMU in ways
//!   the safe layer forbids: [`fmi2::Library`] (public function pointers) and
//!   [`fmi2::Callbacks`] (the C logger shim writing into a per-instance log sink). It also
//!   holds its Co-Simulation instance at the C ABI and its description's conversion.
//!   [`fmi3`] is the same for FMI 3.0 (its logger is not variadic: no C shim).
//! - [`Instance`] is the safe instance of either version: its type follows the
//!   Co-Simulation state machine.
//! - [`error`] is a leaf that every module uses: the errors, the FMI [`Status`] and
//!   the FMU's [`LogLine`]s they carry.
//! - [`sim`] is the master: a [`sim::System`] of instances, start values, connections
//!   and inputs, started as a [`sim::Simulation`] (Gauss–Seidel or Jacobi).
//! - [`results`] takes the rows: [`results::CsvWriter`] (cross-check CSV, written
//!   incrementally, renamed from `.partial` on success) or [`results::Table`].
//! - [`system_file`] reads the JSON system files of `runner system`.

pub mod cache;
mod dylib;
pub mod error;
pub mod fmi2;
pub mod fmi3;
pub mod fmu;
mod log;
pub mod model;
pub mod suggest;
mod xml;

pub use error::{Error, FmiVersion, LogLine, Result, Status};
pub use fmu::Fmu;
pub use log::LogSink;
pub mod instance;
pub use instance::{
    Initializing, Instance, InstanceOptions, Instantiated, Readable, StepOutcome, Stepping,
    ValueReference,
};
pub mod input;
pub mod process;
pub mod python;
pub mod results;
pub mod sim;
pub mod system_file;
pub mod value;

/// An enum of [`model`] as modelDescription.xml spells it (`Causality::Input` as
/// "input"), for messages and tables.
pub fn xml_name(value: impl std::fmt::Debug) -> String {
    let debug = format!("{value:?}");
    let mut chars = debug.chars();
    chars
        .next()
        .map(|first| first.to_lowercase().chain(chars).collect())
        .unwrap_or_default()
}
