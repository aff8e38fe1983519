//! Every integration test, linked as one binary: one link instead of one per
//! file, and one harness whose threads balance the slow tests against the
//! fast ones. Each module is a file of this directory; `common` holds the
//! independent references they share. Add a test file here as a `mod`.

mod common;

mod advisor;
mod answers_text;
mod cancel;
mod cli;
mod compare;
mod delimiters;
mod docs;
mod drive_train;
mod error_messages;
mod exact_engine;
mod figures;
mod friction_record;
mod identify;
mod identify_drive;
mod identify_driven;
mod identify_models;
mod layering;
mod library_api;
mod merge;
mod numerical;
mod output_files;
mod parquet;
mod problem_files;
mod properties;
mod report;
mod risk;
mod safe_region;
mod schema;
mod serve;
mod simulate;
mod steady_sliding;
mod sticking_time;
mod sweep;
mod sweep_drive;
mod sweep_fast_path;
mod units;
