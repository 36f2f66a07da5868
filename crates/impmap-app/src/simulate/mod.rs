//! The simulation pipeline of `impmap paper` and `impmap simulate` on planar arms: the scenario
//! file ([`scenario`]), the run of CIC and the joint models side by side ([`run`]), its
//! `summary.json` ([`summary`], whose schema the other pipelines share), `timeseries.csv`
//! ([`export`]), the paper's figure set ([`figures`]), the one-page report ([`report`]) and the
//! terminal's summary table ([`table`]). URDF scenarios have their own pipeline in
//! [`chain`], which reuses these.

pub mod chain;
pub mod export;
pub mod figures;
pub mod report;
pub mod run;
pub mod scenario;
pub mod summary;
pub mod table;
