//! Time per communication step of the Engine model, three ways, in one run:
//!
//! - **direct**: `engine::Engine` called in Rust through the `fmu_export::Model` trait
//!   (`step` + `outputs`, then the outputs read) — the physical limit;
//! - **runner**: `target/fmu/Engine.fmu` stepped by the runner, two ways. Through
//!   `sim::Simulation`, the master path: doStep, get the outputs, hand each row to a
//!   recorder that does nothing with it. And through the thinner `runner::Instance`
//!   (`do_step` + `get_real`);
//! - **FMPy**: the same FMU in `fmpy.fmi2.FMU2Slave`, a plain `doStep` + `getReal` loop
//!   timed inside Python (`benches/fmpy_step.py`). It uses the python of `$FMPY_PYTHON`,
//!   else `target/venv/bin/python`.
//!
//! All of them run the Engine's default experiment (0 to 10 s, default parameters: the bench
//! run with its throttle step at 2 s). They read all its outputs after every step, at two
//! communication steps. One is 0.01 s, the default stepSize, 10 RK4 substeps of
//! h_max = 1 ms. The other is 0.001 s, one substep, where per-call overhead shows most. Only
//! the stepping loops are timed; instantiation and initialisation are not. Each repetition
//! runs every variant once, interleaved, so that a noisy machine slows all of them alike.
//! The figure is the median over the repetitions, with the spread.
//!
//! Run it with `cargo xtask bench` (packs the FMU and makes the venv first), or
//! `cargo bench -p runner --bench step_overhead` once both exist. Nothing here
//! asserts the ratios; it only prints them. `STEP_OVERHEAD_REPS` overrides the number
//! of repetitions (default 7); `STEP_OVERHEAD_STEP=0.001` runs one of the two
//! communication steps only, and `STEP_OVERHEAD_RUNS=1` one run per repetition and
//! variant (for profiling, e.g. instruction counts under callgrind).

// A benchmark binary: a failed set-up should stop it loudly, not be handled.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

mod common;

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

use common::{engine_fmu, repetitions, stats, target_dir, CountRows};
use engine::Engine;
use fmi2::md::Causality;
use fmu_export::{Env, Model, Values, Var};
use runner::sim::{Algorithm, Experiment, Record, System};
use runner::{Fmu, Instance, InstanceOptions};

/// Runs of the default experiment per repetition and variant, chosen so that a repetition of
/// each variant, FMPy's too, lasts a fraction of a second: long enough to time, short
/// enough to repeat.
const CASES: &[Case] = &[
    Case {
        step: 0.01,
        runs: 400,
        fmpy_runs: 20,
    },
    Case {
        step: 0.001,
        runs: 200,
        fmpy_runs: 4,
    },
];

struct Case {
    step: f64,
    /// Runs of the default experiment per repetition (Rust variants).
    runs: usize,
    fmpy_runs: usize,
}

/// One repetition of one variant: the time of the stepping loops, the steps taken
/// and the outputs after the last step.
struct Sample {
    ns: f64,
    steps: u64,
    last: Vec<f64>,
}

impl Sample {
    fn per_step(&self) -> f64 {
        self.ns / self.steps as f64
    }
}

/// The default experiment's grid, as the runner computes it.
struct Grid {
    start: f64,
    stop: f64,
    step: f64,
    n: u64,
}

impl Grid {
    fn new(step: f64) -> Grid {
        let (start, stop) = (Engine::INFO.start_time, Engine::INFO.stop_time);
        let n = ((stop - start) / step).round() as u64;
        Grid {
            start,
            stop,
            step,
            n,
        }
    }

    /// The communication point after step `i` (0-based), as `Simulation::step` has it.
    #[inline]
    fn next(&self, i: u64) -> f64 {
        if i + 1 == self.n {
            self.stop
        } else {
            self.start + (i + 1) as f64 * self.step
        }
    }
}

/// The outputs every variant reads: all variables of causality output, in table
/// (value reference) order.
fn outputs() -> Vec<(Var, &'static str)> {
    Engine::VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| (Var(i), v.name))
        .collect()
}

/// Times `grid.n` calls of `step(t, t_next)` on the grid; returns the nanoseconds.
/// Generic, so each variant's loop body is inlined and timed as it would run.
fn timed_steps(grid: &Grid, mut step: impl FnMut(f64, f64)) -> f64 {
    let mut t = grid.start;
    let clock = Instant::now();
    for i in 0..grid.n {
        let next = grid.next(i);
        step(t, next);
        t = next;
    }
    clock.elapsed().as_nanos() as f64
}

