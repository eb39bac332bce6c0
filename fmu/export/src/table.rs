//! The variable table: the single source of truth of a model. The model description,
//! the value references, the range checks and the model's own accessors all come from
//! it. The table is checked by a `const fn` ([`table_problem`]), so that
//! [`export_fmu!`](crate::export_fmu) turns a bad table into a build error.

use fmi2::md::{BaseUnit, Causality, Initial, Variability};

/// The type of a variable. Reals, Integers and Booleans are stored as `f64` (an `i32`
/// and a boolean are exact in it); Strings have their own slots in
/// [`Values`](crate::Values).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

/// The index of a variable in its model's table; also its value reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Var(pub usize);

/// A parameter value and where it comes from: a model's parameter set is a list of
/// these, and [`Variable::parameter_from`] puts one into the table in one call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sourced {
    pub value: f64,
    /// A citation, or "typical value: " and the reason (as [`Variable::source`]).
    pub source: &'static str,
}

impl Sourced {
    pub const fn new(value: f64, source: &'static str) -> Self {
        Sourced { value, source }
    }
}

/// One row of the table. Build it with the `const fn` builders:
/// `Variable::real("P_emax", "W").parameter(60e3).range(1e3, 1e6).describe(..).source(..)`.
#[derive(Debug, Clone, Copy)]
pub struct Variable {
    pub name: &'static str,
    pub kind: Kind,
    /// A unit of [`UNITS`]; `None` for Boolean, Integer and String variables.
    pub unit: Option<&'static str>,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    /// The start value of a Real, Integer or Boolean.
    pub start: Option<f64>,
    /// The start value of a String.
    pub start_str: Option<&'static str>,
    /// Inclusive bounds, written to the model description as `min`/`max`.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The lower bound itself is not allowed (e.g. `e_n` in (0, 0.75]); the model
    /// description can only say `min`, so the check is stricter than the XML.
    pub min_exclusive: bool,
    pub description: &'static str,
    /// A citation, or "typical value: " and the reason. Required for every parameter.
    pub source: &'static str,
    /// Outputs: the inputs this output depends on directly (feedthrough) during stepping.
    pub depends_on: &'static [Var],
    /// Outputs: the inputs and exact parameters its initial value depends on.
    pub initial_depends_on: Initially,
}

impl Variable {
    const fn new(name: &'static str, kind: Kind, unit: Option<&'static str>) -> Self {
        Variable {
            name,
            kind,
            unit,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: None,
            start: None,
            start_str: None,
            min: None,
            max: None,
            min_exclusive: false,
            description: "",
            source: "",
            depends_on: &[],
            initial_depends_on: Initially::On(&[]),
        }
    }

    pub const fn real(name: &'static str, unit: &'static str) -> Self {
        Self::new(name, Kind::Real, Some(unit))
    }

    pub const fn integer(name: &'static str) -> Self {
        Self::new(name, Kind::Integer, None)
    }

    pub const fn boolean(name: &'static str) -> Self {
        Self::new(name, Kind::Boolean, None)
    }

    pub const fn string(name: &'static str) -> Self {
        Self::new(name, Kind::String, None)
    }

