//! The stepping master: a started system ([`Simulation`]) stepped with a fixed
//! communication step, Gauss–Seidel or Jacobi.

use super::buffers::{feeds_an_input, Buffers, Inputs, Source};
use super::events::{Events, Fired};
use super::experiment::{steps_per_output, Experiment};
use super::graph::{gauss_seidel_order, topological_order};
use super::plan::{Plan, System};
use super::recorder::Row;
use crate::error::{Error, Result};
use crate::fmu::Fmu;
use crate::input::Signal;
use crate::instance::{Instance, StepOutcome, Stepping};
use crate::results::Recorder;
use crate::value::Value;

/// How the instances of a system are stepped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Algorithm {
    #[default]
    GaussSeidel,
    Jacobi,
}

impl std::str::FromStr for Algorithm {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "gauss-seidel" => Ok(Algorithm::GaussSeidel),
            "jacobi" => Ok(Algorithm::Jacobi),
            _ => Err(Error::BadValue {
                text: s.to_string(),
                reason: "the algorithm is \"gauss-seidel\" or \"jacobi\"".to_string(),
            }),
        }
    }
}

/// Why a run ended before its stop time.
#[derive(Debug, Clone, PartialEq)]
pub struct Stop {
    pub instance: String,
    /// The communication point from which the step was discarded.
    pub time: f64,
    /// The FMU asked to end the simulation (`fmi2Terminated`, FMI 3.0's
    /// `terminateSimulation`).
    pub terminated: bool,
    /// The FMU discarded the step (fmi2Discard, fmi3Discard); false where an FMI 3.0
    /// step completed and asked to terminate.
    pub discarded: bool,
    pub last_successful_time: Option<f64>,
    /// The instance's last log line, if any.
    pub reason: String,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "instance \"{}\" {} the step from t={}{}",
            self.instance,
            if self.discarded {
                "discarded"
            } else {
                "completed"
            },
            self.time,
            if self.terminated {
                " and asked to terminate"
            } else {
                ""
            }
        )?;
        if !self.reason.is_empty() {
            write!(f, ": {}", self.reason)?;
        }
        Ok(())
    }
}

/// What one [`Simulation::step`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// Advanced one communication step; no row is due.
    Stepped,
    /// Advanced, and a row is due at [`Simulation::time`]: see [`Simulation::row`].
    Record,
    /// The run is over: the stop time was reached (`None`) or an FMU discarded a step.
    Ended(Option<Stop>),
}

/// What one [`Simulation::advance`] did: [`Progress`] without the `Stop`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Advance {
    Stepped,
    /// A row is due; it is not filled yet.
    Row,
    /// `Simulation::ended` says why.
    Ended,
}

/// A started system; call [`Simulation::step`] in a loop, or [`Simulation::run`].
pub struct Simulation {
    instances: Vec<Instance<Stepping>>,
    outputs: Vec<Buffers>,
    inputs: Vec<Inputs>,
    signals: Vec<Signal>,
    /// Whether instance `j`'s outputs are read after each of its steps: they feed an
    /// input, or the system has events (which may watch any of them). The others are
    /// read only after the steps that make a row, as FMPy reads an FMU at its output
    /// points.
    read_each_step: Vec<bool>,
    order: Vec<usize>,
    algorithm: Algorithm,
    row: Row,
    start: f64,
    stop: f64,
    step: f64,
    steps: u64,
    steps_per_output: u64,
    /// Steps left until the next row is due (a countdown rather than
    /// `taken % steps_per_output`: no division per step).
    until_row: u64,
    taken: u64,
    /// `taken + 1` as an f64 (exact: a run has at most 10^12 steps), counted beside it: the
    /// next communication point without an integer conversion per step.
    next_index: f64,
    time: f64,
    ended: Option<Option<Stop>>,
    warnings: Vec<String>,
    /// None without events: the step loop then tests only this.
    events: Option<Box<Events>>,
}

impl System {
    /// Checks everything, instantiates and initializes the instances, and returns the
    /// simulation at the start time, its first row computed.
    pub fn start(self, experiment: &Experiment, algorithm: Algorithm) -> Result<Simulation> {
        let plan = Plan::new(self, experiment)?;
        Simulation::start(plan, experiment, algorithm)
    }
}

