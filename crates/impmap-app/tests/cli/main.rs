//! The `impmap` command-line tool's integration tests, built as one test binary (one binary
//! links much faster than one per file). Each module is one behaviour, named after it;
//! `common` holds the helpers that run the built `impmap` binary and edit the shipped scenarios.
//!
//! Every test runs `impmap` as a child process in a temporary folder of its own, so the tests
//! share no working directory or environment variable.

mod common;

mod bad_scenarios;
mod check_and_map;
mod early_failures;
mod endless_inputs;
mod experiment_bad_config;
mod experiment_check_stability;
mod experiment_findings;
mod explore_limits;
mod force_log;
mod manifest_and_lock;
mod numbers_for_people;
mod output_folder;
mod outputs_keep_inputs;
mod paper_outputs;
mod progress_bar;
mod reference_out_of_reach;
mod replay_fine_log;
mod replay_log;
mod replay_six_axis;
mod results_schema;
mod rotation_at_pi;
mod singular_run;
mod size_caps;
mod small_messages;
mod stopped_runs;
mod suspicious_inputs;
mod sweep;
mod sweep_urdf;
mod toml_syntax_errors;
mod unknown_table;
mod urdf_experiment;
mod urdf_hostile;
mod urdf_kinematics_and_map;
mod urdf_position_task;
mod urdf_replay;
mod urdf_scenarios;
mod wrong_kind_files;