    /// A fixed parameter (set before initialisation), `initial="exact"`.
    pub const fn parameter(mut self, start: f64) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self.start = Some(start);
        self
    }

    /// A tunable parameter: like [`Variable::parameter`], and it may also be set
    /// between communication steps. The kit then rebuilds the model with
    /// [`Model::new`](crate::Model::new) (refusing the set if `new` refuses the
    /// values) and keeps its [`Model::State`](crate::Model::State).
    pub const fn tunable(mut self, start: f64) -> Self {
        self = self.parameter(start);
        self.variability = Variability::Tunable;
        self
    }

    /// [`Variable::parameter`] with the value and source of a parameter set's entry.
    pub const fn parameter_from(self, set: Sourced) -> Self {
        self.parameter(set.value).source(set.source)
    }

    /// [`Variable::tunable`] with the value and source of a parameter set's entry.
    pub const fn tunable_from(self, set: Sourced) -> Self {
        self.tunable(set.value).source(set.source)
    }

    /// A fixed String parameter with its start value.
    pub const fn parameter_str(mut self, start: &'static str) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self.start_str = Some(start);
        self
    }

    /// Only Reals can be continuous; Integers and Booleans change at communication
    /// points only.
    const fn time_variability(&self) -> Variability {
        match self.kind {
            Kind::Real => Variability::Continuous,
            Kind::Integer | Kind::Boolean | Kind::String => Variability::Discrete,
        }
    }

    /// An input (continuous if Real, else discrete) with its start value.
    pub const fn input(mut self, start: f64) -> Self {
        self.causality = Causality::Input;
        self.variability = self.time_variability();
        self.initial = None;
        self.start = Some(start);
        self
    }

    /// An output computed by the model (`initial="calculated"`; continuous if Real,
    /// else discrete). It comes with the inputs it depends on directly while stepping, and
    /// the inputs and parameters it depends on at initialisation, each named by its [`Var`]:
    /// `.output(&[SPEED], Initially::On(&[SPEED, P_EMAX]))`.
    pub const fn output(
        mut self,
        depends_on: &'static [Var],
        initial_depends_on: Initially,
    ) -> Self {
        self.causality = Causality::Output;
        self.variability = self.time_variability();
        self.initial = Some(Initial::Calculated);
        self.depends_on = depends_on;
        self.initial_depends_on = initial_depends_on;
        self
    }

    pub const fn range(mut self, min: f64, max: f64) -> Self {
        self.min = Some(min);
        self.max = Some(max);
        self
    }

    /// Bounds (min, max] — the minimum itself is rejected.
    pub const fn range_above(mut self, min: f64, max: f64) -> Self {
        self.min = Some(min);
        self.max = Some(max);
        self.min_exclusive = true;
        self
    }

    pub const fn describe(mut self, description: &'static str) -> Self {
        self.description = description;
        self
    }

    pub const fn source(mut self, source: &'static str) -> Self {
        self.source = source;
        self
    }

    /// `initial` with the standard's default applied.
    pub const fn effective_initial(&self) -> Option<Initial> {
        match self.initial {
            Some(i) => Some(i),
            None => fmi2::md::default_initial(self.causality, self.variability),
        }
    }

    /// The description as written to modelDescription.xml: text, the range where the
    /// XML's inclusive `min` cannot say it, then the source.
    pub fn full_description(&self) -> String {
        let mut d = self.description.to_string();
        if self.min_exclusive {
            d += &format!(" (allowed: {}, the minimum excluded)", self.range_text());
        }
        if !self.source.is_empty() {
            d += &format!(" [source: {}]", self.source);
        }
        d
    }

    /// The allowed range in words, for error messages.
    pub fn range_text(&self) -> String {
        // A dimensionless "1" after a number reads as part of it: leave it out.
        let unit = match self.unit {
            Some(u) if u != "1" => format!(" {u}"),
            _ => String::new(),
        };
        match (self.min, self.max) {
            (Some(lo), Some(hi)) => {
                let open = if self.min_exclusive { "(" } else { "[" };
                format!("{open}{lo}, {hi}]{unit}")
            }
            (Some(lo), None) => {
                format!("{} {lo}{unit}", if self.min_exclusive { ">" } else { ">=" })
            }
            (None, Some(hi)) => format!("<= {hi}{unit}"),
            (None, None) => "any finite value".into(),
        }
    }

    /// Whether `value` is allowed: finite, within the range, whole for an Integer,
    /// 0 or 1 for a Boolean.
    #[inline]
    pub const fn allows(&self, value: f64) -> bool {
        if !value.is_finite() {
            return false;
        }
        if let Some(lo) = self.min {
            if value < lo || (self.min_exclusive && value == lo) {
                return false;
            }
        }
        if let Some(hi) = self.max {
            if value > hi {
                return false;
            }
        }
        match self.kind {
            Kind::Integer => value == (value as i64) as f64,
            Kind::Boolean => value == 0.0 || value == 1.0,
            Kind::Real | Kind::String => true,
        }
    }

    /// `Err` naming the variable and its range when `value` is not allowed. Inlined
    /// into the kit's set loop, which calls it for every value at every step; the
    /// error is built out of line.
    #[inline]
    pub fn check(&self, value: f64) -> Result<(), RangeError> {
        if self.allows(value) {
            Ok(())
        } else {
            Err(self.range_error(value))
        }
    }

    #[cold]
    #[inline(never)]
    fn range_error(&self, value: f64) -> RangeError {
        RangeError {
            name: self.name,
            value,
            allowed: self.range_text(),
        }
    }
}

