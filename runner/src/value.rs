//! Start values given as text (`NAME=VALUE` on the command line, JSON in a system
//! file), typed by the variable they are for.

use fmi2::md::VarType;

use crate::error::{Error, Result};

/// A typed value of an FMI 2.0 variable. Enumerations are `Integer`s.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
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
            VarType::Real => match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Value::Real(v)),
                Ok(_) => Err(bad("a Real start value must be finite")),
                Err(_) => Err(bad("expected a Real number such as 0.5 or 1e-3")),
            },
            VarType::Integer | VarType::Enumeration => t
                .parse::<i32>()
                .map(Value::Integer)
                .map_err(|_| bad("expected a 32-bit Integer such as 3")),
            VarType::Boolean => match t.to_ascii_lowercase().as_str() {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(bad("expected a Boolean: true, false, 1 or 0")),
            },
            VarType::String => Ok(Value::String(text.to_string())),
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
            Value::parse("0.5", VarType::Real).unwrap(),
            Value::Real(0.5)
        );
        assert_eq!(
            Value::parse(" 1e-3 ", VarType::Real).unwrap(),
            Value::Real(1e-3)
        );
        assert_eq!(
            Value::parse("-7", VarType::Integer).unwrap(),
            Value::Integer(-7)
        );
        assert_eq!(
            Value::parse("2", VarType::Enumeration).unwrap(),
            Value::Integer(2)
        );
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
            ("abc", VarType::Real),
            ("nan", VarType::Real),
            ("inf", VarType::Real),
            ("1.5", VarType::Integer),
            ("99999999999", VarType::Integer),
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
