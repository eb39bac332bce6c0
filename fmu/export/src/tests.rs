//! A test model with the kinds of state the vehicle models have. It holds a delay line (the
//! driver's reaction time), a discrete mode (a clutch that locks) and an integrated value
//! kept in the variables. Its parameters include a tunable one with a cross-parameter
//! check, and a String. The tests drive it through the kit's instance code and check
//! that FMU states continue bit-identically.

use crate::{variables, Direct, Env, Initially, Model, ModelError, ModelInfo, Values, Variable};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

variables! {
    pub static DELAY_TABLE;
    U = Variable::real("u", "1").input(0.0).describe("input");
    N = Variable::integer("n").parameter(3.0).range(1.0, 100.0)
        .describe("length of the delay line in steps").source("typical value: test");
    K = Variable::real("k", "1").tunable(0.5).range(0.0, 10.0)
        .describe("threshold of |u| that switches to tracking; must be below k_max")
        .source("typical value: test");
    K_MAX = Variable::real("k_max", "1").parameter(2.0).range(0.0, 10.0)
        .describe("largest allowed k").source("typical value: test");
    LABEL = Variable::string("label").parameter_str("none")
        .describe("a text").source("typical value: test");
    Y = Variable::real("y", "1").output(&[], Initially::On(&[U]))
        .describe("u delayed by n steps, times 2 once tracking");
    X = Variable::real("x", "1").output(&[], Initially::On(&[]))
        .describe("integral of u (kept in the variables)");
    MODE = Variable::integer("mode").output(&[], Initially::On(&[]))
        .describe("0 waiting, 1 tracking");
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Mode {
    Waiting,
    Tracking,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DelayState {
    pub line: VecDeque<f64>,
    pub mode: Mode,
}

#[derive(Debug)]
pub struct Delay {
    n: usize,
    k: f64,
}

impl Model for Delay {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "Delay",
        model_name: "Delay",
        description: "kit test model",
        version: "0",
        start_time: 0.0,
        stop_time: 1.0,
        step_size: 0.1,
    };
    const VARIABLES: &'static [Variable] = DELAY_TABLE;
    type State = DelayState;

    fn new(v: &Values, _: &Env) -> Result<Self, ModelError> {
        if v[K] >= v[K_MAX] {
            return Err(format!("k = {} must be below k_max = {}", v[K], v[K_MAX]).into());
        }
        Ok(Delay {
            n: v.get::<i32>(N) as usize,
            k: v[K],
        })
    }

    fn initialize(&self, v: &mut Values, _: f64) -> Result<DelayState, ModelError> {
        v[X] = 0.0;
        Ok(DelayState {
            line: std::iter::repeat_n(v[U], self.n).collect(),
            mode: Mode::Waiting,
        })
    }

    fn outputs(&self, s: &DelayState, v: &mut Values, _: f64) {
        let gain = if s.mode == Mode::Tracking { 2.0 } else { 1.0 };
        v[Y] = gain * s.line.front().copied().unwrap_or(f64::NAN);
        v[MODE] = (s.mode == Mode::Tracking) as i32 as f64;
    }

    fn step(&self, s: &mut DelayState, v: &mut Values, _: f64, h: f64) -> Result<(), ModelError> {
        s.line.push_back(v[U]);
        s.line.pop_front();
        if v[U].abs() > self.k {
            s.mode = Mode::Tracking;
        }
        v[X] += v[U] * h;
        Ok(())
    }
}

/// The input at step `i`: slow, then above the threshold (so the mode switches).
fn input(i: usize) -> f64 {
    (i as f64 * 0.7).sin() * (0.1 + 0.1 * i as f64)
}

/// Runs `steps` steps from step `from`, returning the bits of y, x and mode.
fn run(d: &mut Direct<Delay>, from: usize, steps: usize) -> Vec<[u64; 3]> {
    (from..from + steps)
        .map(|i| {
            d.set(U, input(i)).unwrap();
            d.step(0.1).unwrap();
            [d[Y].to_bits(), d[X].to_bits(), d[MODE].to_bits()]
        })
        .collect()
}

#[test]
fn get_set_fmu_state_continues_bit_identically() {
    let mut d = Direct::<Delay>::new(&[(N, 4.0)]).unwrap();
    run(&mut d, 0, 5);
    let saved = d.save();
    assert_eq!(
        d.state().unwrap().mode,
        Mode::Waiting,
        "the switch is still ahead"
    );
    let first = run(&mut d, 5, 10);
    assert_eq!(d.state().unwrap().mode, Mode::Tracking, "the mode switched");
    d.restore(&saved).unwrap();
    assert_eq!(d.state().unwrap().mode, Mode::Waiting, "the restored mode");
    assert_eq!(run(&mut d, 5, 10), first);
}

#[test]
fn serialized_fmu_state_continues_bit_identically_in_a_fresh_instance() {
    let mut d = Direct::<Delay>::build(&[(N, 4.0)], &[(LABEL, "from a")], None).unwrap();
    run(&mut d, 0, 5);
    let bytes = d.serialize().unwrap();
    let first = run(&mut d, 5, 10);
    // Another instance with other parameters: the state brings its own.
    let mut fresh = Direct::<Delay>::new(&[(N, 9.0), (K, 0.1)]).unwrap();
    fresh.restore_serialized(&bytes).unwrap();
    assert_eq!(fresh.values().string(LABEL), "from a");
    assert_eq!(
        fresh.model().unwrap().n,
        4,
        "rebuilt from the restored parameters"
    );
    assert_eq!(run(&mut fresh, 5, 10), first);
}

#[test]
fn a_tunable_parameter_reaches_the_model_at_the_next_step() {
    let mut d = Direct::<Delay>::new(&[(K, 5.0), (K_MAX, 6.0)]).unwrap();
    d.set(U, 1.0).unwrap();
    d.step(0.1).unwrap();
    assert_eq!(d.state().unwrap().mode, Mode::Waiting, "|u| = 1 < k = 5");
    d.set(K, 0.9).unwrap();
    assert_eq!(d.model().unwrap().k, 0.9, "rebuilt at the set");
    assert_eq!(d.state().unwrap().line.len(), 3, "the state is kept");
    d.step(0.1).unwrap();
    assert_eq!(d.state().unwrap().mode, Mode::Tracking, "|u| = 1 > k = 0.9");
}

#[test]
fn a_tunable_value_that_new_refuses_is_refused_and_changes_nothing() {
    let mut d = Direct::<Delay>::new(&[]).unwrap();
    let e = d.set(K, 3.0).unwrap_err().to_string();
    assert_eq!(
        e,
        "the new parameter values are refused: k = 3 must be below k_max = 2"
    );
    assert_eq!(d.values()[K], 0.5);
    assert_eq!(d.model().unwrap().k, 0.5);
    // A fixed parameter cannot be set in step mode at all.
    let e = d.set(K_MAX, 9.0).unwrap_err().to_string();
    assert!(e.contains("\"k_max\"") && e.contains("StepComplete"), "{e}");
}

#[test]
fn a_forged_state_with_parameters_that_new_refuses_is_refused() {
    let d = Direct::<Delay>::new(&[]).unwrap();
    let good = d.serialize().unwrap();
    // The same state with k = 3 >= k_max = 2 (range-valid, refused by new).
    let mut forged = d.save().0;
    forged.values[K] = 3.0;
    let bytes = forged.serialize(&crate::guid::<Delay>().unwrap()).unwrap();
    let mut e = Direct::<Delay>::new(&[]).unwrap();
    let err = e.restore_serialized(&bytes).unwrap_err().to_string();
    assert!(err.contains("k = 3 must be below k_max = 2"), "{err}");
    assert_eq!(e.values()[K], 0.5, "nothing changed");
    e.restore_serialized(&good).unwrap();
}