/// A value outside its variable's range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value} is out of range: allowed {allowed}")]
pub struct RangeError {
    pub name: &'static str,
    pub value: f64,
    pub allowed: String,
}

/// What an output's initial value depends on: `initial_depends_on` of
/// [`Variable::output`], e.g. `Initially::On(&[P_EMAX, N_P])`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initially {
    /// These inputs and exact variables (parameters).
    On(&'static [Var]),
    /// Every input and every exact variable of the table: the model description lists
    /// them all, and the model need not name them.
    OnAllInputsAndParameters,
}

/// [`Initially::OnAllInputsAndParameters`], the most common case, by a shorter name.
pub const ALL_INPUTS_AND_PARAMETERS: Initially = Initially::OnAllInputsAndParameters;

/// The units a table may use, with their SI base-unit exponents. One list for every
/// model, so that `rpm` means the same everywhere.
pub const UNITS: &[(&str, BaseUnit)] = &[
    ("1", base(0, 0, 0, 0, 1.0)),
    ("1/s", base(0, 0, -1, 0, 1.0)),
    // A frequency in cycles per second (f of sin(2π f t)), kept apart from "1/s" so
    // that a rate is not read as a frequency.
    ("Hz", base(0, 0, -1, 0, 1.0)),
    ("s", base(0, 0, 1, 0, 1.0)),
    ("m", base(0, 1, 0, 0, 1.0)),
    ("m/s", base(0, 1, -1, 0, 1.0)),
    ("m/s2", base(0, 1, -2, 0, 1.0)),
    ("kg", base(1, 0, 0, 0, 1.0)),
    ("kg.m2", base(1, 2, 0, 0, 1.0)),
    ("N", base(1, 1, -2, 0, 1.0)),
    ("N.m", base(1, 2, -2, 0, 1.0)),
    // Load coefficient of the hydraulic brake, T = k ω²: N·m/(rad/s)² = N·m·s²
    // (the radian is dimensionless and left out, as the paper writes it).
    ("N.m.s2", base(1, 2, 0, 0, 1.0)),
    ("W", base(1, 2, -3, 0, 1.0)),
    ("rad", base(0, 0, 0, 1, 1.0)),
    ("rad/s", base(0, 0, -1, 1, 1.0)),
    ("rpm", base(0, 0, -1, 1, std::f64::consts::PI / 30.0)),
    // Lateral dynamics (paper 2): yaw acceleration, cornering stiffness per radian of
    // slip, the LQR's weights on [y, ẏ, ε, ε̇] and δ, and its gains on δ.
    ("rad/s2", base(0, 0, -2, 1, 1.0)),
    ("N/rad", base(1, 1, -2, -1, 1.0)),
    ("1/m2", base(0, -2, 0, 0, 1.0)),
    ("s2/m2", base(0, -2, 2, 0, 1.0)),
    ("1/rad2", base(0, 0, 0, -2, 1.0)),
    ("s2/rad2", base(0, 0, 2, -2, 1.0)),
    ("rad/m", base(0, -1, 0, 1, 1.0)),
    ("rad.s/m", base(0, -1, 1, 1, 1.0)),
    // Driveline (paper 1, section 4): frontal area, air density, clutch energy.
    ("m2", base(0, 2, 0, 0, 1.0)),
    ("kg/m3", base(1, -3, 0, 0, 1.0)),
    ("J", base(1, 2, -2, 0, 1.0)),
];

const fn base(kg: i32, m: i32, s: i32, rad: i32, factor: f64) -> BaseUnit {
    const fn nz(e: i32) -> Option<i32> {
        if e == 0 {
            None
        } else {
            Some(e)
        }
    }
    BaseUnit {
        kg: nz(kg),
        m: nz(m),
        s: nz(s),
        a: None,
        k: None,
        mol: None,
        cd: None,
        rad: nz(rad),
        factor: if factor == 1.0 { None } else { Some(factor) },
        offset: None,
    }
}

pub fn unit(name: &str) -> Option<&'static BaseUnit> {
    UNITS.iter().find(|(n, _)| *n == name).map(|(_, b)| b)
}

