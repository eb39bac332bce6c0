//! An FMI 3.0 `modelDescription.xml` (`fmi3::md`) as the neutral
//! [`crate::model::ModelDescription`].

use std::collections::HashMap;

use ::fmi3::md::{self, ModelVariable};

use crate::error::FmiVersion;
use crate::model::{
    Causality, CoSimulation, DefaultExperiment, Initial, ModelDescription, Output, Settable,
    VarType, Variability, Variable,
};

/// Reads an FMI 3.0 description (the caller has checked `fmiVersion`).
pub fn read(xml: &str) -> Result<ModelDescription, md::Error> {
    md::ModelDescription::from_xml(xml).map(|md| convert(&md))
}

/// The neutral description of `md`.
pub fn convert(md: &md::ModelDescription) -> ModelDescription {
    let variables = &md.model_variables.variables;
    // FMI 3.0 names variables in <ModelStructure> by value reference, unique per FMU.
    let index: HashMap<u32, usize> = variables
        .iter()
        .enumerate()
        .map(|(i, v)| (v.value_reference(), i))
        .rev()
        .collect();
    ModelDescription {
        version: FmiVersion::Fmi3,
        fmi_version: md.fmi_version.clone(),
        model_name: md.model_name.clone(),
        guid: md.instantiation_token.clone(),
        description: md.description.clone(),
        generation_tool: md.generation_tool.clone(),
        generation_date_and_time: md.generation_date_and_time.clone(),
        co_simulation: md.co_simulation.as_ref().map(|cs| CoSimulation {
            model_identifier: cs.model_identifier.clone(),
            needs_execution_tool: cs.needs_execution_tool,
            can_handle_variable_communication_step_size: cs
                .can_handle_variable_communication_step_size,
            // FMI 3.0 has recommendedIntermediateInputSmoothness instead.
            can_interpolate_inputs: None,
            can_be_instantiated_only_once_per_process: cs.can_be_instantiated_only_once_per_process,
            can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
            can_serialize_fmu_state: cs.can_serialize_fmu_state,
            provides_directional_derivative: cs.provides_directional_derivatives,
        }),
        model_exchange: md
            .model_exchange
            .as_ref()
            .map(|me| me.model_identifier.clone()),
        default_experiment: md.default_experiment.as_ref().map(|d| DefaultExperiment {
            start_time: d.start_time,
            stop_time: d.stop_time,
            tolerance: d.tolerance,
            step_size: d.step_size,
        }),
        log_categories: md
            .log_categories
            .iter()
            .flat_map(|l| &l.categories)
            .map(|c| c.name.clone())
            .collect(),
        variables: variables.iter().map(variable).collect(),
        outputs: md
            .model_structure
            .outputs
            .iter()
            // An output whose value reference names no variable is left out.
            .filter_map(|o| {
                Some(Output {
                    variable: *index.get(&o.value_reference)?,
                    dependencies: match o.dependency_refs() {
                        // A reference that names no variable names no dependency.
                        Some(Ok(refs)) => {
                            Some(refs.iter().filter_map(|r| index.get(r).copied()).collect())
                        }
                        None | Some(Err(_)) => None,
                    },
                })
            })
            .collect(),
    }
}

fn type_of(ty: md::VarType) -> (VarType, &'static str) {
    use md::VarType as T;
    match ty {
        T::Float64 => (VarType::Float64, "Float64"),
        T::Int32 => (VarType::Int32, "Int32"),
        T::Int64 => (VarType::Int64, "Int64"),
        // fmi3GetInt64 and fmi3SetInt64 carry enumerations.
        T::Enumeration => (VarType::Int64, "Enumeration"),
        T::Boolean => (VarType::Boolean, "Boolean"),
        T::String => (VarType::String, "String"),
        T::Float32 => (VarType::Unsupported, "Float32"),
        T::Int8 => (VarType::Unsupported, "Int8"),
        T::UInt8 => (VarType::Unsupported, "UInt8"),
        T::Int16 => (VarType::Unsupported, "Int16"),
        T::UInt16 => (VarType::Unsupported, "UInt16"),
        T::UInt32 => (VarType::Unsupported, "UInt32"),
        T::UInt64 => (VarType::Unsupported, "UInt64"),
        T::Binary => (VarType::Unsupported, "Binary"),
        T::Clock => (VarType::Unsupported, "Clock"),
    }
}

