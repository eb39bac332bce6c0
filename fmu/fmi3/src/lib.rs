//! The FMI 3.0 layer shared by the exporter (`fmu-export`) and the importer (`runner`):
//! the C ABI of `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h` in [`abi`], and
//! `modelDescription.xml` of FMI 3.0 as serde structs in [`md`], written and read with
//! quick-xml.
//!
//! The twin of the `fmi2` crate. The two versions differ in more than names: FMI 3.0
//! has typed variables (`Float64`, `Int32`, …) whose value references are unique
//! across all types, arrays (`<Dimension>`), a `<ModelStructure>` that names
//! variables by value reference rather than by index, a logger that is not variadic,
//! a `bool` Boolean, and a resource *path* rather than a URI.

pub mod abi;
pub mod md;