impl Simulation {
    pub(super) fn start(plan: Plan, e: &Experiment, algorithm: Algorithm) -> Result<Simulation> {
        let steps_per_output = steps_per_output(e)?;
        let Plan {
            members,
            starts,
            mut outputs,
            mut inputs,
            mut signals,
            columns,
            arrays,
            column_slots,
            edges,
            feedthrough,
            options,
            steps,
            events,
            mut warnings,
        } = plan;
        let n = members.len();
        let (init_order, algebraic_loop) = topological_order(n, &feedthrough);
        if algebraic_loop {
            warnings.push(
                "the connections form an algebraic loop (a cycle of direct feedthrough); it is broken by using the previous values"
                    .to_string(),
            );
        }

        let mut initializing = Vec::with_capacity(n);
        for ((name, fmu), starts) in members.iter().zip(&starts) {
            let mut instance = Instance::instantiate(fmu, name, options)?;
            instance.setup_experiment(e.tolerance, e.start, Some(e.stop))?;
            apply_starts(&mut instance, fmu, starts, true)?;
            let mut instance = instance.enter_initialization_mode()?;
            apply_starts(&mut instance, fmu, starts, false)?;
            initializing.push(instance);
        }
        // Inputs in the order of direct feedthrough, so that an output computed from
        // an input already reflects it when it is passed on.
        for &j in &init_order {
            for &(_, _, source) in &inputs[j].sources {
                if let Source::Output(s) = source {
                    outputs[s.unit].read(&mut initializing[s.unit])?;
                }
            }
            inputs[j].fill(&outputs, &mut signals, e.start);
            inputs[j].buffers.write(&mut initializing[j])?;
        }
        let mut instances = Vec::with_capacity(n);
        for instance in initializing {
            instances.push(instance.exit_initialization_mode()?);
        }
        for (buffers, instance) in outputs.iter_mut().zip(&mut instances) {
            buffers.read(instance)?;
        }
        let order = match algorithm {
            Algorithm::GaussSeidel => gauss_seidel_order(n, &edges, &feedthrough),
            Algorithm::Jacobi => (0..n).collect(),
        };
        let row = Row::new(columns, arrays, &column_slots, &outputs, &inputs);
        let read_each_step: Vec<bool> = (0..n)
            .map(|j| events.is_some() || feeds_an_input(&inputs, j))
            .collect();
        let mut sim = Simulation {
            instances,
            outputs,
            inputs,
            signals,
            read_each_step,
            order,
            algorithm,
            row,
            start: e.start,
            stop: e.stop,
            step: e.step,
            steps,
            steps_per_output,
            until_row: steps_per_output,
            taken: 0,
            next_index: 1.0,
            time: e.start,
            ended: None,
            warnings,
            events: events.map(Box::new),
        };
        if let Some(events) = sim.events.as_mut() {
            if events.start(sim.time, &mut sim.outputs, &mut sim.instances)? {
                sim.ended = Some(None);
            }
        }
        sim.fill_row();
        Ok(sim)
    }

    /// The recorded variables' names, in column order (without "time").
    pub fn columns(&self) -> &[String] {
        self.row.columns()
    }

    /// The recorded FMI 3.0 arrays: (name, first column, number of elements); their
    /// elements are columns `name[1]`, `name[2]`, … of [`Simulation::columns`].
    pub fn arrays(&self) -> &[(String, usize, usize)] {
        self.row.arrays()
    }

    /// The rows a run from the start to the stop time records: the start, one every
    /// output interval, and the stop time (fewer if an event stops the run).
    pub fn planned_rows(&self) -> u64 {
        1 + self.steps.div_ceil(self.steps_per_output)
    }

    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The recorded values at the last row's time (refreshed when a step returns
    /// [`Progress::Record`]).
    pub fn row(&self) -> &[f64] {
        self.row.values()
    }

    /// The events that fired so far, in order (none for a system without events).
    pub fn fired(&self) -> &[Fired] {
        self.events.as_ref().map_or(&[], |e| e.fired())
    }

    /// Notes about the system, such as an algebraic loop.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The instances, in the order they were added.
    pub fn instances(&self) -> &[Instance<Stepping>] {
        &self.instances
    }

    pub fn is_ended(&self) -> bool {
        self.ended.is_some()
    }

