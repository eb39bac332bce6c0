//! The FMI 3.0 `modelDescription.xml` of a model, from the same table as the FMI 2.0
//! one, and its instantiation token (the same hash scheme as the GUID).
//!
//! What differs from FMI 2.0:
//! - each variable is an element of its type (Real → `Float64`, Integer → `Int32`, Boolean,
//!   String with a `<Start>` child);
//! - the value references stay the table rows, as in the FMI 2.0 description, and are
//!   unique across all variables as FMI 3.0 requires;
//! - a variable `time` (causality independent) follows them, with the value reference after
//!   the last row;
//! - `<ModelStructure>` names variables by value reference;
//! - inputs have `initial` exact by default.

use crate::error::DescriptionError;
use crate::{Kind, Model, LOG_CATEGORIES};
use fmi2::md::{Causality as C2, Initial as I2, Variability as V2};
use fmi3::md::{self, format_f64, ModelDescription, ModelVariable, Unknown, VarType};

/// The name of the independent variable of every FMI 3.0 description.
pub const TIME_NAME: &str = "time";

/// The value reference of `time`: the one after the last row of the table.
pub const fn time_reference<M: Model>() -> u32 {
    M::VARIABLES.len() as u32
}

const fn causality(c: C2) -> md::Causality {
    match c {
        C2::Parameter => md::Causality::Parameter,
        C2::CalculatedParameter => md::Causality::CalculatedParameter,
        C2::Input => md::Causality::Input,
        C2::Output => md::Causality::Output,
        C2::Local => md::Causality::Local,
        C2::Independent => md::Causality::Independent,
    }
}

const fn variability(v: V2) -> md::Variability {
    match v {
        V2::Constant => md::Variability::Constant,
        V2::Fixed => md::Variability::Fixed,
        V2::Tunable => md::Variability::Tunable,
        V2::Discrete => md::Variability::Discrete,
        V2::Continuous => md::Variability::Continuous,
    }
}

const fn initial(i: I2) -> md::Initial {
    match i {
        I2::Exact => md::Initial::Exact,
        I2::Approx => md::Initial::Approx,
        I2::Calculated => md::Initial::Calculated,
    }
}

