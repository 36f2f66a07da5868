//! The core library's integration tests, built as one test binary (one binary links much faster
//! than one per file). Each module is one behaviour, named after it; `common` holds the shared
//! set-up.
//!
//! The binary's global allocator is the per-thread counting allocator of `common::counting`,
//! which the zero-allocation modules (`*_allocates_nothing`) measure with. It counts only the
//! allocations of the thread that measures, and that thread runs nothing but its own test, so
//! the other tests running in parallel in this binary cannot change a measurement.

#[global_allocator]
static GLOBAL: common::counting::Counting = common::counting::Counting;

mod common;

mod batch_allocates_nothing;
mod batch_matches_scalar;
mod controller_allocates_nothing;
mod controller_cic_ik;
mod controller_config_errors;
mod controller_damping_design;
mod controller_gain_blend;
mod controller_hold_deceleration;
mod controller_matches_joint_law;
mod controller_reset_at;
mod controller_safety;
mod controller_sensor;
mod controller_static_equilibrium;
mod custom_chain_pose_task;
mod divergence_and_stability;
mod enum_names;
mod force_each_matches_force;
mod gain_validation;
mod ik_planar_round_trip;
mod kinematics_derivatives;
mod lanes_allocate_nothing;
mod lanes_match_scalar;
mod law_errors;
mod law_matches_mapping;
mod ldmm_matches_cic;
mod mapping_round_trip;
mod module_layering;
mod plant_allocates_nothing;
mod plant_dynamics;
mod plant_energy;
mod plant_external_load;
mod plant_invalid_config;
mod plant_tracking;
mod rotation_solver_orders;
mod shared_model;
mod singular_lane_stops_alone;
mod smm_cct_second_order_error;
mod solver_convergence;
mod step_allocates_nothing;
mod urdf;
