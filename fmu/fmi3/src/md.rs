//! `modelDescription.xml` of FMI 3.0 as serde structs.
//!
//! Writing (`to_xml`) emits elements in the order of the FMI 3.0 schema. Reading
//! (`from_xml`) is tolerant, as an importer of third-party FMUs must be: unknown
//! elements and attributes (annotations, build descriptions, terminals) are ignored,
//! optional attributes are `Option`s whose defaults the accessor methods apply.
//!
//! Variables are one element per type (`<Float64>`, `<Int32>`, …, interleaved in any
//! order). So [`ModelVariables`] holds a list of [`ModelVariable`], one variant per
//! element name. Each wraps the same [`Variable`] struct, with the union of the
//! attributes. Start, min, max and nominal stay text: a start value is a
//! space-separated list for an array, and 64-bit integers do not fit an `f64`; the
//! accessors parse them.

use serde::{Deserialize, Serialize};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("modelDescription.xml is not valid FMI 3.0 XML: {0}")]
    Parse(String),
    #[error("cannot write modelDescription.xml: {0}")]
    Write(String),
    #[error("modelDescription.xml declares fmiVersion=\"{0}\"; only FMI 3.0 is supported here")]
    Version(String),
}

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    #[serde(rename = "@instantiationToken")]
    pub instantiation_token: String,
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
    #[serde(
        rename = "@copyright",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub copyright: Option<String>,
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
        rename = "ModelExchange",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub model_exchange: Option<Interface>,
    #[serde(
        rename = "CoSimulation",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub co_simulation: Option<CoSimulation>,
    #[serde(
        rename = "ScheduledExecution",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub scheduled_execution: Option<Interface>,
    #[serde(
        rename = "UnitDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    #[serde(
        rename = "TypeDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub type_definitions: Option<TypeDefinitions>,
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

/// `<ModelExchange>` or `<ScheduledExecution>`: the attributes the interfaces share,
/// and those of Model Exchange (absent for Scheduled Execution).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Interface {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(
        rename = "@needsExecutionTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub needs_execution_tool: Option<bool>,
    #[serde(
        rename = "@canBeInstantiatedOnlyOncePerProcess",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_be_instantiated_only_once_per_process: Option<bool>,
    #[serde(
        rename = "@canGetAndSetFMUState",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_get_and_set_fmu_state: Option<bool>,
    #[serde(
        rename = "@canSerializeFMUState",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_serialize_fmu_state: Option<bool>,
    #[serde(
        rename = "@providesDirectionalDerivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_directional_derivatives: Option<bool>,
    #[serde(
        rename = "@providesAdjointDerivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_adjoint_derivatives: Option<bool>,
    #[serde(
        rename = "@providesPerElementDependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_per_element_dependencies: Option<bool>,
    #[serde(
        rename = "@needsCompletedIntegratorStep",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub needs_completed_integrator_step: Option<bool>,
    #[serde(
        rename = "@providesEvaluateDiscreteStates",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_evaluate_discrete_states: Option<bool>,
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
        rename = "@canBeInstantiatedOnlyOncePerProcess",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_be_instantiated_only_once_per_process: Option<bool>,
    #[serde(
        rename = "@canGetAndSetFMUState",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_get_and_set_fmu_state: Option<bool>,
    #[serde(
        rename = "@canSerializeFMUState",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_serialize_fmu_state: Option<bool>,
    #[serde(
        rename = "@providesDirectionalDerivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_directional_derivatives: Option<bool>,
    #[serde(
        rename = "@providesAdjointDerivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_adjoint_derivatives: Option<bool>,
    #[serde(
        rename = "@providesPerElementDependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_per_element_dependencies: Option<bool>,
    #[serde(
        rename = "@canHandleVariableCommunicationStepSize",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_handle_variable_communication_step_size: Option<bool>,
    #[serde(
        rename = "@fixedInternalStepSize",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub fixed_internal_step_size: Option<f64>,
    #[serde(
        rename = "@maxOutputDerivativeOrder",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub max_output_derivative_order: Option<u32>,
    #[serde(
        rename = "@recommendedIntermediateInputSmoothness",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub recommended_intermediate_input_smoothness: Option<i32>,
    #[serde(
        rename = "@providesIntermediateUpdate",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub provides_intermediate_update: Option<bool>,
    #[serde(
        rename = "@mightReturnEarlyFromDoStep",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub might_return_early_from_do_step: Option<bool>,
    #[serde(
        rename = "@canReturnEarlyAfterIntermediateUpdate",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_return_early_after_intermediate_update: Option<bool>,
    #[serde(
        rename = "@hasEventMode",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub has_event_mode: Option<bool>,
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
    pub fn event_mode(&self) -> bool {
        self.has_event_mode.unwrap_or(false)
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
    #[serde(rename = "DisplayUnit", default, skip_serializing_if = "Vec::is_empty")]
    pub display_units: Vec<DisplayUnit>,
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
pub struct DisplayUnit {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@factor", default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<f64>,
    #[serde(rename = "@offset", default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
    #[serde(rename = "@inverse", default, skip_serializing_if = "Option::is_none")]
    pub inverse: Option<bool>,
}

/// `<TypeDefinitions>`: one element per type (`<Float64Type>`, `<EnumerationType>`, …).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct TypeDefinitions {
    /// The type definitions of FMI 3.0's kinds; another element is left out when read.
    #[serde(rename = "$value", default, deserialize_with = "known_types")]
    pub types: Vec<TypeDefinition>,
}