/// What is wrong with a table row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Problem {
    DeclaredTwice,
    NoDescription,
    IllegalCombination,
    RealWithoutUnit,
    UnknownUnit(&'static str),
    UnitOnNonReal,
    NeedsStart,
    CalculatedWithStart,
    StartOutOfRange,
    ParameterWithoutSource,
    DependsOnNonInput(&'static str),
    InitiallyDependsOnNonExact(&'static str),
    DependsOnRowOutsideTable,
    DependenciesOnNonOutput,
}

impl Problem {
    /// The problem in words, after `variable "name"`.
    pub const fn text(self) -> &'static str {
        match self {
            Problem::DeclaredTwice => "is declared twice",
            Problem::NoDescription => "has no description",
            Problem::IllegalCombination => {
                "has a causality, variability and initial that FMI 2.0 does not allow together"
            }
            Problem::RealWithoutUnit => "is Real and has no unit",
            Problem::UnknownUnit(_) => "has a unit that is not in fmu_export::UNITS",
            Problem::UnitOnNonReal => "has a unit but is not Real",
            Problem::NeedsStart => "needs a start value",
            Problem::CalculatedWithStart => "is calculated and must not have a start value",
            Problem::StartOutOfRange => "has a start value outside its range",
            Problem::ParameterWithoutSource => "is a parameter and has no source",
            Problem::DependsOnNonInput(_) => "depends on a variable that is not an input",
            Problem::InitiallyDependsOnNonExact(_) => {
                "initially depends on a variable that is neither an input nor an exact variable"
            }
            Problem::DependsOnRowOutsideTable => {
                "depends on a Var that is not a row of its table (one of another table?)"
            }
            Problem::DependenciesOnNonOutput => "is not an output but lists dependencies",
        }
    }

    /// The other name the problem is about, if any.
    pub const fn other(self) -> Option<&'static str> {
        match self {
            Problem::UnknownUnit(n)
            | Problem::DependsOnNonInput(n)
            | Problem::InitiallyDependsOnNonExact(n) => Some(n),
            _ => None,
        }
    }
}

/// A bad row of a variable table: a build error through
/// [`export_fmu!`](crate::export_fmu), a test failure through [`check_table`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("variable \"{variable}\" {}{}", problem.text(), problem.other().map(|o| format!(" (\"{o}\")")).unwrap_or_default())]
pub struct TableError {
    pub variable: &'static str,
    pub problem: Problem,
}

const fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

const fn find(vars: &[Variable], name: &str) -> Option<usize> {
    let mut i = 0;
    while i < vars.len() {
        if same(vars[i].name, name) {
            return Some(i);
        }
        i += 1;
    }
    None
}

/// The row a [`Var`] names; `None` if it lies beyond the table.
const fn row(vars: &[Variable], var: Var) -> Option<&Variable> {
    if var.0 < vars.len() {
        Some(&vars[var.0])
    } else {
        None
    }
}

const fn known_unit(name: &str) -> bool {
    let mut i = 0;
    while i < UNITS.len() {
        if same(UNITS[i].0, name) {
            return true;
        }
        i += 1;
    }
    false
}

const fn bad(variable: &'static str, problem: Problem) -> Option<TableError> {
    Some(TableError { variable, problem })
}

