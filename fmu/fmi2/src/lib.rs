//! The FMI 2.0 layer shared by the exporter (`fmu-export`) and the importer (`runner`). It
//! holds the C ABI of `fmi2Functions.h` in [`abi`] and `modelDescription.xml` as serde
//! structs in [`md`], written and read with quick-xml. In [`rules`] is the one table of
//! which variables may be set in which state.

pub mod abi;
pub mod md;
pub mod rules;
