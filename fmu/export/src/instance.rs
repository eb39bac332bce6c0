//! One FMU instance: its values, its model and the model's state, the Co-Simulation
//! state machine and its logger. FMI 2.0 and FMI 3.0 instances are the same struct:
//! only their sink (the importer's logger) and the C functions in front differ.

use crate::error::{Error, SnapshotError};
use crate::snapshot::Snapshot;
use crate::{Env, Kind, Model, Values, Variable, LOG_CATEGORIES};
use fmi2::abi::{CallbackLogger, ComponentEnvironment, FmuState, Status};
use fmi2::md::Causality;
use fmi2::rules::{may_set, CsState};
use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::CString;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// The bit of a state in the masks of [`allowed`].
pub(crate) const fn bit(s: CsState) -> u32 {
    1 << s as u32
}

/// Where each function may be called: the masks of the FMI 2.0 Co-Simulation table
/// of allowed function calls (section 4.2.4), for a synchronous FMU (`fmi2DoStep`
/// never returns fmi2Pending, so StepInProgress and StepCanceled never occur). A
/// step that fails leads to Error; StepFailed is where a model that ended within a
/// step ([`crate::ModelError::ended`]) waits for fmi2Terminate.
pub(crate) mod allowed {
    use super::bit;
    use fmi2::rules::CsState::*;
    pub const ANY_BUT_FATAL: u32 = bit(Instantiated)
        | bit(InitializationMode)
        | bit(StepComplete)
        | bit(StepFailed)
        | bit(Terminated)
        | bit(Error);
    pub const FREE: u32 = ANY_BUT_FATAL | bit(Fatal);
    pub const INSTANTIATED: u32 = bit(Instantiated);
    pub const INIT: u32 = bit(InitializationMode);
    pub const STEP: u32 = bit(StepComplete);
    pub const TERMINATE: u32 = bit(StepComplete) | bit(StepFailed);
    pub const GET: u32 = bit(InitializationMode)
        | bit(StepComplete)
        | bit(StepFailed)
        | bit(Terminated)
        | bit(Error);
    pub const SET: u32 = bit(Instantiated) | bit(InitializationMode) | bit(StepComplete);
    /// fmi2CancelStep: only while a step is in progress, which never happens here.
    pub const CANCEL: u32 = bit(StepInProgress);
    /// fmi2Get*Status: after a step (complete or failed) and in terminated.
    pub const STATUS: u32 = bit(StepComplete) | bit(StepFailed) | bit(Terminated) | bit(Error);
}

pub(crate) const CAT_EVENTS: usize = 0;
pub(crate) const CAT_DISCARD: usize = 1;
pub(crate) const CAT_ERROR: usize = 2;
pub(crate) const CAT_FATAL: usize = 3;
pub(crate) const CAT_CALLS: usize = 4;

/// One message an instance logged.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    pub status: Status,
    pub category: &'static str,
    pub message: String,
}

/// Where log messages go: the importer's logger (FMI 2.0's variadic one or FMI 3.0's),
/// nowhere (an FMI 3.0 importer may pass no logger), or memory (for [`crate::Direct`]).
pub(crate) enum Sink {
    Importer {
        logger: CallbackLogger,
        env: ComponentEnvironment,
    },
    Fmi3 {
        logger: fmi3::abi::LogMessageCallback,
        env: fmi3::abi::InstanceEnvironment,
    },
    Silent,
    Memory(RefCell<Vec<LogLine>>),
}

