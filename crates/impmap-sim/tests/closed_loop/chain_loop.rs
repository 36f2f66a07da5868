//! The chain closed loop on the shipped UR5 (pose task): stepping is allocation-free and
//! deterministic, LDMM's command follows the CIC twin on SE(3) on an ideal plant where SMM's
//! does not, the statistics agree with the record, and bad configurations name their field.

use crate::counting::allocations_in;
use impmap::control::wrench::{SensorMount, Tool};
use impmap::control::{ControllerConfig, Mode, SensorConfig};
use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::robot::{chain_from_urdf_file, Chain, ChainSelection, Pose, TaskPose};
use impmap::{CartesianGains, Error, Vector};
use impmap_sim::chain::{ChainLoop, ChainLoopConfig, ChainPlantKind, ChainSource, Operator3, SimSensor};
use impmap_sim::operator::HandParams;
use std::path::Path;

const PERIOD: f64 = 1e-3;

fn q0() -> Vector<6> {
    Vector::<6>::from_column_slice(&[0.3, -1.2, 1.5, -1.9, -1.5, 0.4])
}

fn ur5() -> Chain<6> {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/ur5/ur5.urdf");
    let spec = chain_from_urdf_file(&urdf, &ChainSelection::to_tip("tool0")).unwrap();
    Chain::<6>::new(&spec).unwrap().with_reference(&q0()).unwrap()
}

fn operator() -> Operator3 {
    Operator3 {
        hand: HandParams {
            direction: Vector::<2>::new(1.0, 0.0),
            stiffness: 400.0,
            damping: 20.0,
            lateral_stiffness: 30.0,
            lateral_damping: 3.0,
            start: 0.1,
            reach_time: 0.8,
            reach: 0.1,
            hold_time: 0.5,
            release_time: 0.4,
            retract: 0.02,
        },
        direction: Vector::<3>::new(0.0, -1.0, 0.0),
        twist: Vector::<3>::new(0.2, 0.0, -0.3),
    }
}

fn sim_sensor(noise: f64) -> SimSensor {
    SimSensor {
        mount: SensorMount {
            rotation: impmap::robot::so3::from_rpy(0.0, 0.0, -0.7),
            offset: Vector::<3>::new(0.0, 0.0, 0.03),
        },
        tool: Tool {
            mass: 0.8,
            com: Vector::<3>::new(0.0, 0.01, 0.05),
        },
        bias: Vector::<6>::new(0.4, -0.3, 0.2, 0.01, -0.02, 0.01),
        noise_std: Vector::<6>::repeat(noise),
        seed: 11,
    }
}

fn config<'a>(c: &'a Chain<6>, mode: Mode, noise: f64, period: f64) -> ChainLoopConfig<'a, 6, 6> {
    let s = sim_sensor(noise);
    // The controller undoes the sensor's bias, mount and tool exactly.
    let sensor = SensorConfig::<6> {
        bias: Some(s.bias),
        mount: Some(s.mount),
        tool: Some(s.tool),
        ..SensorConfig::default()
    };
    let gains = CartesianGains::diagonal(
        [5.0, 5.0, 5.0, 0.05, 0.05, 0.05],
        [80.0, 80.0, 80.0, 1.5, 1.5, 1.5],
        [300.0, 300.0, 300.0, 10.0, 10.0, 10.0],
    )
    .unwrap();
    let mut controller = ControllerConfig::new(c, mode, gains, q0());
    controller.solver = Solver::Ode4;
    controller.sensor = sensor;
    ChainLoopConfig {
        controller,
        sensor,
        control_period: period,
        plant: ChainPlantKind::Ideal,
        velocity_limits: [f64::INFINITY; 6],
        operator: operator(),
        sim_sensor: s,
        source: ChainSource::Operator,
    }
}

#[test]
fn ldmm_follows_the_twin_on_se3_and_the_step_allocates_nothing() {
    let c = ur5();
    let run = |method, noise| {
        let mut l: ChainLoop<'_, 6, 6, Pose> =
            ChainLoop::new(config(&c, Mode::Joint(method), noise, PERIOD)).unwrap();
        let mut q = Vec::with_capacity(1800);
        let mut gap = 0.0_f64;
        let allocs = allocations_in(|| {
            for _ in 0..1800 {
                l.step().unwrap();
                q.push(l.output().q_cmd);
                let cmd = c.pose(&l.output().q_cmd);
                gap = gap.max(cmd.position_distance(&l.twin()));
            }
        });
        assert_eq!(allocs, 0, "the chain loop's step allocates");
        (*l.stats(), q, gap)
    };
    let (ldmm, q_a, gap) = run(Method::Ldmm, 0.0);
    let (_, q_b, _) = run(Method::Ldmm, 0.0);
    assert_eq!(q_a, q_b, "the same loop, the same bits");
    // The statistics fold what the loop did.
    assert_eq!(ldmm.max_error_norm, gap);
    assert!(ldmm.peak_force > 10.0, "the operator pushed: {}", ldmm.peak_force);
    assert!(
        ldmm.max_along > 0.01,
        "the tip gave way along the push: {}",
        ldmm.max_along
    );
    assert_eq!(ldmm.max_tracking_error, 0.0, "an ideal plant is its command");
    assert!(
        ldmm.max_error_norm < 1e-6,
        "LDMM vs its twin: {:e}",
        ldmm.max_error_norm
    );
    let (smm, _, _) = run(Method::Smm, 0.0);
    assert!(
        smm.max_error_norm > 100.0 * ldmm.max_error_norm,
        "SMM {:e} vs LDMM {:e}",
        smm.max_error_norm,
        ldmm.max_error_norm
    );
    // Noise changes the readings but not the determinism.
    let (n1, _, _) = run(Method::Ldmm, 0.2);
    let (n2, _, _) = run(Method::Ldmm, 0.2);
    assert_eq!(n1, n2);
    assert_ne!(n1.peak_force, ldmm.peak_force);
}

#[test]
fn bad_chain_configurations_name_their_field() {
    let c = ur5();
    let field = |cfg: ChainLoopConfig<'_, 6, 6>| match ChainLoop::<6, 6, Pose>::new(cfg) {
        Err(Error::InvalidParameter { field, .. }) => field,
        Err(e) => panic!("{e}"),
        Ok(_) => "accepted".into(),
    };
    let ok = || config(&c, Mode::Joint(Method::Ldmm), 0.0, PERIOD);
    assert_eq!(field(ok()), "accepted");
    assert_eq!(
        field(config(&c, Mode::Joint(Method::Ldmm), 0.0, -1.0)),
        "control_period"
    );
    let mut bent = ok();
    bent.operator.direction = Vector::<3>::new(0.0, -2.0, 0.0);
    assert_eq!(field(bent), "operator.direction");
    let mut slow = ok();
    slow.operator.hand.release_time = 0.0;
    assert_eq!(field(slow), "hand.release_time");
    let mut sub = ok();
    sub.controller.substeps = 0;
    assert_eq!(field(sub), "substeps");
}
