//! What every script function uses: its error, its number arguments, the type of a
//! value as a script writer knows it, a value as JSON, and the rule that sweep points
//! have no side effects.

use std::cell::Cell;

use rhai::{Dynamic, EvalAltResult};
use serde_json::Value;

/// What a script function returns: its value, or the error Rhai reports at the call.
/// Rhai's own name for this type, which rhai keeps to itself.
pub type RhaiResultOf<T> = Result<T, Box<EvalAltResult>>;

/// A script error with `message`; Rhai adds the position of the call.
pub fn fail(message: impl std::fmt::Display) -> Box<EvalAltResult> {
    Box::new(EvalAltResult::ErrorRuntime(
        message.to_string().into(),
        rhai::Position::NONE,
    ))
}

/// A number given as a Rhai integer or float.
pub fn number(value: &Dynamic, what: &str) -> RhaiResultOf<f64> {
    if let Ok(v) = value.as_float() {
        return Ok(v);
    }
    if let Ok(v) = value.as_int() {
        return Ok(v as f64);
    }
    Err(fail(format!(
        "{what} must be a number, not {}",
        describe_type(value)
    )))
}

/// The type of a value as a script writer knows it.
pub fn describe_type(value: &Dynamic) -> String {
    match value.type_name() {
        "()" => "() (nothing)".into(),
        "i64" => "an integer".into(),
        "f64" => "a float".into(),
        "string" | "ImmutableString" => format!("the string \"{value}\""),
        "bool" => "a bool".into(),
        "array" => "an array".into(),
        "map" => "a map".into(),
        other => format!("a {}", other.rsplit("::").next().unwrap_or(other)),
    }
}

/// A Rhai value as JSON (numbers, strings, bools, arrays and maps of them).
pub fn to_json(value: &Dynamic) -> RhaiResultOf<Value> {
    rhai::serde::from_dynamic::<Value>(value).map_err(|_| {
        fail(format!(
            "{} cannot be recorded: use numbers, strings, bools, and arrays or maps of them",
            describe_type(value)
        ))
    })
}

/// A sweep's or file's name: letters, digits, `_`, `-` and `.`, so it makes a file
/// name everywhere.
pub fn check_name(what: &str, name: &str) -> RhaiResultOf<()> {
    if crate::records::valid_name(name) {
        Ok(())
    } else {
        Err(fail(format!(
            "the {what} name \"{name}\" must be letters, digits, '_', '-' and '.' (it names files)"
        )))
    }
}

thread_local! {
    /// Set while this thread runs a sweep point or a boundary evaluation.
    static ISOLATED: Cell<Option<&'static str>> = const { Cell::new(None) };
}

/// Marks the current thread as running `what` (a sweep point) until dropped.
pub struct Isolated(Option<&'static str>);

impl Isolated {
    pub fn enter(what: &'static str) -> Isolated {
        Isolated(ISOLATED.with(|c| c.replace(Some(what))))
    }
}

impl Drop for Isolated {
    fn drop(&mut self) {
        ISOLATED.with(|c| c.set(self.0));
    }
}

/// Refuses `function` inside a sweep point or boundary evaluation: those run in
/// parallel (or are repeated), so a check, figure or file made there would depend on
/// the order of the threads.
pub fn outside_points(function: &str) -> RhaiResultOf<()> {
    match ISOLATED.with(Cell::get) {
        None => Ok(()),
        Some(what) => Err(fail(format!(
            "{function}() cannot be called inside {what}: its points run in parallel; return the values from the function and call {function}() after it"
        ))),
    }
}
