//! # impmap-sim: the closed loop
//!
//! The admittance experiment of the paper (spec §5) in software, as a library: a simulated
//! operator pushes the arm, a simulated force sensor reads the push, the admittance
//! controller ([`impmap::control`]) turns the reading into a joint command, the plant
//! ([`impmap::plant`]) follows it, and a CIC twin integrates the ideal Cartesian response to
//! the same processed force. The command-line tool, the Python package and the browser all
//! step this one loop.
//!
//! The API is loop-shaped: build a validated loop once from a typed configuration (the loop
//! borrows or shares one robot model), then call `step()` once per control cycle; each call
//! returns what happened in that cycle as a typed sample, or the [`Failure`] that stopped the
//! loop. `run(n)` steps `n` cycles at once. Stepping allocates nothing.
//!
//! | module | what |
//! | --- | --- |
//! | [`operator`] | the planar operator's hand (spring–damper with a moving target) and the noisy planar force sensor |
//! | [`plant`] | the 2R arm under its position controller and the hand's force |
//! | [`planar`] | the planar loop: [`planar::PlanarLoop`] (hand → sensor → controller → 2R plant → twin) |
//! | [`chain`] | the loop of a serial chain (URDF arm), pose or position task: [`chain::ChainLoop`] (3-D operator → six-axis sensor → controller → chain plant → twin) |
//!
//! Beside them, in this file: [`Events`] (held, limited and saturated cycles) and
//! [`Failure`] (when and why a loop stopped), shared by every loop.

pub mod chain;
pub mod operator;
pub mod planar;
pub mod plant;

use impmap::control::Status;

/// What a loop counted while it ran: held cycles, limited commands, saturated motors.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Events {
    /// Control cycles the controller held (see [`Status::is_held`]).
    pub held_cycles: u64,
    /// The first held cycle: its end time \[s\] and status.
    pub first_hold: Option<(f64, Status)>,
    /// Cycles whose command was velocity- or acceleration-limited.
    pub limited_cycles: u64,
    /// Control periods in which a motor hit its torque limit.
    pub torque_saturated_periods: u64,
    /// Control periods that ended with a joint faster than its velocity limit (the chain
    /// plant's limits; 0 for the planar plant).
    pub velocity_limit_periods: u64,
}

impl Events {
    /// Counts the controller's `status` of the cycle that ends at `end` \[s\].
    #[inline]
    pub fn count(&mut self, status: Status, end: f64) {
        if status.is_held() {
            self.held_cycles += 1;
            if self.first_hold.is_none() {
                self.first_hold = Some((end, status));
            }
        }
        if status.intersects(Status::VELOCITY_LIMITED | Status::ACCELERATION_LIMITED) {
            self.limited_cycles += 1;
        }
    }
}

/// The part of the loop that stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The plant (a non-finite command or torque, or a diverging state).
    Plant,
    /// The CIC twin's integration.
    Twin,
}

/// Why and when a loop stopped: the cycle that began at `time` did not complete.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// Start time of the cycle that failed \[s\].
    pub time: f64,
    /// What stopped.
    pub stage: Stage,
    /// The error it returned.
    pub error: impmap::Error,
}

impl std::fmt::Display for Failure {
    /// `the plant stopped: <error>` or `the CIC twin stopped: <error>`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.stage {
            Stage::Plant => write!(f, "the plant stopped: {}", self.error),
            Stage::Twin => write!(f, "the CIC twin stopped: {}", self.error),
        }
    }
}

impl std::error::Error for Failure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}
