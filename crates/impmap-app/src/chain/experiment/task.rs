//! The task of a URDF experiment, as the run loop sees it: a pose task (`M = 6`, the tip's
//! position and orientation, [`Pose`]) or a position task (`M = 3`, the tip's position,
//! `Vector<3>`). The loop, the replay and the twins are written once, generic in the task;
//! [`on_task`] is the one place that picks the chain's joint count `N` and the task.
//!
//! The operator and the sensor are six-axis in both cases. For a position task only the force
//! part of the processed wrench drives the controller and its twin (moments are not part of
//! the task): [`ExperimentTask::controller_input`] takes the reading's force to the tip in base
//! axes (bias, tool gravity and mount, at the command's tip orientation), and the controller's
//! own three-axis processing does the rest (range check on `|f|`, low-pass, dead band, axis
//! selection of `fx, fy, fz`).

use super::config::ChainExperiment;
use crate::chain::scenario::{TaskGains, TaskKind};
use crate::error::{AppError, AppResult};
use impmap::control::SensorConfig;
use impmap::law::CicTask;
use impmap::robot::{Chain, Pose, SerialChain, TaskPose, GRAVITY};
use impmap::{with_chain, CartesianGains, Matrix, Vector};

/// What a URDF experiment needs of its task's pose type (`Pose` for `M = 6`, `Vector<3>` for
/// `M = 3`).
pub trait ExperimentTask<const M: usize>: CicTask<M> {
    /// The task, as named in files and summaries.
    const KIND: TaskKind;

    /// The task's part of a tip pose: the pose itself, or its position \[m\] (base frame).
    fn of_pose(p: &Pose) -> Self;

    /// The `M` coordinates written to the outputs: position \[m\], then for a pose the rotation
    /// vector `log(R)^∨` \[rad\] (base axes).
    fn coordinates(&self) -> Vector<M>;

    /// The `M×M` Cartesian gains of the experiment, if they are of this task's size.
    fn gains(g: &TaskGains) -> Option<CartesianGains<M>>;

    /// The controller's processing of this task's `M`-vector: the six-axis configuration
    /// itself for a pose task; for a position task its range check, low-pass, dead band and
    /// axis selection of the force axes (the bias, tool and mount act in
    /// [`ExperimentTask::controller_input`]).
    fn controller_sensor(s: &SensorConfig<6>) -> SensorConfig<M>;

    /// The controller's input for a raw six-axis reading `raw` (sensor axes about the sensor
    /// origin, `[f; m]` \[N, N·m\]): the reading itself for a pose task (the controller does
    /// the six-axis processing); for a position task the force at the tip in base axes \[N\],
    /// `R_s (f − b_f) − m_tool g`, with `R_s = base_R_tip · tip_R_sensor` at the tip
    /// orientation `tip()` of the command. Allocation-free.
    fn controller_input(
        s: &SensorConfig<6>,
        raw: &Vector<6>,
        tip: impl FnOnce() -> Matrix<3, 3>,
    ) -> Vector<M>;
}

impl ExperimentTask<6> for Pose {
    const KIND: TaskKind = TaskKind::Pose;

    fn of_pose(p: &Pose) -> Self {
        *p
    }

    fn coordinates(&self) -> Vector<6> {
        self.deviation_from(&Pose::origin())
    }

    fn gains(g: &TaskGains) -> Option<CartesianGains<6>> {
        match g {
            TaskGains::Pose(g) => Some(*g),
            _ => None,
        }
    }

    fn controller_sensor(s: &SensorConfig<6>) -> SensorConfig<6> {
        *s
    }

    fn controller_input(
        _s: &SensorConfig<6>,
        raw: &Vector<6>,
        _tip: impl FnOnce() -> Matrix<3, 3>,
    ) -> Vector<6> {
        *raw
    }
}

impl ExperimentTask<3> for Vector<3> {
    const KIND: TaskKind = TaskKind::Position;

    fn of_pose(p: &Pose) -> Self {
        p.position
    }

