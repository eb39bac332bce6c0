//! One FMU instance: its values, the FMI 2.0 state machine and its logger.

use crate::snapshot::Snapshot;
use crate::{Kind, Model, Values, LOG_CATEGORIES};
use fmi2::abi::{CallbackLogger, ComponentEnvironment, FmuState, Status};
use fmi2::md::{Causality, Initial, Variability};
use std::collections::HashMap;
use std::ffi::CString;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The states of the FMI 2.0 Co-Simulation state machine that a synchronous FMU can
/// be in (no StepInProgress/StepCanceled: `fmi2DoStep` never returns fmi2Pending).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum State {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    Terminated = 3,
    Error = 4,
    Fatal = 5,
}

impl State {
    /// The state of a serialized FMU state. Never Fatal: fmi2GetFMUstate is not
    /// allowed there, so a stored Fatal can only be a forgery.
    pub(crate) fn from_code(code: u8) -> Option<State> {
        [
            State::Instantiated,
            State::InitializationMode,
            State::StepComplete,
            State::Terminated,
            State::Error,
        ]
        .into_iter()
        .find(|s| *s as u8 == code)
    }

    pub(crate) const fn bit(self) -> u32 {
        1 << self as u32
    }

    /// After this state the model has been built from its parameters.
    pub(crate) fn initialized(self) -> bool {
        matches!(self, State::StepComplete | State::Terminated | State::Error)
    }
}

/// Where each function may be called: the masks of the FMI 2.0 state tables.
pub(crate) mod allowed {
    use super::State::*;
    pub const ANY_BUT_FATAL: u32 = Instantiated.bit()
        | InitializationMode.bit()
        | StepComplete.bit()
        | Terminated.bit()
        | Error.bit();
    pub const FREE: u32 = ANY_BUT_FATAL | Fatal.bit();
    pub const INSTANTIATED: u32 = Instantiated.bit();
    pub const INIT: u32 = InitializationMode.bit();
    pub const STEP: u32 = StepComplete.bit();
    pub const TERMINATE: u32 = StepComplete.bit();
    pub const GET: u32 =
        InitializationMode.bit() | StepComplete.bit() | Terminated.bit() | Error.bit();
    pub const SET: u32 = Instantiated.bit() | InitializationMode.bit() | StepComplete.bit();
    pub const STATUS: u32 = StepComplete.bit() | Terminated.bit() | Error.bit();
}

pub(crate) const CAT_EVENTS: usize = 0;
pub(crate) const CAT_ERROR: usize = 1;
pub(crate) const CAT_FATAL: usize = 2;
pub(crate) const CAT_CALLS: usize = 3;

pub struct Instance<M: Model> {
    name: CString,
    logger: CallbackLogger,
    env: ComponentEnvironment,
    logging: [bool; LOG_CATEGORIES.len()],
    pub(crate) state: State,
    pub(crate) values: Values,
    model: Option<M>,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
    pub(crate) stop_time: Option<f64>,
    outputs_stale: bool,
    /// FMU states by handle. A handle is a token, not a pointer: numbered from one
    /// process-wide counter, so it is never reused (a stale handle cannot alias a new
    /// state) and another instance's handle is unknown here.
    snapshots: HashMap<usize, Snapshot>,
}

/// The source of FMU-state handles; 0 is never handed out (it reads as NULL).
static NEXT_HANDLE: AtomicUsize = AtomicUsize::new(1);

impl<M: Model> Instance<M> {
    pub(crate) fn new(
        name: CString,
        logger: CallbackLogger,
        env: ComponentEnvironment,
        logging_on: bool,
    ) -> Self {
        Instance {
            name,
            logger,
            env,
            logging: [logging_on; LOG_CATEGORIES.len()],
            state: State::Instantiated,
            values: Values::start(M::VARIABLES),
            model: None,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            outputs_stale: true,
            snapshots: HashMap::new(),
        }
    }