fn direct(grid: &Grid, runs: usize, vars: &[Var]) -> Sample {
    let mut ns = 0.0;
    let mut out = vec![0.0; vars.len()];
    for _ in 0..runs {
        // Opaque to the optimiser, like the FMU's parameters are to its code.
        let mut v = black_box(Values::start(Engine::VARIABLES));
        let m = Engine::new(&v, &Env::default()).expect("default parameters");
        // The loop any model's direct call takes; the Engine's State happens to be ().
        #[allow(clippy::let_unit_value)]
        let mut s = m.initialize(&mut v, grid.start).expect("initialize");
        m.outputs(&s, &mut v, grid.start);
        ns += timed_steps(grid, |t, next| {
            m.step(&mut s, &mut v, t, next - t).expect("step");
            m.outputs(&s, &mut v, next);
            for (o, &var) in out.iter_mut().zip(vars) {
                *o = v[var];
            }
            black_box(&mut out);
        });
    }
    Sample {
        ns,
        steps: runs as u64 * grid.n,
        last: out,
    }
}

fn instance(fmu: &Fmu, grid: &Grid, runs: usize, vrs: &[u32]) -> Sample {
    let mut ns = 0.0;
    let mut out = vec![0.0; vrs.len()];
    for _ in 0..runs {
        let mut i0 =
            Instance::instantiate(fmu, "bench", InstanceOptions::default()).expect("instantiate");
        i0.setup_experiment(None, grid.start, Some(grid.stop))
            .expect("setup");
        let mut inst = i0
            .enter_initialization_mode()
            .and_then(Instance::exit_initialization_mode)
            .expect("initialize");
        ns += timed_steps(grid, |t, next| {
            inst.do_step(t, next - t).expect("doStep");
            inst.get_real(vrs, &mut out).expect("getReal");
            black_box(&mut out);
        });
    }
    Sample {
        ns,
        steps: runs as u64 * grid.n,
        last: out,
    }
}

fn simulation(fmu: &Arc<Fmu>, grid: &Grid, runs: usize, names: &[&str]) -> Sample {
    let mut ns = 0.0;
    let mut recorder = CountRows { rows: 0 };
    let mut last = Vec::new();
    for _ in 0..runs {
        let mut system = System::new();
        system.add("engine", fmu.clone()).record(Record::Outputs);
        let experiment = Experiment::from_default(fmu, None, None, Some(grid.step));
        let mut sim = system
            .start(&experiment, Algorithm::GaussSeidel)
            .expect("start");
        assert_eq!(sim.columns(), names, "the recorded outputs");
        recorder.rows = 0;
        let clock = Instant::now();
        let stop = sim.run(&mut recorder).expect("run");
        ns += clock.elapsed().as_nanos() as f64;
        assert!(stop.is_none(), "the run ended early: {stop:?}");
        assert_eq!(recorder.rows, grid.n + 1, "a row per step and the start");
        last = sim.row().to_vec();
    }
    Sample {
        ns,
        steps: runs as u64 * grid.n,
        last,
    }
}

