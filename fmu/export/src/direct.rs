//! A model driven from Rust through the kit's own instance code: the same state
//! machine, set checks, tunable rebuilds and FMU states as through the C ABI, with the
//! log kept in memory. For the model crates' tests.

use crate::error::Error;
use crate::instance::{allowed, bit, Instance, LogLine, Sink};
use crate::snapshot::Snapshot;
use crate::{Env, Model, Values, Var};
use std::cell::RefCell;
use std::ffi::CString;
use std::path::Path;

/// An initialised instance of `M` at its start time.
///
/// ```text
/// let mut d = Direct::<Engine>::new(&[(BENCH, 0.0)])?;
/// d.set(SPEED, 300.0)?;
/// d.step(0.01)?;
/// let torque = d[TORQUE];
/// ```
pub struct Direct<M: Model> {
    inst: Instance<M>,
}

/// An FMU state of a [`Direct`] instance (what `fmi2GetFMUstate` keeps).
pub struct Saved<M: Model>(pub(crate) Snapshot<M>);

impl<M: Model> Direct<M> {
    /// Start values from the table, `changes` set as an importer sets parameters and
    /// inputs (in initialization mode, range-checked), then initialised at the
    /// default experiment's start time.
    pub fn new(changes: &[(Var, f64)]) -> Result<Self, Error> {
        Self::build(changes, &[], None)
    }

    /// [`Direct::new`] with String values and a resources folder.
    pub fn build(
        changes: &[(Var, f64)],
        strings: &[(Var, &str)],
        resources: Option<&Path>,
    ) -> Result<Self, Error> {
        let env = Env::new(resources.map(Path::to_path_buf));
        let sink = Sink::Memory(RefCell::new(Vec::new()));
        let mut inst = Instance::new(CString::from(c"direct"), sink, env, false);
        inst.setup_experiment(M::INFO.start_time, None)?;
        inst.enter_initialization_mode();
        let mut d = Direct { inst };
        for &(v, x) in changes {
            d.set_value(v, x)?;
        }
        for &(v, text) in strings {
            d.inst
                .set_strings(&[v.0 as u32], &[text], "fmi2SetString")?;
        }
        d.inst.exit_initialization_mode()?;
        Ok(d)
    }

    fn set_value(&mut self, v: Var, x: f64) -> Result<(), Error> {
        let kind = M::VARIABLES
            .get(v.0)
            .map_or(crate::Kind::Real, |var| var.kind);
        self.inst.set(&[v.0 as u32], kind, |_| x, "Direct::set")
    }

    /// Sets an input (or a tunable parameter) as `fmi2Set*` does, then recomputes
    /// the outputs.
    pub fn set(&mut self, v: Var, x: f64) -> Result<(), Error> {
        self.set_value(v, x)?;
        self.inst.refresh_outputs()
    }

    pub fn set_string(&mut self, v: Var, text: &str) -> Result<(), Error> {
        self.inst
            .set_strings(&[v.0 as u32], &[text], "fmi2SetString")?;
        self.inst.refresh_outputs()
    }

    /// One communication step of `h` from the current time, where `fmi2DoStep` is
    /// allowed. A model that ends within the step ([`crate::ModelError::ended`])
    /// gives [`Error::Ended`] and is then [`Direct::terminated`].
    pub fn step(&mut self, h: f64) -> Result<(), Error> {
        let state = self.inst.live.state;
        if allowed::STEP & bit(state) == 0 {
            return Err(Error::IllegalCall(state));
        }
        let t = self.inst.live.time;
        self.inst.do_step(t, h)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: the model ended within a step.
    pub fn terminated(&self) -> bool {
        self.inst.terminated()
    }

    pub fn time(&self) -> f64 {
        self.inst.live.time
    }

    pub fn values(&self) -> &Values {
        &self.inst.live.values
    }

    /// The model as the kit built it (after initialisation; rebuilt by tunable sets).
    pub fn model(&self) -> Option<&M> {
        self.inst.model()
    }

    /// The model's state.
    pub fn state(&self) -> Option<&M::State> {
        self.inst.model_state()
    }

    /// What the instance logged (errors always; events only with logging on).
    pub fn log(&self) -> Vec<LogLine> {
        self.inst.memory_log()
    }

    /// `fmi2GetFMUstate`.
    pub fn save(&self) -> Saved<M> {
        Saved(self.inst.snapshot())
    }

    /// `fmi2SetFMUstate`.
    pub fn restore(&mut self, saved: &Saved<M>) -> Result<(), Error> {
        self.inst.restore(saved.0.clone())?;
        self.inst.refresh_outputs()
    }

    /// `fmi2SerializeFMUstate` of the current state.
    pub fn serialize(&self) -> Result<Vec<u8>, Error> {
        Ok(self.inst.snapshot().serialize(&Self::guid())?)
    }

    /// `fmi2DeSerializeFMUstate` then `fmi2SetFMUstate`: the model is rebuilt from
    /// the restored parameters.
    pub fn restore_serialized(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let s = Snapshot::deserialize(bytes, &Self::guid(), M::VARIABLES.len())?;
        self.inst.restore(s)?;
        self.inst.refresh_outputs()
    }

    fn guid() -> String {
        crate::guid::<M>().unwrap_or_default()
    }
}

impl<M: Model> std::ops::Index<Var> for Direct<M> {
    type Output = f64;
    fn index(&self, v: Var) -> &f64 {
        &self.inst.live.values[v]
    }
}
