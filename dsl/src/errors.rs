//! The language's errors. The files it reads and writes fail with a typed
//! [`FileError`] that names the path and what was being done. Script errors become
//! `file:line:col: message` here, in one place ([`Describer`]), with a suggestion where
//! one is obvious: the nearest variable or property name written in the same file,
//! the nearest function, or the parameter types a function takes when it was called
//! with others. Errors inside functions and modules name the innermost place first,
//! then where it was called from.

use std::io;
use std::path::{Path, PathBuf};

use rhai::{Engine, EvalAltResult, ParseError, ParseErrorType, Position};
use runner::suggest::nearest;

use crate::limits::Limits;

/// A file or folder of a run (a journal, a manifest, a results folder) that could
/// not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// An I/O call failed: `action` says what it was for.
    #[error("{}: cannot {action}: {error}", path.display())]
    Io {
        action: &'static str,
        path: PathBuf,
        error: io::Error,
    },
    /// A file's JSON is not what it should hold.
    #[error("{}: {what}: {error}", path.display())]
    Json {
        what: &'static str,
        path: PathBuf,
        error: serde_json::Error,
    },
}

impl FileError {
    /// `Err` of an I/O call's `error` on `path`, for `map_err`.
    pub fn io<'a>(
        action: &'static str,
        path: &'a Path,
    ) -> impl FnOnce(io::Error) -> FileError + 'a {
        move |error| FileError::Io {
            action,
            path: path.to_path_buf(),
            error,
        }
    }

    /// `Err` of a value that cannot be written as JSON into `path`, for `map_err`.
    pub fn unwritable(path: &Path) -> impl FnOnce(serde_json::Error) -> FileError + '_ {
        FileError::json("cannot write it as JSON", path)
    }

    /// `Err` of JSON that does not parse (or serialise) as `what` says, for `map_err`.
    pub fn json<'a>(
        what: &'static str,
        path: &'a Path,
    ) -> impl FnOnce(serde_json::Error) -> FileError + 'a {
        move |error| FileError::Json {
            what,
            path: path.to_path_buf(),
            error,
        }
    }
}

/// A journal's writer keeps its first error and gives it to every later call.
impl Clone for FileError {
    fn clone(&self) -> FileError {
        match self {
            FileError::Io {
                action,
                path,
                error,
            } => FileError::Io {
                action,
                path: path.clone(),
                // The same kind and text: io::Error itself is not Clone.
                error: io::Error::new(error.kind(), error.to_string()),
            },
            FileError::Json { what, path, error } => FileError::Json {
                what,
                path: path.clone(),
                // A custom error shows its text alone, which holds the place.
                error: serde::de::Error::custom(error.to_string()),
            },
        }
    }
}

/// Describes errors of the script `main` (as the user named it).
pub struct Describer<'a> {
    pub engine: &'a Engine,
    pub main: &'a Path,
    pub limits: Limits,
}

/// A place in a file.
struct Place {
    file: String,
    pos: Position,
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.pos.line(), self.pos.position()) {
            (Some(line), Some(col)) => write!(f, "{}:{line}:{col}", self.file),
            (Some(line), None) => write!(f, "{}:{line}", self.file),
            _ => f.write_str(&self.file),
        }
    }
}

/// A path for messages: relative to the current folder when it lies inside it.
pub fn shown(path: &Path) -> String {
    std::env::current_dir()
        .ok()
        .and_then(|cwd| path.strip_prefix(cwd).ok().map(Path::to_path_buf))
        .unwrap_or_else(|| path.to_path_buf())
        .display()
        .to_string()
}

