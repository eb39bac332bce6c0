//! The model description as the master sees it, whatever the FMI version: the facts
//! of `modelDescription.xml` the runner needs, and each variable with its name, type,
//! causality, variability and when the standard lets an importer set it.
//!
//! The version modules make it: [`crate::fmi2::description`] from `fmi2::md`,
//! [`crate::fmi3::description`] from `fmi3::md`. Nothing outside them reads the
//! version's own XML types, so the master, the CLI and the scripts work with FMUs of
//! either version alike.

use crate::error::FmiVersion;

/// How the master reads and writes a variable: the family of get/set calls and the
/// value type they carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `fmi2Real`, `fmi3Float64`.
    Float64,
    /// `fmi2Integer` (and FMI 2.0 enumerations), `fmi3Int32`.
    Int32,
    /// `fmi3Int64` (and FMI 3.0 enumerations).
    Int64,
    /// `fmi2Boolean` (an int), `fmi3Boolean` (a C bool).
    Boolean,
    String,
    /// A type the runner does not read or write (FMI 3.0 Float32, the unsigned and
    /// small integers, Binary, Clock): listed, refused where it would be used.
    Unsupported,
}

/// `causality`, as FMI 3.0 has it (FMI 2.0 has all but `structuralParameter`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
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

/// `variability`, the same five in FMI 2.0 and 3.0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    #[default]
    Continuous,
}

/// `initial`, the same three in FMI 2.0 and 3.0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The states of a Co-Simulation instance in which a master sets variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SetState {
    Instantiated,
    InitializationMode,
    /// FMI 2.0 stepComplete, FMI 3.0 Step Mode.
    Stepping,
}

/// In which states the standard lets an importer set a variable (the version's own
/// table: `fmi2::rules` for FMI 2.0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Settable {
    pub instantiated: bool,
    pub initialization_mode: bool,
    pub stepping: bool,
}

/// One variable of `<ModelVariables>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub var_type: VarType,
    /// The type as the description names it (`Real`, `Float64`, `Enumeration`), for
    /// messages and tables.
    pub type_name: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    /// With the standard's defaults applied; `None` where it has none (inputs, the
    /// independent variable).
    pub initial: Option<Initial>,
    /// The start value in the notation of the XML file (several, space separated, for
    /// an array).
    pub start: Option<String>,
    pub description: Option<String>,
    pub unit: Option<String>,
    /// An FMI 3.0 array's dimensions (`None` for one sized by a structural
    /// parameter); empty for a scalar.
    pub dimensions: Vec<Option<u64>>,
    pub settable: Settable,
}

impl Variable {
    /// Whether the standard lets an importer set it in `state`.
    pub fn settable_in(&self, state: SetState) -> bool {
        match state {
            SetState::Instantiated => self.settable.instantiated,
            SetState::InitializationMode => self.settable.initialization_mode,
            SetState::Stepping => self.settable.stepping,
        }
    }

    pub fn is_array(&self) -> bool {
        !self.dimensions.is_empty()
    }

    /// The number of elements of an array whose dimensions are all fixed (`None`
    /// for a scalar, or where a structural parameter sizes a dimension).
    pub fn elements(&self) -> Option<usize> {
        if !self.is_array() {
            return None;
        }
        self.dimensions
            .iter()
            .try_fold(1usize, |n, d| n.checked_mul(usize::try_from((*d)?).ok()?))
    }
}

/// `<CoSimulation>`: what the runner needs of it, and what `runner info` shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: Option<bool>,
    pub can_handle_variable_communication_step_size: Option<bool>,
    pub can_interpolate_inputs: Option<bool>,
    pub can_be_instantiated_only_once_per_process: Option<bool>,
    pub can_get_and_set_fmu_state: Option<bool>,
    pub can_serialize_fmu_state: Option<bool>,
    pub provides_directional_derivative: Option<bool>,
}

impl CoSimulation {
    pub fn variable_step(&self) -> bool {
        self.can_handle_variable_communication_step_size == Some(true)
    }
}

/// `<DefaultExperiment>`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// An output of `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Its index in [`ModelDescription::variables`].
    pub variable: usize,
    /// The indices of the variables it depends on directly; `None` for "on
    /// everything" (no `dependencies` attribute, or one that cannot be read).
    pub dependencies: Option<Vec<usize>>,
}

/// The facts of a `modelDescription.xml` the runner needs.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    pub version: FmiVersion,
    /// `fmiVersion` as written (`2.0`, `3.0`).
    pub fmi_version: String,
    pub model_name: String,
    /// The GUID (FMI 2.0) or instantiation token (FMI 3.0).
    pub guid: String,
    pub description: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    pub co_simulation: Option<CoSimulation>,
    /// The model identifier of `<ModelExchange>`, if there is one.
    pub model_exchange: Option<String>,
    pub default_experiment: Option<DefaultExperiment>,
    /// The names of `<LogCategories>`, in order.
    pub log_categories: Vec<String>,
    pub variables: Vec<Variable>,
    /// The outputs `<ModelStructure>` lists (empty when it lists none).
    pub outputs: Vec<Output>,
}

impl ModelDescription {
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    pub fn outputs(&self) -> &[Output] {
        &self.outputs
    }
}