/// The tag that the first field of every live instance of `M` holds: a hash of the
/// model identifier, so that a pointer to another model's instance (or to anything
/// else that happens to be readable) is refused.
pub(crate) const fn tag<M: Model>() -> u64 {
    let bytes = M::INFO.model_identifier.as_bytes();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ 0x464d_5545_5850_5254; // "FMUEXPRT"
    let mut i = 0;
    while i < bytes.len() {
        h = (h ^ bytes[i] as u64).wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    // Never 0, which marks a freed instance.
    h | 1
}

/// The tag of a live FMI 3.0 instance of `M`: another than the FMI 2.0 one, so the
/// two kinds of instance cannot be mixed up at the C ABI. Never 0.
pub(crate) const fn tag3<M: Model>() -> u64 {
    (tag::<M>() ^ 0x0003_0000_0000_0000) | 1
}

/// What the tag of a freed instance is overwritten with.
pub(crate) const FREED: u64 = 0;

#[repr(C)]
pub struct Instance<M: Model> {
    /// Must stay the first field (repr(C)): the C ABI reads it to check a pointer.
    pub(crate) tag: u64,
    name: CString,
    sink: Sink,
    logging: [bool; LOG_CATEGORIES.len()],
    /// What the instance evolves, in the form an FMU state saves: a snapshot is a
    /// clone of it, restoring one replaces it. Its model is built at
    /// fmi2ExitInitializationMode, rebuilt when a tunable parameter changes and on
    /// restoring a deserialized FMU state, and shared with the snapshots taken with it.
    pub(crate) live: Snapshot<M>,
    env: Env,
    outputs_stale: bool,
    /// The model ended within a step ([`crate::ModelError::ended`]): what
    /// fmi2Terminated answers, in stepFailed and after fmi2Terminate.
    ended: bool,
    /// FMU states by handle. A handle is a token, not a pointer: numbered from one
    /// process-wide counter, so it is never reused (a stale handle cannot alias a new
    /// state) and another instance's handle is unknown here.
    snapshots: HashMap<usize, Snapshot<M>>,
    /// What the last fmi2GetString returned; valid until the next call, as the
    /// standard allows.
    pub(crate) strings_out: Vec<CString>,
    /// FMI 3.0: the importer allowed fmi3DoStep to return early
    /// (`earlyReturnAllowed`), which the kit does only where a model ends.
    pub(crate) early_return_allowed: bool,
}

/// The source of FMU-state handles; 0 is never handed out (it reads as NULL).
static NEXT_HANDLE: AtomicUsize = AtomicUsize::new(1);

impl<M: Model> Instance<M> {
    pub(crate) fn new(name: CString, sink: Sink, env: Env, logging_on: bool) -> Self {
        Instance {
            tag: tag::<M>(),
            name,
            sink,
            logging: [logging_on; LOG_CATEGORIES.len()],
            live: Snapshot::instantiated(),
            env,
            outputs_stale: true,
            ended: false,
            snapshots: HashMap::new(),
            strings_out: Vec::new(),
            early_return_allowed: false,
        }
    }

    /// Passes a message to the sink, if its category is on. Errors and fatal errors
    /// are always passed: the importer needs the reason.
    pub(crate) fn log(&self, status: Status, category: usize, message: &str) {
        let always = matches!(category, CAT_ERROR | CAT_FATAL);
        if always || self.logging[category] {
            self.emit(status, category, message);
        }
    }

    /// Passes a message to the sink whatever its category's setting.
    pub(crate) fn emit(&self, status: Status, category: usize, message: &str) {
        let category_name = LOG_CATEGORIES[category].0;
        match &self.sink {
            Sink::Memory(lines) => lines.borrow_mut().push(LogLine {
                status,
                category: category_name,
                message: message.to_string(),
            }),
            Sink::Importer { logger, env } => {
                // Interior NULs cannot cross as C strings: shown escaped, so nothing
                // is lost or cut.
                let to_c = |s: &str| CString::new(s.replace('\0', "\\0")).unwrap_or_default();
                let (category, message) = (to_c(category_name), to_c(message));
                // SAFETY: the logger was checked non-null at instantiation and is the
                // importer's, valid while the instance lives (FMI 2.0 section 2.1.5). Every
                // string is a valid NUL-terminated C string that outlives the call, and the
                // format "%s" takes exactly the one string passed.
                unsafe {
                    logger(
                        *env,
                        self.name.as_ptr(),
                        status,
                        category.as_ptr(),
                        c"%s".as_ptr(),
                        message.as_ptr(),
                    )
                }
            }
            Sink::Fmi3 { logger, env } => {
                let to_c = |s: &str| CString::new(s.replace('\0', "\\0")).unwrap_or_default();
                let (category, message) = (to_c(category_name), to_c(message));
                // SAFETY: the logger is the importer's, non-null, and valid while the
                // instance lives (FMI 3.0 section 2.3.1); both strings are valid
                // NUL-terminated C strings that outlive the call. fmi2 and fmi3 status
                // codes are the same integers (OK 0 … Fatal 4).
                unsafe {
                    logger(
                        *env,
                        fmi3::abi::Status(status.0),
                        category.as_ptr(),
                        message.as_ptr(),
                    )
                }
            }
            Sink::Silent => {}
        }
    }

    pub(crate) fn log_error(&self, function: &str, e: &Error) {
        let message = format!("{function}: {e}");
        match e {
            // Why the simulation ends is for the importer to show, like an error.
            Error::Ended { .. } => self.emit(e.status(), CAT_DISCARD, &message),
            _ if e.status() == Status::DISCARD => self.log(e.status(), CAT_DISCARD, &message),
            _ => self.log(e.status(), CAT_ERROR, &message),
        }
    }

    pub(crate) fn memory_log(&self) -> Vec<LogLine> {
        match &self.sink {
            Sink::Memory(lines) => lines.borrow().clone(),
            Sink::Importer { .. } | Sink::Fmi3 { .. } | Sink::Silent => Vec::new(),
        }
    }

    pub(crate) fn logs_calls(&self) -> bool {
        self.logging[CAT_CALLS]
    }

    pub(crate) fn model(&self) -> Option<&M> {
        self.live.model.as_deref()
    }

    pub(crate) fn model_state(&self) -> Option<&M::State> {
        self.live.model_state.as_ref()
    }

    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), Error> {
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
                    return Err(Error::UnknownCategory {
                        name: c.to_string(),
                        known: known.join(", "),
                    });
                }
            }
        }
        for i in idx {
            self.logging[i] = on;
        }
        Ok(())
    }

    pub(crate) fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), Error> {
        if !start.is_finite() {
            return Err(Error::Argument(format!(
                "startTime = {start} is not finite"
            )));
        }
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start {
                return Err(Error::Argument(format!(
                    "stopTime = {stop} is not >= startTime = {start}"
                )));
            }
        }
        self.live.start_time = start;
        self.live.stop_time = stop;
        self.live.time = start;
        Ok(())
    }

    pub(crate) fn enter_initialization_mode(&mut self) {
        self.live.time = self.live.start_time;
        self.live.state = CsState::InitializationMode;
        self.outputs_stale = true;
    }

    /// Builds the model from the parameters and computes the initial state and
    /// outputs into the values.
    fn initialized_model(&mut self) -> Result<(M, M::State), Error> {
        let m = M::new(&self.live.values, &self.env)?;
        let s = m.initialize(&mut self.live.values, self.live.time)?;
        m.outputs(&s, &mut self.live.values, self.live.time);
        self.outputs_stale = false;
        Ok((m, s))
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        let (m, s) = self.initialized_model()?;
        self.live.model = Some(Arc::new(m));
        self.live.model_state = Some(s);
        self.live.state = CsState::StepComplete;
        self.log(
            Status::OK,
            CAT_EVENTS,
            &format!("initialised at t = {}", self.live.time),
        );
        Ok(())
    }

    pub(crate) fn terminate(&mut self) {
        self.live.state = CsState::Terminated;
        self.log(
            Status::OK,
            CAT_EVENTS,
            &format!("terminated at t = {}", self.live.time),
        );
    }

    pub(crate) fn reset(&mut self) {
        self.live = Snapshot::instantiated();
        self.outputs_stale = true;
        self.ended = false;
        self.log(Status::OK, CAT_EVENTS, "reset to the instantiated state");
    }

    /// The variable of a value reference, if it is of `kind`. Inlined into the
    /// fmi2Get/fmi2Set loops; the error of a bad reference is built out of line.
    #[inline]
    pub(crate) fn variable(
        vr: u32,
        kind: Kind,
        function: &'static str,
    ) -> Result<&'static Variable, Error> {
        match M::VARIABLES.get(vr as usize) {
            Some(v) if v.kind == kind => Ok(v),
            _ => Err(Self::bad_reference(vr, function)),
        }
    }

    #[cold]
    #[inline(never)]
    pub(crate) fn bad_reference(vr: u32, function: &'static str) -> Error {
        let table = M::VARIABLES;
        match table.get(vr as usize) {
            None => Error::UnknownReference {
                vr,
                model: M::INFO.model_identifier,
                last: table.len().saturating_sub(1),
                fmi3: function.starts_with("fmi3"),
            },
            // Called only when the kind does not match.
            Some(v) => Error::WrongKind {
                vr,
                name: v.name,
                kind: v.kind,
                function,
            },
        }
    }

    /// Recomputes the outputs after an input changed. Out of line, so that the
    /// common case of `get` (outputs current after a step) stays a small function.
    #[inline(never)]
    pub(crate) fn refresh_outputs(&mut self) -> Result<(), Error> {
        match self.live.state {
            CsState::InitializationMode => {
                self.initialized_model()?;
            }
            CsState::StepComplete => {
                if let (Some(m), Some(s)) = (&self.live.model, &self.live.model_state) {
                    m.outputs(s, &mut self.live.values, self.live.time);
                }
                self.outputs_stale = false;
            }
            _ => {}
        }
        Ok(())
    }

    /// Reads numeric variables into `out` (as long as `vrs`), converted by `conv`,
    /// recomputing outputs first when an input changed.
    pub(crate) fn get<T>(
        &mut self,
        vrs: &[u32],
        kind: Kind,
        function: &'static str,
        out: &mut [T],
        conv: impl Fn(f64) -> T,
    ) -> Result<(), Error> {
        if self.outputs_stale {
            self.refresh_outputs()?;
        }
        // This loop runs at every communication step. `numbers` has one entry per
        // table row; slicing it to the table's (constant) length lets the compiler
        // drop the second bounds check, `variable` having checked `vr` against it.
        let values = &self.live.values.numbers()[..M::VARIABLES.len()];
        for (o, &vr) in out.iter_mut().zip(vrs) {
            Self::variable(vr, kind, function)?;
            *o = conv(values[vr as usize]);
        }
        Ok(())
    }

    /// The texts of String variables, for fmi2GetString.
    pub(crate) fn get_strings(
        &mut self,
        vrs: &[u32],
        function: &'static str,
    ) -> Result<&[CString], Error> {
        if self.outputs_stale {
            self.refresh_outputs()?;
        }
        let mut out = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            Self::variable(vr, Kind::String, function)?;
            let text = self.live.values.string(crate::Var(vr as usize));
            // Strings come from the table or fmi2SetString (C strings): no NUL inside.
            out.push(CString::new(text).unwrap_or_default());
        }
        self.strings_out = out;
        Ok(&self.strings_out)
    }

    /// Checks that `v` may be set now by `function` (the one table of `fmi2::rules`).
    fn check_settable(&self, v: &'static Variable, function: &str) -> Result<(), Error> {
        if may_set(
            self.live.state,
            v.causality,
            v.variability,
            v.effective_initial(),
        )
        .accepted()
        {
            Ok(())
        } else {
            Err(Error::NotSettable {
                name: v.name,
                causality: v.causality,
                variability: v.variability,
                state: self.live.state,
                fmi3: function.starts_with("fmi3"),
            })
        }
    }

    /// Sets numeric variables. All are checked before any is changed, so a rejected
    /// call changes nothing. The checks are the value reference, type, whether settable
    /// now, range, and (for a tunable parameter in step mode) the model's own checks.
    /// `value(i)` is the new value of `vrs[i]` (converted by the caller, without a
    /// buffer: this runs at every communication step of a master that sets inputs,
    /// and is inlined into the C entry points; a retune is out of line).
    #[inline(always)]
    pub(crate) fn set(
        &mut self,
        vrs: &[u32],
        kind: Kind,
        value: impl Fn(usize) -> f64,
        function: &'static str,
    ) -> Result<(), Error> {
        let mut retune = false;
        for (i, &vr) in vrs.iter().enumerate() {
            let v = Self::variable(vr, kind, function)?;
            self.check_settable(v, function)?;
            v.check(value(i))?;
            retune |= v.causality == Causality::Parameter;
        }
        if retune && self.live.model.is_some() {
            self.retune_with(vrs, &value)?;
        } else {
            for (i, &vr) in vrs.iter().enumerate() {
                self.live.values.numbers[vr as usize] = value(i);
            }
        }
        self.outputs_stale = true;
        Ok(())
    }

    pub(crate) fn set_strings(
        &mut self,
        vrs: &[u32],
        texts: &[&str],
        function: &'static str,
    ) -> Result<(), Error> {
        let mut retune = false;
        for &vr in vrs {
            let v = Self::variable(vr, Kind::String, function)?;
            self.check_settable(v, function)?;
            retune |= v.causality == Causality::Parameter;
        }
        let mut candidate = self.live.values.clone();
        for (&vr, text) in vrs.iter().zip(texts) {
            candidate.set_string(crate::Var(vr as usize), text);
        }
        if retune && self.live.model.is_some() {
            self.retune(candidate)?;
        } else {
            self.live.values = candidate;
        }
        self.outputs_stale = true;
        Ok(())
    }

    /// Tunable parameters set in step mode: the values with `value(i)` for `vrs[i]`
    /// become the model's, if it can be rebuilt from them.
    #[cold]
    #[inline(never)]
    fn retune_with(&mut self, vrs: &[u32], value: &dyn Fn(usize) -> f64) -> Result<(), Error> {
        let mut candidate = self.live.values.clone();
        for (i, &vr) in vrs.iter().enumerate() {
            candidate.numbers[vr as usize] = value(i);
        }
        self.retune(candidate)
    }

    /// Tunable parameters changed in step mode: the model is rebuilt from the new
    /// values (or the change refused with the model's reason), the state kept.
    fn retune(&mut self, candidate: Values) -> Result<(), Error> {
        let m = M::new(&candidate, &self.env).map_err(Error::Retune)?;
        self.live.values = candidate;
        self.live.model = Some(Arc::new(m));
        self.log(
            Status::OK,
            CAT_EVENTS,
            &format!(
                "tunable parameters changed at t = {}: model rebuilt",
                self.live.time
            ),
        );
        Ok(())
    }

    #[inline]
    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        if !(t.is_finite() && h.is_finite() && h > 0.0) {
            return Err(Error::Argument(format!(
                "communication step from t = {t} with h = {h}: the step size must be positive and finite"
            )));
        }
        // Masters accumulate time in different ways (t += h, t = t0 + i·h), so the
        // communication point is compared with a relative tolerance of 1e-9. That is far
        // above rounding (1e-16 per step) and far below any step a master would take.
        let tol = 1e-9 * self.live.time.abs().max(h).max(1.0);
        if (t - self.live.time).abs() > tol {
            return Err(Error::Argument(format!(
                "currentCommunicationPoint = {t}, but the FMU is at t = {} (the previous step ended there)",
                self.live.time
            )));
        }
        if let Some(stop) = self.live.stop_time {
            if t + h > stop + tol {
                return Err(Error::Argument(format!(
                    "a step from t = {t} with h = {h} would pass the stop time {stop} given at initialisation"
                )));
            }
        }
        let (Some(model), Some(state)) =
            (self.live.model.as_deref(), self.live.model_state.as_mut())
        else {
            // StepComplete always has both; a state restored without them is refused.
            return Err(Error::IllegalCall(self.live.state));
        };
        let (time, ended) = match model.step(state, &mut self.live.values, t, h) {
            Ok(()) => (t + h, None),
            // An end within the step (up to the master's rounding) is the model's
            // last successful time; anywhere else it is the model's bug.
            Err(source) => match source.ended_at() {
                Some(at) if at >= t - tol && at <= t + h + tol => {
                    (at.clamp(t, t + h), Some(source))
                }
                _ => {
                    self.live.state = CsState::Error;
                    return Err(Error::StepFailed { t, h, source });
                }
            },
        };
        self.live.time = time;
        model.outputs(state, &mut self.live.values, time);
        self.outputs_stale = false;
        match ended {
            None => Ok(()),
            Some(source) => {
                self.live.state = CsState::StepFailed;
                self.ended = true;
                Err(Error::Ended {
                    t,
                    h,
                    at: time,
                    why: source.message().to_string(),
                })
            }
        }
    }

    /// fmi2GetBooleanStatus(fmi2Terminated): the model ended within a step.
    pub(crate) fn terminated(&self) -> bool {
        self.ended
    }

    // --- FMU state -----------------------------------------------------------------

    pub(crate) fn snapshot(&self) -> Snapshot<M> {
        self.live.clone()
    }

    /// Keeps a new snapshot and returns its handle for the importer.
    pub(crate) fn keep(&mut self, s: Snapshot<M>) -> FmuState {
        let handle = NEXT_HANDLE.fetch_add(1, Ordering::Relaxed);
        self.snapshots.insert(handle, s);
        handle as FmuState
    }

    /// A snapshot of this instance from its handle; unknown, freed or foreign
    /// handles are an error, never dereferenced.
    pub(crate) fn snapshot_mut(&mut self, handle: FmuState) -> Result<&mut Snapshot<M>, Error> {
        self.snapshots
            .get_mut(&(handle as usize))
            .ok_or(Error::UnknownState(handle as usize))
    }

    pub(crate) fn free_snapshot(&mut self, handle: FmuState) -> Result<(), Error> {
        self.snapshots
            .remove(&(handle as usize))
            .map(drop)
            .ok_or(Error::UnknownState(handle as usize))
    }

    pub(crate) fn restore(&mut self, s: Snapshot<M>) -> Result<(), Error> {
        let inconsistent = |what: String| Error::Snapshot(SnapshotError::Inconsistent(what));
        // A deserialized state comes from outside: its parameters and inputs get the
        // same checks as fmi2Set*, so Model::new sees only values in range.
        for (v, &x) in M::VARIABLES.iter().zip(s.values.numbers()) {
            if v.kind != Kind::String
                && matches!(v.causality, Causality::Parameter | Causality::Input)
            {
                v.check(x).map_err(|e| inconsistent(e.to_string()))?;
            }
        }
        let stop_ok = s.stop_time.is_none_or(|stop| stop >= s.start_time);
        if !(s.start_time.is_finite() && s.time.is_finite() && s.time >= s.start_time && stop_ok) {
            return Err(inconsistent(format!(
                "times are inconsistent (start {}, now {}, stop {:?})",
                s.start_time, s.time, s.stop_time
            )));
        }
        let initialized = matches!(
            s.state,
            CsState::StepComplete | CsState::StepFailed | CsState::Terminated | CsState::Error
        );
        if initialized != s.model_state.is_some() {
            return Err(inconsistent(format!(
                "a state in {:?} {} a model state",
                s.state,
                if initialized { "needs" } else { "cannot have" }
            )));
        }
        let model = match (&s.model, initialized) {
            (Some(m), _) => Some(m.clone()),
            (None, true) => Some(Arc::new(M::new(&s.values, &self.env)?)),
            (None, false) => None,
        };
        if let (Some(m), Some(state)) = (&model, &s.model_state) {
            m.check_state(state)
                .map_err(|e| inconsistent(e.message().to_string()))?;
        }
        self.ended = s.state == CsState::StepFailed;
        self.live = Snapshot { model, ..s };
        self.outputs_stale = true;
        self.log(
            Status::OK,
            CAT_EVENTS,
            &format!("FMU state restored at t = {}", self.live.time),
        );
        Ok(())
    }
}
