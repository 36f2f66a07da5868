//! Tests that a chain of any size goes through the simulation's records
//! ([`crate::record`]), `timeseries.csv` ([`crate::simulate::export`]) and the figures ([`crate::simulate::figures`])
//! with no code written for its size. They read every layer of the pipeline, so they live
//! above all of them rather than inside the record they start from.

use crate::record::*;
use crate::simulate::export::timeseries_csv;
use crate::simulate::figures::write_figures;
use crate::simulate::run::sample;
use impmap::force::ConstantForce;
use impmap::integrate::Solver;
use impmap::mapping::{JointImpedance, JointStiffness, Method};
use impmap::robot::{KinematicState, PlanarArm, PlanarPoseArm};
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::CartesianGains;
use impmap::{Matrix, Vector};

/// The header of `timeseries.csv` of `rec` and its data rows, split into cells.
fn csv_of(rec: &RunRecord) -> (Vec<String>, Vec<Vec<String>>) {
    let text = String::from_utf8(timeseries_csv(rec).expect("csv")).expect("utf-8");
    let mut lines = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
    let header = lines.next().expect("header");
    (header, lines.collect())
}

/// Writes the figure set of `rec` and checks every matrix figure has one panel per element.
fn figures_of(rec: &RunRecord, shapes: &[(&str, (usize, usize))]) {
    let dir = tempfile::tempdir().expect("tempdir");
    let figures = write_figures(rec, dir.path()).expect("figures");
    assert_eq!(figures.len(), 6 + 3 * rec.models.len());
    for f in &figures {
        let svg = std::fs::read_to_string(&f.svg).expect("svg");
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{}",
            f.name
        );
        assert!(!svg.contains("NaN"), "{}", f.name);
        assert!(std::fs::metadata(&f.png).expect("png").len() > 0, "{}", f.name);
    }
    for &(name, (rows, cols)) in shapes {
        let svg = std::fs::read_to_string(dir.path().join(format!("{name}.svg"))).expect(name);
        // One panel per element, each with its caption.
        for (i, j) in [(1, 1), (rows, cols), (rows, 1)] {
            assert!(svg.contains(&format!("({i},{j}) [")), "{name}: ({i},{j})");
        }
        assert!(!svg.contains(&format!("({},{}) [", rows + 1, cols)), "{name}");
        assert!(!svg.contains(&format!("({},{}) [", rows, cols + 1)), "{name}");
        // Grids larger than 3×3 grow so that their panels stay legible.
        let width = if cols > 3 { 80 + 300 * cols } else { 900 };
        assert!(
            svg.starts_with(&format!("<svg width=\"{width}\"")),
            "{name}: {}",
            &svg[..40]
        );
    }
}

#[test]
fn a_planar_3r_pose_arm_goes_through_records_csv_and_figures() {
    let arm = PlanarPoseArm::<3>::new(PlanarArm::new([0.4, 0.3, 0.1]).expect("arm"));
    let q0 = Vector::<3>::new(0.2, 1.4, -0.9);
    let gains = CartesianGains::<3>::diagonal([10.0, 10.0, 0.5], [100.0, 100.0, 5.0], [100.0, 100.0, 5.0])
        .expect("gains");
    let methods = Method::ALL.to_vec();
    let cfg = ComparisonConfig {
        robot: arm,
        gains,
        equilibrium: q0,
        methods: methods.clone(),
        solver: Solver::Ode3,
        step: 1e-3,
        singularity_threshold: 1e-3,
        windows: vec![(0.0, 0.5)],
    };
    let force = ConstantForce(Vector::<3>::new(2.0, -1.0, 0.05));
    let mut sim = Comparison::new(cfg, force).expect("comparison");
    let x0 = *sim.equilibrium_task();
    let mut rec = RunRecord::new(
        "3r",
        vec![0.4, 0.3, 0.1],
        q0.as_slice(),
        x0.as_slice(),
        &methods,
        51,
    );
    let mut kin = KinematicState::default();
    sample(&sim, &mut rec, &mut kin);
    for _ in 0..50 {
        for _ in 0..10 {
            sim.step();
        }
        sample(&sim, &mut rec, &mut kin);
    }
    assert_eq!((rec.n_joints, rec.task_dim, rec.t.len()), (3, 3, 51));
    for m in &rec.models {
        assert_eq!(m.series.len(), 51, "{:?}", m.method);
        assert_eq!(m.series.mass.len(), 51 * 9);
        assert_eq!(m.series.stiffness.len(), 51 * 9);
    }

    let (header, rows) = csv_of(&rec);
    let per_model = 3 + 3 + 3 + 3 + 1 + 3 * 9;
    assert_eq!(header.len(), 1 + 3 + 3 + 3 * per_model);
    assert_eq!(
        &header[..7],
        ["t", "Fx1", "Fx2", "Fx3", "cic_x1", "cic_x2", "cic_x3"]
    );
    let ldmm: Vec<&str> = header.iter().filter_map(|h| h.strip_prefix("ldmm_")).collect();
    assert_eq!(
        &ldmm[..13],
        ["q1", "q2", "q3", "qd1", "qd2", "qd3", "x1", "x2", "x3", "ex1", "ex2", "ex3", "sing"]
    );
    assert_eq!(&ldmm[13..16], ["M11", "M12", "M13"]);
    assert_eq!(ldmm.last(), Some(&"K33"));
    assert_eq!(rows.len(), 51);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    // The first sample is at rest at the equilibrium: q = θ₀, x = X₀.
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let cell = |name: &str| rows[0][col(name)].parse::<f64>().expect(name);
    assert_eq!(cell("smm_q3"), q0[2]);
    assert_eq!(cell("cct_x3"), x0[2]);
    // The push moves every model, and LDMM stays on CIC.
    let last = |name: &str| rows[50][col(name)].parse::<f64>().expect(name);
    assert!((last("ldmm_x1") - last("cic_x1")).abs() < 1e-6);
    assert!((last("cic_x1") - x0[0]).abs() > 1e-4);

    figures_of(
        &rec,
        &[
            ("smm_stiffness", (3, 3)),
            ("ldmm_damping", (3, 3)),
            ("cct_mass", (3, 3)),
        ],
    );
}

