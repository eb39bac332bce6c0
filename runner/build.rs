//! Compiles the variadic `fmi2CallbackLogger` shim: stable Rust cannot define a C
//! variadic function, so the formatting (`vsnprintf`) happens in C.

fn main() {
    println!("cargo:rerun-if-changed=c/logger.c");
    cc::Build::new()
        .file("c/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("runner_logger");
}