    /// One communication step of every instance.
    pub fn step(&mut self) -> Result<Progress> {
        Ok(match self.advance()? {
            Advance::Stepped => Progress::Stepped,
            Advance::Row => {
                self.fill_row();
                Progress::Record
            }
            Advance::Ended => Progress::Ended(self.stop_reason()),
        })
    }

    /// Records the current row, then steps to the end; returns why it ended.
    pub fn run(&mut self, recorder: &mut dyn Recorder) -> Result<Option<Stop>> {
        if !self.row.arrays().is_empty() {
            recorder.arrays(self.row.arrays());
        }
        recorder.header(self.row.columns())?;
        recorder.row(self.time, self.row.values())?;
        loop {
            match self.advance()? {
                Advance::Stepped => {}
                Advance::Row => {
                    self.fill_row();
                    recorder.row(self.time, self.row.values())?;
                }
                Advance::Ended => return Ok(self.stop_reason()),
            }
        }
    }

    /// [`Simulation::step`] without building a [`Progress`] or the row: `run` calls
    /// it in its loop, so the hot path moves a one-byte [`Advance`] instead of an
    /// `Option<Stop>`, and everything rare is out of line.
    #[inline(always)]
    fn advance(&mut self) -> Result<Advance> {
        if self.taken == self.steps || self.ended.is_some() {
            return Ok(self.end());
        }
        let t = self.time;
        let last = self.taken + 1 == self.steps;
        let next = if last {
            self.stop
        } else {
            self.start + self.next_index * self.step
        };
        let h = next - t;
        // Every instance's outputs are read after a step that makes a row.
        let row_due = last || self.until_row == 1;
        match self.algorithm {
            Algorithm::GaussSeidel => {
                for k in 0..self.order.len() {
                    let j = self.order[k];
                    self.set_inputs(j, t)?;
                    if !self.do_step(j, t, h)? {
                        return Ok(Advance::Ended);
                    }
                    self.read_after_step(j, row_due)?;
                }
            }
            Algorithm::Jacobi => {
                for j in 0..self.instances.len() {
                    self.set_inputs(j, t)?;
                }
                for j in 0..self.instances.len() {
                    if !self.do_step(j, t, h)? {
                        return Ok(Advance::Ended);
                    }
                }
                for j in 0..self.instances.len() {
                    self.read_after_step(j, row_due)?;
                }
            }
        }
        self.taken += 1;
        self.next_index += 1.0;
        self.time = next;
        self.until_row -= 1;
        if self.events.is_some() && self.events_stop(t, next)? {
            // The row at the stop point, then `Ended`.
            self.ended = Some(None);
            return Ok(Advance::Row);
        }
        if self.ended.is_some() {
            // An FMU completed the step and asked to end the run: this row, then `Ended`.
            if !row_due {
                self.read_for_row()?;
            }
            return Ok(Advance::Row);
        }
        if self.until_row == 0 || self.taken == self.steps {
            if self.until_row == 0 {
                self.until_row = self.steps_per_output;
            }
            return Ok(Advance::Row);
        }
        Ok(Advance::Stepped)
    }

    /// The events after the step from `t` to `next`; true if one stops the run.
    #[inline(never)]
    fn events_stop(&mut self, t: f64, next: f64) -> Result<bool> {
        match self.events.as_mut() {
            Some(events) => events.after_step(t, next, &mut self.outputs, &mut self.instances),
            None => Ok(false),
        }
    }

    /// The run is over: the stop time was reached now, or it ended before.
    #[cold]
    fn end(&mut self) -> Advance {
        if self.ended.is_none() {
            self.ended = Some(None);
        }
        Advance::Ended
    }

    /// Why the run ended, once [`Simulation::advance`] said it did.
    #[cold]
    fn stop_reason(&self) -> Option<Stop> {
        self.ended.clone().flatten()
    }

    /// The check is inlined into `step`; the work, if any, is not.
    #[inline(always)]
    fn set_inputs(&mut self, j: usize, t: f64) -> Result<()> {
        if self.inputs[j].sources.is_empty() {
            return Ok(());
        }
        self.write_inputs(j, t)
    }

    #[inline(never)]
    fn write_inputs(&mut self, j: usize, t: f64) -> Result<()> {
        let inputs = &mut self.inputs[j];
        inputs.fill(&self.outputs, &mut self.signals, t);
        inputs.buffers.write(&mut self.instances[j])
    }