/// A list of value references (table rows) as the `dependencies` attribute.
fn references(rows: &[usize]) -> String {
    rows.iter()
        .map(|r| r.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The FMI 2.0 log category descriptions name fmi2 statuses; here the fmi3 ones.
fn category_description(d: &str) -> String {
    d.replace("fmi2", "fmi3")
}

fn description_without_token<M: Model>() -> Result<ModelDescription, DescriptionError> {
    let table = M::VARIABLES;
    crate::check_table(table).map_err(|source| DescriptionError::Table {
        model: M::INFO.model_identifier,
        source,
    })?;
    if table.iter().any(|v| v.name == TIME_NAME) {
        return Err(DescriptionError::ReservedName {
            model: M::INFO.model_identifier,
            name: TIME_NAME,
        });
    }
    let info = M::INFO;

    // `s` for time, then every unit of the table.
    let mut units: Vec<&str> = std::iter::once("s")
        .chain(table.iter().filter_map(|v| v.unit))
        .collect();
    units.sort_unstable();
    units.dedup();

    let time = ModelVariable::Float64(md::Variable {
        name: TIME_NAME.into(),
        value_reference: time_reference::<M>(),
        description: Some("Simulation time".into()),
        causality: Some(md::Causality::Independent),
        variability: Some(md::Variability::Continuous),
        unit: Some("s".into()),
        ..Default::default()
    });
    let mut variables = vec![time];
    for (i, v) in table.iter().enumerate() {
        let c = causality(v.causality);
        let var = variability(v.variability);
        let mut mv = md::Variable {
            name: v.name.into(),
            value_reference: i as u32,
            description: Some(v.full_description()),
            causality: Some(c),
            variability: Some(var),
            // Written only where it is not FMI 3.0's default for the pair (inputs
            // have none in the table and are exact by default).
            initial: v
                .initial
                .map(initial)
                .filter(|&i| md::default_initial(c, var) != Some(i)),
            ..Default::default()
        };
        let ty = match v.kind {
            Kind::Real => {
                mv.unit = v.unit.map(Into::into);
                mv.min = v.min.map(format_f64);
                mv.max = v.max.map(format_f64);
                mv.start = v.start.map(format_f64);
                VarType::Float64
            }
            Kind::Integer => {
                mv.min = v.min.map(|x| (x as i32).to_string());
                mv.max = v.max.map(|x| (x as i32).to_string());
                mv.start = v.start.map(|x| (x as i32).to_string());
                VarType::Int32
            }
            Kind::Boolean => {
                mv.start = v.start.map(|x| (x != 0.0).to_string());
                VarType::Boolean
            }
            Kind::String => {
                mv.starts = v
                    .start_str
                    .map(|s| md::Start { value: s.into() })
                    .into_iter()
                    .collect();
                VarType::String
            }
        };
        variables.push(ModelVariable::new(ty, mv));
    }

    let outputs = table
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == C2::Output)
        .map(|(i, v)| Unknown {
            value_reference: i as u32,
            dependencies: Some(references(&crate::description::rows(v.depends_on))),
            dependencies_kind: None,
        })
        .collect();
    // As in FMI 2.0: outputs with initial approx/calculated and calculated
    // parameters, in table order.
    let initial_unknowns = table
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            (v.causality == C2::Output && matches!(v.initial, Some(I2::Approx | I2::Calculated)))
                || v.causality == C2::CalculatedParameter
        })
        .map(|(i, v)| Unknown {
            value_reference: i as u32,
            dependencies: Some(references(&crate::description::initial_rows(
                table,
                v.initial_depends_on,
            ))),
            dependencies_kind: None,
        })
        .collect();

    Ok(ModelDescription {
        fmi_version: "3.0".into(),
        model_name: info.model_name.into(),
        instantiation_token: String::new(),
        description: Some(info.description.into()),
        version: Some(info.version.into()),
        generation_tool: Some(concat!("fmu-export ", env!("CARGO_PKG_VERSION")).into()),
        variable_naming_convention: Some("flat".into()),
        co_simulation: Some(md::CoSimulation {
            model_identifier: info.model_identifier.into(),
            can_handle_variable_communication_step_size: Some(true),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            // Only to end a run within a step (a model's record ends), and only
            // where the importer allowed it: see the crate's README.
            might_return_early_from_do_step: Some(true),
            has_event_mode: Some(false),
            provides_intermediate_update: Some(false),
            ..Default::default()
        }),
        unit_definitions: Some(md::UnitDefinitions {
            units: units
                .iter()
                .map(|u| md::Unit {
                    name: (*u).into(),
                    base_unit: base_unit(u),
                    display_units: Vec::new(),
                })
                .collect(),
        }),
        log_categories: Some(md::LogCategories {
            categories: LOG_CATEGORIES
                .iter()
                .map(|(name, description)| md::Category {
                    name: (*name).into(),
                    description: Some(category_description(description)),
                })
                .collect(),
        }),
        default_experiment: Some(md::DefaultExperiment {
            start_time: Some(info.start_time),
            stop_time: Some(info.stop_time),
            tolerance: None,
            step_size: Some(info.step_size),
        }),
        model_variables: md::ModelVariables { variables },
        model_structure: md::ModelStructure {
            outputs,
            initial_unknowns,
            ..Default::default()
        },
        ..Default::default()
    })
}

/// The SI exponents of a unit of the kit's table ([`crate::UNITS`]), or of `s`.
fn base_unit(name: &str) -> Option<md::BaseUnit> {
    if name == "s" && crate::unit(name).is_none() {
        return Some(md::BaseUnit {
            s: Some(1),
            ..Default::default()
        });
    }
    crate::unit(name).map(|b| md::BaseUnit {
        kg: b.kg,
        m: b.m,
        s: b.s,
        a: b.a,
        k: b.k,
        mol: b.mol,
        cd: b.cd,
        rad: b.rad,
        factor: b.factor,
        offset: b.offset,
    })
}

/// The instantiation token: the SHA-256 of the FMI 3.0 description written without
/// a token, as `{8-4-4-4-12}` hex (the GUID's scheme). Any change of the table
/// changes it.
pub fn instantiation_token<M: Model>() -> Result<String, DescriptionError> {
    Ok(crate::description::hash_token(
        &description_without_token::<M>()?.to_xml()?,
    ))
}

