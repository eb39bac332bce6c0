//! The Crash FMU and library: paper 3 (MVM 36(1), 2010, "Measurement of deceleration
//! on the accelerator pedal connection").
//!
//! Paper 3's Table 1, the vehicle sets and the pedal-joint variants, with their figures,
//! are in `fmu/crash/README.md`.
//!
//! The library, usable on any series (records, filtered channels, simulated runs):
//!
//! - [`record`]: displacement records (CSV: time \[s\], displacement \[m\]); Table 1 of the
//!   paper ships as `resources/table1.csv`.
//! - [`pulse`]: speed and acceleration from a record, by the paper's forward differences
//!   or by the SAE J211-1 / ISO 6487 route (CFC filter, zero phase, central
//!   differences).
//! - [`criteria`]: peak, 3 ms clip, GSI, HIC15/HIC36, Δv, one sign, maximum and
//!   permanent deformation and the restitution coefficient.
//! - [`barrier`]: the lumped-mass frontal impact into a rigid barrier, its closed form,
//!   damped and two-mass variants.
//! - [`sets`]: the documented vehicle sets, designed for 30 g.
//! - [`joint`]: the paper's pedal-joint variants, by its method: modified displacement
//!   records of Table 1, compared by the criteria.
//!
//! # The FMU (`Crash`)
//!
//! Integer parameter `mode`:
//!
//! - 0, playback: a displacement record (`record_file`, empty for the packed Table 1)
//!   differentiated by the paper's forward differences, or, with `cfc_filter`, by the
//!   J211 route with channel class `cfc`. The outputs x, v, a interpolate the analysed
//!   samples linearly (on the 8 ms grid of the default experiment they are Table 1's
//!   rows). The record's end is the FMU's: a step past it ends there with
//!   fmi2Discard and fmi2Terminated = true (FMI 2.0 section 4.2.3), so that FMPy and
//!   the runner end the run at it.
//! - 1, barrier impact: the lumped-mass model at `v0` (13.42 m/s, ECE R33) against the
//!   loading curve (x_load1, F_load1) … (x_load3, F_load3). It unloads `unload_ratio` times
//!   stiffer than its steepest slope, with damping ratio `zeta`. A positive `m_engine` adds
//!   the engine block (front: it reaches the barrier after `gap_engine`). RK4 in steps of
//!   at most `h_max`. x is the front structure's deformation, v and a the body's speed and
//!   acceleration.
//!
//! The criteria outputs are running values: those of the pulse from the start up to the
//! current time. They are sampled at every record sample reached (mode 0), or on a 10 kHz
//! grid from the start time whatever `h_max` ([`SAMPLE_INTERVAL`], mode 1). Between samples
//! they wait for the next. At the end of the run they are those of the whole record (in
//! mode 1, up to the last grid sample). `a_g = a/g` with the named parameter `g`: standard
//! gravity [`fmu_export::G0`], 9.80665 m/s², by default. The paper's Table 1 divides by 10:
//! set g = 10 to reproduce its g column.
//!
//! The export kit has no N/m or N·s/m unit, so stiffnesses are given as force points
//! \[N\] at deformations \[m\], stiffness ratios, damping ratios and mount frequencies.

pub mod barrier;
pub mod criteria;
pub mod joint;
pub mod pulse;
pub mod record;
pub mod sets;

/// Why a series, record or configuration was refused: the export kit's message type,
/// so that the library's refusals pass through the FMU unchanged and a script binding
/// needs to know one error type.
pub use fmu_export::ModelError as Error;

use fmu_export::integrate::{substeps, MAX_SUBSTEPS};
use fmu_export::{variables, Env, Model, ModelInfo, Values, Variable, ALL_INPUTS_AND_PARAMETERS};
use serde::{Deserialize, Serialize};

const V: sets::Set = sets::VEHICLE;
const ENGINE: sets::EngineSet = sets::FRONT_ENGINE;
const ENGINE_CONTACT: (f64, f64, f64) = sets::FRONT_ENGINE_CONTACT;