    /// `fmi2DoStep` of instance `j`; false if it discarded the step (or an FMI 3.0
    /// step stopped short of its end), and then `self.ended` says why; true with
    /// `self.ended` set if it completed the step and asked to end the run. (A bool rather than an `Option<Stop>`, which the hot
    /// path would move around at every step.)
    #[inline(always)]
    fn do_step(&mut self, j: usize, t: f64, h: f64) -> Result<bool> {
        match self.instances[j].do_step(t, h)? {
            StepOutcome::Complete => Ok(true),
            StepOutcome::Discarded {
                terminated,
                last_successful_time,
            } => {
                self.discarded(j, t, terminated, last_successful_time);
                Ok(self.completed(j, t + h, last_successful_time))
            }
        }
    }

    /// The run ends at `t`: on a discarded step, and on an FMI 3.0 step that asked to
    /// terminate (see [`Simulation::completed`] for which of them keep the step's row).
    #[cold]
    fn discarded(&mut self, j: usize, t: f64, terminated: bool, last_successful_time: Option<f64>) {
        let instance = &self.instances[j];
        self.ended = Some(Some(Stop {
            instance: instance.name().to_string(),
            time: t,
            terminated,
            discarded: instance.step_discarded(),
            last_successful_time,
            reason: instance
                .log()
                .last()
                .map(|l| l.message.clone())
                .unwrap_or_default(),
        }));
    }

    /// Whether instance `j`, which asked to end the run, did so after completing its step to
    /// `next` (FMI 3.0's `terminateSimulation` with `lastSuccessfulTime` at the step's end).
    /// Then the step's results stand and make the run's last row, as FMPy records them. A
    /// discarded step, or one that stopped short, ends the run with the rows before it.
    #[cold]
    fn completed(&self, j: usize, next: f64, last_successful_time: Option<f64>) -> bool {
        !self.instances[j].step_discarded()
            && last_successful_time.is_some_and(|l| l >= next - 1e-12 * next.abs().max(1.0))
    }

    #[inline(always)]
    fn fill_row(&mut self) {
        self.row.fill(&mut self.outputs);
    }

    /// Reads instance `j`'s outputs after its step if they feed an input, events may
    /// watch them, or the step makes a row.
    #[inline(always)]
    fn read_after_step(&mut self, j: usize, row_due: bool) -> Result<()> {
        if row_due || self.read_each_step[j] {
            self.outputs[j].read(&mut self.instances[j])?;
        }
        Ok(())
    }

    /// Reads the instances not read after each step, for a row the step did not plan:
    /// an FMU that completed its step asked to end the run.
    #[cold]
    fn read_for_row(&mut self) -> Result<()> {
        let units = self.outputs.iter_mut().zip(&mut self.instances);
        for ((buffers, instance), &read) in units.zip(&self.read_each_step) {
            if !read {
                buffers.read(instance)?;
            }
        }
        Ok(())
    }
}

fn apply_starts<S>(
    instance: &mut Instance<S>,
    fmu: &Fmu,
    starts: &[(usize, Value, bool)],
    instantiated: bool,
) -> Result<()> {
    for (var, value, in_instantiated) in starts {
        if *in_instantiated != instantiated {
            continue;
        }
        let vr = [fmu.model_description().variables()[*var].value_reference];
        match value {
            Value::Real(v) => instance.set_real(&vr, &[*v])?,
            Value::Integer(v) => instance.set_integer(&vr, &[*v])?,
            Value::Int64(v) => instance.set_int64(&vr, &[*v])?,
            Value::Boolean(v) => instance.set_boolean(&vr, &[i32::from(*v)])?,
            Value::String(v) => instance.set_string(&vr, &[v.as_str()])?,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_simulation_can_move_to_another_thread() {
        fn assert_send<T: Send>() {}
        assert_send::<Simulation>();
    }

    #[test]
    fn algorithm_names() {
        assert_eq!("jacobi".parse::<Algorithm>().unwrap(), Algorithm::Jacobi);
        assert!("gauss"
            .parse::<Algorithm>()
            .unwrap_err()
            .to_string()
            .contains("gauss-seidel"));
    }
}