impl Describer<'_> {
    fn main_file(&self) -> String {
        self.main.display().to_string()
    }

    /// A parse error of the file `file` (the script, or a module).
    pub fn parse(&self, err: &ParseError, file: &str) -> String {
        let place = Place {
            file: file.to_string(),
            pos: err.position(),
        };
        format!("{place}: {}", self.parse_message(&err.0, file))
    }

    fn parse_message(&self, t: &ParseErrorType, file: &str) -> String {
        match t {
            ParseErrorType::VariableUndefined(name) => {
                format!("unknown variable \"{name}\"{}", self.word_hint(name, file))
            }
            ParseErrorType::ModuleUndefined(name) => {
                format!("unknown module \"{name}\" (import it first: import \"path\" as {name};)")
            }
            other => other.to_string(),
        }
    }

    /// The full description of a runtime (or wrapped parse) error.
    pub fn runtime(&self, err: &EvalAltResult) -> String {
        let mut trail: Vec<String> = Vec::new();
        let (place, message) = self.walk(err, self.main_file(), &mut trail);
        let mut text = format!("{place}: {message}");
        for t in trail.iter().rev() {
            text.push_str("\n    ");
            text.push_str(t);
        }
        text
    }

    /// The innermost place and message; `trail` gets the calls on the way, outermost
    /// first.
    fn walk(&self, err: &EvalAltResult, file: String, trail: &mut Vec<String>) -> (Place, String) {
        match err {
            EvalAltResult::ErrorInFunctionCall(name, source, inner, pos) => {
                let what = if name.starts_with("anon$") {
                    "in the function called from here".to_string()
                } else {
                    format!("in {name}(), called from here")
                };
                if !pos.is_none() {
                    trail.push(format!(
                        "{}: {what}",
                        Place {
                            file: file.clone(),
                            pos: *pos
                        }
                    ));
                }
                let inner_file = if source.is_empty() {
                    file
                } else {
                    shown(Path::new(source))
                };
                self.walk(inner, inner_file, trail)
            }
            EvalAltResult::ErrorInModule(name, inner, pos) => {
                if !pos.is_none() {
                    trail.push(format!(
                        "{}: in the module imported here",
                        Place {
                            file: file.clone(),
                            pos: *pos
                        }
                    ));
                }
                let module_file = if Path::new(name).is_absolute() {
                    shown(Path::new(name))
                } else {
                    file
                };
                self.walk(inner, module_file, trail)
            }
            leaf => {
                let message = self.leaf_message(leaf, &file);
                (
                    Place {
                        file,
                        pos: leaf.position(),
                    },
                    message,
                )
            }
        }
    }

    fn leaf_message(&self, err: &EvalAltResult, file: &str) -> String {
        match err {
            EvalAltResult::ErrorParsing(t, _) => self.parse_message(t, file),
            EvalAltResult::ErrorRuntime(value, _) => value.to_string(),
            EvalAltResult::ErrorVariableNotFound(name, _) => {
                format!("unknown variable \"{name}\"{}", self.word_hint(name, file))
            }
            EvalAltResult::ErrorPropertyNotFound(name, _) => format!(
                "no property or map field \"{name}\"{}",
                self.word_hint(name, file)
            ),
            EvalAltResult::ErrorFunctionNotFound(signature, _) => self.function_message(signature),
            EvalAltResult::ErrorTooManyOperations(_) => format!(
                "the script did not finish within {} operations (an endless loop?); stopped. If it is meant to run longer, raise the limit with --max-operations",
                self.limits.max_operations
            ),
            EvalAltResult::ErrorStackOverflow(_) => format!(
                "function calls nested deeper than {} levels (endless recursion?); stopped",
                self.limits.max_call_levels
            ),
            EvalAltResult::ErrorDataTooLarge(what, _) => format!(
                "{what} is larger than a script may make (strings up to {} bytes, arrays up to {} items, maps up to {} fields)",
                crate::limits::MAX_STRING,
                crate::limits::MAX_ARRAY,
                crate::limits::MAX_MAP
            ),
            EvalAltResult::ErrorModuleNotFound(path, _) => format!("no module \"{path}\""),
            other => {
                // Rhai's text ends with " (line L, position C)", which the place says.
                let text = other.to_string();
                let suffix = format!(" ({})", other.position());
                text.strip_suffix(&suffix).unwrap_or(&text).to_string()
            }
        }
    }

    /// "function not found: name (types)": the nearest function, or the parameter
    /// types of the same name.
    fn function_message(&self, signature: &str) -> String {
        let name = signature
            .split([' ', '('])
            .next()
            .unwrap_or(signature)
            .trim();
        let got = signature[name.len()..].trim();
        let signatures = self.engine.gen_fn_signatures(true);
        let same: Vec<&String> = signatures
            .iter()
            .filter(|s| s.split('(').next() == Some(name))
            .collect();
        if !same.is_empty() {
            let mut listed: Vec<String> = same.iter().map(|s| readable(s)).collect();
            listed.sort();
            listed.dedup();
            let hint = if matches!(name, "<" | "<=" | ">" | ">=" | "==" | "!=")
                && got.contains("Signal")
            {
                " (conditions compare signals with <, <=, > and >=)"
            } else {
                ""
            };
            return format!(
                "{name} cannot take the arguments {}{hint}; it takes: {}",
                types(got),
                listed.join("; ")
            );
        }
        let names: Vec<&str> = signatures
            .iter()
            .filter_map(|s| s.split('(').next())
            .collect();
        let suggestion = nearest(name, names.iter().copied())
            .map(|s| format!("; did you mean \"{s}\"?"))
            .unwrap_or_default();
        format!("unknown function {name} {}{suggestion}", types(got))
    }

    /// "; did you mean "x"?" with the nearest other word of `file`.
    fn word_hint(&self, name: &str, file: &str) -> String {
        let path = PathBuf::from(file);
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let words: Vec<&str> = identifiers(&text).filter(|w| *w != name).collect();
        nearest(name, words.iter().copied())
            .map(|s| format!("; did you mean \"{s}\"?"))
            .unwrap_or_default()
    }
}

