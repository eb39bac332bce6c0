//! Start values given as text (`NAME=VALUE` on the command line, JSON in a system
//! file), typed by the variable they are for.

use crate::model::VarType;

use crate::error::{Error, Result};

/// A typed value of a variable. FMI 2.0 enumerations are `Integer`s, FMI 3.0 ones
/// `Int64`s.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Int64(i64),
    Boolean(bool),
    String(String),
}

impl Value {
    /// Parses `text` as a value of type `ty`: a finite number for Real, an integer for
    /// Integer and Enumeration, `true`/`false`/`1`/`0` for Boolean, anything for String.
    pub fn parse(text: &str, ty: VarType) -> Result<Value> {
        let bad = |reason: &str| Error::BadValue {
            text: text.to_string(),
            reason: reason.to_string(),
        };
        let t = text.trim();
        match ty {
            VarType::Float64 => match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Value::Real(v)),
                Ok(_) => Err(bad("a Real start value must be finite")),
                Err(_) => Err(bad("expected a Real number such as 0.5 or 1e-3")),
            },
            VarType::Int32 => t
                .parse::<i32>()
                .map(Value::Integer)
                .map_err(|_| bad("expected a 32-bit Integer such as 3")),
            VarType::Int64 => t
                .parse::<i64>()
                .map(Value::Int64)
                .map_err(|_| bad("expected a 64-bit Integer such as 3")),
            VarType::Boolean => match t.to_ascii_lowercase().as_str() {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(bad("expected a Boolean: true, false, 1 or 0")),
            },
            VarType::String => Ok(Value::String(text.to_string())),
            VarType::Unsupported => Err(bad("the runner does not set variables of this type")),
        }
    }
}

/// Splits `NAME=VALUE` at the first `=`.
pub fn parse_assignment(text: &str) -> Result<(&str, &str)> {
    match text.split_once('=') {
        Some((name, value)) if !name.trim().is_empty() => Ok((name.trim(), value)),
        _ => Err(Error::BadValue {
            text: text.to_string(),
            reason: "expected NAME=VALUE, for example throttle=0.5".to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_by_type() {
        assert_eq!(
            Value::parse("0.5", VarType::Float64).unwrap(),
            Value::Real(0.5)
        );
        assert_eq!(
            Value::parse(" 1e-3 ", VarType::Float64).unwrap(),
            Value::Real(1e-3)
        );
        assert_eq!(
            Value::parse("-7", VarType::Int32).unwrap(),
            Value::Integer(-7)
        );
        assert_eq!(Value::parse("2", VarType::Int64).unwrap(), Value::Int64(2));
        assert_eq!(
            Value::parse("TRUE", VarType::Boolean).unwrap(),
            Value::Boolean(true)
        );
        assert_eq!(
            Value::parse("0", VarType::Boolean).unwrap(),
            Value::Boolean(false)
        );
        assert_eq!(
            Value::parse(" a b", VarType::String).unwrap(),
            Value::String(" a b".into())
        );
        for (text, ty) in [
            ("abc", VarType::Float64),
            ("nan", VarType::Float64),
            ("inf", VarType::Float64),
            ("1.5", VarType::Int32),
            ("99999999999", VarType::Int32),
            ("yes", VarType::Boolean),
        ] {
            let e = Value::parse(text, ty).unwrap_err().to_string();
            assert!(e.contains(text), "{e}");
        }
    }

    #[test]
    fn splits_assignments() {
        assert_eq!(parse_assignment("k=2").unwrap(), ("k", "2"));
        assert_eq!(parse_assignment(" e1.k = 2").unwrap(), ("e1.k", " 2"));
        assert_eq!(parse_assignment("s=a=b").unwrap(), ("s", "a=b"));
        assert!(parse_assignment("k").is_err());
        assert!(parse_assignment("=2").is_err());
    }
}
