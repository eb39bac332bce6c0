//! `modelDescription.xml` from a model's table, and the GUID derived from it.

use crate::error::DescriptionError;
use crate::{Initially, Kind, Model, Var, LOG_CATEGORIES};
use fmi2::md::{self, Causality, Initial, ModelDescription, Unknown, Unknowns};
use sha2::{Digest, Sha256};

/// The 0-based rows of `vars`, sorted, without duplicates.
pub(crate) fn rows(vars: &[Var]) -> Vec<usize> {
    let mut rows: Vec<usize> = vars.iter().map(|v| v.0).collect();
    rows.sort_unstable();
    rows.dedup();
    rows
}

/// The 0-based rows an output's initial value depends on, sorted, without duplicates.
pub(crate) fn initial_rows(table: &[crate::Variable], on: Initially) -> Vec<usize> {
    match on {
        Initially::On(vars) => rows(vars),
        Initially::OnAllInputsAndParameters => (0..table.len())
            .filter(|&i| {
                table[i].causality == Causality::Input || table[i].initial == Some(Initial::Exact)
            })
            .collect(),
    }
}

/// Rows as FMI 2.0's `dependencies` attribute: their 1-based indices.
fn dependency_list(rows: &[usize]) -> String {
    rows.iter()
        .map(|i| (i + 1).to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The model description with an empty GUID: what the GUID is computed from.
fn description_without_guid<M: Model>() -> Result<ModelDescription, DescriptionError> {
    let table = M::VARIABLES;
    crate::check_table(table).map_err(|source| DescriptionError::Table {
        model: M::INFO.model_identifier,
        source,
    })?;
    let info = M::INFO;

    let mut units: Vec<&str> = table.iter().filter_map(|v| v.unit).collect();
    units.sort_unstable();
    units.dedup();

    let variables = table
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let mut sv = md::ScalarVariable {
                name: v.name.into(),
                value_reference: i as u32,
                description: Some(v.full_description()),
                causality: Some(v.causality),
                variability: Some(v.variability),
                // `initial` is written only where it is not the default of the
                // causality/variability pair.
                initial: v
                    .initial
                    .filter(|&i| md::default_initial(v.causality, v.variability) != Some(i)),
                ..Default::default()
            };
            match v.kind {
                Kind::Real => {
                    sv.real = Some(md::RealAttributes {
                        unit: v.unit.map(Into::into),
                        min: v.min,
                        max: v.max,
                        start: v.start,
                        ..Default::default()
                    })
                }
                Kind::Integer => {
                    sv.integer = Some(md::IntegerAttributes {
                        min: v.min.map(|x| x as i32),
                        max: v.max.map(|x| x as i32),
                        start: v.start.map(|x| x as i32),
                        ..Default::default()
                    })
                }
                Kind::Boolean => {
                    sv.boolean = Some(md::BooleanAttributes {
                        start: v.start.map(|x| x != 0.0),
                        ..Default::default()
                    })
                }
                Kind::String => {
                    sv.string = Some(md::StringAttributes {
                        start: v.start_str.map(Into::into),
                        ..Default::default()
                    })
                }
            }
            sv
        })
        .collect();

    let outputs: Vec<Unknown> = table
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| Unknown {
            index: i as u32 + 1,
            dependencies: Some(dependency_list(&rows(v.depends_on))),
            dependencies_kind: None,
        })
        .collect();
    // Initial unknowns: outputs with initial approx/calculated and calculated
    // parameters, in index order (the table order).
    let initial_unknowns: Vec<Unknown> = table
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            (v.causality == Causality::Output
                && matches!(v.initial, Some(Initial::Approx | Initial::Calculated)))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, v)| Unknown {
            index: i as u32 + 1,
            dependencies: Some(dependency_list(&initial_rows(table, v.initial_depends_on))),
            dependencies_kind: None,
        })
        .collect();
    let non_empty = |u: Vec<Unknown>| (!u.is_empty()).then_some(Unknowns { unknowns: u });

    Ok(ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.model_name.into(),
        guid: String::new(),
        description: Some(info.description.into()),
        version: Some(info.version.into()),
        generation_tool: Some(concat!("fmu-export ", env!("CARGO_PKG_VERSION")).into()),
        variable_naming_convention: Some("flat".into()),
        number_of_event_indicators: Some(0),
        co_simulation: Some(md::CoSimulation {
            model_identifier: info.model_identifier.into(),
            can_handle_variable_communication_step_size: Some(true),
            can_not_use_memory_management_functions: Some(true),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            ..Default::default()
        }),
        unit_definitions: Some(md::UnitDefinitions {
            units: units
                .iter()
                .map(|u| md::Unit {
                    name: (*u).into(),
                    base_unit: crate::unit(u).cloned(),
                })
                .collect(),
        }),
        log_categories: Some(md::LogCategories {
            categories: LOG_CATEGORIES
                .iter()
                .map(|(name, description)| md::Category {
                    name: (*name).into(),
                    description: Some((*description).into()),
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
            outputs: non_empty(outputs),
            derivatives: None,
            initial_unknowns: non_empty(initial_unknowns),
        },
        ..Default::default()
    })
}

/// The GUID: the SHA-256 of the description written without a GUID, as
/// `{8-4-4-4-12}` hex. Any change of the table changes it.
pub fn guid<M: Model>() -> Result<String, DescriptionError> {
    Ok(hash_token(&description_without_guid::<M>()?.to_xml()?))
}

/// The first 128 bits of the SHA-256 of a text, as `{8-4-4-4-12}` hex: the GUID of
/// FMI 2.0 and the instantiation token of FMI 3.0.
pub(crate) fn hash_token(xml: &str) -> String {
    let h = Sha256::digest(xml.as_bytes());
    let hex: String = h[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The complete model description of `M`.
pub fn model_description<M: Model>() -> Result<ModelDescription, DescriptionError> {
    let mut md = description_without_guid::<M>()?;
    md.guid = guid::<M>()?;
    Ok(md)
}

pub fn model_description_xml<M: Model>() -> Result<String, DescriptionError> {
    Ok(model_description::<M>()?.to_xml()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Env, ModelError, ModelInfo, Values, Variable, ALL_INPUTS_AND_PARAMETERS};

    // The rows of the tables below.
    const U: Var = Var(0);
    const K: Var = Var(1);

    /// A small table; the two test models differ only in k's start value.
    const fn table(k_start: f64) -> [Variable; 4] {
        [
            Variable::real("u", "1").input(0.0).describe("input"),
            Variable::real("k", "1")
                .parameter(k_start)
                .range(0.0, 10.0)
                .describe("gain")
                .source("typical value: test"),
            Variable::real("y", "1")
                .output(&[U], Initially::On(&[U, K]))
                .describe("y = k u"),
            Variable::real("z", "1")
                .output(&[], Initially::On(&[]))
                .describe("state-like output"),
        ]
    }
    static TABLE_A: [Variable; 4] = table(2.0);
    static TABLE_B: [Variable; 4] = table(3.0);

    macro_rules! model {
        ($name:ident, $table:ident) => {
            struct $name;
            impl Model for $name {
                const INFO: ModelInfo = ModelInfo {
                    model_identifier: "T",
                    model_name: "T",
                    description: "test",
                    version: "0",
                    start_time: 0.0,
                    stop_time: 1.0,
                    step_size: 0.1,
                };
                const VARIABLES: &'static [Variable] = &$table;
                type State = ();
                fn new(_: &Values, _: &Env) -> Result<Self, ModelError> {
                    Ok($name)
                }
                fn initialize(&self, _: &mut Values, _: f64) -> Result<(), ModelError> {
                    Ok(())
                }
                fn outputs(&self, _: &(), _: &mut Values, _: f64) {}
                fn step(
                    &self,
                    _: &mut (),
                    _: &mut Values,
                    _: f64,
                    _: f64,
                ) -> Result<(), ModelError> {
                    Ok(())
                }
            }
        };
    }
    model!(A, TABLE_A);
    model!(B, TABLE_B);

    #[test]
    fn all_inputs_and_parameters_lists_exactly_those() {
        static T: [Variable; 5] = [
            Variable::real("u", "1").input(0.0).describe("input"),
            Variable::real("k", "1")
                .parameter(1.0)
                .describe("gain")
                .source("typical value: test"),
            Variable::real("y", "1")
                .output(&[U], ALL_INPUTS_AND_PARAMETERS)
                .describe("y"),
            Variable::real("p", "1")
                .tunable(1.0)
                .describe("tunable")
                .source("typical value: test"),
            Variable::real("z", "1")
                .output(&[], Initially::On(&[]))
                .describe("z"),
        ];
        struct C;
        impl Model for C {
            const INFO: ModelInfo = ModelInfo {
                model_identifier: "C",
                model_name: "C",
                description: "test",
                version: "0",
                start_time: 0.0,
                stop_time: 1.0,
                step_size: 0.1,
            };
            const VARIABLES: &'static [Variable] = &T;
            type State = ();
            fn new(_: &Values, _: &Env) -> Result<Self, ModelError> {
                Ok(C)
            }
            fn initialize(&self, _: &mut Values, _: f64) -> Result<(), ModelError> {
                Ok(())
            }
            fn outputs(&self, _: &(), _: &mut Values, _: f64) {}
            fn step(&self, _: &mut (), _: &mut Values, _: f64, _: f64) -> Result<(), ModelError> {
                Ok(())
            }
        }
        let md = model_description::<C>().unwrap();
        let init = &md.model_structure.initial_unknowns.unwrap().unknowns;
        // y (index 3) on u (1), k (2) and p (4); the output z (5) is no known.
        assert_eq!(init[0].index, 3);
        assert_eq!(init[0].dependencies.as_deref(), Some("1 2 4"));
    }

    #[test]
    fn guid_is_pinned_and_follows_the_table() {
        // Pinned: the same table gives the same GUID in every build and on every
        // machine (nothing random or order-dependent goes into it). The value is the
        // first 128 bits of `sha256sum` over table A's description written without a
        // GUID (checked once by hand with coreutils). It changes, on purpose, with
        // anything the description holds, the kit's version in generationTool
        // included: then every FMU's GUID changes too, so update the pin knowingly.
        let a = guid::<A>().unwrap();
        assert_eq!(a, "{ee790b94-3c0e-11d1-76cf-0f9299169479}");
        // One start value differs: a different GUID.
        assert_ne!(a, guid::<B>().unwrap());
        assert_eq!(model_description::<A>().unwrap().guid, a);
    }

    #[test]
    fn model_structure_is_exact() {
        let md = model_description::<A>().unwrap();
        let s = &md.model_structure;
        let pairs = |u: &Option<Unknowns>| -> Vec<(u32, Option<String>)> {
            u.as_ref()
                .unwrap()
                .unknowns
                .iter()
                .map(|u| (u.index, u.dependencies.clone()))
                .collect()
        };
        let outs = pairs(&s.outputs);
        // y (index 3) depends on u (1); z (4) on nothing: dependencies="" (not absent).
        assert_eq!(outs, vec![(3, Some("1".into())), (4, Some(String::new()))]);
        let init = pairs(&s.initial_unknowns);
        assert_eq!(
            init,
            vec![(3, Some("1 2".into())), (4, Some(String::new()))]
        );
        let units: Vec<_> = md
            .unit_definitions
            .unwrap()
            .units
            .into_iter()
            .map(|u| u.name)
            .collect();
        assert_eq!(units, vec!["1"]);
    }
}