/// A type definition as read: one of FMI 3.0's, or another (skipped).
#[derive(Deserialize)]
enum ReadType {
    Float32Type(SimpleType),
    Float64Type(SimpleType),
    Int8Type(SimpleType),
    UInt8Type(SimpleType),
    Int16Type(SimpleType),
    UInt16Type(SimpleType),
    Int32Type(SimpleType),
    UInt32Type(SimpleType),
    Int64Type(SimpleType),
    UInt64Type(SimpleType),
    BooleanType(SimpleType),
    StringType(SimpleType),
    BinaryType(SimpleType),
    EnumerationType(SimpleType),
    ClockType(SimpleType),
    #[serde(other)]
    Other,
}

fn known_types<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<TypeDefinition>, D::Error> {
    use ReadType as R;
    use TypeDefinition as T;
    let read = Vec::<ReadType>::deserialize(d)?;
    Ok(read
        .into_iter()
        .filter_map(|r| {
            Some(match r {
                R::Float32Type(t) => T::Float32Type(t),
                R::Float64Type(t) => T::Float64Type(t),
                R::Int8Type(t) => T::Int8Type(t),
                R::UInt8Type(t) => T::UInt8Type(t),
                R::Int16Type(t) => T::Int16Type(t),
                R::UInt16Type(t) => T::UInt16Type(t),
                R::Int32Type(t) => T::Int32Type(t),
                R::UInt32Type(t) => T::UInt32Type(t),
                R::Int64Type(t) => T::Int64Type(t),
                R::UInt64Type(t) => T::UInt64Type(t),
                R::BooleanType(t) => T::BooleanType(t),
                R::StringType(t) => T::StringType(t),
                R::BinaryType(t) => T::BinaryType(t),
                R::EnumerationType(t) => T::EnumerationType(t),
                R::ClockType(t) => T::ClockType(t),
                R::Other => return None,
            })
        })
        .collect())
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub enum TypeDefinition {
    Float32Type(SimpleType),
    Float64Type(SimpleType),
    Int8Type(SimpleType),
    UInt8Type(SimpleType),
    Int16Type(SimpleType),
    UInt16Type(SimpleType),
    Int32Type(SimpleType),
    UInt32Type(SimpleType),
    Int64Type(SimpleType),
    UInt64Type(SimpleType),
    BooleanType(SimpleType),
    StringType(SimpleType),
    BinaryType(SimpleType),
    EnumerationType(SimpleType),
    ClockType(SimpleType),
}

impl TypeDefinition {
    pub fn simple_type(&self) -> &SimpleType {
        use TypeDefinition::*;
        match self {
            Float32Type(t) | Float64Type(t) | Int8Type(t) | UInt8Type(t) | Int16Type(t)
            | UInt16Type(t) | Int32Type(t) | UInt32Type(t) | Int64Type(t) | UInt64Type(t)
            | BooleanType(t) | StringType(t) | BinaryType(t) | EnumerationType(t)
            | ClockType(t) => t,
        }
    }
}

/// The attributes of a type definition (the union over the types; those that do not
/// apply to a type are `None`).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct SimpleType {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(
        rename = "@displayUnit",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub display_unit: Option<String>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<String>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<String>,
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<String>,
    #[serde(rename = "@mimeType", default, skip_serializing_if = "Option::is_none")]
    pub mime_type: Option<String>,
    #[serde(rename = "@maxSize", default, skip_serializing_if = "Option::is_none")]
    pub max_size: Option<u64>,
    #[serde(rename = "Item", default, skip_serializing_if = "Vec::is_empty")]
    pub items: Vec<Item>,
}

/// An `<Item>` of an `<EnumerationType>`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Item {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@value")]
    pub value: i64,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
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

// --- variables --------------------------------------------------------------------------

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct ModelVariables {
    /// The variables of the types FMI 3.0 defines; an element of another name (a
    /// later version's type, a vendor's) is left out when reading.
    #[serde(rename = "$value", default, deserialize_with = "known_variables")]
    pub variables: Vec<ModelVariable>,
}

