//! `modelDescription.xml` of FMI 2.0 as serde structs.
//!
//! Writing (`to_xml`) emits elements in the order of the FMI 2.0 schema. Reading
//! (`from_xml`) is tolerant, as an importer must be: unknown elements and attributes
//! (vendor annotations, type definitions, Model Exchange details) are ignored and
//! optional attributes are `Option`s whose defaults the accessor methods apply.

use serde::{Deserialize, Serialize};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("modelDescription.xml is not valid FMI 2.0 XML: {0}")]
    Parse(String),
    #[error("cannot write modelDescription.xml: {0}")]
    Write(String),
    #[error("modelDescription.xml declares fmiVersion=\"{0}\"; only FMI 2.0 is supported")]
    Version(String),
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    #[serde(rename = "@guid")]
    pub guid: String,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(rename = "@author", default, skip_serializing_if = "Option::is_none")]
    pub author: Option<String>,
    #[serde(rename = "@version", default, skip_serializing_if = "Option::is_none")]
    pub version: Option<String>,
    #[serde(rename = "@license", default, skip_serializing_if = "Option::is_none")]
    pub license: Option<String>,
    #[serde(
        rename = "@generationTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_tool: Option<String>,
    #[serde(
        rename = "@generationDateAndTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_date_and_time: Option<String>,
    #[serde(
        rename = "@variableNamingConvention",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variable_naming_convention: Option<String>,
    #[serde(
        rename = "@numberOfEventIndicators",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub number_of_event_indicators: Option<u32>,

    /// Read so that an importer can say "this FMU is Model Exchange only"; written
    /// only for test fixtures (our FMUs are Co-Simulation only).
    #[serde(
        rename = "ModelExchange",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub model_exchange: Option<ModelExchange>,
    #[serde(
        rename = "CoSimulation",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub co_simulation: Option<CoSimulation>,
    #[serde(
        rename = "UnitDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    #[serde(
        rename = "LogCategories",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub log_categories: Option<LogCategories>,
    #[serde(
        rename = "DefaultExperiment",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub default_experiment: Option<DefaultExperiment>,
    #[serde(rename = "ModelVariables", default)]
    pub model_variables: ModelVariables,
    #[serde(rename = "ModelStructure", default)]
    pub model_structure: ModelStructure,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(
        rename = "@needsExecutionTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub needs_execution_tool: Option<bool>,
    #[serde(
        rename = "@canHandleVariableCommunicationStepSize",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_handle_variable_communication_step_size: Option<bool>,
    #[serde(
        rename = "@canInterpolateInputs",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_interpolate_inputs: Option<bool>,
    #[serde(
        rename = "@maxOutputDerivativeOrder",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub max_output_derivative_order: Option<u32>,
    #[serde(
        rename = "@canRunAsynchronuously",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_run_asynchronuously: Option<bool>,
    #[serde(
        rename = "@canBeInstantiatedOnlyOncePerProcess",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_be_instantiated_only_once_per_process: Option<bool>,
    #[serde(
        rename = "@canNotUseMemoryManagementFunctions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_not_use_memory_management_functions: Option<bool>,
    #[serde(
        rename = "@canGetAndSetFMUstate",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_get_and_set_fmu_state: Option<bool>,
    #[serde(
        rename = "@canSerializeFMUstate",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_serialize_fmu_state: Option<bool>,
    #[serde(
        rename = "@providesDirectionalDerivative",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_directional_derivative: Option<bool>,
}

