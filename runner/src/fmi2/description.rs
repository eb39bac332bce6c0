//! An FMI 2.0 `modelDescription.xml` (`fmi2::md`) as the neutral
//! [`crate::model::ModelDescription`].

use ::fmi2::md::{self, ScalarVariable};
use ::fmi2::rules::{may_set, CsState};

use crate::error::FmiVersion;
use crate::model::{
    Causality, CoSimulation, DefaultExperiment, Initial, ModelDescription, Output, Settable,
    VarType, Variability, Variable,
};

/// Reads an FMI 2.0 description (the caller has checked `fmiVersion`).
pub fn read(xml: &str) -> Result<ModelDescription, md::Error> {
    md::ModelDescription::from_xml(xml).map(convert)
}

/// The neutral description of `md` (taken apart: its strings move over).
pub fn convert(md: md::ModelDescription) -> ModelDescription {
    let outputs = md
        .outputs()
        .iter()
        .map(|o| Output {
            variable: (o.index as usize).saturating_sub(1),
            dependencies: match o.dependency_indices() {
                // An index 0 names no variable and so no dependency.
                Some(Ok(deps)) => Some(
                    deps.into_iter()
                        .filter(|&d| d >= 1)
                        .map(|d| d as usize - 1)
                        .collect(),
                ),
                None | Some(Err(_)) => None,
            },
        })
        .collect();
    ModelDescription {
        version: FmiVersion::Fmi2,
        fmi_version: md.fmi_version,
        model_name: md.model_name,
        guid: md.guid,
        description: md.description,
        generation_tool: md.generation_tool,
        generation_date_and_time: md.generation_date_and_time,
        co_simulation: md.co_simulation.map(|cs| CoSimulation {
            model_identifier: cs.model_identifier,
            needs_execution_tool: cs.needs_execution_tool,
            can_handle_variable_communication_step_size: cs
                .can_handle_variable_communication_step_size,
            can_interpolate_inputs: cs.can_interpolate_inputs,
            can_be_instantiated_only_once_per_process: cs.can_be_instantiated_only_once_per_process,
            can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
            can_serialize_fmu_state: cs.can_serialize_fmu_state,
            provides_directional_derivative: cs.provides_directional_derivative,
        }),
        model_exchange: md.model_exchange.map(|me| me.model_identifier),
        default_experiment: md.default_experiment.as_ref().map(|d| DefaultExperiment {
            start_time: d.start_time,
            stop_time: d.stop_time,
            tolerance: d.tolerance,
            step_size: d.step_size,
        }),
        log_categories: md
            .log_categories
            .into_iter()
            .flat_map(|l| l.categories)
            .map(|c| c.name)
            .collect(),
        variables: md
            .model_variables
            .variables
            .into_iter()
            .map(variable)
            .collect(),
        outputs,
    }
}

fn variable(mut v: ScalarVariable) -> Variable {
    // ModelDescription::from_xml refuses variables without a type element.
    let ty = v.var_type().unwrap_or(md::VarType::Real);
    let (var_type, type_name) = match ty {
        md::VarType::Real => (VarType::Float64, "Real"),
        md::VarType::Integer => (VarType::Int32, "Integer"),
        md::VarType::Enumeration => (VarType::Int32, "Enumeration"),
        md::VarType::Boolean => (VarType::Boolean, "Boolean"),
        md::VarType::String => (VarType::String, "String"),
    };
    let (c, va, i) = (v.causality(), v.variability(), v.initial());
    let allowed = |state| may_set(state, c, va, i).allowed();
    let start = v.start_text();
    let unit = v.real.as_mut().and_then(|r| r.unit.take());
    Variable {
        name: v.name,
        value_reference: v.value_reference,
        var_type,
        type_name,
        causality: causality(c),
        variability: variability(va),
        initial: i.map(initial),
        start,
        description: v.description,
        unit,
        dimensions: Vec::new(),
        settable: Settable {
            instantiated: allowed(CsState::Instantiated),
            initialization_mode: allowed(CsState::InitializationMode),
            stepping: allowed(CsState::StepComplete),
        },
    }
}

fn causality(c: md::Causality) -> Causality {
    match c {
        md::Causality::Parameter => Causality::Parameter,
        md::Causality::CalculatedParameter => Causality::CalculatedParameter,
        md::Causality::Input => Causality::Input,
        md::Causality::Output => Causality::Output,
        md::Causality::Local => Causality::Local,
        md::Causality::Independent => Causality::Independent,
    }
}

fn variability(v: md::Variability) -> Variability {
    match v {
        md::Variability::Constant => Variability::Constant,
        md::Variability::Fixed => Variability::Fixed,
        md::Variability::Tunable => Variability::Tunable,
        md::Variability::Discrete => Variability::Discrete,
        md::Variability::Continuous => Variability::Continuous,
    }
}

fn initial(i: md::Initial) -> Initial {
    match i {
        md::Initial::Exact => Initial::Exact,
        md::Initial::Approx => Initial::Approx,
        md::Initial::Calculated => Initial::Calculated,
    }
}
