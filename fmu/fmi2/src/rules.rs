//! Which variables may be set in which state of the Co-Simulation state machine: the
//! one table that the export kit (which refuses a set) and the runner (which chooses
//! when to set a start value) both read.
//!
//! FMI 2.0.4, section 4.2.4, the table of allowed function calls, footnotes to
//! `fmi2SetXXX`:
//! - *instantiated*: "for a variable with variability ≠ constant that has
//!   initial = exact or approx";
//! - *initializationMode*: "for a variable with variability ≠ constant that has
//!   initial = exact, or causality = input";
//! - *stepComplete*: "for a variable with causality = input or (causality = parameter
//!   and variability = tunable)";
//! - in every other state, no variable.
//!
//! One case is outside the standard yet common: FMPy's `simulate_fmu` sets the start
//! values of inputs right after instantiation (its `settable_in_instantiated` includes
//! `causality == 'input'`), although an input has no `initial` and the footnote does not
//! cover it. An FMU that refused it would fail in FMPy, so the table marks it
//! [`Permission::Tolerated`]: an exporter accepts it, an importer does not do it.

use crate::md::{Causality, Initial, Variability};

/// The states of the FMI 2.0 Co-Simulation state machine (section 4.2.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CsState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

/// Whether a variable may be set in a state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Permission {
    /// The standard allows it.
    Allowed,
    /// The standard does not say so, but importers do it (see the module docs):
    /// accepted by an FMU, never done by an importer.
    Tolerated,
    Forbidden,
}

impl Permission {
    /// What an FMU accepts.
    pub const fn accepted(self) -> bool {
        matches!(self, Permission::Allowed | Permission::Tolerated)
    }

    /// What an importer does.
    pub const fn allowed(self) -> bool {
        matches!(self, Permission::Allowed)
    }
}