/// A signature as Rhai's metadata writes it, with the Rust type names made short:
/// `add(s: &mut SystemSpec, name: &str, fmu: &str) -> Result<()>` → `add(System, name,
/// fmu)` is too lossy, so only paths are dropped.
fn readable(signature: &str) -> String {
    let mut out = String::new();
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        out.push_str(word.rsplit("::").next().unwrap_or(word));
        word.clear();
    };
    for c in signature.chars() {
        if c.is_alphanumeric() || c == '_' || c == ':' {
            word.push(c);
        } else {
            flush(&mut word, &mut out);
            out.push(c);
        }
    }
    flush(&mut word, &mut out);
    // The return type says nothing to a script writer; closures have no parameter
    // names ("_: ").
    let out = out.split(" -> ").next().unwrap_or(&out).replace("_: ", "");
    types(&out)
}

/// Rust type names as a script writer knows them.
fn types(text: &str) -> String {
    text.replace("&str | ImmutableString | String", "string")
        .replace("Dynamic", "?")
        .replace("ImmutableString", "string")
        .replace("&str", "string")
        .replace("&mut ", "")
        .replace("SystemSpec", "System")
        .replace("RunResult", "Run")
        .replace("PlotSpec", "Plot")
}

/// The identifier-like words of a text.
fn identifiers(text: &str) -> impl Iterator<Item = &str> {
    text.split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| {
            w.chars()
                .next()
                .is_some_and(|c| c.is_alphabetic() || c == '_')
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_and_signatures() {
        let words: Vec<&str> = identifiers("let speed = 3.5 * x_1o; // ok").collect();
        assert_eq!(words, ["let", "speed", "x_1o", "ok"]);
        assert_eq!(
            readable("add(s: &mut dsl::system::SystemSpec, name: &str, fmu: &str) -> RhaiResult"),
            "add(s: System, name: string, fmu: string)"
        );
        assert_eq!(
            readable("add(_: SystemSpec, _: &str, _: &str) -> Result<(), Box<EvalAltResult>>"),
            "add(System, string, string)"
        );
    }
}
