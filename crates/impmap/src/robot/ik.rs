//! Exact inverse kinematics (being built).