fn fmpy(python: &Path, fmu: &Path, grid: &Grid, runs: usize, names: &[&str]) -> Sample {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/fmpy_step.py");
    let out = Command::new(python)
        .arg(&script)
        .arg(fmu)
        .arg(grid.step.to_string())
        .arg(runs.to_string())
        .arg(names.join(","))
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    if !out.status.success() {
        panic!(
            "{} {} failed ({}):\n{}",
            python.display(),
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let json: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("fmpy_step.py prints one JSON object");
    let last = json["last"]
        .as_array()
        .expect("last")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect();
    let steps = json["steps"].as_u64().expect("steps");
    assert_eq!(steps, runs as u64 * grid.n, "FMPy's number of steps");
    Sample {
        ns: json["ns"].as_f64().expect("ns"),
        steps,
        last,
    }
}

fn python() -> PathBuf {
    let python = std::env::var_os("FMPY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| target_dir().join("venv/bin/python"));
    if !python.is_file() {
        eprintln!(
            "step_overhead: no python at {} (set FMPY_PYTHON, or run `cargo xtask bench`, which makes target/venv with FMPy)",
            python.display()
        );
        std::process::exit(2);
    }
    python
}

/// The largest relative difference of two output vectors (the FMU's must equal the
/// direct call's: same code, same parameters, same grid).
fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / x.abs().max(y.abs()).max(1e-300))
        .fold(0.0, f64::max)
}

fn main() {
    let fmu_path = engine_fmu();
    let python = python();
    let reps = repetitions("STEP_OVERHEAD_REPS", 7);
    let fmu = Arc::new(Fmu::load(&fmu_path).expect("load Engine.fmu"));
    let outs = outputs();
    let vars: Vec<Var> = outs.iter().map(|o| o.0).collect();
    let names: Vec<&str> = outs.iter().map(|o| o.1).collect();
    let md = fmu.model_description();
    let vrs: Vec<u32> = names
        .iter()
        .map(|n| {
            md.variables()
                .iter()
                .find(|v| v.name == *n)
                .unwrap_or_else(|| panic!("Engine.fmu has no variable {n}"))
                .value_reference
        })
        .collect();

    println!(
        "Engine default experiment ({} to {} s, default parameters), {} outputs read per step: {}",
        Engine::INFO.start_time,
        Engine::INFO.stop_time,
        names.len(),
        names.join(", ")
    );
    println!(
        "{reps} repetitions, variants interleaved; median ns per communication step [min - max]"
    );
    println!("fmu: {}\npython: {}", fmu_path.display(), python.display());

    const VARIANTS: [&str; 4] = [
        "direct (Model trait)",
        "runner sim::Simulation",
        "runner Instance",
        "FMPy FMU2Slave",
    ];
    let only: Option<f64> = std::env::var("STEP_OVERHEAD_STEP")
        .ok()
        .and_then(|s| s.parse().ok());
    let runs_override: Option<usize> = std::env::var("STEP_OVERHEAD_RUNS")
        .ok()
        .and_then(|s| s.parse().ok());
    for case in CASES.iter().filter(|c| only.is_none_or(|s| s == c.step)) {
        let grid = Grid::new(case.step);
        let (runs, fmpy_runs) =
            runs_override.map_or((case.runs, case.fmpy_runs), |r| (r.max(1), 1));
        // Warm up caches, the page cache and the FMU cache folder.
        direct(&grid, 1, &vars);
        instance(&fmu, &grid, 1, &vrs);
        simulation(&fmu, &grid, 1, &names);
        let mut per_step: [Vec<f64>; 4] = Default::default();
        let mut last: [Vec<f64>; 4] = Default::default();
        for _ in 0..reps {
            let samples = [
                direct(&grid, runs, &vars),
                simulation(&fmu, &grid, runs, &names),
                instance(&fmu, &grid, runs, &vrs),
                fmpy(&python, &fmu_path, &grid, fmpy_runs, &names),
            ];
            for (k, s) in samples.into_iter().enumerate() {
                per_step[k].push(s.per_step());
                last[k] = s.last;
            }
        }
        let substeps = (case.step / 1e-3).round();
        println!(
            "\ncommunication step {} s ({} RK4 substeps), {} steps per run; {} runs per repetition ({} for FMPy)",
            case.step, substeps, grid.n, runs, fmpy_runs
        );
        let mut medians = [0.0; 4];
        for (k, name) in VARIANTS.iter().enumerate() {
            let (median, min, max) = stats(per_step[k].clone());
            medians[k] = median;
            println!(
                "  {name:<24} {median:>10.1} ns/step  [{min:.1} - {max:.1}]  spread {:.1} %",
                100.0 * (max - min) / median
            );
        }
        println!(
            "  runner/direct: Simulation {:.3}, Instance {:.3}   (goal <= 1.25)",
            medians[1] / medians[0],
            medians[2] / medians[0]
        );
        println!(
            "  FMPy/runner:   Simulation {:.1}, Instance {:.1}   (goal at 1 ms: >= 50)",
            medians[3] / medians[1],
            medians[3] / medians[2]
        );
        let agree = (1..4)
            .map(|k| max_rel_diff(&last[0], &last[k]))
            .fold(0.0, f64::max);
        println!("  final outputs agree across the variants to {agree:.1e} (relative)");
        if agree > 1e-9 {
            println!(
                "  WARNING: the variants do not compute the same outputs:\n    {:?}",
                last
            );
        }
    }
}
