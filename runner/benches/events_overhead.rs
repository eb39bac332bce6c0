//! What events cost the master, in two systems. One is the Engine's default experiment at a
//! 1 ms step: 10 000 steps, one RK4 substep each, the cheapest step we have, so the largest
//! relative cost. The other is Engine + Driveline (the Fig. 17 system, 10 s at 1 ms). Each
//! runs:
//!
//! - without events (the master's hot path tests one `Option`);
//! - with a condition event tested at every step that never fires (`n >= 1e9`);
//! - with a compound one (`n >= 1e9 && time >= 0 || torque < -1e9`: three comparisons).
//!
//! The figure is the median time per communication step over interleaved repetitions
//! and the ratio to the run without events (goal: at most 1.2). Run it with
//! `cargo xtask bench`, or `cargo bench -p runner --bench events_overhead` after
//! `cargo xtask pack`. `EVENTS_OVERHEAD_REPS` overrides the repetitions (default 9);
//! `EVENTS_OVERHEAD_ONLY=S:C` runs only system S (0: the Engine, 1: the Fig. 17 system)
//! with condition C (0: none, 1, 2), for counting its instructions under callgrind
//! (`events_stop` is one call per step).

// A benchmark fails loudly on a broken setup.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use runner::results::Recorder;
use runner::sim::{Algorithm, Cmp, Condition, Event, Experiment, Expr, System, Trigger};
use runner::Fmu;

struct Discard;

impl Recorder for Discard {
    fn header(&mut self, _: &[String]) -> runner::Result<()> {
        Ok(())
    }
    fn row(&mut self, time: f64, values: &[f64]) -> runner::Result<()> {
        black_box((time, values));
        Ok(())
    }
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"))
}

fn load(name: &str) -> Arc<Fmu> {
    let path = target_dir().join("fmu").join(format!("{name}.fmu"));
    if !path.is_file() {
        eprintln!(
            "events_overhead: {} is missing: run `cargo xtask pack`",
            path.display()
        );
        std::process::exit(2);
    }
    Arc::new(Fmu::load(&path).expect("load"))
}

/// The two systems: (name, builder, number of steps).
fn engine_alone(engine: &Arc<Fmu>) -> System {
    let mut s = System::new();
    s.add("engine", engine.clone());
    s
}

fn engine_and_driveline(engine: &Arc<Fmu>, driveline: &Arc<Fmu>) -> System {
    let mut s = System::new();
    s.add("engine", engine.clone())
        .add("car", driveline.clone());
    s.start_value("engine.bench", "false")
        .start_value("engine.throttle", "1")
        .start_value("car.gear", "4")
        .start_value("car.v_0", "25");
    s.connect("engine.torque", "car.engine_torque")
        .connect("engine.n_T", "car.n_T")
        .connect("engine.n_Pmax", "car.n_P")
        .connect("car.engine_speed", "engine.speed");
    s
}

fn conditions(prefix: &str) -> [Option<Condition>; 3] {
    let v = |n: &str| Expr::var(&format!("{prefix}{n}"));
    let simple = v("n").compare(Cmp::Ge, Expr::Const(1e9));
    let compound = v("n")
        .compare(Cmp::Ge, Expr::Const(1e9))
        .and(Expr::Time.compare(Cmp::Ge, Expr::Const(0.0)))
        .or(v("torque").compare(Cmp::Lt, Expr::Const(-1e9)));
    [None, Some(simple), Some(compound)]
}

/// ns per step of one run.
fn time_run(mut system: System, condition: &Option<Condition>) -> f64 {
    if let Some(c) = condition {
        system.event(Event {
            name: "never".into(),
            trigger: Trigger::When(c.clone()),
            actions: vec![],
        });
    }
    let e = Experiment::new(0.0, 10.0, 1e-3);
    let mut sim = system.start(&e, Algorithm::GaussSeidel).expect("start");
    let clock = Instant::now();
    sim.run(&mut Discard).expect("run");
    let ns = clock.elapsed().as_nanos() as f64;
    assert!(sim.fired().is_empty(), "the condition never holds");
    ns / 10_000.0
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() {
    let reps: usize = std::env::var("EVENTS_OVERHEAD_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(9)
        .max(1);
    let only: Option<(usize, usize)> = std::env::var("EVENTS_OVERHEAD_ONLY").ok().map(|s| {
        let (a, b) = s.split_once(':').expect("EVENTS_OVERHEAD_ONLY=S:C");
        (a.parse().expect("S"), b.parse().expect("C"))
    });
    let engine = load("Engine");
    let driveline = load("Driveline");
    let names = ["no events", "1 condition", "3 comparisons"];
    println!("median ns per communication step over {reps} interleaved repetitions (10 000 steps of 1 ms)");
    for (system, (label, prefix, runs)) in [
        ("Engine alone (bench)", "", 20),
        ("Engine + Driveline (Fig. 17 system)", "engine.", 4),
    ]
    .into_iter()
    .enumerate()
    {
        let conds = conditions(prefix);
        let build = || {
            if prefix.is_empty() {
                engine_alone(&engine)
            } else {
                engine_and_driveline(&engine, &driveline)
            }
        };
        if let Some((s, c)) = only {
            if s == system {
                let ns = time_run(build(), &conds[c]);
                println!("{label}, {}: {ns:.1} ns/step", names[c]);
            }
            continue;
        }
        for c in &conds {
            time_run(build(), c); // warm up
        }
        let mut samples: [Vec<f64>; 3] = Default::default();
        for _ in 0..reps {
            for (k, c) in conds.iter().enumerate() {
                let t: f64 = (0..runs).map(|_| time_run(build(), c)).sum::<f64>() / runs as f64;
                samples[k].push(t);
            }
        }
        let medians: Vec<f64> = samples.into_iter().map(median).collect();
        println!("\n{label}");
        for (k, name) in names.iter().enumerate() {
            println!(
                "  {name:<14} {:>9.1} ns/step   ratio {:.3}{}",
                medians[k],
                medians[k] / medians[0],
                if k > 0 { "   (goal <= 1.2)" } else { "" }
            );
        }
    }
}
