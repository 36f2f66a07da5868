//! The batched engine against the scalar one: every lane of a batch equals the cell's own
//! `Comparison` run, field for field and bit for bit (the issue asks for 1e-12 relative; the
//! engine is built to give identical IEEE operations, so the test asks for equality), on a
//! seeded grid of random cells that includes cells failing mid-run — singular, diverged,
//! non-finite — and on both instruction-set paths.

use impmap::force::{ForceProfile, ForceSegment, PulseShape};
use impmap::integrate::Solver;
use impmap::law::DEFAULT_SINGULARITY_THRESHOLD;
use impmap::mapping::Method;
use impmap::robot::PlanarArm;
use impmap::sim::batch::{Batch, BatchCell, BatchConfig, CellOutcome, Isa, LANES};
use impmap::sim::{Comparison, ComparisonConfig};
use impmap::{CartesianGains, CartesianImpedance, Error, Matrix, Vector};

/// xorshift64*, uniform in `[0, 1)`.
pub(crate) struct Rng(pub(crate) u64);
impl Rng {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(crate) fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

pub(crate) struct Cell {
    pub(crate) robot: PlanarArm<2>,
    pub(crate) gains: CartesianGains<2>,
    pub(crate) q0: Vector<2>,
    pub(crate) force: ForceProfile<2>,
}

pub(crate) fn random_cell(rng: &mut Rng) -> Cell {
    let robot = PlanarArm::new([rng.range(0.2, 0.6), rng.range(0.15, 0.5)]).unwrap();
    let sign = if rng.next() < 0.5 { -1.0 } else { 1.0 };
    let q0 = Vector::<2>::new(rng.range(-3.0, 3.0), sign * rng.range(0.15, 2.9));
    // Diagonal or full symmetric positive definite gains, M, D, K over a wide range.
    let spd = |rng: &mut Rng, lo: f64, hi: f64| {
        let (a, b) = (rng.range(lo, hi), rng.range(lo, hi));
        let c = if rng.next() < 0.5 {
            0.0
        } else {
            0.4 * (a * b).sqrt() * rng.range(-1.0, 1.0)
        };
        Matrix::<2, 2>::new(a, c, c, b)
    };
    let gains = CartesianGains::new(CartesianImpedance {
        mass: spd(rng, 1.0, 20.0),
        damping: spd(rng, 10.0, 300.0),
        stiffness: spd(rng, 50.0, 3000.0),
    })
    .unwrap();
    let mut segments = Vec::new();
    for k in 0..(1 + (rng.next() * 2.0) as usize) {
        let ang = rng.range(0.0, std::f64::consts::TAU);
        let shape = match (rng.next() * 4.0) as usize {
            0 => PulseShape::Sin2,
            1 => PulseShape::Constant,
            2 => PulseShape::Ramp,
            _ => PulseShape::Trapezoid { rise: 0.05 },
        };
        segments.push(
            ForceSegment::new(
                shape,
                0.1 * k as f64,
                rng.range(0.2, 0.5),
                rng.range(0.5, 120.0),
                Vector::<2>::new(ang.cos(), ang.sin()),
            )
            .unwrap(),
        );
    }
    Cell {
        robot,
        gains,
        q0,
        force: ForceProfile::new(segments),
    }
}

pub(crate) fn scalar(cfg: &BatchConfig, c: &Cell) -> CellOutcome {
    let mut sim = Comparison::new(
        ComparisonConfig {
            robot: c.robot,
            gains: c.gains,
            equilibrium: c.q0,
            methods: cfg.methods.clone(),
            solver: cfg.solver,
            step: cfg.step,
            singularity_threshold: cfg.singularity_threshold,
            windows: cfg.windows.clone(),
        },
        c.force.clone(),
    )
    .unwrap();
    for _ in 0..cfg.steps {
        sim.step();
    }
    CellOutcome {
        cic_state: *sim.cic_state(),
        cic_failure: sim.cic_failure().cloned(),
        cic_peak_displacement: sim.cic_peak_displacement(),
        cic_left_workspace: sim.cic_left_workspace(),
        models: sim
            .lanes()
            .iter()
            .map(|l| impmap::sim::batch::LaneOutcome {
                method: l.method(),
                state: *l.state(),
                failure: l.failure().cloned(),
                stats: l.stats().clone(),
                task_velocity: l.kinematics().j * l.state().vel,
            })
            .collect(),
    }
}

fn batched(cfg: &BatchConfig, cells: &[Cell], isa: Isa) -> Vec<CellOutcome> {
    let bc: Vec<BatchCell<'_, ForceProfile<2>>> = cells
        .iter()
        .map(|c| BatchCell {
            robot: c.robot,
            gains: c.gains,
            equilibrium: c.q0,
            force: &c.force,
        })
        .collect();
    let mut b = Batch::new(cfg, &bc).unwrap();
    b.run(isa);
    assert_eq!(b.steps_done(), cfg.steps);
    b.outcomes()
}

/// What failed how, over the whole grid (to show the grid exercises every failure).
#[derive(Default, Debug)]
struct Seen {
    ok: usize,
    singular: usize,
    diverged: usize,
    non_finite: usize,
    cic_failed: usize,
    left: usize,
}

fn tally(seen: &mut Seen, o: &CellOutcome) {
    seen.cic_failed += usize::from(o.cic_failure.is_some());
    seen.left += usize::from(o.cic_left_workspace.is_some());
    for m in &o.models {
        match m.failure.as_ref().map(|f| &f.error) {
            None => seen.ok += 1,
            Some(Error::Singular { .. }) => seen.singular += 1,
            Some(Error::Diverged { .. }) => seen.diverged += 1,
            Some(Error::NonFinite { .. }) => seen.non_finite += 1,
            Some(_) => {}
        }
    }
}

/// Every lane of every batch equals its cell's scalar run, on both paths, over 5 solvers ×
/// 4 steps × batches of random cells (ragged last batches included).
#[test]
fn batched_cells_equal_scalar_runs() {
    let mut rng = Rng(0x5EED_1234_ABCD_0001);
    let mut seen = Seen::default();
    let paths: Vec<Isa> = [Isa::Portable, Isa::Avx2]
        .into_iter()
        .filter(|i| i.available())
        .collect();
    for solver in Solver::ALL {
        for (h, steps) in [(1e-3, 600u64), (4e-3, 200), (2e-2, 60), (6e-2, 30)] {
            let cfg = BatchConfig {
                methods: Method::ALL.to_vec(),
                solver,
                step: h,
                steps,
                singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
                windows: vec![(0.0, 0.25), (0.25, 10.0)],
            };
            let n = 2 * LANES + 1 + (rng.next() * 3.0) as usize;
            let cells: Vec<Cell> = (0..n).map(|_| random_cell(&mut rng)).collect();
            let want: Vec<CellOutcome> = cells.iter().map(|c| scalar(&cfg, c)).collect();
            for isa in &paths {
                for (chunk, want) in cells.chunks(LANES).zip(want.chunks(LANES)) {
                    let got = batched(&cfg, chunk, *isa);
                    assert_eq!(got.len(), chunk.len());
                    for (g, w) in got.iter().zip(want) {
                        assert_eq!(g, w, "{solver} h = {h} on {}", isa.name());
                    }
                }
            }
            want.iter().for_each(|o| tally(&mut seen, o));
        }
    }
    eprintln!("{seen:?}");
    assert!(seen.ok > 100, "{seen:?}");
    assert!(seen.singular > 10, "{seen:?}");
    assert!(seen.diverged + seen.non_finite > 10, "{seen:?}");
    assert!(seen.cic_failed > 0 && seen.left > 0, "{seen:?}");
}

/// Cells as a sweep makes them — one pulse window for every cell, with its own amplitude and
/// direction, so the batch evaluates each window's sine once for all lanes — equal their scalar
/// runs on both paths; one batch also mixes in a cell with windows of its own.
#[test]
fn cells_sharing_pulse_windows_equal_scalar_runs() {
    let mut rng = Rng(0x5EED_0000_0013);
    let paths: Vec<Isa> = [Isa::Portable, Isa::Avx2]
        .into_iter()
        .filter(|i| i.available())
        .collect();
    let mut nonzero = 0;
    for (solver, h, steps) in [
        (Solver::Ode3, 1e-3, 700u64),
        (Solver::Ode4, 4e-3, 200),
        (Solver::Ode5, 2e-3, 300),
    ] {
        let cfg = BatchConfig {
            methods: Method::ALL.to_vec(),
            solver,
            step: h,
            steps,
            singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
            windows: vec![(0.0, 0.3)],
        };
        let shared = |rng: &mut Rng| {
            let mut c = random_cell(rng);
            let ang = rng.range(0.0, std::f64::consts::TAU);
            let u = Vector::<2>::new(ang.cos(), ang.sin());
            let mut segments =
                vec![ForceSegment::new(PulseShape::Sin2, 0.0, 0.5, rng.range(0.5, 60.0), u).unwrap()];
            if rng.next() < 0.5 {
                segments
                    .push(ForceSegment::new(PulseShape::Sin2, 0.1, 0.25, rng.range(0.5, 30.0), -u).unwrap());
            }
            c.force = ForceProfile::new(segments);
            c
        };
        let mut cells: Vec<Cell> = (0..2 * LANES).map(|_| shared(&mut rng)).collect();
        cells[LANES + 2] = random_cell(&mut rng);
        let want: Vec<CellOutcome> = cells.iter().map(|c| scalar(&cfg, c)).collect();
        for isa in &paths {
            for (chunk, want) in cells.chunks(LANES).zip(want.chunks(LANES)) {
                let got = batched(&cfg, chunk, *isa);
                for (g, w) in got.iter().zip(want) {
                    assert_eq!(g, w, "{solver} h = {h} on {}", isa.name());
                }
            }
        }
        nonzero += want.iter().filter(|o| o.cic_peak_displacement > 0.0).count();
    }
    assert_eq!(nonzero, 3 * 2 * LANES);
}

/// A lane's result does not depend on the cells beside it: the same cell alone, repeated in
/// every lane, or among others gives the same outcome.
#[test]
fn lanes_are_independent() {
    let mut rng = Rng(42);
    let cells: Vec<Cell> = (0..LANES).map(|_| random_cell(&mut rng)).collect();
    let cfg = BatchConfig {
        methods: vec![Method::Ldmm, Method::Cct],
        solver: Solver::Ode3,
        step: 2e-3,
        steps: 300,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: vec![],
    };
    let all = batched(&cfg, &cells, Isa::detect());
    for (i, c) in cells.iter().enumerate() {
        let alone = batched(&cfg, std::slice::from_ref(c), Isa::Portable);
        assert_eq!(alone[0], all[i]);
    }
}

/// Bad batches are refused by name.
#[test]
fn bad_batches_are_refused() {
    let mut rng = Rng(9);
    let c = random_cell(&mut rng);
    let cell = BatchCell {
        robot: c.robot,
        gains: c.gains,
        equilibrium: c.q0,
        force: &c.force,
    };
    let cfg = BatchConfig {
        methods: Method::ALL.to_vec(),
        solver: Solver::Ode3,
        step: 1e-3,
        steps: 10,
        singularity_threshold: DEFAULT_SINGULARITY_THRESHOLD,
        windows: vec![],
    };
    let field = |r: Result<Batch<'_, ForceProfile<2>>, Error>| match r {
        Err(Error::InvalidParameter { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(field(Batch::new(&cfg, &[])), "cells");
    assert_eq!(field(Batch::new(&cfg, &[cell; 5])), "cells");
    let bad = BatchConfig {
        step: 0.0,
        ..cfg.clone()
    };
    assert_eq!(field(Batch::new(&bad, &[cell])), "step");
    let singular = BatchCell {
        equilibrium: Vector::<2>::new(0.3, 0.0),
        ..cell
    };
    assert!(matches!(
        Batch::new(&cfg, &[cell, singular]),
        Err(Error::Singular { .. })
    ));
}