/// The first problem of a table, if any. It checks unique names, a description for every
/// row, a legal FMI 2.0 combination, and known units on Reals only. It checks start values
/// where required (and in range) and nowhere else, and a source for every parameter.
/// Dependencies must be on outputs only and be rows of the table that are inputs (at
/// initialisation, inputs or exact variables).
pub const fn table_problem(vars: &[Variable]) -> Option<TableError> {
    let mut i = 0;
    while i < vars.len() {
        let v = &vars[i];
        let name = v.name;
        if let Some(j) = find(vars, v.name) {
            if j < i {
                return bad(name, Problem::DeclaredTwice);
            }
        }
        if v.description.is_empty() {
            return bad(name, Problem::NoDescription);
        }
        let real = matches!(v.kind, Kind::Real);
        if !fmi2::md::is_legal(v.causality, v.variability, v.effective_initial(), real) {
            return bad(name, Problem::IllegalCombination);
        }
        match (real, v.unit) {
            (true, None) => return bad(name, Problem::RealWithoutUnit),
            (true, Some(u)) if !known_unit(u) => return bad(name, Problem::UnknownUnit(u)),
            (false, Some(_)) => return bad(name, Problem::UnitOnNonReal),
            _ => {}
        }
        let needs_start = matches!(v.causality, Causality::Parameter | Causality::Input);
        let has_start = match v.kind {
            Kind::String => v.start_str.is_some(),
            _ => v.start.is_some(),
        };
        if needs_start && !has_start {
            return bad(name, Problem::NeedsStart);
        }
        if !needs_start && (v.start.is_some() || v.start_str.is_some()) {
            return bad(name, Problem::CalculatedWithStart);
        }
        if let Some(s) = v.start {
            if !v.allows(s) {
                return bad(name, Problem::StartOutOfRange);
            }
        }
        if matches!(v.causality, Causality::Parameter) && v.source.is_empty() {
            return bad(name, Problem::ParameterWithoutSource);
        }
        let initial_depends_on = match v.initial_depends_on {
            Initially::On(list) => list,
            Initially::OnAllInputsAndParameters => &[],
        };
        let lists_dependencies =
            !v.depends_on.is_empty() || !matches!(v.initial_depends_on, Initially::On(&[]));
        if lists_dependencies && !matches!(v.causality, Causality::Output) {
            return bad(name, Problem::DependenciesOnNonOutput);
        }
        let mut k = 0;
        while k < v.depends_on.len() {
            let Some(d) = row(vars, v.depends_on[k]) else {
                return bad(name, Problem::DependsOnRowOutsideTable);
            };
            if !matches!(d.causality, Causality::Input) {
                return bad(name, Problem::DependsOnNonInput(d.name));
            }
            k += 1;
        }
        k = 0;
        while k < initial_depends_on.len() {
            let Some(d) = row(vars, initial_depends_on[k]) else {
                return bad(name, Problem::DependsOnRowOutsideTable);
            };
            let input_or_exact = matches!(d.causality, Causality::Input)
                || matches!(d.initial, Some(Initial::Exact));
            if !input_or_exact {
                return bad(name, Problem::InitiallyDependsOnNonExact(d.name));
            }
            k += 1;
        }
        i += 1;
    }
    None
}

/// [`table_problem`] as a `Result`, for tests.
pub fn check_table(vars: &[Variable]) -> Result<(), TableError> {
    table_problem(vars).map_or(Ok(()), Err)
}

/// Fails the build (from a `const`) with the variable's name and the problem: used by
/// [`export_fmu!`](crate::export_fmu).
// The one intended panic of the kit: evaluated at compile time, it is a build error.
#[allow(clippy::panic)]
pub const fn assert_table(vars: &[Variable]) {
    const LEN: usize = 256;
    let Some(e) = table_problem(vars) else {
        return;
    };
    // Const panics take one &str argument: compose "variable NAME PROBLEM (OTHER)".
    let mut buf = [0u8; LEN];
    let mut n = 0;
    let parts = [
        "invalid variable table: variable \"",
        e.variable,
        "\" ",
        e.problem.text(),
        match e.problem.other() {
            Some(_) => ": \"",
            None => "",
        },
        match e.problem.other() {
            Some(o) => o,
            None => "",
        },
        match e.problem.other() {
            Some(_) => "\"",
            None => "",
        },
    ];
    let mut p = 0;
    while p < parts.len() {
        let bytes = parts[p].as_bytes();
        let mut b = 0;
        while b < bytes.len() && n < LEN {
            buf[n] = bytes[b];
            n += 1;
            b += 1;
        }
        p += 1;
    }
    // Cut at a character boundary if a long name filled the buffer.
    while n > 0 && (buf[n - 1] & 0xC0) == 0x80 {
        n -= 1;
    }
    let (text, _) = buf.split_at(n);
    match std::str::from_utf8(text) {
        Ok(s) => panic!("{}", s),
        Err(_) => panic!("invalid variable table"),
    }
}

/// Declares a model's variable table and one [`Var`] constant per row, numbered in
/// order, so the names the model code uses can never drift from the table:
///
/// ```
/// fmu_export::variables! {
///     pub static VARIABLES;
///     GAIN = fmu_export::Variable::real("k", "1").parameter(2.0)
///         .describe("Gain").source("typical value: example");
/// }
/// assert_eq!(VARIABLES[GAIN.0].name, "k");
/// ```
#[macro_export]
macro_rules! variables {
    ($vis:vis static $table:ident; $($id:ident = $def:expr;)*) => {
        $vis static $table: &[$crate::Variable] = &[$($def),*];
        $crate::variables!(@ids 0usize; $($id)*);
    };
    (@ids $i:expr;) => {};
    (@ids $i:expr; $head:ident $($rest:ident)*) => {
        pub const $head: $crate::Var = $crate::Var($i);
        $crate::variables!(@ids $i + 1usize; $($rest)*);
    };
}

