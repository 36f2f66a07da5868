//! URDF chains (one module of the library test binary): kinematics against Pinocchio's golden data, random chains against finite
//! differences, the FUM SCARA's URDF against `PlanarArm`, and the catalogue of refused files.
//! Each module is one behaviour.

mod bad_urdf;
mod chain_plant_tracking;
mod chain_reach;
pub mod common;
mod controller_is_the_joint_law;
pub mod controller_pose_task;
mod controller_robustness;
mod controller_tool_gravity;
mod dynamics_pinocchio;
mod golden_pinocchio;
mod hostile_urdf;
mod kinematics_allocates_nothing;
mod law_matches_assembled_mass;
mod ldmm_matches_cic_on_se3;
mod nullspace_projector;
mod panda_software_experiment;
mod planar_pose_task;
mod planar_urdf_matches_planar_arm;
mod pose_comparison;
mod random_chains;
mod redundant_ldmm;
mod singularity_measure;
mod so3_exp_log;
mod stage_clearance;
mod tool_gravity_compensation;
