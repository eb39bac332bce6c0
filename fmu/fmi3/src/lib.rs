//! The FMI 3.0 layer shared by the exporter (`fmu-export`) and the importer (`runner`):
//! the C ABI of `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h` in [`abi`], and
//! `modelDescription.xml` of FMI 3.0 as serde structs in [`md`], written and read with
//! quick-xml.
//!
//! The twin of the `fmi2` crate. The two versions differ in more than names. FMI 3.0 has
//! typed variables (`Float64`, `Int32`, …) whose value references are unique across all
//! types, and arrays (`<Dimension>`). Its `<ModelStructure>` names variables by value
//! reference rather than by index. Its logger is not variadic, its Boolean a `bool`, and
//! its resource location a *path* rather than a URI.

pub mod abi;
pub mod md;
