//! The Rhai scenario language: an experiment as a short script — FMUs, parameters,
//! connections, events, checks, sweeps, boundary searches, plots — run over the
//! runner's co-simulation master ([`runner::sim`]), which keeps the stepping loop in
//! Rust: scripts configure and decide.
//!
//! [`run_script`] runs one script into a results folder and returns its [`Report`]
//! (checks, figures, sweeps, files, error; `summary.json`); a [`Session`] runs one
//! again and again with its engine built once; [`suite`] runs a folder of them as a
//! regression suite with JUnit XML. The script functions are documented,
//! each with a runnable example, in `dsl/README.md`.
//!
//! One idea per module: `engine` (the Rhai engine and its limits), `sandbox` (the
//! folders a script may touch, module imports), `context` (the state script functions
//! share), `errors` (`file:line:col: message` with suggestions), `expr` (signals and
//! conditions), `system` (building systems), `run` (running them, querying results),
//! `checks`, `sweep` (its points' `records`, kept on disk by `journal` and in memory by
//! `rows`, its `worker` processes), `shard` (shards,
//! resume, merge), `boundary`, `sampling` (seeded distributions and designs), `probability`
//! (estimates with intervals), `table` (terminal tables and CSV), `plot` (SVG and
//! PNG), `criteria` (the crash library's criteria on any series), `report` (the
//! verdict and `summary.json`), `scenario` (one script run), `suite` (`runner test`)
//! with `baseline` (its reference results) and `html` (its report page).

pub mod baseline;
mod boundary;
mod checks;
pub mod context;
mod criteria;
mod engine;
pub mod errors;
mod expr;
pub mod html;
pub mod journal;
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
