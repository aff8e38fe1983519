//! Problem files: the schema of every section, parsing and `--set`
//! overrides, parameter paths, and validation into designs and methods.

pub mod fields;
pub mod spec;
