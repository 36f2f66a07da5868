//! What every pipeline reads and writes with, and no pipeline owns: the scenario files' TOML
//! readers with their located errors ([`toml_util`]), the bounded reading of every input file
//! ([`input`]), the staged, whole-or-nothing writing of outputs and their manifest
//! ([`output`]), and the provenance block of every `summary.json` ([`provenance`]).

pub mod input;
pub mod output;
pub mod provenance;
pub mod toml_util;