#[test]
fn a_7_joint_6d_record_has_systematic_columns_and_renders() {
    let q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8];
    let x0 = [0.3, 0.0, 0.5, 3.1, 0.0, 0.0];
    let methods = Method::ALL.to_vec();
    let mut rec = RunRecord::new(
        "7dof",
        vec![0.33, 0.32, 0.38, 0.09, 0.1, 0.1, 0.1],
        &q0,
        &x0,
        &methods,
        101,
    );
    for i in 0..101 {
        let s = f64::from(i) * 0.01;
        let f = Vector::<6>::from_fn(|k, _| (s + k as f64).sin());
        let x = Vector::<6>::from_fn(|k, _| x0[k] + 0.01 * (s * (k + 1) as f64).sin());
        rec.push_reference(s, &f, &x);
        for m in &mut rec.models {
            let q = Vector::<7>::from_fn(|k, _| q0[k] + 0.1 * s * k as f64);
            let jn = |scale: f64| Matrix::<7, 7>::from_fn(|r, c| scale * (1.0 + s) / (1 + r + c) as f64);
            let stiffness = if m.method == Method::Ldmm {
                JointStiffness::Quasi(Matrix::<7, 6>::from_fn(|r, c| (r * 6 + c) as f64 * s))
            } else {
                JointStiffness::Joint(jn(50.0))
            };
            let imp = JointImpedance {
                mass: jn(1.0),
                damping: jn(10.0),
                stiffness,
            };
            m.series.push(&q, &(q * 0.1), &x, &(x * 1e-3), 0.5, &imp);
        }
    }
    let (header, rows) = csv_of(&rec);
    let per_model = |k: usize| 7 + 7 + 6 + 6 + 1 + 49 + 49 + k;
    assert_eq!(header.len(), 1 + 6 + 6 + 2 * per_model(49) + per_model(42));
    let smm: Vec<&str> = header.iter().filter_map(|h| h.strip_prefix("smm_")).collect();
    assert_eq!(&smm[..3], ["q1", "q2", "q3"]);
    assert!(smm.contains(&"M77") && smm.contains(&"D17") && smm.contains(&"K77"));
    let ldmm: Vec<&str> = header.iter().filter_map(|h| h.strip_prefix("ldmm_")).collect();
    assert!(
        ldmm.contains(&"K76") && !ldmm.contains(&"K77"),
        "LDMM's K'_θ is 7×6"
    );
    assert_eq!(rows.len(), 101);
    assert!(rows.iter().all(|r| r.len() == header.len()));

    figures_of(
        &rec,
        &[
            ("smm_stiffness", (7, 7)),
            ("ldmm_stiffness", (7, 6)),
            ("cct_mass", (7, 7)),
        ],
    );
}