/// A variable element as read: one of FMI 3.0's, or another (skipped).
#[derive(Deserialize)]
enum ReadVariable {
    Float32(Variable),
    Float64(Variable),
    Int8(Variable),
    UInt8(Variable),
    Int16(Variable),
    UInt16(Variable),
    Int32(Variable),
    UInt32(Variable),
    Int64(Variable),
    UInt64(Variable),
    Boolean(Variable),
    String(Variable),
    Binary(Variable),
    Enumeration(Variable),
    Clock(Variable),
    #[serde(other)]
    Other,
}

fn known_variables<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<ModelVariable>, D::Error> {
    use ModelVariable as M;
    use ReadVariable as R;
    let read = Vec::<ReadVariable>::deserialize(d)?;
    Ok(read
        .into_iter()
        .filter_map(|r| {
            Some(match r {
                R::Float32(v) => M::Float32(v),
                R::Float64(v) => M::Float64(v),
                R::Int8(v) => M::Int8(v),
                R::UInt8(v) => M::UInt8(v),
                R::Int16(v) => M::Int16(v),
                R::UInt16(v) => M::UInt16(v),
                R::Int32(v) => M::Int32(v),
                R::UInt32(v) => M::UInt32(v),
                R::Int64(v) => M::Int64(v),
                R::UInt64(v) => M::UInt64(v),
                R::Boolean(v) => M::Boolean(v),
                R::String(v) => M::String(v),
                R::Binary(v) => M::Binary(v),
                R::Enumeration(v) => M::Enumeration(v),
                R::Clock(v) => M::Clock(v),
                R::Other => return None,
            })
        })
        .collect())
}

/// One variable element; the variant is the element name, hence the type.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub enum ModelVariable {
    Float32(Variable),
    Float64(Variable),
    Int8(Variable),
    UInt8(Variable),
    Int16(Variable),
    UInt16(Variable),
    Int32(Variable),
    UInt32(Variable),
    Int64(Variable),
    UInt64(Variable),
    Boolean(Variable),
    String(Variable),
    Binary(Variable),
    Enumeration(Variable),
    Clock(Variable),
}

/// The type of a variable, which selects the `fmi3Get*`/`fmi3Set*` family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    Float32,
    Float64,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    Binary,
    Enumeration,
    Clock,
}

impl VarType {
    pub fn is_float(self) -> bool {
        matches!(self, VarType::Float32 | VarType::Float64)
    }
}

impl std::fmt::Display for VarType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self, f)
    }
}

impl ModelVariable {
    /// Wraps a variable in the element of a type.
    pub fn new(ty: VarType, v: Variable) -> ModelVariable {
        use ModelVariable as M;
        match ty {
            VarType::Float32 => M::Float32(v),
            VarType::Float64 => M::Float64(v),
            VarType::Int8 => M::Int8(v),
            VarType::UInt8 => M::UInt8(v),
            VarType::Int16 => M::Int16(v),
            VarType::UInt16 => M::UInt16(v),
            VarType::Int32 => M::Int32(v),
            VarType::UInt32 => M::UInt32(v),
            VarType::Int64 => M::Int64(v),
            VarType::UInt64 => M::UInt64(v),
            VarType::Boolean => M::Boolean(v),
            VarType::String => M::String(v),
            VarType::Binary => M::Binary(v),
            VarType::Enumeration => M::Enumeration(v),
            VarType::Clock => M::Clock(v),
        }
    }

    pub fn var_type(&self) -> VarType {
        use ModelVariable as M;
        match self {
            M::Float32(_) => VarType::Float32,
            M::Float64(_) => VarType::Float64,
            M::Int8(_) => VarType::Int8,
            M::UInt8(_) => VarType::UInt8,
            M::Int16(_) => VarType::Int16,
            M::UInt16(_) => VarType::UInt16,
            M::Int32(_) => VarType::Int32,
            M::UInt32(_) => VarType::UInt32,
            M::Int64(_) => VarType::Int64,
            M::UInt64(_) => VarType::UInt64,
            M::Boolean(_) => VarType::Boolean,
            M::String(_) => VarType::String,
            M::Binary(_) => VarType::Binary,
            M::Enumeration(_) => VarType::Enumeration,
            M::Clock(_) => VarType::Clock,
        }
    }

    pub fn variable(&self) -> &Variable {
        use ModelVariable as M;
        match self {
            M::Float32(v)
            | M::Float64(v)
            | M::Int8(v)
            | M::UInt8(v)
            | M::Int16(v)
            | M::UInt16(v)
            | M::Int32(v)
            | M::UInt32(v)
            | M::Int64(v)
            | M::UInt64(v)
            | M::Boolean(v)
            | M::String(v)
            | M::Binary(v)
            | M::Enumeration(v)
            | M::Clock(v) => v,
        }
    }

