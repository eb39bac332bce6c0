//! FMI 3.0, in three parts:
//! - the raw library: [`Library`] with the functions a Co-Simulation importer calls,
//!   [`Logger`] for the non-variadic logger callback;
//! - the Co-Simulation instance at the C ABI (`cs`);
//! - the description's conversion into the neutral model ([`description`]).

pub(crate) mod cs;
pub mod description;
mod library;

pub use library::{Library, Logger, RESOLVED_NAMES};