variables! {
    pub static VARIABLES;
    MODE = Variable::integer("mode").parameter(0.0).range(0.0, 1.0)
        .describe("0: play back a displacement record (record_file); 1: simulate the lumped-mass barrier impact")
        .source("typical value: 0, the paper's measured record (paper 3, Table 1), which the default experiment plays back");
    G = Variable::real("g", "m/s2").parameter(fmu_export::G0).range(9.7, 10.0)
        .describe("Standard gravity g, for a_g = a/g and the criteria in g (paper 3's Table 1 uses 10)")
        .source("3rd CGPM (1901), standard acceleration of gravity 9.80665 m/s2; range from the lowest local gravity on Earth to the paper's rounded 10");
    RECORD_FILE = Variable::string("record_file").parameter_str("")
        .describe("Mode 0: CSV record, time [s], displacement [m] (empty: the packed paper 3 Table 1); a relative path is relative to the importer's working directory")
        .source("paper 3, Table 1 (resources/table1.csv) when empty");
    CFC_FILTER = Variable::boolean("cfc_filter").parameter(0.0)
        .describe("Mode 0: false, the paper's forward differences; true, SAE J211-1 / ISO 6487: CFC filter (4-pole phaseless), then central differences")
        .source("paper 3, Table 1 (forward differences); SAE J211-1 MAR95, Appendix C");
    CFC = Variable::integer("cfc").parameter(60.0).range(1.0, 10000.0)
        .describe("Mode 0 with cfc_filter: channel frequency class CFC [Hz]; J211 defines 60, 180, 600 and 1000, other values extrapolate its formula; the record needs at least 10 CFC samples per second (the default Table 1, at 125 Hz, allows no J211 class) and 10 ms")
        .source("SAE J211-1 MAR95: CFC 60 for vehicle structural accelerations in total vehicle comparison");
    M = Variable::real("m", "kg").parameter(V.mass).range_above(0.0, 1e5)
        .describe("Mode 1: body mass (without the engine block when m_engine > 0)")
        .source("typical value: 1000 kg, a mid-class car (paper 3, section 1.2: medium class passenger cars)");
    V0 = Variable::real("v0", "m/s").parameter(V.speed).range_above(0.0, 100.0)
        .describe("Mode 1: impact speed against the rigid barrier")
        .source("ECE Regulation No. 33 frontal impact, 13.42 m/s (paper 3, Fig. 4)");
    X_LOAD1 = Variable::real("x_load1", "m").parameter(V.points[0].0).range_above(0.0, 10.0)
        .describe("Mode 1: deformation of the first point of the loading curve (0 < x_load1 < x_load2 < x_load3)")
        .source("typical value: the linear structure k = m (30 g/v0)^2 = 480.6 kN/m through 0.2, 0.4, 0.6 m, which stops 1000 kg from 13.42 m/s at 30 g (paper 3, Fig. 4: about 30 g)");
    F_LOAD1 = Variable::real("F_load1", "N").parameter(V.points[0].1).range_above(0.0, 1e8)
        .describe("Mode 1: force of the front structure at x_load1")
        .source("typical value: 480.6 kN/m x 0.2 m (see x_load1)");
    X_LOAD2 = Variable::real("x_load2", "m").parameter(V.points[1].0).range_above(0.0, 10.0)
        .describe("Mode 1: deformation of the second point of the loading curve")
        .source("typical value: see x_load1");
    F_LOAD2 = Variable::real("F_load2", "N").parameter(V.points[1].1).range_above(0.0, 1e8)
        .describe("Mode 1: force at x_load2 (below F_load1: a structure that relaxes after an initially stiff phase)")
        .source("typical value: 480.6 kN/m x 0.4 m (see x_load1)");
    X_LOAD3 = Variable::real("x_load3", "m").parameter(V.points[2].0).range_above(0.0, 10.0)
        .describe("Mode 1: deformation of the third point; beyond it the curve continues with its last slope")
        .source("typical value: see x_load1");
    F_LOAD3 = Variable::real("F_load3", "N").parameter(V.points[2].1).range_above(0.0, 1e8)
        .describe("Mode 1: force at x_load3, above F_load2 so that the curve stops any mass")
        .source("typical value: 480.6 kN/m x 0.6 m (see x_load1)");
    UNLOAD_RATIO = Variable::real("unload_ratio", "1").parameter(V.unload_ratio).range(1.0, 1e6)
        .describe("Mode 1: unloading stiffness over the steepest loading slope (1: as elastic as the curve allows; large: plastic)")
        .source("100: restitution sqrt(1/100) = 0.1 on a linear curve, 'approximately 0.1' for medium and high velocity collisions (SAE 931842)");
    ZETA = Variable::real("zeta", "1").parameter(V.zeta).range(0.0, 1.0)
        .describe("Mode 1: damping ratio of the front structure's dashpot, c = 2 zeta sqrt(k1 m) with k1 = F_load1/x_load1")
        .source("typical value: 0, the undamped spring (sets::vehicle_damped uses 0.1)");
    M_ENGINE = Variable::real("m_engine", "kg").parameter(0.0).range(0.0, 1e4)
        .describe("Mode 1: engine block mass on its mounts (0: a single mass)")
        .source("typical value: 0, the single-mass model (the two-mass sets use 200 kg: 20 % of a 1000 kg car, a cast-iron 1.3-1.6 l four-cylinder with its gearbox)");
    ENGINE_FRONT = Variable::boolean("engine_front").parameter(1.0)
        .describe("Mode 1 with m_engine > 0: true, a front engine that reaches the barrier after gap_engine of crush; false, a rear engine")
        .source("paper 3, Figs. 8-9 (front and rear engines)");
    GAP_ENGINE = Variable::real("gap_engine", "m").parameter(ENGINE_CONTACT.0).range(0.0, 10.0)
        .describe("Mode 1, front engine: body crush at which the engine block reaches the barrier")
        .source("typical value: 0.4 m, bumper, crash boxes and radiator in front of a transverse engine in a compact car (some 0.3-0.5 m)");
    F_ENGINE = Variable::real("F_engine", "N").parameter(ENGINE_CONTACT.1).range_above(0.0, 1e8)
        .describe("Mode 1, front engine: force of the structure in front of the engine at x_engine of its own crush (linear)")
        .source("typical value: 200 kN/m (20 kN at 0.1 m) for the radiator, fan and cross member between engine and barrier; the engine-position finding holds from 50 to 500 kN/m");
    X_ENGINE = Variable::real("x_engine", "m").parameter(ENGINE_CONTACT.2).range_above(0.0, 10.0)
        .describe("Mode 1, front engine: the crush at which F_engine is reached")
        .source("typical value: see F_engine");
    OMEGA_MOUNT = Variable::real("omega_mount", "rad/s").parameter(ENGINE.mount_omega).range_above(0.0, 1e4)
        .describe("Mode 1 with m_engine > 0: natural frequency of the engine on its mounts with the body held")
        .source("typical value: 10 Hz; engine mounts are tuned to some 8-15 Hz, above the body's ride and below its structural modes");
    ZETA_MOUNT = Variable::real("zeta_mount", "1").parameter(ENGINE.mount_zeta).range(0.0, 10.0)
        .describe("Mode 1 with m_engine > 0: damping ratio of the mounts")
        .source("typical value: 0.2 for rubber mounts");
    H_MAX = Variable::real("h_max", "s").parameter(1e-4).range(1e-6, 1e-4)
        .describe("Mode 1: largest RK4 step; the steps also end on the criteria's 10 kHz sample grid; h_max times the fastest natural frequency must stay below 0.2")
        .source("typical value: 1e-4 s, the criteria's sample interval; at least 1e-6 s, which bounds a run's cost (1e6 RK4 steps per simulated second), and h_max omega <= 0.2 is checked against the parameters' fastest frequency omega");
    X = Variable::real("x", "m").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Deformation: the record's displacement (filtered on the CFC route), or the front structure's crush");
    VEL = Variable::real("v", "m/s").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Speed: of the record's point, or of the body");
    A = Variable::real("a", "m/s2").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Acceleration (negative: deceleration)");
    A_G = Variable::real("a_g", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Acceleration in g, a/g");
    A_PEAK_G = Variable::real("a_peak_g", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Largest |a| so far, in g");
    T_PEAK = Variable::real("t_peak", "s").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Time of the largest |a| (its first occurrence)");
    CLIP3MS_G = Variable::real("clip3ms_g", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("3 ms clip so far: the highest |a| in g reached for a cumulative 3 ms");
    GSI = Variable::real("GSI", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Gadd Severity Index so far, integral of |a|^2.5 dt with a in g and t in s");
    HIC15 = Variable::real("HIC15", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Head Injury Criterion so far over windows up to 15 ms (a in g, t in s)");
    HIC36 = Variable::real("HIC36", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Head Injury Criterion so far over windows up to 36 ms");
    DELTA_V = Variable::real("delta_v", "m/s").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Velocity change so far, integral of a dt (signed)");
    X_MAX = Variable::real("x_max", "m").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Largest deformation so far");
    T_X_MAX = Variable::real("t_x_max", "s").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Time of the largest deformation");
    X_PERM = Variable::real("x_perm", "m").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Permanent deformation: the deformation at the end of the pulse so far");
    T_X_PERM = Variable::real("t_x_perm", "s").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Time from which the deformation has stayed at x_perm");
    RESTITUTION = Variable::real("restitution", "1").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Restitution coefficient: -(lowest speed after the maximum deformation) / (highest speed up to it)");
    ONE_SIGN = Variable::boolean("one_sign").output(&[], ALL_INPUTS_AND_PARAMETERS)
        .describe("Whether the acceleration has kept one sign so far (paper 3's design criterion for the pedal joint)");
}

/// A sample reached by a step that ends within a millionth of a sample interval before
/// it still counts: masters accumulate communication points with rounding.
const REACHED: f64 = 1e-6;

/// Mode 1 feeds the criteria the simulated pulse every 0.1 ms (10 kHz) from the start time,
/// whatever h_max. That is the lowest rate SAE J211-1 recommends for a CFC 1000 channel (head
/// accelerations, the HIC) with simple reconstruction, ten times its F_H. So the criteria's
/// cost and state do not grow as h_max shrinks: HIC36's history holds the 361 samples of the
/// last 36 ms.
pub const SAMPLE_INTERVAL: f64 = 1e-4;

/// The analysed record of mode 0.
#[derive(Debug, Clone)]
struct Playback {
    name: String,
    checksum: u64,
    t: Vec<f64>,
    d: pulse::Derivatives,
}

impl Playback {
    /// The slack within which time `t` counts as having reached sample i.
    fn reached(&self, i: usize, t: f64) -> bool {
        let interval = if i > 0 {
            self.t[i] - self.t[i - 1]
        } else {
            self.t[1] - self.t[0]
        };
        self.t[i] <= t + REACHED * interval
    }

    /// Feeds the criteria every sample that time t has reached.
    fn play(&self, state: &mut State, t: f64) -> Result<(), Error> {
        while state.next < self.t.len() && self.reached(state.next, t) {
            let i = state.next;
            state
                .running
                .push(self.t[i], self.d.x[i], self.d.v[i], self.d.a[i])
                .map_err(|e| model_error(&self.name, e))?;
            state.next += 1;
        }
        Ok(())
    }

    /// x, v, a at time t: linear between the samples.
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let n = self.t.len();
        let j = self.t.partition_point(|&s| s <= t).clamp(1, n - 1);
        let (t0, t1) = (self.t[j - 1], self.t[j]);
        let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let lerp = |y: &[f64]| y[j - 1] + w * (y[j] - y[j - 1]);
        (lerp(&self.d.x), lerp(&self.d.v), lerp(&self.d.a))
    }
}

#[derive(Debug, Clone)]
enum Source {
    Record(Playback),
    Barrier { impact: barrier::Impact, h_max: f64 },
}

/// The Crash model: what its parameters (and the record) fix.
#[derive(Debug, Clone)]
pub struct Crash {
    g: f64,
    source: Source,
}

/// The criteria of the pulse so far.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Running {
    pub pulse: criteria::Pulse,
    pub deformation: criteria::Deformation,
}

impl Running {
    fn push(&mut self, t: f64, x: f64, v: f64, a: f64) -> Result<(), Error> {
        self.pulse.push(t, a)?;
        self.deformation.push(t, x, v)
    }
}

/// What evolves: the running criteria and the index of the next sample they take (of the
/// record in mode 0, of the 10 kHz grid from the start time in mode 1). Also the checksum of
/// the record played back (mode 0) and the impact (mode 1).
///
/// A deserialised FMU state rebuilds the model from its parameters, which reads the
/// record file again: a state whose record checksum differs from the file's now is
/// refused ([`Model::check_state`]) rather than replayed on other data.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct State {
    pub running: Running,
    pub next: usize,
    pub start: f64,
    pub record: Option<u64>,
    pub impact: barrier::State,
}

fn model_error(what: &str, e: Error) -> Error {
    Error::new(format!("{what}: {e}"))
}

impl Crash {
    fn playback(v: &Values, env: &Env) -> Result<Playback, Error> {
        let file = v.string(RECORD_FILE);
        let path = if file.is_empty() {
            env.resource("table1.csv")?
        } else {
            std::path::PathBuf::from(file)
        };
        let r = record::read(&path).map_err(|e| model_error(VARIABLES[RECORD_FILE.0].name, e))?;
        let d = if v.get::<bool>(CFC_FILTER) {
            pulse::filtered_differences(&r.t, &r.x, f64::from(v.get::<i32>(CFC))).map_err(|e| {
                model_error(
                    &format!(
                        "cfc_filter = true, cfc = {}, record {}",
                        v.get::<i32>(CFC),
                        r.name
                    ),
                    e,
                )
            })?
        } else {
            pulse::forward_differences(&r.t, &r.x).map_err(|e| model_error(&r.name, e))?
        };
        Ok(Playback {
            name: r.name,
            checksum: r.checksum,
            t: r.t,
            d,
        })
    }

    fn barrier(v: &Values) -> Result<(barrier::Impact, f64), Error> {
        let engine = (v[M_ENGINE] > 0.0).then(|| sets::EngineSet {
            mass: v[M_ENGINE],
            mount_omega: v[OMEGA_MOUNT],
            mount_zeta: v[ZETA_MOUNT],
            front: v
                .get::<bool>(ENGINE_FRONT)
                .then(|| (v[GAP_ENGINE], v[F_ENGINE], v[X_ENGINE])),
        });
        let set = sets::Set {
            name: "parameters",
            mass: v[M],
            speed: v[V0],
            points: [
                (v[X_LOAD1], v[F_LOAD1]),
                (v[X_LOAD2], v[F_LOAD2]),
                (v[X_LOAD3], v[F_LOAD3]),
            ],
            unload_ratio: v[UNLOAD_RATIO],
            zeta: v[ZETA],
            engine,
        };
        let impact = set.impact()?;
        let h = v[H_MAX];
        let omega = impact.fastest_frequency();
        if h * omega > barrier::MAX_H_OMEGA {
            return Err(format!(
                "h_max = {h} s is too large: the fastest natural frequency of these parameters is \
                 {omega:.1} rad/s, and RK4 needs h_max <= {}/omega = {:.3e} s",
                barrier::MAX_H_OMEGA,
                barrier::MAX_H_OMEGA / omega
            )
            .into());
        }
        Ok((impact, h))
    }

    /// x, v, a of a state.
    fn sample(&self, state: &State, time: f64) -> (f64, f64, f64) {
        match &self.source {
            Source::Barrier { impact, .. } => {
                let s = &state.impact;
                (impact.deformation(s), s.v, impact.acceleration(s))
            }
            Source::Record(p) => p.at(time),
        }
    }
}

impl Model for Crash {
    const INFO: ModelInfo = fmu_export::model_info! {
        identifier: "Crash",
        start_time: 0.0,
        // Table 1: 21 samples 8 ms apart; one communication step per row.
        stop_time: 0.16,
        step_size: 0.008,
    };
    const VARIABLES: &'static [Variable] = VARIABLES;
    type State = State;

    fn new(v: &Values, env: &Env) -> Result<Self, Error> {
        let source = if v.get::<i32>(MODE) == 0 {
            Source::Record(Self::playback(v, env)?)
        } else {
            let (impact, h_max) = Self::barrier(v)?;
            Source::Barrier { impact, h_max }
        };
        Ok(Crash { g: v[G], source })
    }

    fn initialize(&self, _: &mut Values, time: f64) -> Result<State, Error> {
        let mut running = Running {
            pulse: criteria::Pulse::new(self.g).map_err(|e| model_error(VARIABLES[G.0].name, e))?,
            deformation: criteria::Deformation::new(),
        };
        match &self.source {
            Source::Record(p) => {
                let (first, last) = (p.t[0], p.t[p.t.len() - 1]);
                if !p.reached(0, time) || time >= last {
                    return Err(format!(
                        "mode 0: the start time {time} s lies outside the record {} ({first} to {last} s)",
                        p.name
                    )
                    .into());
                }
                let mut state = State {
                    running,
                    next: 0,
                    start: time,
                    record: Some(p.checksum),
                    impact: barrier::State::default(),
                };
                p.play(&mut state, time)?;
                Ok(state)
            }
            Source::Barrier { impact, .. } => {
                let s = impact.initial(time);
                running
                    .push(time, impact.deformation(&s), s.v, impact.acceleration(&s))
                    .map_err(|e| model_error("mode 1", e))?;
                Ok(State {
                    running,
                    next: 1,
                    start: time,
                    record: None,
                    impact: s,
                })
            }
        }
    }

    fn outputs(&self, state: &State, v: &mut Values, time: f64) {
        let (x, vel, a) = self.sample(state, time);
        v[X] = x;
        v[VEL] = vel;
        v[A] = a;
        v[A_G] = a / self.g;
        let p = state.running.pulse.criteria();
        let d = state.running.deformation.criteria();
        v[A_PEAK_G] = p.a_peak_g;
        v[T_PEAK] = p.t_peak;
        v[CLIP3MS_G] = p.clip3ms_g;
        v[GSI] = p.gsi;
        v[HIC15] = p.hic15.value;
        v[HIC36] = p.hic36.value;
        v[DELTA_V] = p.delta_v;
        v[X_MAX] = d.x_max;
        v[T_X_MAX] = d.t_x_max;
        v[X_PERM] = d.x_perm;
        v[T_X_PERM] = d.t_x_perm;
        v[RESTITUTION] = d.restitution;
        v.set(ONE_SIGN, p.one_sign);
    }

    fn check_state(&self, state: &State) -> Result<(), Error> {
        let now = match &self.source {
            Source::Record(p) => Some(p.checksum),
            Source::Barrier { .. } => None,
        };
        if state.record == now {
            return Ok(());
        }
        let name = match &self.source {
            Source::Record(p) => p.name.as_str(),
            Source::Barrier { .. } => "(none: mode 1)",
        };
        let hex = |c: Option<u64>| c.map_or("none".to_string(), |c| format!("{c:016x}"));
        Err(format!(
            "record_file {name}: the state was saved with a record of checksum {}, the file \
             now has {}: it has changed since, and the state cannot be restored on it",
            hex(state.record),
            hex(now)
        )
        .into())
    }

    fn step(&self, state: &mut State, _: &mut Values, time: f64, h: f64) -> Result<(), Error> {
        let end = time + h;
        match &self.source {
            Source::Record(p) => {
                let last = p.t.len() - 1;
                let slack = REACHED * (p.t[last] - p.t[last - 1]);
                if end > p.t[last] + slack {
                    // The record's end is the model's: the importer ends the run there.
                    p.play(state, p.t[last])?;
                    return Err(Error::ended(
                        p.t[last],
                        format!("mode 0: the record {} ends at {} s", p.name, p.t[last]),
                    ));
                }
                p.play(state, end)
            }
            Source::Barrier { impact, h_max } => {
                let samples = h / SAMPLE_INTERVAL;
                if samples > MAX_SUBSTEPS as f64 {
                    return Err(format!(
                        "a step of {h} s would feed the criteria {samples:e} samples of \
                         {SAMPLE_INTERVAL} s, more than {MAX_SUBSTEPS:e}: take shorter \
                         communication steps"
                    )
                    .into());
                }
                let start = state.start;
                let sample = |k: usize| start + k as f64 * SAMPLE_INTERVAL;
                let slack = REACHED * SAMPLE_INTERVAL;
                // On to every grid sample the step reaches (within a millionth of the
                // interval, for a master's rounding), then on to its end.
                loop {
                    let k = state.next;
                    let t_k = sample(k);
                    let reached = t_k <= end + slack;
                    let to = if reached { t_k } else { end };
                    // From one grid sample to the next, the interval itself: the
                    // substeps of a run with that step, not of a difference of times.
                    let span = if reached && state.impact.t == sample(k - 1) {
                        SAMPLE_INTERVAL
                    } else {
                        to - state.impact.t
                    };
                    if span > slack {
                        let n = substeps(span, *h_max)?;
                        for _ in 0..n {
                            impact.step(&mut state.impact, span / n as f64);
                        }
                        state.impact.t = to;
                    }
                    if !reached {
                        return Ok(());
                    }
                    state.impact.t = t_k;
                    let s = &state.impact;
                    state
                        .running
                        .push(t_k, impact.deformation(s), s.v, impact.acceleration(s))
                        .map_err(|e| model_error("mode 1", e))?;
                    state.next += 1;
                }
            }
        }
    }
}

fmu_export::export_fmu!(Crash);
