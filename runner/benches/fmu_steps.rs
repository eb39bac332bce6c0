//! The cost of a communication step of every FMU of the workspace and of the Fig. 17
//! system (Engine + Driveline, `scenarios/overtaking/fig17_power.rhai`), two ways:
//!
//! - **direct**: the model run by `fmu_export::Direct`, the outputs read for each row.
//!   That is the kit's instance without the C ABI: the floor an FMU's step can reach. The
//!   system's two models are connected by hand in the runner's Gauss–Seidel order;
//! - **runner**: `target/fmu/NAME.fmu` stepped by `sim::Simulation`, every output recorded
//!   into a recorder that does nothing with it.
//!
//! A row is recorded at every step, except in "Engine, rows 1 s", which records one
//! every 1 000 steps, as `runner simulate --output-interval` does.
//!
//! For each it prints the median ns per step over interleaved repetitions and, where
//! `valgrind` is installed, the instructions per step (callgrind's Ir, counted in the
//! stepping loop only: machine-free, unlike the times on a shared machine). The
//! instruction counts run this binary again under callgrind, one variant at a time.
//!
//! `cargo xtask bench` runs it; `cargo bench -p runner --bench fmu_steps` once the FMUs
//! are packed. `FMU_STEPS_REPS` sets the repetitions (default 7); `FMU_STEPS_IR=0`
//! skips the instruction counts.

// A benchmark binary: a failed set-up should stop it loudly, not be handled.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

#[allow(dead_code)]
mod common;

use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

use common::{repetitions, stats, target_dir, CountRows};
use crash::Crash;
use driveline::Driveline;
use engine::Engine;
use fmi2::md::Causality;
use fmu_export::{Direct, Model, Var};
use lateral::LateralDynamics;
use runner::sim::{Algorithm, Experiment, Record, System};
use runner::Fmu;

/// One row of the table: a model or a system, its step and stop time.
struct Case {
    /// The row's label, and its name for `--ir-child`.
    name: &'static str,
    /// The FMU, or "Fig17" for the system.
    model: &'static str,
    step: f64,
    stop: f64,
    /// Steps per recorded row: 1 records every step; more reads the outputs only for
    /// a row, both directly and through the runner.
    rows_every: u64,
    /// Runs per repetition and variant.
    runs: usize,
}

const CASES: &[Case] = &[
    Case {
        name: "Engine",
        model: "Engine",
        step: 1e-3,
        stop: 10.0,
        rows_every: 1,
        runs: 20,
    },
    Case {
        name: "Engine, rows 1 s",
        model: "Engine",
        step: 1e-3,
        stop: 10.0,
        rows_every: 1000,
        runs: 20,
    },
    Case {
        name: "Driveline",
        model: "Driveline",
        step: 1e-3,
        stop: 20.0,
        rows_every: 1,
        runs: 4,
    },
    Case {
        name: "LateralDynamics",
        model: "LateralDynamics",
        step: 1e-2,
        stop: 10.0,
        rows_every: 1,
        runs: 40,
    },
    Case {
        name: "Crash",
        model: "Crash",
        step: 8e-3,
        stop: 0.16,
        rows_every: 1,
        runs: 400,
    },
    Case {
        name: "Fig17",
        model: "Fig17",
        step: 1e-3,
        stop: 10.0,
        rows_every: 1,
        runs: 4,
    },
];

fn var<M: Model>(name: &str) -> Var {
    Var(M::VARIABLES
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("{} has no variable {name}", M::INFO.model_identifier)))
}

fn output_vars<M: Model>() -> Vec<Var> {
    M::VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| Var(i))
        .collect()
}

/// The Fig. 17 engine: the Florida's, driven, at full throttle.
fn fig17_engine() -> Vec<(Var, f64)> {
    vec![
        (var::<Engine>("bench"), 0.0),
        (var::<Engine>("throttle"), 1.0),
        (var::<Engine>("P_emax"), 52e3),
        (var::<Engine>("n_P"), 6000.0),
        (var::<Engine>("e_n"), 0.5),
    ]
}

/// The Fig. 17 car: the Florida in 4th gear from its default 90 km/h.
fn fig17_car() -> Vec<(Var, f64)> {
    vec![
        (var::<Driveline>("shift_law"), 0.0),
        (var::<Driveline>("gear"), 4.0),
    ]
}

/// The loop callgrind counts (its name is the toggle): everything it calls is the
/// cost of the steps.
#[inline(never)]
fn measured_loop<T>(f: impl FnOnce() -> T) -> T {
    f()
}

fn steps(case: &Case) -> u64 {
    (case.stop / case.step).round() as u64
}

