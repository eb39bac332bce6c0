//! FMI 2.0 Co-Simulation importer and master.
//!
//! - [`Fmu::load`] unpacks a `.fmu` into a content-addressed cache ([`fmu::unpack`]),
//!   reads its `modelDescription.xml` and resolves all 34 functions of its binary. The
//!   cache is the user's own ([`cache::cache_root`]: `$FMU_RUNNER_CACHE`, else
//!   `$XDG_CACHE_HOME/fmu-runner`, else `~/.cache/fmu-runner`), created with mode 0700;
//!   a cache folder that is a symbolic link, another user's, or writable by others is
//!   refused, since the runner executes the binaries it finds there. [`cache`] lists
//!   and cleans it; an entry that a process has loaded is never removed.
//! - [`python`]: an FMU exported by PythonFMU, whose binary needs the Python C API,
//!   gets the libpython of the `python3` on `PATH`, loaded before its binary.
//! - [`fmi`] is the raw C ABI: [`fmi::Library`] (public function pointers) and
//!   [`fmi::Callbacks`] (the C logger shim writing into a per-instance log sink), for
//!   driving an FMU in ways the safe layer forbids.
//! - [`Instance`] is the safe instance: its type follows the FMI 2.0 state machine.
//! - [`sim`] is the master: a [`sim::System`] of instances, start values, connections
//!   and inputs, started as a [`sim::Simulation`] (Gauss–Seidel or Jacobi).
//! - [`results`] takes the rows: [`results::CsvWriter`] (cross-check CSV, written
//!   incrementally, renamed from `.partial` on success) or [`results::Table`].
//! - [`system_file`] reads the JSON system files of `runner system`.

pub mod cache;
pub mod error;
pub mod fmi;
pub mod fmu;
pub mod suggest;
mod xml;

pub use error::{Error, Result};
pub use fmu::Fmu;
pub mod instance;
pub use instance::{
    Initializing, Instance, InstanceOptions, Instantiated, Readable, StepOutcome, Stepping,
};
pub mod input;
pub mod process;
pub mod python;
pub mod results;
pub mod sim;
pub mod system_file;
pub mod value;

/// An enum of `fmi2::md` as modelDescription.xml spells it (`Causality::Input` as
/// "input"), for messages and tables.
pub fn xml_name(value: impl std::fmt::Debug) -> String {
    let debug = format!("{value:?}");
    let mut chars = debug.chars();
    chars
        .next()
        .map(|first| first.to_lowercase().chain(chars).collect())
        .unwrap_or_default()
}
