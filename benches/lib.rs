//! The benchmarks of stickslip live in this package's bench targets, apart from the
//! library so that `cargo test` does not build criterion. Run them with
//! `cargo bench -p stickslip-benches --bench NAME` from the repository root.
