//! FMI 2.0: the raw library ([`Library`], [`Callbacks`] with the C logger shim), the
//! Co-Simulation instance at the C ABI (`cs`), and the description's conversion
//! into the neutral model ([`description`]).

pub(crate) mod cs;
pub mod description;
mod library;

pub use crate::error::LogLine;
pub use library::{Callbacks, Library, LogSink};