/// `runs` runs of `n` steps of one model, its outputs read every `rows_every` steps:
/// the ns of the stepping loops. `resources`: the model's resources folder, if it
/// reads one.
fn direct<M: Model>(
    changes: &[(Var, f64)],
    resources: Option<&Path>,
    (h, n, rows_every): (f64, u64, u64),
    runs: usize,
) -> f64 {
    let outs = output_vars::<M>();
    let mut buf = vec![0.0; outs.len()];
    let mut ns = 0.0;
    for _ in 0..runs {
        let mut d = Direct::<M>::build(black_box(changes), &[], resources).expect("direct");
        let clock = Instant::now();
        measured_loop(|| {
            let mut until_row = rows_every;
            for _ in 0..n {
                d.step(h).expect("step");
                until_row -= 1;
                if until_row == 0 {
                    until_row = rows_every;
                    for (o, &v) in buf.iter_mut().zip(&outs) {
                        *o = d[v];
                    }
                    black_box(&mut buf);
                }
            }
        });
        ns += clock.elapsed().as_nanos() as f64;
    }
    ns
}

/// The Fig. 17 system called directly: the Driveline first with the torque and
/// speeds of the last communication point, then the Engine with the new speed.
fn direct_fig17(h: f64, n: u64, runs: usize) -> f64 {
    let (torque, n_t, n_p) = (
        var::<Engine>("torque"),
        var::<Engine>("n_T"),
        var::<Engine>("n_Pmax"),
    );
    let (c_torque, c_n_t, c_n_p, c_speed) = (
        var::<Driveline>("engine_torque"),
        var::<Driveline>("n_T"),
        var::<Driveline>("n_P"),
        var::<Driveline>("engine_speed"),
    );
    let speed = var::<Engine>("speed");
    let mut ns = 0.0;
    for _ in 0..runs {
        let mut e = Direct::<Engine>::new(&fig17_engine()).expect("engine");
        let mut car = Direct::<Driveline>::new(&fig17_car()).expect("car");
        e.set(speed, car[c_speed]).expect("speed");
        let clock = Instant::now();
        measured_loop(|| {
            for _ in 0..n {
                car.set(c_torque, e[torque]).expect("torque");
                car.set(c_n_t, e[n_t]).expect("n_T");
                car.set(c_n_p, e[n_p]).expect("n_P");
                car.step(h).expect("car step");
                e.set(speed, car[c_speed]).expect("speed");
                e.step(h).expect("engine step");
                black_box((&e, &car));
            }
        });
        ns += clock.elapsed().as_nanos() as f64;
    }
    ns
}

fn fmu(name: &str) -> Arc<Fmu> {
    let path = target_dir().join("fmu").join(format!("{name}.fmu"));
    if !path.is_file() {
        eprintln!(
            "{} is missing: run `cargo xtask pack --host-only` (or `cargo xtask bench`)",
            path.display()
        );
        std::process::exit(2);
    }
    Arc::new(Fmu::load(&path).expect("load"))
}

fn system(case: &Case, fmus: &[Arc<Fmu>]) -> System {
    let mut s = System::new();
    if case.model == "Fig17" {
        s.add("engine", fmus[0].clone())
            .add("car", fmus[1].clone())
            .record(Record::Outputs);
        for (k, v) in [
            ("engine.bench", "false"),
            ("engine.throttle", "1"),
            ("engine.P_emax", "52000"),
            ("engine.n_P", "6000"),
            ("engine.e_n", "0.5"),
            ("car.shift_law", "0"),
            ("car.gear", "4"),
        ] {
            s.start_value(k, v);
        }
        for (a, b) in [
            ("engine.torque", "car.engine_torque"),
            ("engine.n_T", "car.n_T"),
            ("engine.n_Pmax", "car.n_P"),
            ("car.engine_speed", "engine.speed"),
        ] {
            s.connect(a, b);
        }
    } else {
        s.add(case.model, fmus[0].clone()).record(Record::Outputs);
    }
    s
}

/// `runs` runs through the runner's master: the ns of the stepping loops.
fn runner(case: &Case, fmus: &[Arc<Fmu>], runs: usize) -> f64 {
    let n = steps(case);
    let mut ns = 0.0;
    let mut recorder = CountRows { rows: 0 };
    for _ in 0..runs {
        let mut experiment = Experiment::new(0.0, case.stop, case.step);
        experiment.output_interval = Some(case.step * case.rows_every as f64);
        let mut sim = system(case, fmus)
            .start(&experiment, Algorithm::GaussSeidel)
            .expect("start");
        recorder.rows = 0;
        let clock = Instant::now();
        let stop = measured_loop(|| sim.run(&mut recorder)).expect("run");
        ns += clock.elapsed().as_nanos() as f64;
        assert!(stop.is_none(), "{} ended early: {stop:?}", case.name);
        assert_eq!(
            recorder.rows,
            n / case.rows_every + 1,
            "{}: a row every {} steps",
            case.name,
            case.rows_every
        );
    }
    ns
}

fn fmus_of(case: &Case) -> Vec<Arc<Fmu>> {
    if case.model == "Fig17" {
        vec![fmu("Engine"), fmu("Driveline")]
    } else {
        vec![fmu(case.model)]
    }
}