    pub fn variable_mut(&mut self) -> &mut Variable {
        use ModelVariable as M;
        match self {
            M::Float32(v)
            | M::Float64(v)
            | M::Int8(v)
            | M::UInt8(v)
            | M::Int16(v)
            | M::UInt16(v)
            | M::Int32(v)
            | M::UInt32(v)
            | M::Int64(v)
            | M::UInt64(v)
            | M::Boolean(v)
            | M::String(v)
            | M::Binary(v)
            | M::Enumeration(v)
            | M::Clock(v) => v,
        }
    }

    pub fn name(&self) -> &str {
        &self.variable().name
    }

    pub fn value_reference(&self) -> u32 {
        self.variable().value_reference
    }

    /// `variability` with FMI 3.0's default applied: fixed for parameters,
    /// continuous for other floats, discrete for everything else.
    pub fn variability(&self) -> Variability {
        let v = self.variable();
        v.variability
            .unwrap_or(match (v.causality(), self.var_type().is_float()) {
                (
                    Causality::Parameter
                    | Causality::CalculatedParameter
                    | Causality::StructuralParameter,
                    _,
                ) => Variability::Fixed,
                (_, true) => Variability::Continuous,
                _ => Variability::Discrete,
            })
    }

    /// `initial` with the defaults of FMI 3.0 applied; `None` where the standard has
    /// none (the independent variable, clocks).
    pub fn initial(&self) -> Option<Initial> {
        let v = self.variable();
        if v.initial.is_some() {
            return v.initial;
        }
        if self.var_type() == VarType::Clock {
            return None;
        }
        default_initial(v.causality(), self.variability())
    }

    /// The start values: the `start` attribute split at whitespace, or the `value`s of
    /// the `<Start>` children (String, Binary). Empty where there is none.
    pub fn start_values(&self) -> Vec<&str> {
        let v = self.variable();
        match &v.start {
            Some(s) => s.split_whitespace().collect(),
            None => v.starts.iter().map(|s| s.value.as_str()).collect(),
        }
    }

    /// The start values of a Float32/Float64 variable as numbers.
    pub fn start_f64(&self) -> Result<Vec<f64>, Error> {
        self.start_values()
            .into_iter()
            .map(|s| parse_f64(s).ok_or_else(|| self.bad_start(s)))
            .collect()
    }

    /// The start values of an integer or enumeration variable.
    pub fn start_i64(&self) -> Result<Vec<i64>, Error> {
        self.start_values()
            .into_iter()
            .map(|s| s.parse::<i64>().map_err(|_| self.bad_start(s)))
            .collect()
    }

    /// The start values of a Boolean (`true`/`false`/`1`/`0`, xs:boolean).
    pub fn start_bool(&self) -> Result<Vec<bool>, Error> {
        self.start_values()
            .into_iter()
            .map(|s| match s {
                "true" | "1" => Ok(true),
                "false" | "0" => Ok(false),
                _ => Err(self.bad_start(s)),
            })
            .collect()
    }

    fn bad_start(&self, s: &str) -> Error {
        Error::Parse(format!(
            "variable \"{}\": start value \"{s}\" is not a {}",
            self.name(),
            self.var_type()
        ))
    }

    /// Whether the variable is an array (has `<Dimension>` children).
    pub fn is_array(&self) -> bool {
        !self.variable().dimensions.is_empty()
    }
}

/// An xs:double, with the schema's `INF`, `-INF` and `NaN`.
pub fn parse_f64(s: &str) -> Option<f64> {
    match s {
        "INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        _ => s.parse().ok(),
    }
}

/// An `f64` as an xs:double that reads back to the same bits (Rust's shortest
/// round-trip notation; `INF`, `-INF`, `NaN` as the schema spells them).
pub fn format_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "INF" } else { "-INF" }.into()
    } else {
        format!("{x:?}")
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    StructuralParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The default of `initial` for a causality and variability (FMI 3.0, the table of
/// section 2.4.7.5); `None` for the independent variable and for combinations that
/// are not legal. Unlike FMI 2.0, an input's `initial` is `exact`.
pub const fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Independent, _) => None,
        (C::Output | C::Local, V::Constant) => Some(Initial::Exact),
        (C::Parameter | C::StructuralParameter, V::Fixed | V::Tunable) => Some(Initial::Exact),
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => Some(Initial::Calculated),
        (C::Input, V::Discrete | V::Continuous) => Some(Initial::Exact),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(Initial::Calculated),
        _ => None,
    }
}

