//! Events in the runner's master (`runner::sim::events`), through the Rust API on the
//! packed Engine and Driveline FMUs.

use std::sync::Arc;

use e2e::fmu;
use runner::results::Table;
use runner::sim::{Action, Algorithm, Cmp, Event, Experiment, Expr, Record, System, Trigger};
use runner::Fmu;

fn engine() -> Arc<Fmu> {
    Arc::new(Fmu::load(fmu("Engine")).unwrap())
}

fn event(name: &str, trigger: Trigger, actions: Vec<Action>) -> Event {
    Event {
        name: name.into(),
        trigger,
        actions,
    }
}

/// A time event that sets the throttle gives the FMU's own programmed step (same
/// inputs at the same communication points), in both algorithms: to 1e-12 relative,
/// since the program's 0.2 + 0.4 is 0.6000000000000001 and the event's 0.6 is not.
#[test]
fn a_time_event_is_the_programmed_step() {
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let run = |evented: bool| {
            let mut s = System::new();
            s.add("e", engine());
            if evented {
                s.start_value("bench_step_height", "0");
                s.event(event(
                    "step",
                    Trigger::At(2.0),
                    vec![Action::Set {
                        name: "throttle".into(),
                        value: 0.6,
                    }],
                ));
            }
            let mut sim = s
                .start(&Experiment::new(0.0, 5.0, 0.01), algorithm)
                .unwrap();
            let mut t = Table::default();
            sim.run(&mut t).unwrap();
            (t, sim.fired().to_vec())
        };
        let (programmed, _) = run(false);
        let (evented, fired) = run(true);
        assert_eq!(programmed.times, evented.times);
        let (a, b) = (
            programmed.column("n").unwrap(),
            evented.column("n").unwrap(),
        );
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs() / x.abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{algorithm:?}: {worst}");
        assert!(b[b.len() - 1] > 1.5 * b[0], "the step happened");
        assert_eq!(fired.len(), 1);
        assert_eq!(
            (fired[0].time, fired[0].at, fired[0].stop),
            (2.0, 2.0, false)
        );
    }
}

/// A condition event that stops the run. The crossing is located within the step (against a
/// run at a step 100 times finer). The run ends at the next communication point with a row
/// there, and conditions on several variables and time combine.
#[test]
fn a_condition_event_locates_its_crossing_and_stops() {
    let cond = Expr::var("n").compare(Cmp::Ge, Expr::Const(4000.0));
    let run = |h: f64, stop: bool| {
        let mut s = System::new();
        s.add("e", engine());
        let actions = if stop { vec![Action::Stop] } else { vec![] };
        s.event(event("fast", Trigger::When(cond.clone()), actions));
        let mut sim = s
            .start(&Experiment::new(0.0, 5.0, h), Algorithm::GaussSeidel)
            .unwrap();
        let mut t = Table::default();
        sim.run(&mut t).unwrap();
        (t, sim.fired().to_vec())
    };
    let (coarse, fired) = run(0.01, true);
    let (_, fine) = run(1e-4, false);
    let (t_coarse, t_fine) = (fired[0].time, fine[0].time);
    // The interpolation's error is about h^2/8 |n''/n'|: some 1e-5 s at 10 ms; the fine
    // run's own is 1e4 times smaller.
    assert!((t_coarse - t_fine).abs() < 1e-4, "{t_coarse} vs {t_fine}");
    assert!(fired[0].stop && fired[0].at >= t_coarse && fired[0].at - t_coarse < 0.01);
    assert_eq!(
        *coarse.times.last().unwrap(),
        fired[0].at,
        "a row at the stop point"
    );
    let n = coarse.column("n").unwrap();
    assert!(n[n.len() - 1] >= 4000.0 && n[n.len() - 2] < 4000.0);
    // Stopped early: far before 5 s.
    assert!(fired[0].at < 3.0);

    // A conjunction with time: n >= 3000 and t >= 2.5 fires at 2.5 (n is above 3000
    // from some 2.2 s on, at 60 % throttle), the time comparison's crossing.
    let both = Expr::var("n")
        .compare(Cmp::Ge, Expr::Const(3000.0))
        .and(Expr::Time.compare(Cmp::Ge, Expr::Const(2.505)));
    let mut s = System::new();
    s.add("e", engine());
    s.event(event("both", Trigger::When(both), vec![]));
    let mut sim = s
        .start(&Experiment::new(0.0, 5.0, 0.01), Algorithm::GaussSeidel)
        .unwrap();
    sim.run(&mut Table::default()).unwrap();
    let f = &sim.fired()[0];
    assert!(
        (f.time - 2.505).abs() < 1e-9 && (f.at - 2.51).abs() < 1e-9,
        "{f:?}"
    );
}

