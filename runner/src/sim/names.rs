//! Instance and variable names of a system, looked up for the plan and the events. A name is
//! `instance.variable`, or the plain name in a system of one instance. Lookups suggest the
//! nearest real name, and tell what may be read or set.

use std::sync::Arc;

use super::buffers::{Kind, Port};
use crate::error::{Error, Result};
use crate::fmu::Fmu;
use crate::model::{SetState, VarType, Variable};
use crate::suggest::nearest;
use crate::xml_name;

/// Looks names up in the system's instances.
pub(super) struct Names<'a> {
    pub(super) members: &'a [(String, Arc<Fmu>)],
}

impl Names<'_> {
    pub(super) fn variable(&self, p: Port) -> &Variable {
        &self.members[p.unit].1.model_description().variables()[p.var]
    }

    /// Refuses a variable that the master cannot read or write: an FMI 3.0 array, or
    /// a type it has no calls for, naming it.
    pub(super) fn usable(&self, p: Port) -> Result<()> {
        let v = self.variable(p);
        let why = if v.is_array() {
            let dims: Vec<String> = v
                .dimensions
                .iter()
                .map(|d| d.map_or("?".to_string(), |n| n.to_string()))
                .collect();
            format!(
                "it is an array variable ({} [{}]); the runner records Float64 arrays of fixed size, and connects, sets and tests scalar variables only",
                v.type_name,
                dims.join(", ")
            )
        } else if v.var_type == VarType::Unsupported {
            format!(
                "it is of type {}; the runner reads and writes Float64, Int32, Int64, Boolean and String variables only",
                v.type_name
            )
        } else {
            return Ok(());
        };
        Err(Error::BadValue {
            text: self.display(p),
            reason: why,
        })
    }

    /// `instance.variable`, or the plain name in a system of one instance.
    pub(super) fn display(&self, p: Port) -> String {
        let var = &self.variable(p).name;
        if self.members.len() == 1 {
            var.clone()
        } else {
            format!("{}.{var}", self.members[p.unit].0)
        }
    }

    pub(super) fn resolve(&self, name: &str) -> Result<Port> {
        let find = |unit: usize, var_name: &str| {
            let md = self.members[unit].1.model_description();
            md.variables()
                .iter()
                .position(|v| v.name == var_name)
                .map(|var| Port { unit, var })
        };
        if self.members.len() == 1 {
            if let Some(p) = find(0, name) {
                return Ok(p);
            }
        }
        if let Some((instance, var_name)) = name.split_once('.') {
            if let Some(unit) = self.members.iter().position(|(n, _)| n == instance) {
                if let Some(p) = find(unit, var_name) {
                    return Ok(p);
                }
            }
        }
        let all: Vec<String> = (0..self.members.len())
            .flat_map(|unit| {
                let md = self.members[unit].1.model_description();
                (0..md.variables().len()).map(move |var| Port { unit, var })
            })
            .map(|p| self.display(p))
            .collect();
        Err(Error::UnknownVariable {
            owner: match self.members {
                [(_, fmu)] => format!("the FMU {}", fmu.path().display()),
                _ => "the system".to_string(),
            },
            name: name.to_string(),
            suggestion: nearest(name, all.iter().map(String::as_str)),
        })
    }

    /// `name` as a variable that a master may set between steps, for `setter` (the
    /// message's subject: "an event", "an external input"). FMI 2.0 lets a master set
    /// inputs and tunable parameters there (as FMPy does for input-file columns of
    /// either); String variables are not set by the master.
    pub(super) fn settable(&self, name: &str, setter: &str) -> Result<(Port, &Variable, Kind)> {
        let port = self.resolve(name)?;
        let var = self.variable(port);
        let bad = |reason: String| Error::BadValue {
            text: name.to_string(),
            reason,
        };
        if !var.settable_in(SetState::Stepping) {
            return Err(bad(format!(
                "{setter} can set only inputs and tunable parameters, not a variable of causality {} and variability {}",
                xml_name(var.causality),
                xml_name(var.variability)
            )));
        }
        self.usable(port)?;
        let kind = Kind::of(var.var_type)
            .ok_or_else(|| bad(format!("{setter} cannot set a String variable")))?;
        Ok((port, var, kind))
    }
}