    fn coordinates(&self) -> Vector<3> {
        *self
    }

    fn gains(g: &TaskGains) -> Option<CartesianGains<3>> {
        match g {
            TaskGains::Position(g) => Some(*g),
            _ => None,
        }
    }

    fn controller_sensor(s: &SensorConfig<6>) -> SensorConfig<3> {
        SensorConfig {
            cutoff_hz: s.cutoff_hz,
            dead_band: s.dead_band.map(|d| Vector::<3>::new(d[0], d[1], d[2])),
            keep_axes: s.keep_axes.map(|k| [k[0], k[1], k[2]]),
            max_force: s.max_force,
            ..SensorConfig::default()
        }
    }

    fn controller_input(
        s: &SensorConfig<6>,
        raw: &Vector<6>,
        tip: impl FnOnce() -> Matrix<3, 3>,
    ) -> Vector<3> {
        let mut w = *raw;
        if let Some(b) = &s.bias {
            w -= b;
        }
        let f = match (&s.mount, &s.rotation) {
            (Some(mount), _) => {
                let r_tip = tip();
                if let Some(tool) = &s.tool {
                    w = tool.compensate(&w, &mount.sensor_rotation(&r_tip), &s.gravity.unwrap_or(GRAVITY));
                }
                mount.to_tip_in_base(&w, &r_tip)
            }
            (None, rotation) => {
                if let Some(tool) = &s.tool {
                    w = tool.compensate(&w, &tip(), &s.gravity.unwrap_or(GRAVITY));
                }
                rotation.map_or(w, |r| r * w)
            }
        };
        Vector::<3>::new(f[0], f[1], f[2])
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

#[cfg(test)]
mod tests {
    use super::*;
    use impmap::control::sensor::ForcePipeline;
    use impmap::control::wrench::{SensorMount, Tool};
    use impmap::robot::so3;

    #[test]
    fn the_position_input_is_the_force_part_of_the_six_axis_processing() {
        // The three-axis front end (bias, tool, mount) followed by the controller's three-axis
        // stages must give the force part of the six-axis pipeline, whatever the moments.
        let six = SensorConfig::<6> {
            bias: Some(Vector::<6>::new(0.8, -1.1, 2.4, 0.03, 0.02, -0.04)),
            mount: Some(SensorMount {
                rotation: so3::from_rpy(0.2, -0.4, 0.9),
                offset: Vector::<3>::new(0.01, 0.0, -0.05),
            }),
            tool: Some(Tool {
                mass: 1.3,
                com: Vector::<3>::new(0.0, 0.02, 0.07),
            }),
            cutoff_hz: Some(30.0),
            dead_band: Some(Vector::<6>::new(0.3, 0.1, 0.2, 0.01, 0.01, 0.01)),
            keep_axes: Some([true, false, true, true, true, false]),
            max_force: Some(200.0),
            ..SensorConfig::default()
        };
        let mut p6 = ForcePipeline::new(six).unwrap();
        let mut p3 = ForcePipeline::new(<Vector<3> as ExperimentTask<3>>::controller_sensor(&six)).unwrap();
        let r_tip = so3::from_rpy(2.5, 0.3, -1.2);
        for k in 0..50 {
            let s = f64::from(k);
            let raw = Vector::<6>::new(
                3.0 + s.sin(),
                -12.0 * s.cos(),
                4.0 - 0.1 * s,
                0.5,
                -0.7 * s.sin(),
                0.2,
            );
            let w6 = p6.process_at(&raw, 1e-3, Some(&r_tip)).unwrap();
            let f3 = p3
                .process(
                    &<Vector<3> as ExperimentTask<3>>::controller_input(&six, &raw, || r_tip),
                    1e-3,
                )
                .unwrap();
            let f6 = Vector::<3>::new(w6[0], w6[1], w6[2]);
            assert!((f3 - f6).norm() < 1e-12, "cycle {k}: {f3} vs {f6}");
            assert_eq!(f3[1], 0.0, "fy is dropped");
        }
    }
}
