//! One scenario's comparison on the batched engine, its joint models side by side: the
//! planar 2R arm's ([`PlanarArm<2>`](crate::robot::PlanarArm)) CIC reference and its joint
//! models (SMM, CCT, LDMM, in any order and number) advanced together, one model per lane of
//! [`batch`](super::batch)'s structure-of-arrays state, so that the three joint models of the
//! paper's scenario take one pass of the vectorised step loop per step instead of three.
//!
//! Every lane evaluates the torque of each law and keeps its own method's (the laws share
//! the Jacobian, the mass matrix `Jᵀ M_x J` and its solve); everything else is the batched
//! engine's step, operation for operation. So the results equal the scalar engine's
//! [`Comparison`](super::Comparison) of the same scenario bit for bit, for CIC and for every
//! model: the final states, the per-step error statistics (window maxima included), and the
//! failures — a model that stops (singular configuration or mass matrix, non-finite force,
//! state or acceleration, the divergence guard) stops alone, at the same step with the same
//! error, and the other lanes run on. With up to three methods CIC takes the register's spare
//! lane: one pass per step advances CIC and every joint model, and the models' error
//! statistics read CIC's new tip from that lane. The force is the scenario's one input,
//! evaluated once per time for all lanes.
//!
//! With [`LANES`](super::batch::LANES) methods or more the models take several passes, four
//! methods each, and CIC a pass of its own (the same values in every lane); spare lanes of
//! the last pass repeat its last method and are not reported. Any solver of
//! the batched engine, any step size, error windows and singularity threshold as
//! [`BatchConfig`] says. The CPU is chosen at run time ([`Isa`]); both paths give the same
//! bits, and [`LaneComparison::run`] allocates nothing.

use super::batch::{Batch, BatchCell, BatchConfig, CellOutcome, Isa};
use crate::force::ForceInput;
use crate::Result;

/// One planar comparison with its joint models as lanes of the batched engine (see the
/// module docs).
#[derive(Debug, Clone)]
pub struct LaneComparison<'a, F> {
    batch: Batch<'a, F>,
}

impl<'a, F: ForceInput<2>> LaneComparison<'a, F> {
    /// Builds the comparison of `cell` (arm, gains, equilibrium `θ₀` \[rad\], force `F(t)`
    /// \[N\] in the base frame) with the methods, solver, step `h` \[s\], number of steps,
    /// singularity threshold and error windows \[s\] of `cfg`, at rest at the equilibrium at
    /// `t = 0`, as [`Comparison::new`](super::Comparison::new) builds it.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter) naming `step`, or anything
    /// [`Comparison::new`](super::Comparison::new) refuses for this cell (a singular
    /// equilibrium, for one).
    pub fn new(cfg: &BatchConfig, cell: BatchCell<'a, F>) -> Result<Self> {
        Ok(Self {
            batch: Batch::with_lanes(cfg, cell)?,
        })
    }

    /// Completed steps.
    #[must_use]
    pub fn steps_done(&self) -> u64 {
        self.batch.steps_done()
    }

    /// Runs the remaining steps of [`BatchConfig::steps`] with the step loop compiled for
    /// `isa` (the portable loop where the processor lacks it). Allocates nothing.
    pub fn run(&mut self, isa: Isa) {
        self.batch.run(isa);
    }

    /// What the comparison gave so far: the CIC reference and the joint models in the order
    /// of [`BatchConfig::methods`], with the fields the scalar engine's accessors report
    /// (final states \[rad, rad/s\] and \[m, m/s\], failures, error statistics \[m\], task
    /// velocity `J θ̇` \[m/s\]).
    #[must_use]
    pub fn outcome(&self) -> CellOutcome {
        self.batch.lane_outcome()
    }
}