impl CoSimulation {
    pub fn variable_step(&self) -> bool {
        self.can_handle_variable_communication_step_size
            .unwrap_or(false)
    }
    pub fn get_set_state(&self) -> bool {
        self.can_get_and_set_fmu_state.unwrap_or(false)
    }
    pub fn serialize_state(&self) -> bool {
        self.can_serialize_fmu_state.unwrap_or(false)
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct UnitDefinitions {
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Unit {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "BaseUnit", default, skip_serializing_if = "Option::is_none")]
    pub base_unit: Option<BaseUnit>,
}

/// SI base-unit exponents, `factor` and `offset` (value in SI = factor·value + offset).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct BaseUnit {
    #[serde(rename = "@kg", default, skip_serializing_if = "Option::is_none")]
    pub kg: Option<i32>,
    #[serde(rename = "@m", default, skip_serializing_if = "Option::is_none")]
    pub m: Option<i32>,
    #[serde(rename = "@s", default, skip_serializing_if = "Option::is_none")]
    pub s: Option<i32>,
    #[serde(rename = "@A", default, skip_serializing_if = "Option::is_none")]
    pub a: Option<i32>,
    #[serde(rename = "@K", default, skip_serializing_if = "Option::is_none")]
    pub k: Option<i32>,
    #[serde(rename = "@mol", default, skip_serializing_if = "Option::is_none")]
    pub mol: Option<i32>,
    #[serde(rename = "@cd", default, skip_serializing_if = "Option::is_none")]
    pub cd: Option<i32>,
    #[serde(rename = "@rad", default, skip_serializing_if = "Option::is_none")]
    pub rad: Option<i32>,
    #[serde(rename = "@factor", default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<f64>,
    #[serde(rename = "@offset", default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct LogCategories {
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Category {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct DefaultExperiment {
    #[serde(
        rename = "@startTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub start_time: Option<f64>,
    #[serde(rename = "@stopTime", default, skip_serializing_if = "Option::is_none")]
    pub stop_time: Option<f64>,
    #[serde(
        rename = "@tolerance",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub tolerance: Option<f64>,
    #[serde(rename = "@stepSize", default, skip_serializing_if = "Option::is_none")]
    pub step_size: Option<f64>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    #[default]
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The default of `initial` for a causality and variability (FMI 2.0, section 2.2.7);
/// `None` where the attribute does not apply (inputs, the independent variable).
pub const fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    match (c, v) {
        (Causality::Input | Causality::Independent, _) => None,
        (_, Variability::Constant) | (Causality::Parameter, _) => Some(Initial::Exact),
        _ => Some(Initial::Calculated),
    }
}

/// Whether FMI 2.0 allows this combination (the tables of section 2.2.7); `initial`
/// is the effective one, defaults applied. `real` says whether the variable is a Real:
/// only Reals may be continuous.
pub const fn is_legal(c: Causality, v: Variability, initial: Option<Initial>, real: bool) -> bool {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    if matches!(v, V::Continuous) && !real {
        return false;
    }
    let calc_or_approx = matches!(initial, Some(I::Calculated | I::Approx));
    let exact = matches!(initial, Some(I::Exact));
    match (c, v) {
        (C::Parameter, V::Fixed | V::Tunable) => exact,
        (C::CalculatedParameter, V::Fixed | V::Tunable) => calc_or_approx,
        (C::Input, V::Discrete | V::Continuous) => initial.is_none(),
        (C::Output | C::Local, V::Constant) => exact,
        (C::Local, V::Fixed | V::Tunable) => calc_or_approx,
        (C::Output | C::Local, V::Discrete | V::Continuous) => initial.is_some(),
        (C::Independent, V::Continuous) => initial.is_none(),
        _ => false,
    }
}

/// The type of a variable, which selects the `fmi2Get*`/`fmi2Set*` family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl std::fmt::Display for VarType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self, f)
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct ScalarVariable {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(
        rename = "@causality",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub causality: Option<Causality>,
    #[serde(
        rename = "@variability",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variability: Option<Variability>,
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Initial>,
    #[serde(rename = "Real", default, skip_serializing_if = "Option::is_none")]
    pub real: Option<RealAttributes>,
    #[serde(rename = "Integer", default, skip_serializing_if = "Option::is_none")]
    pub integer: Option<IntegerAttributes>,
    #[serde(rename = "Boolean", default, skip_serializing_if = "Option::is_none")]
    pub boolean: Option<BooleanAttributes>,
    #[serde(rename = "String", default, skip_serializing_if = "Option::is_none")]
    pub string: Option<StringAttributes>,
    #[serde(
        rename = "Enumeration",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub enumeration: Option<IntegerAttributes>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct RealAttributes {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<f64>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    #[serde(
        rename = "@derivative",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivative: Option<u32>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct IntegerAttributes {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<i32>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct BooleanAttributes {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<bool>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct StringAttributes {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

impl ScalarVariable {
    pub fn causality(&self) -> Causality {
        self.causality.unwrap_or_default()
    }

    pub fn variability(&self) -> Variability {
        self.variability.unwrap_or_default()
    }

    /// `initial` with the defaults of FMI 2.0 (section 2.2.7) applied; `None` where
    /// the standard has none (inputs and the independent variable).
    pub fn initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        default_initial(self.causality(), self.variability())
    }

    /// The type element, or `None` for a variable without one (malformed).
    pub fn var_type(&self) -> Option<VarType> {
        if self.real.is_some() {
            Some(VarType::Real)
        } else if self.integer.is_some() {
            Some(VarType::Integer)
        } else if self.boolean.is_some() {
            Some(VarType::Boolean)
        } else if self.string.is_some() {
            Some(VarType::String)
        } else if self.enumeration.is_some() {
            Some(VarType::Enumeration)
        } else {
            None
        }
    }

    pub fn unit(&self) -> Option<&str> {
        self.real.as_ref().and_then(|r| r.unit.as_deref())
    }

    /// The start value as text, in the notation of the XML file.
    pub fn start_text(&self) -> Option<String> {
        if let Some(r) = &self.real {
            return r.start.map(|v| v.to_string());
        }
        if let Some(i) = self.integer.as_ref().or(self.enumeration.as_ref()) {
            return i.start.map(|v| v.to_string());
        }
        if let Some(b) = &self.boolean {
            return b.start.map(|v| v.to_string());
        }
        self.string.as_ref().and_then(|s| s.start.clone())
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct ModelStructure {
    #[serde(rename = "Outputs", default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Unknowns>,
    #[serde(
        rename = "Derivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivatives: Option<Unknowns>,
    #[serde(
        rename = "InitialUnknowns",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub initial_unknowns: Option<Unknowns>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Unknowns {
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// An entry of `<ModelStructure>`: `index` is 1-based into `<ModelVariables>`;
/// `dependencies` is a space-separated list of such indices. `None` means "depends on
/// everything"; `Some("")` means "depends on nothing".
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Unknown {
    #[serde(rename = "@index")]
    pub index: u32,
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies: Option<String>,
    #[serde(
        rename = "@dependenciesKind",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies_kind: Option<String>,
}

impl Unknown {
    /// The 1-based indices this unknown depends on, `None` for "all".
    pub fn dependency_indices(&self) -> Option<Result<Vec<u32>, Error>> {
        self.dependencies.as_ref().map(|d| {
            d.split_whitespace()
                .map(|s| {
                    s.parse::<u32>().map_err(|_| {
                        Error::Parse(format!(
                            "Unknown index=\"{}\": dependency \"{s}\" is not an index",
                            self.index
                        ))
                    })
                })
                .collect()
        })
    }
}

impl ModelDescription {
    /// Reads a modelDescription.xml, tolerating unknown elements and attributes.
    pub fn from_xml(xml: &str) -> Result<Self, Error> {
        let md: ModelDescription =
            quick_xml::de::from_str(xml).map_err(|e| Error::Parse(e.to_string()))?;
        if md.fmi_version.trim() != "2.0" {
            return Err(Error::Version(md.fmi_version));
        }
        for v in &md.model_variables.variables {
            if v.var_type().is_none() {
                return Err(Error::Parse(format!(
                    "variable \"{}\" has no type element (Real, Integer, Boolean, String or Enumeration)",
                    v.name
                )));
            }
        }
        Ok(md)
    }

    /// Writes the description as a UTF-8 document, elements in schema order.
    pub fn to_xml(&self) -> Result<String, Error> {
        let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let mut ser = quick_xml::se::Serializer::new(&mut out);
        ser.indent(' ', 2);
        self.serialize(ser)
            .map_err(|e| Error::Write(e.to_string()))?;
        out.push('\n');
        Ok(out)
    }

    pub fn variables(&self) -> &[ScalarVariable] {
        &self.model_variables.variables
    }

    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables().iter().find(|v| v.name == name)
    }

    pub fn outputs(&self) -> &[Unknown] {
        self.model_structure
            .outputs
            .as_ref()
            .map(|o| o.unknowns.as_slice())
            .unwrap_or(&[])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_tolerance() {
        // A third-party style description: vendor annotations, type definitions, an
        // unknown attribute, missing optional attributes.
        let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{x}" vendorThing="1">
  <CoSimulation modelIdentifier="M" canGetAndSetFMUstate="true"><SourceFiles><File name="a.c"/></SourceFiles></CoSimulation>
  <UnitDefinitions><Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit></UnitDefinitions>
  <TypeDefinitions><SimpleType name="T"><Real unit="rad/s"/></SimpleType></TypeDefinitions>
  <VendorAnnotations><Tool name="X"><Anything/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="w" valueReference="1" causality="output"><Real declaredType="T"/><Annotations/></ScalarVariable>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="0"><Boolean start="true"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1" dependencies=""/></Outputs></ModelStructure>
</fmiModelDescription>"#;
        let md = ModelDescription::from_xml(xml).unwrap();
        assert_eq!(md.variables().len(), 3);
        assert_eq!(md.variables()[0].causality(), Causality::Output);
        assert_eq!(md.variables()[1].integer.as_ref().unwrap().start, Some(3));
        assert_eq!(md.variables()[2].causality(), Causality::Local);
        assert_eq!(
            md.variables()[2].boolean.as_ref().unwrap().start,
            Some(true)
        );
        assert!(md.co_simulation.as_ref().unwrap().get_set_state());
        assert!(!md.co_simulation.as_ref().unwrap().variable_step());
        assert_eq!(
            md.outputs()[0].dependency_indices().unwrap().unwrap(),
            vec![]
        );

        let again = ModelDescription::from_xml(&md.to_xml().unwrap()).unwrap();
        assert_eq!(again, md);
    }

    #[test]
    fn initial_defaults() {
        let var = |c, v, i| ScalarVariable {
            causality: Some(c),
            variability: Some(v),
            initial: i,
            ..Default::default()
        };
        use {Causality as C, Initial as I, Variability as V};
        assert_eq!(var(C::Parameter, V::Fixed, None).initial(), Some(I::Exact));
        assert_eq!(
            var(C::CalculatedParameter, V::Tunable, None).initial(),
            Some(I::Calculated)
        );
        assert_eq!(var(C::Output, V::Constant, None).initial(), Some(I::Exact));
        assert_eq!(
            var(C::Output, V::Continuous, None).initial(),
            Some(I::Calculated)
        );
        assert_eq!(var(C::Local, V::Fixed, None).initial(), Some(I::Calculated));
        assert_eq!(var(C::Input, V::Continuous, None).initial(), None);
        assert_eq!(
            var(C::Output, V::Continuous, Some(I::Exact)).initial(),
            Some(I::Exact)
        );
    }

    #[test]
    fn rejects_other_versions_and_untyped_variables() {
        let fmi1 = r#"<fmiModelDescription fmiVersion="1.0" modelName="M" guid="g"/>"#;
        assert!(matches!(ModelDescription::from_xml(fmi1), Err(Error::Version(v)) if v == "1.0"));
        let untyped = r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
          <ModelVariables><ScalarVariable name="x" valueReference="0"/></ModelVariables>
        </fmiModelDescription>"#;
        let e = ModelDescription::from_xml(untyped).unwrap_err().to_string();
        assert!(e.contains("\"x\" has no type element"), "{e}");
    }
}
