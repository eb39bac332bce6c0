//! The FMI 3.0 Co-Simulation side of the kit, beside the FMI 2.0 one: the model
//! description from the same table ([`description`]) and the `fmi3*` functions
//! ([`ffi`]) over the same instance code. One binary exports both symbol sets (their
//! names never clash), so the FMI 2.0 and the FMI 3.0 archive carry the same binary.

pub mod description;
#[doc(hidden)]
pub mod ffi;

pub use description::{
    instantiation_token, model_description3, model_description3_xml, time_reference, TIME_NAME,
};
