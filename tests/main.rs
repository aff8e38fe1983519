//! Every integration test, linked as one binary: one link instead of one per
//! file, and one harness whose threads balance the slow tests against the
//! fast ones. Each module is a file of this directory; `common` holds the
//! independent references they share. Add a test file here as a `mod`.

mod common;

mod advisor;
mod answers_text;
mod cancel;
mod cli;
mod compare_models;
mod derived_and_repeated_inputs;
mod error_catalogue;
mod exact_engine;
mod figures_legible;
mod fuzz_merge_and_outputs;
mod fuzz_problem_files;
mod honest_outputs;
mod identify;
mod identify_models;
mod layering;
mod library_api;
mod numerical;
mod output_safety;
mod parquet;
mod properties;
mod readme;
mod report;
mod report_honesty;
mod report_provenance;
mod schema;
mod serve;
mod sticking_time;
mod sweep;
mod throughput;
mod trust_advisor;
mod trust_cli;
mod trust_engine;
mod trust_files;
mod trust_inputs;