/// The attributes and children of a variable element: the union over the types, those
/// that do not apply to a type are `None` (or empty).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Variable {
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
    #[serde(
        rename = "@canHandleMultipleSetPerTimeInstant",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    #[serde(
        rename = "@intermediateUpdate",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub intermediate_update: Option<bool>,
    #[serde(rename = "@previous", default, skip_serializing_if = "Option::is_none")]
    pub previous: Option<u32>,
    /// Value references of the clocks the variable belongs to (space-separated).
    #[serde(rename = "@clocks", default, skip_serializing_if = "Option::is_none")]
    pub clocks: Option<String>,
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
    #[serde(
        rename = "@displayUnit",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub display_unit: Option<String>,
    #[serde(
        rename = "@relativeQuantity",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub relative_quantity: Option<bool>,
    #[serde(
        rename = "@unbounded",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unbounded: Option<bool>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<String>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<String>,
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<String>,
    /// The start value(s) of a numeric, Boolean or Enumeration variable: a
    /// space-separated list for an array. (String and Binary use [`Variable::starts`].)
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    /// The value reference of the variable this one is the derivative of.
    #[serde(
        rename = "@derivative",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivative: Option<u32>,
    #[serde(rename = "@reinit", default, skip_serializing_if = "Option::is_none")]
    pub reinit: Option<bool>,
    #[serde(rename = "@mimeType", default, skip_serializing_if = "Option::is_none")]
    pub mime_type: Option<String>,
    #[serde(rename = "@maxSize", default, skip_serializing_if = "Option::is_none")]
    pub max_size: Option<u64>,
    // Clock attributes.
    #[serde(
        rename = "@canBeDeactivated",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_be_deactivated: Option<bool>,
    #[serde(rename = "@priority", default, skip_serializing_if = "Option::is_none")]
    pub priority: Option<u32>,
    #[serde(
        rename = "@intervalVariability",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub interval_variability: Option<String>,
    #[serde(
        rename = "@intervalDecimal",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub interval_decimal: Option<f64>,
    #[serde(
        rename = "@shiftDecimal",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub shift_decimal: Option<f64>,
    #[serde(
        rename = "@supportsFraction",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub supports_fraction: Option<bool>,
    #[serde(
        rename = "@resolution",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub resolution: Option<u64>,
    #[serde(
        rename = "@intervalCounter",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub interval_counter: Option<u64>,
    #[serde(
        rename = "@shiftCounter",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub shift_counter: Option<u64>,
    #[serde(rename = "Dimension", default, skip_serializing_if = "Vec::is_empty")]
    pub dimensions: Vec<Dimension>,
    /// The `<Start value="…"/>` children of String and Binary variables.
    #[serde(rename = "Start", default, skip_serializing_if = "Vec::is_empty")]
    pub starts: Vec<Start>,
    #[serde(rename = "Alias", default, skip_serializing_if = "Vec::is_empty")]
    pub aliases: Vec<Alias>,
}

impl Variable {
    /// `causality` with its default, `local`.
    pub fn causality(&self) -> Causality {
        self.causality.unwrap_or_default()
    }
}

/// A `<Dimension>` of an array variable: a fixed size (`start`) or the value
/// reference of a structural parameter that holds it.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Dimension {
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<u64>,
    #[serde(
        rename = "@valueReference",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub value_reference: Option<u32>,
}

/// A `<Start value="…"/>` child (String: the text; Binary: hexadecimal bytes).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Start {
    #[serde(rename = "@value")]
    pub value: String,
}

/// An `<Alias>`: another name for the same value reference.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Alias {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(
        rename = "@displayUnit",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub display_unit: Option<String>,
}

// --- model structure --------------------------------------------------------------------

/// `<ModelStructure>`, whose entries name variables by value reference (FMI 2.0 used
/// 1-based indices).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct ModelStructure {
    #[serde(rename = "Output", default, skip_serializing_if = "Vec::is_empty")]
    pub outputs: Vec<Unknown>,
    #[serde(
        rename = "ContinuousStateDerivative",
        default,
        skip_serializing_if = "Vec::is_empty"
    )]
    pub continuous_state_derivatives: Vec<Unknown>,
    #[serde(
        rename = "ClockedState",
        default,
        skip_serializing_if = "Vec::is_empty"
    )]
    pub clocked_states: Vec<Unknown>,
    #[serde(
        rename = "InitialUnknown",
        default,
        skip_serializing_if = "Vec::is_empty"
    )]
    pub initial_unknowns: Vec<Unknown>,
    #[serde(
        rename = "EventIndicator",
        default,
        skip_serializing_if = "Vec::is_empty"
    )]
    pub event_indicators: Vec<Unknown>,
}

/// An entry of `<ModelStructure>`. `dependencies` is a space-separated list of value
/// references: `None` means "depends on everything", `Some("")` "on nothing".
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Unknown {
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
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
    /// The value references this unknown depends on, `None` for "all".
    pub fn dependency_refs(&self) -> Option<Result<Vec<u32>, Error>> {
        self.dependencies.as_ref().map(|d| {
            d.split_whitespace()
                .map(|s| {
                    s.parse::<u32>().map_err(|_| {
                        Error::Parse(format!(
                            "ModelStructure entry valueReference=\"{}\": dependency \"{s}\" is not a value reference",
                            self.value_reference
                        ))
                    })
                })
                .collect()
        })
    }
}