fn variable(mv: &ModelVariable) -> Variable {
    let v = mv.variable();
    let (var_type, type_name) = type_of(mv.var_type());
    let (c, va, i) = (
        causality(v.causality()),
        variability(mv.variability()),
        mv.initial().map(initial),
    );
    let starts = mv.start_values();
    Variable {
        name: v.name.clone(),
        value_reference: v.value_reference,
        var_type,
        type_name,
        causality: c,
        variability: va,
        initial: i,
        start: (!starts.is_empty()).then(|| starts.join(" ")),
        description: v.description.clone(),
        unit: v.unit.clone(),
        dimensions: v.dimensions.iter().map(|d| d.start).collect(),
        settable: settable(c, va, i),
    }
}

/// When FMI 3.0 lets an importer set a variable in a Co-Simulation instance (the table of
/// `fmi3Set{VariableType}`):
/// - in Instantiated, "variables with variability ≠ constant that have initial = exact or
///   approx";
/// - in Initialization Mode, those with initial = exact, and inputs;
/// - in Step Mode, inputs and tunable parameters.
///
/// A structural parameter otherwise changes only in Configuration Mode, which the runner
/// does not enter.
fn settable(c: Causality, v: Variability, i: Option<Initial>) -> Settable {
    let not_constant = v != Variability::Constant;
    let structural = c == Causality::StructuralParameter;
    let input = c == Causality::Input;
    Settable {
        instantiated: not_constant && matches!(i, Some(Initial::Exact | Initial::Approx)),
        initialization_mode: input || (not_constant && !structural && i == Some(Initial::Exact)),
        stepping: input || (c == Causality::Parameter && v == Variability::Tunable),
    }
}

fn causality(c: md::Causality) -> Causality {
    match c {
        md::Causality::Parameter => Causality::Parameter,
        md::Causality::CalculatedParameter => Causality::CalculatedParameter,
        md::Causality::StructuralParameter => Causality::StructuralParameter,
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

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{t}">
  <CoSimulation modelIdentifier="M" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.5"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="4" causality="input" start="1"/>
    <Int32 name="n" valueReference="5" causality="parameter" variability="tunable" start="3"/>
    <Enumeration name="e" valueReference="6" declaredType="E" causality="parameter" variability="fixed" start="2"/>
    <Float64 name="y" valueReference="7" causality="output"/>
    <Float64 name="x" valueReference="8" causality="output" start="1 2 3"><Dimension start="3"/></Float64>
    <UInt8 name="b" valueReference="9" causality="output"/>
    <Boolean name="on" valueReference="10" causality="local" start="true"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="7" dependencies="4 5"/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9"/>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn converts_types_roles_and_structure() {
        let md = read(XML).unwrap();
        assert_eq!(md.version, FmiVersion::Fmi3);
        assert_eq!(md.guid, "{t}");
        assert!(md.co_simulation.as_ref().unwrap().variable_step());
        let v = |name: &str| md.variable(name).unwrap();
        assert_eq!(
            (v("u").var_type, v("u").type_name),
            (VarType::Float64, "Float64")
        );
        assert_eq!(v("n").var_type, VarType::Int32);
        assert_eq!(
            (v("e").var_type, v("e").type_name),
            (VarType::Int64, "Enumeration")
        );
        assert_eq!(
            (v("b").var_type, v("b").type_name),
            (VarType::Unsupported, "UInt8")
        );
        assert_eq!(v("x").dimensions, [Some(3)]);
        assert_eq!(v("x").start.as_deref(), Some("1 2 3"));
        assert_eq!(v("on").start.as_deref(), Some("true"));
        // Inputs in initialization mode and steps, tunable parameters in every
        // state, fixed ones before steps, outputs never.
        let s = |name: &str| {
            let s = v(name).settable;
            [s.instantiated, s.initialization_mode, s.stepping]
        };
        assert_eq!(s("u")[1..], [true, true]);
        assert_eq!(s("n"), [true, true, true]);
        assert_eq!(s("e"), [true, true, false]);
        assert_eq!(s("y"), [false, false, false]);
        // Dependencies by value reference become variable indices.
        let outputs = md.outputs();
        assert_eq!(outputs.len(), 3);
        assert_eq!(outputs[0].variable, 4);
        assert_eq!(outputs[0].dependencies.as_deref(), Some(&[1, 2][..]));
        assert_eq!(outputs[1].dependencies.as_deref(), Some(&[][..]));
        assert_eq!(outputs[2].dependencies, None);
    }
}
