//! Real-time admittance controller (being built).
