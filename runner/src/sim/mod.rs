//! The co-simulation master: a [`System`] of FMU instances, start values, connections
//! and external inputs, started as a [`Simulation`] that steps them with a fixed
//! communication step (Gauss–Seidel or Jacobi).
//!
//! ```no_run
//! use std::sync::Arc;
//! use runner::sim::{Algorithm, Experiment, System};
//! use runner::{results::Table, Fmu};
//!
//! // e1 runs on the test bench; e2 (bench = false) is driven at e1's crank speed.
//! let engine = Arc::new(Fmu::load("Engine.fmu")?);
//! let mut system = System::new();
//! system.add("e1", engine.clone()).add("e2", engine);
//! system.start_value("e1.throttle", "0.5").start_value("e2.bench", "false");
//! system.connect("e1.crank_speed", "e2.speed");
//! system.input_fn("e2.throttle", |t| if t < 1.0 { 0.2 } else { 0.6 });
//! let mut sim = system.start(&Experiment::new(0.0, 10.0, 1e-3), Algorithm::GaussSeidel)?;
//! let mut table = Table::default();
//! sim.run(&mut table)?;
//! # Ok::<(), runner::Error>(())
//! ```
//!
//! Names are `instance.variable`; a system of one instance also takes plain variable
//! names. Everything is resolved and checked in [`System::start`], before the first
//! FMU call, and a bad name gets the nearest real one as a suggestion.
//!
//! The calling sequence follows FMPy: instantiate, setupExperiment, start values that may be
//! set in state instantiated, enterInitializationMode. Then the other start values, inputs
//! (connections propagated in the order of the direct-feedthrough graph), and
//! exitInitializationMode; a row at the start time. Then per communication step: set inputs,
//! doStep, get outputs, and a row at each output interval. Gauss–Seidel steps the instances
//! one after the other in the order of the connection graph, each using the newest outputs
//! of the others. Jacobi steps all of them from the outputs of the previous communication
//! point.
//!
//! The modules, one idea each:
//! - [`experiment`]: the time grid and FMPy's step rules;
//! - `plan`: the system as given (names resolved, start values and connections checked,
//!   suggestions);
//! - `buffers`: the value buffers of each instance;
//! - [`graph`]: the connection graph and its orderings;
//! - `master`: the stepping loop;
//! - `recorder`: the row of recorded values;
//! - [`condition`]: conditions on variables and time, compiled for testing at every step;
//! - [`events`]: at a time or when a condition first holds, set inputs or stop; the
//!   master's only hook.

mod buffers;
pub mod condition;
pub mod events;
pub mod experiment;
pub mod graph;
mod master;
mod names;
mod plan;
mod recorder;

pub use condition::{Cmp, Condition, Expr, Leaf, Op};
pub use events::{Action, Event, Fired, Trigger};
pub use experiment::{auto_interval, Experiment};
pub use graph::{gauss_seidel_order, topological_order};
pub use master::{Algorithm, Progress, Simulation, Stop};
pub use plan::{check_start, find_variable, Record, System};