    /// Passes a message to the importer's logger as `"%s"`, if its category is on.
    /// Errors and fatal errors are always passed: the importer needs the reason.
    pub(crate) fn log(&self, status: Status, category: usize, message: &str) {
        let always = matches!(category, CAT_ERROR | CAT_FATAL);
        if !(always || self.logging[category]) {
            return;
        }
        let category = CString::new(LOG_CATEGORIES[category].0).expect("no NUL in names");
        let message = CString::new(message.replace('\0', "\\0")).expect("NULs replaced");
        // SAFETY: the logger was checked non-null at instantiation; every string is a
        // valid NUL-terminated C string that outlives the call.
        unsafe {
            (self.logger)(
                self.env,
                self.name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        }
    }

    pub(crate) fn logs_calls(&self) -> bool {
        self.logging[CAT_CALLS]
    }

    pub(crate) fn set_debug_logging(
        &mut self,
        on: bool,
        categories: &[&str],
    ) -> Result<(), String> {
        if categories.is_empty() {
            self.logging = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        let mut idx = Vec::with_capacity(categories.len());
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => idx.push(i),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    return Err(format!(
                        "unknown log category \"{c}\"; this FMU has {}",
                        known.join(", ")
                    ));
                }
            }
        }
        for i in idx {
            self.logging[i] = on;
        }
        Ok(())
    }

    pub(crate) fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        if !start.is_finite() {
            return Err(format!("startTime = {start} is not finite"));
        }
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start {
                return Err(format!("stopTime = {stop} is not >= startTime = {start}"));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        Ok(())
    }

    pub(crate) fn enter_initialization_mode(&mut self) {
        self.time = self.start_time;
        self.state = State::InitializationMode;
        self.outputs_stale = true;
    }

    /// Builds the model from the parameters and computes the initial states and
    /// outputs into the values.
    fn initialized_model(&mut self) -> Result<M, String> {
        let mut m = M::new(&self.values)?;
        m.initialize(&mut self.values, self.time)?;
        m.outputs(&mut self.values, self.time);
        self.outputs_stale = false;
        Ok(m)
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Result<(), String> {
        let m = self.initialized_model()?;
        self.model = Some(m);
        self.state = State::StepComplete;
        self.log(
            Status::OK,
            CAT_EVENTS,
            &format!("initialised at t = {}", self.time),
        );
        Ok(())
    }

    pub(crate) fn terminate(&mut self) {
        self.state = State::Terminated;
        self.log(
            Status::OK,
            CAT_EVENTS,
            &format!("terminated at t = {}", self.time),
        );
    }

    pub(crate) fn reset(&mut self) {
        self.values = Values::start(M::VARIABLES);
        self.model = None;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.outputs_stale = true;
        self.state = State::Instantiated;
        self.log(Status::OK, CAT_EVENTS, "reset to the instantiated state");
    }

    /// The variable of a value reference, if it is of `kind`. Inlined into the
    /// fmi2Get/fmi2Set loops; the message of a bad reference is built out of line.
    #[inline]
    fn variable(vr: u32, kind: Kind, function: &str) -> Result<&'static crate::Variable, String> {
        match M::VARIABLES.get(vr as usize) {
            Some(v) if v.kind == kind => Ok(v),
            _ => Err(Self::bad_reference(vr, function)),
        }
    }

    #[cold]
    #[inline(never)]
    fn bad_reference(vr: u32, function: &str) -> String {
        let table = M::VARIABLES;
        match table.get(vr as usize) {
            None => format!(
                "unknown value reference {vr}: {} has value references 0 to {}",
                M::INFO.model_identifier,
                table.len() - 1
            ),
            // Called only when the kind does not match.
            Some(v) => format!(
                "value reference {vr} is \"{}\", a {:?} variable: use fmi2Get{:?}/fmi2Set{:?}, not {function}",
                v.name, v.kind, v.kind, v.kind
            ),
        }
    }

    /// Recomputes the outputs after an input changed. Out of line, so that the
    /// common case of `get` (outputs current after a step) stays a small function.
    #[inline(never)]
    fn refresh_outputs(&mut self) -> Result<(), String> {
        match self.state {
            State::InitializationMode => {
                self.initialized_model()?;
            }
            State::StepComplete => {
                if let Some(m) = &self.model {
                    m.outputs(&mut self.values, self.time);
                }
                self.outputs_stale = false;
            }
            _ => {}
        }
        Ok(())
    }

    /// Reads variables into `out` (as long as `vrs`), converted by `conv`,
    /// recomputing outputs first when an input changed.
    pub(crate) fn get<T>(
        &mut self,
        vrs: &[u32],
        kind: Kind,
        function: &str,
        out: &mut [T],
        conv: impl Fn(f64) -> T,
    ) -> Result<(), String> {
        if self.outputs_stale {
            self.refresh_outputs()?;
        }
        // This loop runs at every communication step. `values` has one entry per table
        // row; slicing it to the table's (constant) length lets the compiler drop the
        // second bounds check, `variable` having checked `vr` against the table.
        let values = &self.values.0[..M::VARIABLES.len()];
        for (o, &vr) in out.iter_mut().zip(vrs) {
            Self::variable(vr, kind, function)?;
            *o = conv(values[vr as usize]);
        }
        Ok(())
    }

    /// Whether a variable may be set in the current state (FMI 2.0 section 4.2.4 for
    /// Co-Simulation).
    fn settable(&self, v: &crate::Variable) -> bool {
        let input = v.causality == Causality::Input;
        match self.state {
            State::Instantiated => {
                v.variability != Variability::Constant
                    && (input || matches!(v.initial, Some(Initial::Exact | Initial::Approx)))
            }
            State::InitializationMode => {
                v.variability != Variability::Constant
                    && (input || v.initial == Some(Initial::Exact))
            }
            State::StepComplete => {
                input
                    || (v.causality == Causality::Parameter
                        && v.variability == Variability::Tunable)
            }
            _ => false,
        }
    }

    /// Sets variables: all are checked (value reference, type, whether settable now,
    /// range) before any is changed, so a rejected call changes nothing. `value(i)` is
    /// the new value of `vrs[i]` (converted by the caller, without a buffer: this runs
    /// at every communication step of a master that sets inputs).
    pub(crate) fn set(
        &mut self,
        vrs: &[u32],
        kind: Kind,
        value: impl Fn(usize) -> f64,
        function: &str,
    ) -> Result<(), String> {
        for (i, &vr) in vrs.iter().enumerate() {
            let x = value(i);
            let v = Self::variable(vr, kind, function)?;
            if !self.settable(v) {
                return Err(format!(
                    "\"{}\" (causality {:?}, variability {:?}) cannot be set in state {:?}",
                    v.name, v.causality, v.variability, self.state
                ));
            }
            v.check(x)?;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            self.values.0[vr as usize] = value(i);
        }
        self.outputs_stale = true;
        Ok(())
    }

    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        if !(t.is_finite() && h.is_finite() && h > 0.0) {
            return Err(format!(
                "communication step from t = {t} with h = {h}: the step size must be positive and finite"
            ));
        }
        // Masters accumulate time in different ways (t += h, t = t0 + i·h), so the
        // communication point is compared with a relative tolerance of 1e-9, far above
        // rounding (1e-16 per step) and far below any step a master would take.
        let tol = 1e-9 * self.time.abs().max(h).max(1.0);
        if (t - self.time).abs() > tol {
            return Err(format!(
                "currentCommunicationPoint = {t}, but the FMU is at t = {} (the previous step ended there)",
                self.time
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + tol {
                return Err(format!(
                    "a step from t = {t} with h = {h} would pass the stop time {stop} given to fmi2SetupExperiment"
                ));
            }
        }
        let model = self.model.as_mut().expect("StepComplete has a model");
        if let Err(e) = model.step(&mut self.values, t, h) {
            self.state = State::Error;
            return Err(format!("step from t = {t} with h = {h} failed: {e}"));
        }
        self.time = t + h;
        model.outputs(&mut self.values, self.time);
        self.outputs_stale = false;
        Ok(())
    }

    // --- FMU state -----------------------------------------------------------------

    pub(crate) fn snapshot(&self) -> Snapshot {
        Snapshot {
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            values: self.values.0.clone(),
        }
    }

    /// Keeps a new snapshot and returns its handle for the importer.
    pub(crate) fn keep(&mut self, s: Snapshot) -> FmuState {
        let handle = NEXT_HANDLE.fetch_add(1, Ordering::Relaxed);
        self.snapshots.insert(handle, s);
        handle as FmuState
    }

    /// A snapshot of this instance from its handle; unknown, freed or foreign
    /// handles are an error, never dereferenced.
    pub(crate) fn snapshot_mut(&mut self, handle: FmuState) -> Result<&mut Snapshot, String> {
        self.snapshots.get_mut(&(handle as usize)).ok_or_else(|| {
            format!("{handle:?} is not an FMU state of this instance (or was freed)")
        })
    }

    pub(crate) fn free_snapshot(&mut self, handle: FmuState) -> Result<(), String> {
        self.snapshots
            .remove(&(handle as usize))
            .map(drop)
            .ok_or_else(|| {
                format!("{handle:?} is not an FMU state of this instance (or was freed)")
            })
    }

    pub(crate) fn restore(&mut self, s: Snapshot) -> Result<(), String> {
        // A deserialized state comes from outside: its parameters and inputs get the
        // same checks as fmi2Set*, so Model::new sees only values in range.
        for (v, &x) in M::VARIABLES.iter().zip(&s.values) {
            if matches!(v.causality, Causality::Parameter | Causality::Input) {
                v.check(x).map_err(|e| format!("FMU state: {e}"))?;
            }
        }
        let stop_ok = s.stop_time.is_none_or(|stop| stop >= s.start_time);
        if !(s.start_time.is_finite() && s.time.is_finite() && s.time >= s.start_time && stop_ok) {
            return Err(format!(
                "FMU state: times are inconsistent (start {}, now {}, stop {:?})",
                s.start_time, s.time, s.stop_time
            ));
        }
        let model = if s.state.initialized() {
            Some(M::new(&Values(s.values.clone()))?)
        } else {
            None
        };
        self.state = s.state;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.values = Values(s.values);
        self.model = model;
        self.outputs_stale = true;
        self.log(
            Status::OK,
            CAT_EVENTS,
            &format!("FMU state restored at t = {}", self.time),
        );
        Ok(())
    }
}
