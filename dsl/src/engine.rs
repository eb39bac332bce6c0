//! The one Rhai engine of a script run: its limits, its sandbox, and every script
//! function registered as a typed Rust function.

use std::sync::Arc;

use rhai::Engine;

use crate::context::Context;
use crate::limits::{MAX_ARRAY, MAX_CALL_LEVELS, MAX_MAP, MAX_STRING};
use crate::sandbox::Resolver;

/// The engine for the script of `ctx`.
pub fn build(ctx: &Arc<Context>) -> Engine {
    let mut engine = Engine::new();
    engine
        .set_max_operations(ctx.options.max_operations)
        .set_max_call_levels(MAX_CALL_LEVELS)
        .set_max_expr_depths(64, 32)
        .set_max_string_size(MAX_STRING)
        .set_max_array_size(MAX_ARRAY)
        .set_max_map_size(MAX_MAP)
        .set_max_modules(64)
        .set_max_variables(10_000)
        .set_max_functions(10_000)
        // A misspelt variable is an error when the script is compiled, and so is a
        // missing map field when it is read, rather than an empty value later on.
        .set_strict_variables(true)
        .set_fail_on_invalid_map_property(true)
        .set_module_resolver(Resolver::new(
            ctx.sandbox.clone(),
            &ctx.script,
            ctx.imports.clone(),
        ));
    // Code from strings would escape the file:line:col of its errors.
    engine.disable_symbol("eval");
    if ctx.options.echo {
        engine.on_print(|text| println!("{text}"));
        engine.on_debug(|text, source, pos| {
            eprintln!("{}:{pos}: {text}", source.unwrap_or("script"))
        });
    } else {
        engine.on_print(|_| {});
        engine.on_debug(|_, _, _| {});
    }
    crate::rows::register(&mut engine);
    crate::expr::register(&mut engine);
    crate::system::register(&mut engine, ctx);
    crate::run::register(&mut engine, ctx);
    crate::checks::register(&mut engine, ctx);
    crate::sweep::register(&mut engine, ctx);
    crate::boundary::register(&mut engine, ctx);
    crate::table::register(&mut engine, ctx);
    crate::plot::register(&mut engine, ctx);
    crate::criteria::register(&mut engine);
    crate::sampling::register(&mut engine);
    crate::probability::register(&mut engine, ctx);
    engine
}

/// The names of the script functions and properties (not operators, nor the text
/// forms `to_string`/`to_debug`), sorted: what `dsl/README.md` documents.
pub fn function_names() -> Vec<String> {
    let sandbox = crate::sandbox::Sandbox {
        script_dir: Default::default(),
        lib_dir: None,
        results: Default::default(),
    };
    let Ok(ctx) = Context::new(std::path::Path::new("-"), sandbox, Default::default()) else {
        return Vec::new();
    };
    let engine = build(&Arc::new(ctx));
    let mut names: Vec<String> = engine
        .gen_fn_signatures(false)
        .into_iter()
        .filter_map(|s| {
            let name = s.split('(').next()?.to_string();
            let name = name
                .strip_prefix("get$")
                .or_else(|| name.strip_prefix("set$"))
                .unwrap_or(&name)
                .to_string();
            // Indexers (`index$get$`) are `[]`, an operator.
            let word = name.chars().next()?.is_alphabetic() && !name.contains('$');
            (word && name != "to_string" && name != "to_debug").then_some(name)
        })
        .collect();
    names.sort();
    names.dedup();
    names
}
