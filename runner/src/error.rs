//! The runner's errors. Each one names the file, instance or variable that was wrong
//! and what was expected, and an FMU's failure carries the FMU's own log lines.
//!
//! A leaf: it imports nothing of the crate, so every module may use it. What an
//! error carries is here too: the FMI [`Status`] (the same codes in FMI 2.0 and 3.0,
//! shown with the name of the version that returned it) and the [`LogLine`]s.

use std::fmt;
use std::path::PathBuf;

/// The FMI version an FMU implements, which names its functions and statuses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FmiVersion {
    Fmi2,
    Fmi3,
}

impl FmiVersion {
    /// The prefix of the version's C names: `fmi2`, `fmi3`.
    pub fn prefix(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "fmi2",
            FmiVersion::Fmi3 => "fmi3",
        }
    }

    /// As the standard calls itself: `FMI 2.0`, `FMI 3.0`.
    pub fn standard(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "FMI 2.0",
            FmiVersion::Fmi3 => "FMI 3.0",
        }
    }
}

/// An FMI status: `fmi2Status` or `fmi3Status`, whose five values have the same codes
/// (FMI 2.0 adds `fmi2Pending`). A plain code rather than an enum: a value that comes
/// back from a foreign binary need not be one of them.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Status(pub i32);

impl Status {
    pub const OK: Status = Status(0);
    pub const WARNING: Status = Status(1);
    pub const DISCARD: Status = Status(2);
    pub const ERROR: Status = Status(3);
    pub const FATAL: Status = Status(4);
    /// FMI 2.0 only (asynchronous `fmi2DoStep`).
    pub const PENDING: Status = Status(5);

    /// The standard's name of the status in `version`: `fmi2Error`, `fmi3Warning`.
    pub fn name(self, version: FmiVersion) -> String {
        let base = match self.0 {
            0 => "OK",
            1 => "Warning",
            2 => "Discard",
            3 => "Error",
            4 => "Fatal",
            5 if version == FmiVersion::Fmi2 => "Pending",
            _ => return format!("invalid {}Status {}", version.prefix(), self.0),
        };
        format!("{}{base}", version.prefix())
    }
}

impl fmt::Debug for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Status({})", self.0)
    }
}

/// One message an FMU sent to its logger callback.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// The instance name the FMU passed (empty when it passed NULL).
    pub instance: String,
    pub status: Status,
    /// The log category (empty when the FMU passed NULL).
    pub category: String,
    pub message: String,
    /// The version of the FMU that logged it, which names its status.
    pub version: FmiVersion,
}

impl fmt::Display for LogLine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}] ", self.status.name(self.version))?;
        if !self.category.is_empty() {
            write!(f, "{}: ", self.category)?;
        }
        f.write_str(&self.message)
    }
}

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
        "{}: refusing to unpack it: {what} (a compression bomb?); the runner unpacks at most {entries} entries, {} MiB per entry and {} MiB in all (set {env} to a number of MiB to raise both sizes)",
        path.display(),
        entry_bytes >> 20,
        total_bytes >> 20,
    )]
    TooLarge {
        path: PathBuf,
        what: String,
        /// The limits it is over (`fmu::UnpackLimits`) and the variable that sets them.
        entries: usize,
        entry_bytes: u64,
        total_bytes: u64,
        env: &'static str,
    },
    #[error(
        "{}: refusing to use this folder as the FMU cache: {why} (set {env} to a folder of your own)",
        path.display(),
    )]
    UnsafeCache {
        path: PathBuf,
        why: String,
        /// The variable that names another cache folder.
        env: &'static str,
    },
    #[error("{} is not an FMU: the archive has no modelDescription.xml at its root", path.display())]
    NoModelDescription { path: PathBuf },
    #[error(
        "{}: modelDescription.xml declares fmiVersion=\"{version}\", but the runner imports FMI 2.0 and FMI 3.0 FMUs only",
        path.display()
    )]
    UnsupportedVersion { path: PathBuf, version: String },
    #[error("{}: {source}", path.display())]
    ModelDescription {
        path: PathBuf,
        /// The version crate's parse error (`fmi2::md::Error`, `fmi3::md::Error`).
        source: Box<dyn std::error::Error + Send + Sync>,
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
        "{} does not export the {} function {symbol} ({required})",
        library.display(),
        version.standard()
    )]
    MissingSymbol {
        library: PathBuf,
        symbol: &'static str,
        version: FmiVersion,
        /// Which functions a binary of this version must export.
        required: &'static str,
    },
    #[error(
        "{}: {function} returned NULL for instance \"{instance}\": the FMU refused to instantiate with the {} {guid} of its modelDescription.xml (or another argument){log}",
        fmu.display(),
        if *function == "fmi2Instantiate" { "GUID" } else { "instantiation token" }
    )]
    Instantiate {
        fmu: PathBuf,
        instance: String,
        function: &'static str,
        /// The GUID (FMI 2.0) or instantiation token (FMI 3.0).
        guid: String,
        log: Log,
    },
    #[error(
        "instance \"{instance}\" of {}: {function} returned {}{log}",
        fmu.display(),
        status.name(*version)
    )]
    Call {
        instance: String,
        /// The `.fmu` the instance was made from.
        fmu: PathBuf,
        function: &'static str,
        status: Status,
        version: FmiVersion,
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