impl ModelDescription {
    /// Reads a modelDescription.xml, tolerating unknown elements and attributes;
    /// refuses any fmiVersion but 3.x.
    pub fn from_xml(xml: &str) -> Result<Self, Error> {
        // The version first, so that an FMI 2.0 file gets the version error rather
        // than a complaint about its ScalarVariable elements.
        let version = Self::version_of(xml)?;
        if !version.trim().starts_with("3.") {
            return Err(Error::Version(version));
        }
        quick_xml::de::from_str(xml).map_err(|e| Error::Parse(e.to_string()))
    }

    /// The `fmiVersion` attribute of the root element (the rest is skipped).
    fn version_of(xml: &str) -> Result<String, Error> {
        #[derive(Deserialize)]
        struct Root {
            #[serde(rename = "@fmiVersion")]
            fmi_version: Option<String>,
        }
        let root: Root = quick_xml::de::from_str(xml).map_err(|e| Error::Parse(e.to_string()))?;
        root.fmi_version
            .ok_or_else(|| Error::Parse("the root element has no fmiVersion attribute".into()))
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

    pub fn variables(&self) -> &[ModelVariable] {
        &self.model_variables.variables
    }

    pub fn variable(&self, name: &str) -> Option<&ModelVariable> {
        self.variables().iter().find(|v| v.name() == name)
    }

    /// The variable of a value reference (aliases share their variable's).
    pub fn by_value_reference(&self, vr: u32) -> Option<&ModelVariable> {
        self.variables().iter().find(|v| v.value_reference() == vr)
    }

    /// The variable with causality `independent` (time), if there is one.
    pub fn independent(&self) -> Option<&ModelVariable> {
        self.variables()
            .iter()
            .find(|v| v.variable().causality() == Causality::Independent)
    }

    pub fn outputs(&self) -> &[Unknown] {
        &self.model_structure.outputs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shaped like the Reference FMUs' BouncingBall and Feedthrough (written here):
    /// two interfaces, display units, type definitions, aliases, annotations, an
    /// unknown vendor attribute, every kind of start value, arrays, a clock.
    const THIRD_PARTY: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Ball" instantiationToken="{abc}"
    generationTool="Some Tool 1.2" vendor:extra="x" xmlns:vendor="urn:v">
  <ModelExchange modelIdentifier="Ball" canGetAndSetFMUState="true"/>
  <CoSimulation modelIdentifier="Ball" canHandleVariableCommunicationStepSize="true"
      providesIntermediateUpdate="true" fixedInternalStepSize="1e-3" hasEventMode="true">
    <SourceFiles/>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="ft" factor="3.280839895"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Position" quantity="Position" unit="m"/>
    <EnumerationType name="Option">
      <Item name="Option 1" value="1" description="First"/>
      <Item name="Option 2" value="2"/>
    </EnumerationType>
    <Float128Type name="Later"/>
  </TypeDefinitions>
  <LogCategories><Category name="logEvents" description="Log events"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="1e-2"/>
  <ModelVariables>
    <!-- a comment, as tools write them between variables -->
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="h" valueReference="1" causality="output" initial="exact" declaredType="Position" start="1" reinit="true">
      <Annotations><Annotation type="x"><Anything/></Annotation></Annotations>
      <Alias name="h_ft" displayUnit="ft"/>
    </Float64>
    <Float64 name="der(h)" valueReference="2" derivative="1"/>
    <Float64 name="e" valueReference="6" causality="parameter" variability="tunable" start="0.7" min="0.5" max="1"/>
    <UInt64 name="big" valueReference="7" causality="input" start="18446744073709551615"/>
    <Boolean name="b" valueReference="8" causality="input" start="true"/>
    <String name="s" valueReference="9" causality="parameter" variability="fixed"><Start value="a b"/></String>
    <Binary name="bin" valueReference="10" causality="input"><Start value="0aff"/></Binary>
    <Enumeration name="opt" valueReference="11" declaredType="Option" causality="input" start="2"/>
    <UInt64 name="n" valueReference="12" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="A" valueReference="13" causality="parameter" variability="tunable" start="1 2 3">
      <Dimension valueReference="12"/>
    </Float64>
    <Float32 name="M" valueReference="14" causality="output">
      <Dimension start="2"/><Dimension start="2"/>
    </Float32>
    <Clock name="c" valueReference="15" causality="input" intervalVariability="triggered"/>
    <Int32 name="k" valueReference="16" causality="output" clocks="15"/>
    <Float128 name="later" valueReference="17" start="1"><Dimension start="2"/></Float128>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="14"/>
    <Output valueReference="16" dependencies="7 11" dependenciesKind="dependent constant"/>
    <ContinuousStateDerivative valueReference="2" dependencies="1" dependenciesKind="constant"/>
    <InitialUnknown valueReference="2" dependencies="1"/>
    <EventIndicator valueReference="1"/>
  </ModelStructure>
  <Annotations><Annotation type="vendor"/></Annotations>
</fmiModelDescription>"#;

    #[test]
    fn reads_a_third_party_description() {
        let md = ModelDescription::from_xml(THIRD_PARTY).unwrap();
        assert_eq!(md.instantiation_token, "{abc}");
        assert!(md.model_exchange.is_some());
        let cs = md.co_simulation.as_ref().unwrap();
        assert!(cs.variable_step() && cs.event_mode() && !cs.get_set_state());
        assert_eq!(cs.fixed_internal_step_size, Some(1e-3));
        let units = &md.unit_definitions.as_ref().unwrap().units;
        assert_eq!(units[0].display_units[0].name, "ft");
        let types = &md.type_definitions.as_ref().unwrap().types;
        assert_eq!(types.len(), 2);
        assert_eq!(types[1].simple_type().items[1].value, 2);
        assert!(
            matches!(&types[0], TypeDefinition::Float64Type(t) if t.unit.as_deref() == Some("m"))
        );

        // An element of no FMI 3.0 type (Float128) is left out.
        assert_eq!(md.variables().len(), 14);
        let time = md.independent().unwrap();
        assert_eq!((time.name(), time.initial()), ("time", None));
        let h = md.variable("h").unwrap();
        assert_eq!(h.var_type(), VarType::Float64);
        assert_eq!(h.variability(), Variability::Continuous);
        assert_eq!(h.start_f64().unwrap(), vec![1.0]);
        assert_eq!(h.variable().aliases[0].name, "h_ft");
        let der = md.variable("der(h)").unwrap();
        assert_eq!(der.variable().derivative, Some(1));
        assert_eq!(der.variable().causality(), Causality::Local);
        assert_eq!(der.initial(), Some(Initial::Calculated));
        let big = md.variable("big").unwrap();
        assert_eq!(big.start_values(), vec!["18446744073709551615"]);
        assert_eq!(big.variability(), Variability::Discrete);
        assert_eq!(big.initial(), Some(Initial::Exact));
        assert_eq!(md.variable("b").unwrap().start_bool().unwrap(), vec![true]);
        assert_eq!(md.variable("s").unwrap().start_values(), vec!["a b"]);
        assert_eq!(md.variable("bin").unwrap().var_type(), VarType::Binary);
        assert_eq!(md.variable("opt").unwrap().start_i64().unwrap(), vec![2]);
        let a = md.variable("A").unwrap();
        assert!(a.is_array());
        assert_eq!(a.variable().dimensions[0].value_reference, Some(12));
        assert_eq!(a.start_f64().unwrap(), vec![1.0, 2.0, 3.0]);
        assert_eq!(md.variable("M").unwrap().variable().dimensions.len(), 2);
        let c = md.by_value_reference(15).unwrap();
        assert_eq!((c.var_type(), c.initial()), (VarType::Clock, None));
        assert_eq!(
            md.variable("k").unwrap().variable().clocks.as_deref(),
            Some("15")
        );

        let ms = &md.model_structure;
        assert_eq!(ms.outputs.len(), 3);
        assert_eq!(ms.outputs[0].dependency_refs().unwrap().unwrap(), vec![]);
        assert!(ms.outputs[1].dependency_refs().is_none());
        assert_eq!(
            ms.outputs[2].dependency_refs().unwrap().unwrap(),
            vec![7, 11]
        );
        assert_eq!(ms.continuous_state_derivatives[0].value_reference, 2);
        assert_eq!(ms.initial_unknowns.len(), 1);
        assert_eq!(ms.event_indicators[0].value_reference, 1);

        // What it writes reads back the same.
        let again = ModelDescription::from_xml(&md.to_xml().unwrap()).unwrap();
        assert_eq!(again, md);
    }

    #[test]
    fn round_trip_of_a_written_description() {
        let var = |name: &str, vr, c, v| Variable {
            name: name.into(),
            value_reference: vr,
            causality: Some(c),
            variability: v,
            ..Default::default()
        };
        let md = ModelDescription {
            fmi_version: "3.0".into(),
            model_name: "Lag".into(),
            instantiation_token: "{1-2}".into(),
            description: Some("a <lag> & more".into()),
            co_simulation: Some(CoSimulation {
                model_identifier: "Lag".into(),
                can_handle_variable_communication_step_size: Some(true),
                can_get_and_set_fmu_state: Some(true),
                can_serialize_fmu_state: Some(true),
                has_event_mode: Some(false),
                ..Default::default()
            }),
            unit_definitions: Some(UnitDefinitions {
                units: vec![Unit {
                    name: "1/s".into(),
                    base_unit: Some(BaseUnit {
                        s: Some(-1),
                        ..Default::default()
                    }),
                    display_units: vec![],
                }],
            }),
            log_categories: Some(LogCategories {
                categories: vec![Category {
                    name: "logEvents".into(),
                    description: None,
                }],
            }),
            default_experiment: Some(DefaultExperiment {
                start_time: Some(0.0),
                stop_time: Some(10.0),
                tolerance: None,
                step_size: Some(1e-3),
            }),
            model_variables: ModelVariables {
                variables: vec![
                    ModelVariable::Float64(var(
                        "time",
                        0,
                        Causality::Independent,
                        Some(Variability::Continuous),
                    )),
                    ModelVariable::Float64(Variable {
                        start: Some(format_f64(0.1)),
                        unit: Some("1/s".into()),
                        min: Some(format_f64(0.0)),
                        ..var("k", 1, Causality::Parameter, Some(Variability::Tunable))
                    }),
                    ModelVariable::Int32(Variable {
                        start: Some("3".into()),
                        ..var("n", 2, Causality::Input, Some(Variability::Discrete))
                    }),
                    ModelVariable::Boolean(Variable {
                        start: Some("false".into()),
                        ..var("on", 3, Causality::Input, Some(Variability::Discrete))
                    }),
                    ModelVariable::String(Variable {
                        starts: vec![Start {
                            value: "table1.csv".into(),
                        }],
                        ..var("file", 4, Causality::Parameter, Some(Variability::Fixed))
                    }),
                    ModelVariable::Float64(var("y", 5, Causality::Output, None)),
                ],
            },
            model_structure: ModelStructure {
                outputs: vec![Unknown {
                    value_reference: 5,
                    dependencies: Some("".into()),
                    dependencies_kind: None,
                }],
                initial_unknowns: vec![Unknown {
                    value_reference: 5,
                    dependencies: Some("1".into()),
                    dependencies_kind: None,
                }],
                ..Default::default()
            },
            ..Default::default()
        };
        let xml = md.to_xml().unwrap();
        // Schema order: interfaces, units, categories, experiment, variables, structure.
        let at = |s: &str| xml.find(s).unwrap_or_else(|| panic!("{s} not in {xml}"));
        assert!(at("<CoSimulation") < at("<UnitDefinitions"));
        assert!(at("<UnitDefinitions") < at("<LogCategories"));
        assert!(at("<LogCategories") < at("<DefaultExperiment"));
        assert!(at("<DefaultExperiment") < at("<ModelVariables"));
        assert!(at("<ModelVariables") < at("<ModelStructure"));
        assert!(at("<Output ") < at("<InitialUnknown "));
        assert!(
            xml.contains(r#"<Int32 name="n" valueReference="2""#),
            "{xml}"
        );
        assert!(xml.contains(r#"<Start value="table1.csv"/>"#), "{xml}");
        assert!(xml.contains(r#"dependencies="""#), "{xml}");
        assert!(xml.contains("a &lt;lag&gt; &amp; more"), "{xml}");
        let again = ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(again, md);
        assert_eq!(again.variable("k").unwrap().start_f64().unwrap(), vec![0.1]);
        assert_eq!(
            again.variable("y").unwrap().initial(),
            Some(Initial::Calculated)
        );
        assert_eq!(
            again.variable("n").unwrap().initial(),
            Some(Initial::Exact),
            "FMI 3.0 inputs are exact"
        );
    }

    #[test]
    fn rejects_other_versions() {
        let fmi2 = r#"<?xml version="1.0"?><fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
          <ModelVariables><ScalarVariable name="x" valueReference="0"><Real/></ScalarVariable></ModelVariables>
        </fmiModelDescription>"#;
        assert!(matches!(ModelDescription::from_xml(fmi2), Err(Error::Version(v)) if v == "2.0"));
        let none = r#"<fmiModelDescription modelName="M"/>"#;
        let e = ModelDescription::from_xml(none).unwrap_err().to_string();
        assert!(e.contains("no fmiVersion"), "{e}");
        // A later 3.x is read.
        let v31 = r#"<fmiModelDescription fmiVersion="3.1" modelName="M" instantiationToken="t"/>"#;
        assert_eq!(ModelDescription::from_xml(v31).unwrap().fmi_version, "3.1");
    }

    #[test]
    fn numbers_round_trip_through_text() {
        for x in [0.1, 1e-300, 1e300, -0.0, 123456.789, f64::MIN_POSITIVE] {
            assert_eq!(parse_f64(&format_f64(x)).unwrap().to_bits(), x.to_bits());
        }
        assert_eq!(format_f64(f64::INFINITY), "INF");
        assert_eq!(parse_f64("-INF"), Some(f64::NEG_INFINITY));
        assert!(parse_f64("NaN").unwrap().is_nan());
    }
}
