//! The Rhai scenario language: an experiment as a short script (FMUs, parameters,
//! connections, events, checks, sweeps, boundary searches, plots). It runs over the
//! runner's co-simulation master ([`runner::sim`]), which keeps the stepping loop in
//! Rust: scripts configure and decide.
//!
//! [`run_script`] runs one script into a results folder and returns its [`Report`]
//! (checks, figures, sweeps, files, error; `summary.json`); a [`Session`] runs one
//! again and again with its engine built once; [`suite`] runs a folder of them as a
//! regression suite with JUnit XML. The script functions are documented,
//! each with a runnable example, in `dsl/README.md`.
//!
//! One idea per module, each importing only those listed before it:
//!
//! - At the bottom: `limits` (what a script may take); `errors` (the typed errors of
//!   files, and script errors as `file:line:col: message` with suggestions); `hash`
//!   (script and module hashes); `shard` (K of N); `records` (a sweep point's record);
//!   `report` (the verdict and `summary.json`); `baseline` (reference results);
//!   `sandbox` (the folders a script may touch, module imports); `call` (what every
//!   script function uses); `rows` (rows of values held by column, as `grid`,
//!   sampling and sweeps return them); `journal` (records on disk).
//! - `context`: the state the script functions share.
//! - The script functions: `expr` (signals and conditions); `system` (building
//!   systems); `run` (running them, querying results); `checks`; `criteria` (the crash
//!   library's criteria on any series); `sampling` (seeded distributions and designs);
//!   `probability` (estimates with intervals); `boundary`; `table` (terminal tables and
//!   CSV); `plot` (SVG and PNG). Then `outcomes` (a sweep's outcomes in memory); `plan`
//!   (which points a sweep computes); `worker` (its worker processes); `sweep`.
//! - `engine` (the Rhai engine with every function), `manifest` (what made a results
//!   folder), `scenario` (one script run), `suite` (`runner test`), `html` (its report
//!   page), `merge` (test shards joined).

pub mod baseline;
mod boundary;
mod call;
mod checks;
pub mod context;
mod criteria;
mod engine;
pub mod errors;
mod expr;
pub mod hash;
pub mod html;
pub mod journal;
pub mod limits;
pub mod manifest;
pub mod merge;
pub mod outcomes;
pub mod plan;
mod plot;
pub mod probability;
pub mod records;
pub mod report;
pub mod rows;
mod run;
pub mod sampling;
pub mod sandbox;
pub mod scenario;
pub mod shard;
pub mod suite;
mod sweep;
mod system;
mod table;
pub mod worker;

pub use context::{Isolation, Options, Runner};
pub use engine::function_names;
pub use records::{point_id, PointRecord};
pub use report::{Report, Verdict};
pub use scenario::{run_script, Outcome, Session};