/// The complete FMI 3.0 model description of `M`.
pub fn model_description3<M: Model>() -> Result<ModelDescription, DescriptionError> {
    let mut md = description_without_token::<M>()?;
    md.instantiation_token = instantiation_token::<M>()?;
    Ok(md)
}

pub fn model_description3_xml<M: Model>() -> Result<String, DescriptionError> {
    Ok(model_description3::<M>()?.to_xml()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Env, Initially, ModelError, ModelInfo, Values, Var, Variable};

    static TABLE: [Variable; 6] = [
        Variable::real("u", "1")
            .input(0.5)
            .range(0.0, 1.0)
            .describe("input"),
        Variable::real("k", "1/s")
            .tunable(2.0)
            .range(0.0, 10.0)
            .describe("gain")
            .source("typical value: test"),
        Variable::integer("n").input(3.0).describe("a count"),
        Variable::boolean("on")
            .parameter(1.0)
            .describe("switch")
            .source("typical value: test"),
        Variable::string("file")
            .parameter_str("a.csv")
            .describe("data")
            .source("typical value: test"),
        Variable::real("y", "1")
            // On u (row 0) and, initially, k (row 1).
            .output(&[Var(0)], Initially::On(&[Var(0), Var(1)]))
            .describe("y"),
    ];

    struct T;
    impl Model for T {
        const INFO: ModelInfo = ModelInfo {
            model_identifier: "T",
            model_name: "T",
            description: "test",
            version: "0",
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
        };
        const VARIABLES: &'static [Variable] = &TABLE;
        type State = ();
        fn new(_: &Values, _: &Env) -> Result<Self, ModelError> {
            Ok(T)
        }
        fn initialize(&self, _: &mut Values, _: f64) -> Result<(), ModelError> {
            Ok(())
        }
        fn outputs(&self, _: &(), _: &mut Values, _: f64) {}
        fn step(&self, _: &mut (), _: &mut Values, _: f64, _: f64) -> Result<(), ModelError> {
            Ok(())
        }
    }

    #[test]
    fn the_fmi3_description_follows_the_table() {
        let xml = model_description3_xml::<T>().unwrap();
        // Read back by the fmi3 crate's tolerant reader, as an importer reads it.
        let md = fmi3::md::ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(md.instantiation_token, instantiation_token::<T>().unwrap());
        assert_ne!(md.instantiation_token, crate::guid::<T>().unwrap());
        let types: Vec<(&str, VarType, u32)> = md
            .variables()
            .iter()
            .map(|v| (v.name(), v.var_type(), v.value_reference()))
            .collect();
        assert_eq!(
            types,
            [
                ("time", VarType::Float64, 6),
                ("u", VarType::Float64, 0),
                ("k", VarType::Float64, 1),
                ("n", VarType::Int32, 2),
                ("on", VarType::Boolean, 3),
                ("file", VarType::String, 4),
                ("y", VarType::Float64, 5),
            ]
        );
        let time = md.independent().unwrap();
        assert_eq!(time.variable().unit.as_deref(), Some("s"));
        assert!(md
            .unit_definitions
            .as_ref()
            .unwrap()
            .units
            .iter()
            .any(|u| u.name == "s"));
        // Inputs: FMI 3.0's default initial (exact), so no attribute.
        let u = md.variable("u").unwrap();
        assert_eq!(
            (u.variable().initial, u.initial()),
            (None, Some(md::Initial::Exact))
        );
        assert_eq!(u.start_f64().unwrap(), [0.5]);
        assert_eq!(md.variable("n").unwrap().start_i64().unwrap(), [3]);
        assert_eq!(md.variable("on").unwrap().start_bool().unwrap(), [true]);
        assert_eq!(md.variable("file").unwrap().start_values(), ["a.csv"]);
        assert_eq!(
            md.variable("y").unwrap().initial(),
            Some(md::Initial::Calculated)
        );
        // ModelStructure by value reference: y (5) on u (0); initially on u and k (1).
        let ms = &md.model_structure;
        assert_eq!(ms.outputs.len(), 1);
        assert_eq!(ms.outputs[0].value_reference, 5);
        assert_eq!(ms.outputs[0].dependencies.as_deref(), Some("0"));
        assert_eq!(ms.initial_unknowns[0].dependencies.as_deref(), Some("0 1"));
        let cs = md.co_simulation.unwrap();
        assert!(cs.get_set_state() && cs.serialize_state() && !cs.event_mode());
    }
}