/// Whether `fmi2SetXXX` may set a variable of this causality, variability and
/// effective `initial` (defaults applied, see [`crate::md::default_initial`]) in `state`.
pub const fn may_set(
    state: CsState,
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
) -> Permission {
    let not_constant = !matches!(variability, Variability::Constant);
    let input = matches!(causality, Causality::Input);
    let yes = match state {
        CsState::Instantiated => {
            if input {
                return Permission::Tolerated;
            }
            not_constant && matches!(initial, Some(Initial::Exact | Initial::Approx))
        }
        CsState::InitializationMode => {
            input || (not_constant && matches!(initial, Some(Initial::Exact)))
        }
        CsState::StepComplete => {
            input
                || (matches!(causality, Causality::Parameter)
                    && matches!(variability, Variability::Tunable))
        }
        _ => false,
    };
    if yes {
        Permission::Allowed
    } else {
        Permission::Forbidden
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::md::is_legal;
    use Causality as C;
    use Initial as I;
    use Permission::{Allowed as A, Forbidden as F, Tolerated as T};
    use Variability as V;

    /// Every legal combination of FMI 2.0 section 2.2.7, with the permission in
    /// instantiated, initializationMode and stepComplete. The permissions are read off
    /// the footnotes of section 4.2.4 one row at a time, not computed from `may_set`'s
    /// conditions.
    #[rustfmt::skip]
    const STANDARD: &[(Causality, Variability, Option<Initial>, [Permission; 3])] = &[
        (C::Parameter, V::Fixed, Some(I::Exact), [A, A, F]),
        (C::Parameter, V::Tunable, Some(I::Exact), [A, A, A]),
        (C::CalculatedParameter, V::Fixed, Some(I::Calculated), [F, F, F]),
        (C::CalculatedParameter, V::Fixed, Some(I::Approx), [A, F, F]),
        (C::CalculatedParameter, V::Tunable, Some(I::Calculated), [F, F, F]),
        (C::CalculatedParameter, V::Tunable, Some(I::Approx), [A, F, F]),
        (C::Input, V::Discrete, None, [T, A, A]),
        (C::Input, V::Continuous, None, [T, A, A]),
        (C::Output, V::Constant, Some(I::Exact), [F, F, F]),
        (C::Output, V::Discrete, Some(I::Calculated), [F, F, F]),
        (C::Output, V::Discrete, Some(I::Exact), [A, A, F]),
        (C::Output, V::Discrete, Some(I::Approx), [A, F, F]),
        (C::Output, V::Continuous, Some(I::Calculated), [F, F, F]),
        (C::Output, V::Continuous, Some(I::Exact), [A, A, F]),
        (C::Output, V::Continuous, Some(I::Approx), [A, F, F]),
        (C::Local, V::Constant, Some(I::Exact), [F, F, F]),
        (C::Local, V::Fixed, Some(I::Calculated), [F, F, F]),
        (C::Local, V::Fixed, Some(I::Approx), [A, F, F]),
        (C::Local, V::Tunable, Some(I::Calculated), [F, F, F]),
        (C::Local, V::Tunable, Some(I::Approx), [A, F, F]),
        (C::Local, V::Discrete, Some(I::Calculated), [F, F, F]),
        (C::Local, V::Discrete, Some(I::Exact), [A, A, F]),
        (C::Local, V::Discrete, Some(I::Approx), [A, F, F]),
        (C::Local, V::Continuous, Some(I::Calculated), [F, F, F]),
        (C::Local, V::Continuous, Some(I::Exact), [A, A, F]),
        (C::Local, V::Continuous, Some(I::Approx), [A, F, F]),
        (C::Independent, V::Continuous, None, [F, F, F]),
    ];

    const CAUSALITIES: [Causality; 6] = [
        C::Parameter,
        C::CalculatedParameter,
        C::Input,
        C::Output,
        C::Local,
        C::Independent,
    ];
    const VARIABILITIES: [Variability; 5] = [
        V::Constant,
        V::Fixed,
        V::Tunable,
        V::Discrete,
        V::Continuous,
    ];
    const INITIALS: [Option<Initial>; 4] =
        [None, Some(I::Exact), Some(I::Approx), Some(I::Calculated)];

    #[test]
    fn the_table_lists_exactly_the_legal_combinations() {
        for c in CAUSALITIES {
            for v in VARIABILITIES {
                for i in INITIALS {
                    let listed = STANDARD.iter().any(|r| (r.0, r.1, r.2) == (c, v, i));
                    assert_eq!(listed, is_legal(c, v, i, true), "{c:?} {v:?} {i:?}");
                }
            }
        }
    }

    #[test]
    fn may_set_follows_the_standard_table() {
        let states = [
            CsState::Instantiated,
            CsState::InitializationMode,
            CsState::StepComplete,
        ];
        for &(c, v, i, expected) in STANDARD {
            for (state, want) in states.into_iter().zip(expected) {
                assert_eq!(
                    may_set(state, c, v, i),
                    want,
                    "{state:?}: {c:?} {v:?} {i:?}"
                );
            }
        }
    }

    #[test]
    fn nothing_is_set_outside_the_three_states() {
        for state in [
            CsState::StepInProgress,
            CsState::StepFailed,
            CsState::StepCanceled,
            CsState::Terminated,
            CsState::Error,
            CsState::Fatal,
        ] {
            for &(c, v, i, _) in STANDARD {
                assert_eq!(may_set(state, c, v, i), F, "{state:?}: {c:?} {v:?} {i:?}");
            }
        }
    }

    /// What the predicates say of each permission. That the runner indeed never
    /// uses a tolerance (never sets an input right after instantiation) is checked
    /// end to end, in tests/tests/runner_engine.rs.
    #[test]
    fn permission_predicates() {
        assert!(T.accepted() && !T.allowed());
        assert!(A.accepted() && A.allowed());
        assert!(!F.accepted() && !F.allowed());
    }
}
