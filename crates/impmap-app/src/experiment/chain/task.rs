//! The task of a URDF experiment, as the app sees it: a pose task (`M = 6`, the tip's
//! position and orientation, [`Pose`]) or a position task (`M = 3`, the tip's position,
//! `Vector<3>`). The closed loop ([`impmap_sim::chain`]), the replay and the twins are
//! written once, generic in the task; [`on_task`] is the one place that picks the chain's
//! joint count `N` and the task.
//!
//! The operator and the sensor are six-axis in both cases. For a position task only the force
//! part of the processed wrench drives the controller and its twin (moments are not part of
//! the task): [`ChainTask::controller_input`] takes the reading's force to the tip in base
//! axes (bias, tool gravity and mount, at the command's tip orientation), and the controller's
//! own three-axis processing does the rest (range check on `|f|`, low-pass, dead band, axis
//! selection of `fx, fy, fz`).

use super::config::ChainExperiment;
use crate::error::{AppError, AppResult};
use crate::simulate::chain::scenario::{TaskGains, TaskKind};
use impmap::robot::{Chain, Pose, SerialChain};
use impmap::{with_chain, CartesianGains, Vector};
pub use impmap_sim::chain::ChainTask;

/// What a URDF experiment needs of its task's pose type (`Pose` for `M = 6`, `Vector<3>` for
/// `M = 3`) beyond what the closed loop needs ([`ChainTask`]: coordinates, sensor
/// processing, controller input).
pub trait ExperimentTask<const M: usize>: ChainTask<M> {
    /// The task, as named in files and summaries.
    const KIND: TaskKind;

    /// The `M×M` Cartesian gains of the experiment, if they are of this task's size.
    fn gains(g: &TaskGains) -> Option<CartesianGains<M>>;
}

impl ExperimentTask<6> for Pose {
    const KIND: TaskKind = TaskKind::Pose;

    fn gains(g: &TaskGains) -> Option<CartesianGains<6>> {
        match g {
            TaskGains::Pose(g) => Some(*g),
            _ => None,
        }
    }
}

impl ExperimentTask<3> for Vector<3> {
    const KIND: TaskKind = TaskKind::Position;

    fn gains(g: &TaskGains) -> Option<CartesianGains<3>> {
        match g {
            TaskGains::Position(g) => Some(*g),
            _ => None,
        }
    }
}

/// A computation generic in the joint count `N` and the task (`M`, `P`), run by [`on_task`].
pub(crate) trait TaskRun {
    /// What it returns.
    type Output;

    /// Runs on the chain `c` with the task of pose type `P`.
    ///
    /// # Errors
    /// Whatever the computation reports.
    fn run<const N: usize, const M: usize, P>(self, c: &Chain<N>) -> AppResult<Self::Output>
    where
        P: ExperimentTask<M>,
        Chain<N>: SerialChain<N, M, Pose = P>;
}

/// Runs `v` on `exp`'s chain and task: the one dispatch of the URDF experiment and replay.
///
/// # Errors
/// [`AppError::Usage`] for a planar task (the reader refuses it); else `v`'s errors.
pub(crate) fn on_task<V: TaskRun>(exp: &ChainExperiment, v: V) -> AppResult<V::Output> {
    with_chain!(&exp.chain, c, N => match exp.task {
        TaskKind::Pose => v.run::<N, 6, Pose>(c),
        TaskKind::Position => v.run::<N, 3, Vector<3>>(c),
        TaskKind::Planar => Err(AppError::Usage(
            "a URDF experiment runs a pose or a position task, not a planar one".into(),
        )),
    })
}