/// An event may set an Integer input of another FMU (the Driveline's gear), and what
/// it may not set is refused before the first FMU call, naming why.
#[test]
fn event_targets_are_checked() {
    let driveline = Arc::new(Fmu::load(fmu("Driveline")).unwrap());
    let mut s = System::new();
    s.add("engine", engine()).add("car", driveline.clone());
    s.start_value("engine.bench", "false")
        .start_value("engine.throttle", "1")
        .start_value("car.gear", "3")
        .start_value("car.v_0", "20");
    s.connect("engine.torque", "car.engine_torque")
        .connect("car.engine_speed", "engine.speed");
    s.event(event(
        "shift",
        Trigger::When(Expr::var("car.v").compare(Cmp::Ge, Expr::Const(20.5))),
        vec![Action::Set {
            name: "car.gear".into(),
            value: 4.0,
        }],
    ));
    s.record(runner::sim::Record::Variables(vec![
        "car.v".into(),
        "car.gear_engaged".into(),
    ]));
    let mut sim = s
        .start(&Experiment::new(0.0, 4.0, 1e-3), Algorithm::GaussSeidel)
        .unwrap();
    let mut t = Table::default();
    sim.run(&mut t).unwrap();
    assert_eq!(
        sim.fired().len(),
        1,
        "the shift: {:?}",
        t.column("car.v").unwrap().last()
    );
    let fired = sim.fired()[0].clone();
    let gears = t.column("car.gear_engaged").unwrap();
    assert_eq!(gears[0], 3.0);
    assert_eq!(*gears.last().unwrap(), 4.0, "shifted after {fired:?}");

    let refused = |name: &str| {
        let mut s = System::new();
        s.add("engine", engine()).add("car", driveline.clone());
        s.connect("engine.torque", "car.engine_torque");
        s.event(event(
            "x",
            Trigger::At(1.0),
            vec![Action::Set {
                name: name.into(),
                value: 1.0,
            }],
        ));
        match s.start(&Experiment::new(0.0, 1.0, 0.01), Algorithm::GaussSeidel) {
            Ok(_) => panic!("{name} was accepted"),
            Err(e) => e.to_string(),
        }
    };
    let e = refused("car.engine_torque");
    assert!(
        e.contains("event \"x\"") && e.contains("driven by engine.torque -> car.engine_torque"),
        "{e}"
    );
    let e = refused("car.m");
    assert!(e.contains("only inputs and tunable parameters"), "{e}");
    let e = refused("car.gera");
    assert!(e.contains("did you mean \"car.gear\"?"), "{e}");
    // A tunable parameter may be set: the road's grade.
    let mut s = System::new();
    s.add("car", driveline);
    s.event(event(
        "hill",
        Trigger::At(0.5),
        vec![Action::Set {
            name: "grade".into(),
            value: 0.05,
        }],
    ));
    assert!(s
        .start(&Experiment::new(0.0, 1.0, 0.01), Algorithm::GaussSeidel)
        .is_ok());
}

/// A condition on a discrete output (the Driveline's Integer gear_engaged) fires at the
/// communication point where it holds. The gear jumps from 0 (shifting) to 4 between two
/// points. A crossing of 3.5 interpolated between them (7/8 of the step) would be a time at
/// which nothing was computed.
#[test]
fn a_condition_on_a_discrete_output_fires_where_it_holds() {
    let driveline = Arc::new(Fmu::load(fmu("Driveline")).unwrap());
    let mut s = System::new();
    s.add("car", driveline);
    s.start_value("gear", "3").start_value("v_0", "20");
    s.event(event(
        "shift",
        Trigger::At(0.5),
        vec![Action::Set {
            name: "gear".into(),
            value: 4.0,
        }],
    ));
    s.event(event(
        "in 4th",
        Trigger::When(Expr::var("gear_engaged").compare(Cmp::Ge, Expr::Const(3.5))),
        vec![],
    ));
    s.record(runner::sim::Record::Variables(vec!["gear_engaged".into()]));
    let mut sim = s
        .start(&Experiment::new(0.0, 2.0, 0.01), Algorithm::GaussSeidel)
        .unwrap();
    let mut t = Table::default();
    sim.run(&mut t).unwrap();
    let fired = &sim.fired()[1];
    assert_eq!(fired.name, "in 4th");
    assert_eq!(fired.time, fired.at, "{fired:?}");
    // It is the first row with 4th engaged, after rows of shifting (0).
    let gears = t.column("gear_engaged").unwrap();
    let first = gears.iter().position(|&g| g == 4.0).unwrap();
    assert_eq!(t.times[first], fired.at);
    assert_eq!(gears[first - 1], 0.0, "shifting before: {gears:?}");
}

