//! The runner's errors. Each one names the file, instance or variable that was wrong
//! and what was expected, and an FMU's failure carries the FMU's own log lines.

use std::fmt;
use std::path::PathBuf;

use fmi2::abi::Status;

use crate::fmi::LogLine;

/// The log lines an FMU instance wrote, shown after the error that they explain.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Log(pub Vec<LogLine>);

/// How many of an instance's last log lines an error shows.
pub const LOG_LINES_IN_ERRORS: usize = 20;

impl fmt::Display for Log {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str(" (the FMU logged nothing)");
        }
        f.write_str("; the FMU logged:")?;
        for line in &self.0 {
            write!(f, "\n    {line}")?;
        }
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        source: std::io::Error,
    },
    #[error("{} is not an FMU: it is not a zip archive ({reason})", path.display())]
    NotAZip { path: PathBuf, reason: String },
    #[error(
        "{}: refusing to extract the archive entry \"{entry}\": {why}; an FMU's entries must stay inside its folder",
        path.display()
    )]
    UnsafeEntry {
        path: PathBuf,
        entry: String,
        why: &'static str,
    },
    #[error(
        "{}: refusing to unpack it: {what} (a compression bomb?); the runner unpacks at most {} entries, {} MiB per entry and {} MiB in all (set {} to a number of MiB to raise both sizes)",
        path.display(),
        limits.entries,
        limits.entry_bytes >> 20,
        limits.total_bytes >> 20,
        crate::fmu::MAX_UNPACKED_ENV
    )]
    TooLarge {
        path: PathBuf,
        what: String,
        limits: crate::fmu::UnpackLimits,
    },
    #[error(
        "{}: refusing to use this folder as the FMU cache: {why} (set {} to a folder of your own)",
        path.display(),
        crate::cache::CACHE_ENV
    )]
    UnsafeCache { path: PathBuf, why: String },
    #[error("{} is not an FMU: the archive has no modelDescription.xml at its root", path.display())]
    NoModelDescription { path: PathBuf },
    #[error(
        "{}: modelDescription.xml declares fmiVersion=\"{version}\", but the runner imports FMI 2.0 FMUs only",
        path.display()
    )]
    UnsupportedVersion { path: PathBuf, version: String },
    #[error("{}: {source}", path.display())]
    ModelDescription {
        path: PathBuf,
        source: fmi2::md::Error,
    },
    #[error(
        "{}: modelDescription.xml has no <CoSimulation> element{}; the runner needs a Co-Simulation FMU",
        path.display(),
        if *model_exchange { " (the FMU is Model Exchange only)" } else { "" }
    )]
    NoCoSimulation { path: PathBuf, model_exchange: bool },
    #[error(
        "{}: no binary for this platform: expected the entry {expected}; the archive has {}",
        path.display(),
        if found.is_empty() { "no binaries at all".to_string() } else { found.join(", ") }
    )]
    NoBinary {
        path: PathBuf,
        expected: String,
        found: Vec<String>,
    },
    #[error("cannot load the FMU binary {}: {reason}", library.display())]
    Load { library: PathBuf, reason: String },
    #[error(
        "{} does not export the FMI 2.0 function {symbol} (an FMI 2.0 binary must export all 34 of them)",
        library.display()
    )]
    MissingSymbol {
        library: PathBuf,
        symbol: &'static str,
    },
    #[error(
        "{}: fmi2Instantiate returned NULL for instance \"{instance}\": the FMU refused to instantiate with the GUID {guid} of its modelDescription.xml (or another argument){log}",
        fmu.display()
    )]
    Instantiate {
        fmu: PathBuf,
        instance: String,
        guid: String,
        log: Log,
    },
    #[error("instance \"{instance}\" of {}: {function} returned {status}{log}", fmu.display())]
    Call {
        instance: String,
        /// The `.fmu` the instance was made from.
        fmu: PathBuf,
        function: &'static str,
        status: Status,
        log: Log,
    },
    #[error(
        "{owner} has no variable \"{name}\"{}",
        suggestion.as_ref().map(|s| format!("; did you mean \"{s}\"?")).unwrap_or_default()
    )]
    UnknownVariable {
        owner: String,
        name: String,
        suggestion: Option<String>,
    },
    #[error("\"{text}\": {reason}")]
    BadValue { text: String, reason: String },
    #[error("connection \"{connection}\": {reason}")]
    Connection { connection: String, reason: String },
    #[error("{}:{line}: {reason}", path.display())]
    Parse {
        path: PathBuf,
        line: u64,
        reason: String,
    },
    #[error("{0}")]
    Setup(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub(crate) fn io(
        path: impl Into<PathBuf>,
        action: &'static str,
    ) -> impl FnOnce(std::io::Error) -> Error {
        let path = path.into();
        move |source| Error::Io {
            path,
            action,
            source,
        }
    }
}
