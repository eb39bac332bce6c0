//! The time grid of a run: start, stop, communication step and output interval, with
//! FMPy's rules for the defaults, and the checks that the grid can be stepped.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::fmu::Fmu;

/// The time grid of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    /// The communication step size.
    pub step: f64,
    /// A multiple of `step`; `None` records every step.
    pub output_interval: Option<f64>,
    /// Passed to `fmi2SetupExperiment`.
    pub tolerance: Option<f64>,
}

impl Experiment {
    pub fn new(start: f64, stop: f64, step: f64) -> Experiment {
        Experiment {
            start,
            stop,
            step,
            output_interval: None,
            tolerance: None,
        }
    }

    /// The FMU's `DefaultExperiment`, each value overridable, completed as FMPy 0.3's
    /// `simulate_fmu` does for a Co-Simulation FMU (`fmpy/simulation.py`), so that the
    /// same options give the same grid in both:
    ///
    /// - start: `startTime`, else 0; stop: `stopTime`, else start + 1;
    /// - the communication step (FMPy's `output_interval`): the DefaultExperiment
    ///   `stepSize`, doubled while it makes more than 1000 steps; without a `stepSize`,
    ///   `auto_interval(stop − start)` of `fmpy/util.py` (see [`auto_interval`]).
    ///
    /// (FMPy's own `step_size` option is for its Model Exchange solvers only.)
    pub fn from_default(
        fmu: &Fmu,
        start: Option<f64>,
        stop: Option<f64>,
        step: Option<f64>,
    ) -> Experiment {
        let default = fmu
            .model_description()
            .default_experiment
            .unwrap_or_default();
        let start = start.or(default.start_time).unwrap_or(0.0);
        let stop = stop.or(default.stop_time).unwrap_or(start + 1.0);
        let step = step.unwrap_or_else(|| default_step(start, stop, default.step_size));
        Experiment {
            start,
            stop,
            step,
            output_interval: None,
            tolerance: default.tolerance,
        }
    }

    /// [`Experiment::from_default`] with an output interval, as FMPy's `simulate_fmu` reads its
    /// options for a Co-Simulation FMU. There `output_interval` *is* the communication step.
    /// With only an output interval given, the FMU is stepped at that interval (rather than at
    /// the default step and sampled). With both, `step` is the communication step and the output
    /// interval a multiple of it.
    pub fn from_options(
        fmu: &Fmu,
        start: Option<f64>,
        stop: Option<f64>,
        step: Option<f64>,
        output_interval: Option<f64>,
    ) -> Experiment {
        Experiment {
            output_interval,
            ..Experiment::from_default(fmu, start, stop, step.or(output_interval))
        }
    }
}

/// FMPy's default communication step from `start` to `stop` given the
/// DefaultExperiment `stepSize` (`simulate_fmu`: `while (stop_time - start_time) /
/// output_interval > 1000: output_interval *= 2`, else `auto_interval`).
pub(super) fn default_step(start: f64, stop: f64, step_size: Option<f64>) -> f64 {
    let total = stop - start;
    match step_size {
        Some(mut h) if h > 0.0 && h.is_finite() => {
            while total / h > 1000.0 {
                h *= 2.0;
            }
            h
        }
        // FMPy would fail on a zero interval (log10(0)); any positive step then
        // makes the one row at the start time.
        _ if total <= 0.0 => 1.0,
        _ => auto_interval(total),
    }
}

/// FMPy's `fmpy.util.auto_interval(t)`: "a nice interval that divides t into 500 - 1000
/// steps". That is `h = 10^(round(log10 t) − 3)`. It is then scaled by 5, 4, 2, 1/5, 1/4 or
/// 1/2 by the number of samples `t / h` (numpy rounds half to even).
pub fn auto_interval(t: f64) -> f64 {
    let h = 10f64.powf(t.log10().round_ties_even() - 3.0);
    let n = t / h;
    if n >= 2500.0 {
        h * 5.0
    } else if n >= 2000.0 {
        h * 4.0
    } else if n >= 1000.0 {
        h * 2.0
    } else if n <= 200.0 {
        h / 5.0
    } else if n <= 250.0 {
        h / 4.0
    } else if n <= 500.0 {
        h / 2.0
    } else {
        h
    }
}

