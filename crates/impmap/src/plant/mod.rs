//! Simulated robot plant: rigid-body dynamics and a joint position controller (being built).
