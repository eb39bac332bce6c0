//! The variable table: the single source of truth of a model. The model description,
//! the value references, the range checks and the model's own accessors all come from
//! it.

use fmi2::md::{BaseUnit, Causality, Initial, Variability};

/// The type of a variable. Every value is stored as an `f64` (an `i32` and a boolean
/// are exact in it), so the whole state of an instance is one vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

/// The index of a variable in its model's table; also its value reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Var(pub usize);

/// One row of the table. Build it with the `const fn` builders:
/// `Variable::real("P_emax", "W").parameter(60e3).range(1e3, 1e6).describe(..).source(..)`.
#[derive(Debug, Clone, Copy)]
pub struct Variable {
    pub name: &'static str,
    pub kind: Kind,
    /// A unit of [`UNITS`]; `None` for Boolean and Integer flags.
    pub unit: Option<&'static str>,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<f64>,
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
    pub depends_on: &'static [&'static str],
    /// Outputs: the inputs and exact parameters its initial value depends on.
    pub initial_depends_on: &'static [&'static str],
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
            min: None,
            max: None,
            min_exclusive: false,
            description: "",
            source: "",
            depends_on: &[],
            initial_depends_on: &[],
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

    /// A fixed parameter (set before initialisation), `initial="exact"`.
    pub const fn parameter(mut self, start: f64) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self.start = Some(start);
        self
    }

    /// Only Reals can be continuous; Integers and Booleans change at communication
    /// points only.
    const fn time_variability(&self) -> Variability {
        match self.kind {
            Kind::Real => Variability::Continuous,
            Kind::Integer | Kind::Boolean => Variability::Discrete,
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
    /// else discrete), with the inputs it depends on directly while stepping and the
    /// inputs and parameters it depends on at initialisation.
    pub const fn output(
        mut self,
        depends_on: &'static [&'static str],
        initial_depends_on: &'static [&'static str],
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

    /// `Err` with a message naming the variable and its range when `value` is not
    /// allowed: NaN, infinite, out of range, or a non-integer for an Integer.
    pub fn check(&self, value: f64) -> Result<(), String> {
        let bad = !value.is_finite()
            || self
                .min
                .is_some_and(|lo| value < lo || (self.min_exclusive && value == lo))
            || self.max.is_some_and(|hi| value > hi)
            || (self.kind == Kind::Integer && value.fract() != 0.0)
            || (self.kind == Kind::Boolean && value != 0.0 && value != 1.0);
        if bad {
            Err(format!(
                "{} = {value} is out of range: allowed {}",
                self.name,
                self.range_text()
            ))
        } else {
            Ok(())
        }
    }
}

/// The units a table may use, with their SI base-unit exponents. One list for every
/// model, so that `rpm` means the same everywhere.
pub const UNITS: &[(&str, BaseUnit)] = &[
    ("1", base(0, 0, 0, 0, 1.0)),
    ("1/s", base(0, 0, -1, 0, 1.0)),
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

/// Checks a table for what the model description and the checks rely on: unique names,
/// known units, start values where required and within range, a source for every
/// parameter, dependencies that name inputs (and, at initialisation, exact variables).
pub fn check_table(vars: &[Variable]) -> Result<(), String> {
    let find = |name: &str| vars.iter().find(|v| v.name == name);
    for (i, v) in vars.iter().enumerate() {
        let at = format!("variable \"{}\"", v.name);
        if vars[..i].iter().any(|w| w.name == v.name) {
            return Err(format!("{at} is declared twice"));
        }
        if v.description.is_empty() {
            return Err(format!("{at} has no description"));
        }
        let initial = v
            .initial
            .or_else(|| fmi2::md::default_initial(v.causality, v.variability));
        if !fmi2::md::is_legal(v.causality, v.variability, initial, v.kind == Kind::Real) {
            return Err(format!(
                "{at}: causality {:?}, variability {:?}, initial {initial:?} is not a legal FMI 2.0 combination for a {:?}",
                v.causality, v.variability, v.kind
            ));
        }
        match (v.kind, v.unit) {
            (Kind::Real, Some(u)) if unit(u).is_none() => {
                return Err(format!(
                    "{at} has unit \"{u}\", which is not in fmu_export::UNITS"
                ))
            }
            (Kind::Real, None) => return Err(format!("{at} is Real and has no unit")),
            _ => {}
        }
        let needs_start = matches!(v.causality, Causality::Parameter | Causality::Input);
        match (needs_start, v.start) {
            (true, None) => return Err(format!("{at} needs a start value")),
            (false, Some(_)) => {
                return Err(format!(
                    "{at} is calculated and must not have a start value"
                ))
            }
            (true, Some(s)) => v.check(s).map_err(|e| format!("start value: {e}"))?,
            _ => {}
        }
        if v.causality == Causality::Parameter && v.source.is_empty() {
            return Err(format!("{at} is a parameter and has no source"));
        }
        for d in v.depends_on {
            match find(d) {
                Some(w) if w.causality == Causality::Input => {}
                _ => return Err(format!("{at} depends on \"{d}\", which is not an input")),
            }
        }
        for d in v.initial_depends_on {
            match find(d) {
                Some(w) if w.causality == Causality::Input || w.initial == Some(Initial::Exact) => {}
                _ => {
                    return Err(format!(
                        "{at} initially depends on \"{d}\", which is neither an input nor an exact variable"
                    ))
                }
            }
        }
    }
    Ok(())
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
            e_n.check(0.0).unwrap_err(),
            "e_n = 0 is out of range: allowed (0, 0.75]"
        );
        assert!(e_n.check(0.76).is_err());
        assert!(e_n.check(f64::NAN).unwrap_err().contains("e_n = NaN"));
        let n = Variable::integer("n").parameter(1.0).range(0.0, 3.0);
        assert!(n.check(1.5).is_err());
        let b = Variable::boolean("b").parameter(1.0);
        assert!(b.check(0.0).is_ok() && b.check(1.0).is_ok() && b.check(0.5).is_err());
    }

    #[test]
    fn table_errors() {
        let no_source = [Variable::real("p", "W").parameter(1.0).describe("p")];
        assert!(check_table(&no_source)
            .unwrap_err()
            .contains("has no source"));
        let bad_unit = [Variable::real("x", "furlong").input(0.0).describe("x")];
        assert!(check_table(&bad_unit).unwrap_err().contains("furlong"));
        let bad_dep = [Variable::real("y", "1")
            .output(&["nope"], &[])
            .describe("y")];
        assert!(check_table(&bad_dep).unwrap_err().contains("\"nope\""));
        let bad_start = [Variable::real("u", "1")
            .input(2.0)
            .range(0.0, 1.0)
            .describe("u")];
        assert!(check_table(&bad_start).unwrap_err().contains("start value"));
        // A Boolean input or output is discrete, never continuous.
        let flags = [
            Variable::boolean("b").input(0.0).describe("b"),
            Variable::integer("g").output(&["b"], &["b"]).describe("g"),
        ];
        assert!(flags.iter().all(|v| v.variability == Variability::Discrete));
        check_table(&flags).unwrap();
        let mut continuous_flag = Variable::boolean("c").input(0.0).describe("c");
        continuous_flag.variability = Variability::Continuous;
        let e = check_table(&[continuous_flag]).unwrap_err();
        assert!(e.contains("not a legal FMI 2.0 combination"), "{e}");
    }
}