/// The number of communication steps, and whether the last one is shorter.
pub(super) fn check_grid(members: &[(String, Arc<Fmu>)], e: &Experiment) -> Result<(u64, bool)> {
    let bad = |reason: String| Err(Error::Setup(reason));
    if !(e.start.is_finite() && e.stop.is_finite() && e.stop >= e.start) {
        return bad(format!(
            "the stop time {} must be at or after the start time {}",
            e.stop, e.start
        ));
    }
    if !(e.step.is_finite() && e.step > 0.0) {
        return bad(format!(
            "the step size {} must be a positive number",
            e.step
        ));
    }
    let ratio = (e.stop - e.start) / e.step;
    if ratio > 1e12 {
        return bad(format!(
            "the step size {} makes {ratio} steps from {} to {}; that is more than 10^12",
            e.step, e.start, e.stop
        ));
    }
    let whole = ratio.round();
    if (ratio - whole).abs() <= 1e-9 * ratio.max(1.0) {
        return Ok((whole as u64, false));
    }
    if let Some((name, fmu)) = members
        .iter()
        .find(|(_, f)| !f.co_simulation().variable_step())
    {
        return bad(format!(
            "the step size {} does not divide the interval from {} to {} ({ratio} steps), and instance \"{name}\" ({}) cannot shorten the last step: its canHandleVariableCommunicationStepSize is not true. Choose a step size that divides the interval",
            e.step,
            e.start,
            e.stop,
            fmu.path().display()
        ));
    }
    Ok((ratio.floor() as u64 + 1, true))
}

/// How many steps make one output interval.
pub(super) fn steps_per_output(e: &Experiment) -> Result<u64> {
    let Some(interval) = e.output_interval else {
        return Ok(1);
    };
    let k = interval / e.step;
    let whole = k.round();
    if !(whole >= 1.0 && (k - whole).abs() <= 1e-9 * k) {
        return Err(Error::Setup(format!(
            "the output interval {interval} must be a whole multiple of the step size {}",
            e.step
        )));
    }
    Ok(whole as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_steps_are_fmpys() {
        // fmpy.util.auto_interval, worked by hand: 10^(round(log10 t) − 3), scaled.
        assert_eq!(auto_interval(1.0), 0.002);
        assert_eq!(auto_interval(5.0), 0.005);
        assert_eq!(auto_interval(30.0), 0.05);
        assert_eq!(auto_interval(100.0), 0.2);
        // The DefaultExperiment stepSize, doubled while there are more than 1000 steps.
        assert_eq!(default_step(0.0, 10.0, Some(0.01)), 0.01);
        assert_eq!(default_step(0.0, 30.0, Some(0.01)), 0.04);
        assert_eq!(default_step(10.0, 40.0, Some(0.01)), 0.04);
        assert_eq!(default_step(0.0, 300.0, Some(0.1)), 0.4);
        assert_eq!(default_step(0.0, 30.0, None), 0.05);
    }

    #[test]
    fn output_interval_must_be_a_multiple() {
        let mut e = Experiment::new(0.0, 1.0, 0.1);
        assert_eq!(steps_per_output(&e).unwrap(), 1);
        e.output_interval = Some(0.3);
        assert_eq!(steps_per_output(&e).unwrap(), 3);
        e.output_interval = Some(0.25);
        assert!(steps_per_output(&e)
            .unwrap_err()
            .to_string()
            .contains("multiple"));
        assert_eq!(check_grid(&[], &e).unwrap(), (10, false));
        let e = Experiment::new(0.0, 1.0, 0.3);
        assert_eq!(
            check_grid(&[], &e).unwrap(),
            (4, true),
            "no members: nobody refuses"
        );
        assert!(check_grid(&[], &Experiment::new(1.0, 0.0, 0.1)).is_err());
        assert!(check_grid(&[], &Experiment::new(0.0, 1.0, 0.0)).is_err());
    }
}