/// Declares a struct that a model reads from its values, each field with the variable
/// (or array of variables) it is read from, and its reader `fn read(&Values)`.
///
/// `struct S from TABLE` has fields of a [`Scalar`](crate::Scalar) type (`f64`, `i32`,
/// `bool`), and `read` cannot fail. `struct S try from TABLE` may also have fields of a
/// model's enum coded as an Integer ([`FromValue`](crate::FromValue)); its `read` then
/// returns a `Result`, its error naming the variable of a code that names no variant.
/// `impl S from TABLE { field = VAR, ... }` gives a struct declared elsewhere in the
/// crate (a physics module's, which knows nothing of the table) the same `read`.
///
/// ```
/// fmu_export::variables! {
///     pub static VARIABLES;
///     GAIN = fmu_export::Variable::real("k", "1").parameter(2.0)
///         .describe("Gain").source("typical value: example");
///     ON = fmu_export::Variable::boolean("on").input(1.0).describe("On");
/// }
/// fmu_export::table_struct! {
///     pub struct Params from VARIABLES {
///         pub gain: f64 = GAIN,
///         pub on: [bool; 1] = [ON],
///     }
/// }
/// let p = Params::read(&fmu_export::Values::start(VARIABLES));
/// assert_eq!((p.gain, p.on), (2.0, [true]));
///
/// struct Physics {
///     gain: f64,
/// }
/// fmu_export::table_struct! {
///     impl Physics from VARIABLES { gain = GAIN }
/// }
/// assert_eq!(Physics::read(&fmu_export::Values::start(VARIABLES)).gain, 2.0);
/// ```
#[macro_export]
macro_rules! table_struct {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident from $table:ident {
            $($(#[$field_meta:meta])* $field_vis:vis $field:ident : $ty:ty = $src:tt),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $($(#[$field_meta])* $field_vis $field: $ty,)*
        }

        $crate::table_struct!(@reader $vis $name from $table { $($field = $src),* });
    };
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident try from $table:ident {
            $($(#[$field_meta:meta])* $field_vis:vis $field:ident : $ty:ty = $src:tt),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $($(#[$field_meta])* $field_vis $field: $ty,)*
        }

        impl $name {
            /// Reads every field from the variable it is declared with.
            $vis fn read(values: &$crate::Values) -> ::std::result::Result<Self, $crate::ModelError> {
                Ok($name {
                    $($field: $crate::table_struct!(@read values, $table, $src),)*
                })
            }
        }
    };
    (
        impl $name:ident from $table:ident {
            $($field:ident = $src:tt),* $(,)?
        }
    ) => {
        $crate::table_struct!(@reader pub(crate) $name from $table { $($field = $src),* });
    };
    (@reader $vis:vis $name:ident from $table:ident { $($field:ident = $src:tt),* }) => {
        impl $name {
            /// Reads every field from the variable it is declared with.
            $vis fn read(values: &$crate::Values) -> Self {
                // The table is named for the `try from` form's errors only.
                let _ = $table;
                $name {
                    $($field: $crate::table_struct!(@get values, $src),)*
                }
            }
        }
    };
    (@get $values:ident, [$($var:ident),* $(,)?]) => {
        [$($values.get($var)),*]
    };
    (@get $values:ident, $var:ident) => {
        $values.get($var)
    };
    (@read $values:ident, $table:ident, [$($var:ident),* $(,)?]) => {
        [$($crate::read_value($values, $table, $var)?),*]
    };
    (@read $values:ident, $table:ident, $var:ident) => {
        $crate::read_value($values, $table, $var)?
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_names_variable_and_range() {
        let e_n = Variable::real("e_n", "1")
            .parameter(0.5)
            .range_above(0.0, 0.75);
        assert!(e_n.check(0.75).is_ok());
        assert_eq!(
            e_n.check(0.0).unwrap_err().to_string(),
            "e_n = 0 is out of range: allowed (0, 0.75]"
        );
        assert!(e_n.check(0.76).is_err());
        assert!(e_n
            .check(f64::NAN)
            .unwrap_err()
            .to_string()
            .contains("e_n = NaN"));
        let n = Variable::integer("n").parameter(1.0).range(0.0, 3.0);
        assert!(n.check(1.5).is_err());
        let b = Variable::boolean("b").parameter(1.0);
        assert!(b.check(0.0).is_ok() && b.check(1.0).is_ok() && b.check(0.5).is_err());
    }

    fn problem(vars: &[Variable]) -> Problem {
        table_problem(vars).expect("a problem").problem
    }

    #[test]
    fn table_errors() {
        let no_source = [Variable::real("p", "W").parameter(1.0).describe("p")];
        assert_eq!(problem(&no_source), Problem::ParameterWithoutSource);
        assert_eq!(
            check_table(&no_source).unwrap_err().to_string(),
            "variable \"p\" is a parameter and has no source"
        );
        let bad_unit = [Variable::real("x", "furlong").input(0.0).describe("x")];
        assert_eq!(problem(&bad_unit), Problem::UnknownUnit("furlong"));
        assert!(check_table(&bad_unit)
            .unwrap_err()
            .to_string()
            .contains("(\"furlong\")"));
        // A Var names a row, so a dependency cannot be misspelt; what it names can
        // still be the wrong kind of row, or no row of this table.
        let u = Variable::real("u", "1").input(0.0).describe("u");
        let k = Variable::real("k", "1")
            .parameter(1.0)
            .describe("k")
            .source("typical value: test");
        let y = |deps, initial| Variable::real("y", "1").output(deps, initial).describe("y");
        assert_eq!(
            problem(&[u, k, y(&[Var(0), Var(1)], Initially::On(&[]))]),
            Problem::DependsOnNonInput("k")
        );
        assert_eq!(
            problem(&[u, k, y(&[], Initially::On(&[Var(1), Var(2)]))]),
            Problem::InitiallyDependsOnNonExact("y")
        );
        assert_eq!(
            problem(&[u, k, y(&[Var(3)], Initially::On(&[]))]),
            Problem::DependsOnRowOutsideTable
        );
        assert_eq!(
            problem(&[u, k, y(&[], Initially::On(&[Var(7)]))]),
            Problem::DependsOnRowOutsideTable
        );
        check_table(&[u, k, y(&[Var(0)], Initially::On(&[Var(0), Var(1)]))]).unwrap();
        check_table(&[u, k, y(&[], ALL_INPUTS_AND_PARAMETERS)]).unwrap();
        let mut local = y(&[Var(0)], Initially::On(&[]));
        local.causality = Causality::Local;
        assert_eq!(problem(&[u, local]), Problem::DependenciesOnNonOutput);
        let bad_start = [Variable::real("u", "1")
            .input(2.0)
            .range(0.0, 1.0)
            .describe("u")];
        assert_eq!(problem(&bad_start), Problem::StartOutOfRange);
        let twice = [
            Variable::real("u", "1").input(0.0).describe("u"),
            Variable::real("u", "1").input(0.0).describe("u again"),
        ];
        assert_eq!(problem(&twice), Problem::DeclaredTwice);
        let no_text = [Variable::real("u", "1").input(0.0)];
        assert_eq!(problem(&no_text), Problem::NoDescription);
        let no_string_start = [Variable::string("f").input(0.0).describe("f")];
        assert_eq!(problem(&no_string_start), Problem::NeedsStart);
        let string_param = [Variable::string("f")
            .parameter_str("x.csv")
            .describe("f")
            .source("typical value: test")];
        assert_eq!(table_problem(&string_param), None);
        // A Boolean input or output is discrete, never continuous.
        let flags = [
            Variable::boolean("b").input(0.0).describe("b"),
            Variable::integer("g")
                .output(&[Var(0)], Initially::On(&[Var(0)]))
                .describe("g"),
        ];
        assert!(flags.iter().all(|v| v.variability == Variability::Discrete));
        check_table(&flags).unwrap();
        let mut continuous_flag = Variable::boolean("c").input(0.0).describe("c");
        continuous_flag.variability = Variability::Continuous;
        assert_eq!(problem(&[continuous_flag]), Problem::IllegalCombination);
        let tunable = Variable::real("k", "1")
            .tunable(1.0)
            .describe("k")
            .source("typical value: test");
        assert_eq!(tunable.variability, Variability::Tunable);
        assert_eq!(table_problem(&[tunable]), None);
    }

    #[test]
    #[should_panic(
        expected = "invalid variable table: variable \"x\" has a unit that is not in fmu_export::UNITS: \"furlong\""
    )]
    fn assert_table_names_the_variable() {
        assert_table(&[Variable::real("x", "furlong").input(0.0).describe("x")]);
    }
}
