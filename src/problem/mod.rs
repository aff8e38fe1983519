//! Problem files: the schema of every section, parsing and `--set`
//! overrides, parameter paths, and validation into designs and methods.

pub mod fields;
pub mod measurement;
pub mod other_model;
pub mod overrides;
pub mod scenario;
pub mod spec;
pub mod tables;