/// One variant of one case, `runs` times: the ns of its stepping loops.
fn run_variant(case: &Case, fmus: &[Arc<Fmu>], variant: &str, runs: usize) -> f64 {
    let (h, n) = (case.step, steps(case));
    let grid = (h, n, case.rows_every);
    match (case.model, variant) {
        ("Engine", "direct") => direct::<Engine>(&[], None, grid, runs),
        ("Driveline", "direct") => direct::<Driveline>(&[], None, grid, runs),
        ("LateralDynamics", "direct") => direct::<LateralDynamics>(&[], None, grid, runs),
        ("Crash", "direct") => {
            let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fmu/crash/resources");
            direct::<Crash>(&[], Some(&resources), grid, runs)
        }
        ("Fig17", "direct") => direct_fig17(h, n, runs),
        (_, "runner") => runner(case, fmus, runs),
        other => panic!("no variant {other:?}"),
    }
}

/// Instructions per step of one variant, from callgrind counting `measured_loop`
/// only; Err says why there is no count.
fn instructions(case: &Case, variant: &str) -> Result<f64, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let out = std::env::temp_dir().join(format!(
        "fmu_steps.{}.{}.{}.callgrind",
        std::process::id(),
        case.name.replace(|c: char| !c.is_ascii_alphanumeric(), "_"),
        variant
    ));
    let status = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg("--collect-atstart=no")
        .arg("--toggle-collect=*measured_loop*")
        .arg(&exe)
        .arg("--ir-child")
        .arg(case.name)
        .arg(variant)
        .env("FMU_STEPS_IR", "0")
        .output()
        .map_err(|e| format!("valgrind is not installed ({e})"))?;
    if !status.status.success() {
        return Err(format!(
            "valgrind failed: {}",
            String::from_utf8_lossy(&status.stderr)
                .lines()
                .last()
                .unwrap_or("")
        ));
    }
    let text = std::fs::read_to_string(&out).map_err(|e| e.to_string())?;
    let _ = std::fs::remove_file(&out);
    let total: f64 = text
        .lines()
        .find_map(|l| {
            l.strip_prefix("summary:")
                .or_else(|| l.strip_prefix("totals:"))
        })
        .and_then(|s| s.trim().parse().ok())
        .ok_or("no totals in the callgrind file")?;
    Ok(total / steps(case) as f64)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    // Under callgrind: one run of one variant.
    if let Some(i) = args.iter().position(|a| a == "--ir-child") {
        let case = CASES
            .iter()
            .find(|c| c.name == args[i + 1])
            .expect("a case");
        let fmus = fmus_of(case);
        run_variant(case, &fmus, &args[i + 2], 1);
        return;
    }
    let reps = repetitions("FMU_STEPS_REPS", 7);
    let with_ir = std::env::var("FMU_STEPS_IR").map_or(true, |v| v != "0");
    println!(
        "ns per communication step, median of {reps} interleaved repetitions [min - max]; \
         Ir: instructions per step under callgrind"
    );
    println!("direct: fmu_export::Direct (no C ABI); runner: target/fmu/*.fmu through sim::Simulation, all outputs read for each row");
    println!();
    println!(
        "| {:<24} | {:>7} | {:>6} | {:>22} | {:>22} | {:>5} | {:>9} | {:>9} |",
        "FMU",
        "step s",
        "steps",
        "direct ns/step",
        "runner ns/step",
        "ratio",
        "direct Ir",
        "runner Ir"
    );
    println!(
        "|{:-<26}|{:->9}|{:->8}|{:->24}|{:->24}|{:->7}|{:->11}|{:->11}|",
        "", "", "", "", "", "", "", ""
    );
    let mut why_no_ir = None;
    for case in CASES {
        let fmus = fmus_of(case);
        let per_step = |ns: f64, runs: usize| ns / (runs as u64 * steps(case)) as f64;
        // Warm up caches and the FMU cache folder.
        run_variant(case, &fmus, "direct", 1);
        run_variant(case, &fmus, "runner", 1);
        let (mut d, mut r) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            d.push(per_step(
                run_variant(case, &fmus, "direct", case.runs),
                case.runs,
            ));
            r.push(per_step(
                run_variant(case, &fmus, "runner", case.runs),
                case.runs,
            ));
        }
        let (dm, dmin, dmax) = stats(d);
        let (rm, rmin, rmax) = stats(r);
        let ir = |variant: &str, why: &mut Option<String>| {
            if !with_ir {
                return "-".to_string();
            }
            match instructions(case, variant) {
                Ok(ir) => format!("{ir:.0}"),
                Err(e) => {
                    *why = Some(e);
                    "not measured".to_string()
                }
            }
        };
        let di = ir("direct", &mut why_no_ir);
        let ri = ir("runner", &mut why_no_ir);
        let label = if case.model == "Fig17" {
            "Fig. 17 Engine+Driveline"
        } else {
            case.name
        };
        println!(
            "| {label:<24} | {:>7} | {:>6} | {:>22} | {:>22} | {:>5.2} | {di:>9} | {ri:>9} |",
            case.step,
            steps(case),
            format!("{dm:.0} [{dmin:.0} - {dmax:.0}]"),
            format!("{rm:.0} [{rmin:.0} - {rmax:.0}]"),
            rm / dm
        );
    }
    if let Some(why) = why_no_ir {
        println!("\nIr not measured: {why}");
    } else if !with_ir {
        println!("\nIr skipped (FMU_STEPS_IR=0)");
    }
}