/// An action that makes another event's condition true makes it fire at the same
/// communication point, with that point as its time. It fires neither one step later nor at
/// a time interpolated from the margin before the action. Such actions chain: the driven
/// Engine's n follows its speed input at once (n = 30 omega / pi).
#[test]
fn a_condition_an_action_makes_true_fires_at_once() {
    let set_speed = |value: f64| {
        vec![Action::Set {
            name: "speed".into(),
            value,
        }]
    };
    let mut s = System::new();
    s.add("e", engine());
    s.start_value("bench", "false").start_value("speed", "200");
    // 500 rad/s is 4775 rpm; 100 rad/s 955 rpm.
    s.event(event("fast", Trigger::At(1.0), set_speed(500.0)));
    let n = |cmp, v| Trigger::When(Expr::var("n").compare(cmp, Expr::Const(v)));
    s.event(event("above 4000", n(Cmp::Ge, 4000.0), set_speed(100.0)));
    s.event(event("below 1000", n(Cmp::Le, 1000.0), vec![]));
    let mut sim = s
        .start(&Experiment::new(0.0, 2.0, 0.01), Algorithm::GaussSeidel)
        .unwrap();
    sim.run(&mut Table::default()).unwrap();
    let fired: Vec<(&str, f64, f64)> = sim
        .fired()
        .iter()
        .map(|f| (f.name.as_str(), f.time, f.at))
        .collect();
    assert_eq!(
        fired,
        [
            ("fast", 1.0, 1.0),
            ("above 4000", 1.0, 1.0),
            ("below 1000", 1.0, 1.0)
        ]
    );
}

/// A condition on a variable that is not recorded (the throttle input, beside the recorded
/// outputs) takes a read slot after the row's. The row is still the FMU's output buffer,
/// swapped rather than copied. The rows are those of the copying path, bit for bit, before
/// and after the event's action, and the action took effect. (The copying run records the
/// outputs and the first one again. A column twice is two runs of buffer slots, which the
/// swap cannot serve. Recording them in another order would not do, since recorded
/// variables take their slots in column order.)
#[test]
fn a_row_swapped_with_a_buffer_that_events_also_read_is_the_copied_row() {
    let run = |record: Option<Vec<String>>, evented: bool| {
        let mut s = System::new();
        s.add("e", engine());
        if let Some(names) = record {
            s.record(Record::Variables(names));
        }
        if evented {
            // After the bench program's step (0.2 + 0.4 at 2 s), lift the pedal
            // once the engine passes 4000 rpm.
            let lift = Expr::var("throttle")
                .compare(Cmp::Gt, Expr::Const(0.1))
                .and(Expr::var("n").compare(Cmp::Ge, Expr::Const(4000.0)));
            s.event(event(
                "lift off",
                Trigger::When(lift),
                vec![Action::Set {
                    name: "throttle".into(),
                    value: 0.0,
                }],
            ));
        }
        let mut sim = s
            .start(&Experiment::new(0.0, 10.0, 0.01), Algorithm::GaussSeidel)
            .unwrap();
        let mut t = Table::default();
        sim.run(&mut t).unwrap();
        (t, sim.fired().to_vec())
    };
    let (swapped, fired) = run(None, true);
    assert_eq!(fired.len(), 1, "the event fired once");
    let mut twice = swapped.names.clone();
    twice.push(twice[0].clone());
    let (copied, fired_copied) = run(Some(twice), true);
    assert_eq!(fired, fired_copied);
    assert_eq!(swapped.times, copied.times);
    assert_eq!(copied.names.len(), swapped.names.len() + 1);
    for (c, name) in swapped.names.iter().enumerate() {
        let a: Vec<f64> = swapped.column_values(c).collect();
        let b: Vec<f64> = copied.column_values(c).collect();
        let same = a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "{name}: the swapped row differs from the copied one");
    }
    let last: Vec<f64> = copied.column_values(swapped.names.len()).collect();
    assert_eq!(last, copied.column_values(0).collect::<Vec<_>>());
    // Without the event the engine runs on at 60 % (4886 rpm at 10 s).
    let (plain, _) = run(None, false);
    let end = |t: &Table| *t.column("n").unwrap().last().unwrap();
    assert!(
        end(&swapped) < end(&plain) - 100.0,
        "{} {}",
        end(&swapped),
        end(&plain)
    );
}
