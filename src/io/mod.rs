//! Files: every output is written atomically ([`atomic`], for any caller);
//! the command line's run also protects its inputs from being overwritten and
//! removes its temporary files on a signal ([`files`], feature `cli`).

pub mod atomic;
#[cfg(feature = "cli")]
pub mod files;
