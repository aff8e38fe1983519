//! Files: every output is written atomically, inputs are protected from
//! being overwritten, and temporary files are removed on a signal.

pub mod files;
