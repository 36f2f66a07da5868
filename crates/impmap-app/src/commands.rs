//! The commands: parse → validate → run → export.

use crate::cli::MapArgs;
use crate::error::{AppError, AppResult};
use crate::io::output::{write_atomic, Staged};
use crate::record::rows;
use crate::simulate::scenario::{Scenario, ScenarioForce};
use crate::simulate::{figures, report, run, summary, table};
use impmap::mapping::{map_to_joint, JointStiffness, Method};
use impmap::robot::SerialChain;
use impmap::Vector;
use std::path::Path;
use std::time::Instant;

/// Runs `scn` and writes every output into `out`; prints the summary table.
///
/// Order: the run, then `timeseries.csv`, a copy of the scenario as `scenario.toml`, the
/// figures, `report.html` and `summary.json`, all rendered into a staging folder and moved
/// into `out` together ([`Staged`]): `out` gets the whole set or is left as it was.
///
/// `command` (`paper` or `simulate`) is recorded in the summary's provenance.
///
/// Returns the exit code ([`crate::verdict::exit_code`]): 0, or 3 when a joint model stopped,
/// 4 when the reference did.
///
/// # Errors
/// Any write or figure error; a model failing is not an error (it is in the summary and the
/// exit code).
pub fn simulate(command: &str, scn: &Scenario, out: &Path, started: Instant, quiet: bool) -> AppResult<u8> {
    // The staging folder first: an output folder that cannot be written fails before the run.
    let staged = Staged::new(out)?;
    let dir = staged.dir();
    let csv = dir.join("timeseries.csv");
    let outcome = crate::progress::with_bar(scn.steps(), &scn.name, !quiet, |p| {
        run::run_streamed(scn, p, &csv)
    })?;
    write_atomic(&dir.join("scenario.toml"), scn.toml.as_bytes())?;
    let figures = figures::write_figures(&outcome.record, dir)?;
    let summary = summary::build(command, scn, &outcome, started.elapsed());
    let value = serde_json::to_value(&summary).map_err(|e| AppError::Usage(format!("summary: {e}")))?;
    let mut json = serde_json::to_vec_pretty(&value).map_err(|e| AppError::Usage(format!("summary: {e}")))?;
    json.push(b'\n');
    report::write_report(
        &outcome.record,
        &figures,
        &summary,
        &String::from_utf8_lossy(&json),
        &scn.toml,
        dir,
    )?;
    write_atomic(&dir.join("summary.json"), &json)?;
    let has_report = dir.join(report::REPORT_FILE).is_file();
    staged.commit()?;

    print!(
        "{}",
        table::summary_table(&summary, started.elapsed().as_secs_f64(), &scn.methods)
    );
    for (method, m) in scn.methods.iter().zip(&outcome.models) {
        if let Some(f) = &m.failure {
            eprintln!("warning: {method} stopped at t = {:.4} s: {}", f.time, f.reason);
        }
    }
    if let Some(f) = &outcome.cic_failure {
        eprintln!(
            "warning: the CIC reference stopped at t = {:.4} s: {}",
            f.time, f.reason
        );
    }
    println!(
        "wrote {} (timeseries.csv, summary.json, scenario.toml{}{})",
        out.display(),
        if figures.is_empty() {
            String::new()
        } else {
            format!(", {} figures", figures.len())
        },
        if has_report { ", report.html" } else { "" }
    );
    Ok(crate::verdict::exit_code(
        outcome.cic_failure.is_some(),
        outcome.models.iter().any(|m| m.failure.is_some()),
    ))
}

/// Prints a one-paragraph summary of a valid scenario.
#[must_use]
pub fn check_summary(scn: &Scenario) -> String {
    let force = match &scn.force {
        ScenarioForce::Segments(p) => format!("{} force segment(s)", p.segments().len()),
        ScenarioForce::Log { path, samples, .. } => {
            format!("force log {} ({} samples)", path.display(), samples.times().len())
        }
    };
    let methods: Vec<&str> = scn.methods.iter().map(|m| m.label()).collect();
    format!(
        "OK: {}: scenario `{}`: {} (l = {:?} m), θ0 = ({:.3}°, {:.3}°), {}, {} with h = {} s to {} s ({} steps), output every {} s, models CIC + {}\n",
        scn.file,
        scn.name,
        scn.robot_kind.name(),
        scn.robot.link_lengths(),
        scn.equilibrium[0].to_degrees(),
        scn.equilibrium[1].to_degrees(),
        force,
        scn.solver,
        scn.step,
        scn.end_time,
        scn.steps(),
        scn.output_interval,
        methods.join(", ")
    ) + &format!(
        "    estimated run time ≈ {:.2} s ({} steps × {} models)\n",
        crate::progress::estimate_seconds(scn.steps(), scn.methods.len() + 1, crate::progress::PLANAR_MODEL_STEP),
        scn.steps(),
        scn.methods.len() + 1
    ) + &if scn.description.is_empty() {
        String::new()
    } else {
        format!("    {}\n", scn.description)
    }
}

/// The `models` block of `map --json`: each method's `mass`, `damping`, `stiffness` (rows)
/// and `stiffness_kind` (`joint`, or `quasi` for LDMM's `Jᵀ K_x`), for any `N×M`.
pub(crate) fn models_json<const N: usize, const M: usize>(
    maps: &[(Method, impmap::mapping::JointImpedance<N, M>)],
) -> serde_json::Map<String, serde_json::Value> {
    let mut methods = serde_json::Map::new();
    for (m, imp) in maps {
        let (kind, k) = match &imp.stiffness {
            JointStiffness::Joint(k) => ("joint", rows(k)),
            JointStiffness::Quasi(k) => ("quasi", rows(k)),
        };
        methods.insert(
            m.label().to_string(),
            serde_json::json!({
                "mass": rows(&imp.mass),
                "damping": rows(&imp.damping),
                "stiffness": k,
                "stiffness_kind": kind,
            }),
        );
    }
    methods
}

/// `v` as pretty JSON with a final newline.
pub(crate) fn pretty_json(v: &serde_json::Value) -> AppResult<String> {
    let mut s = serde_json::to_string_pretty(v).map_err(|e| AppError::Usage(e.to_string()))?;
    s.push('\n');
    Ok(s)
}

/// `impmap map`: the joint impedance of every method at one state, as a table or JSON.
///
/// # Errors
/// [`AppError::Usage`] for a non-finite flag value; scenario errors of `--scenario`.
pub fn map(args: &MapArgs) -> AppResult<String> {
    let (Some(q1), Some(q2)) = (args.q1, args.q2) else {
        return Err(AppError::Usage(
            "--q1 and --q2 are required (or --urdf with --q)".into(),
        ));
    };
    for (name, v) in [
        ("--q1", q1),
        ("--q2", q2),
        ("--qd1", args.qd1),
        ("--qd2", args.qd2),
        ("--fx", args.fx),
        ("--fy", args.fy),
    ] {
        if !v.is_finite() {
            return Err(AppError::Usage(format!("{name} = {v} is not a finite number")));
        }
    }
    let scn = match &args.scenario {
        Some(p) => Scenario::load(p)?,
        None => Scenario::canonical()?,
    };
    // Without --unit the flags keep their documented units (deg, rad/s); with it, both follow.
    let (q, qd, q_deg) = match args.chain.unit {
        None => (
            Vector::<2>::new(q1.to_radians(), q2.to_radians()),
            Vector::<2>::new(args.qd1, args.qd2),
            [q1, q2],
        ),
        Some(u) => {
            let q = Vector::<2>::new(q1, q2) * u.to_rad();
            (
                q,
                Vector::<2>::new(args.qd1, args.qd2) * u.to_rad(),
                [q[0].to_degrees(), q[1].to_degrees()],
            )
        }
    };
    let f = Vector::<2>::new(args.fx, args.fy);
    let kin = scn.robot.kinematic_state(&q, &qd, &f);
    let measure = scn.robot.singularity_measure(&kin.j);
    let maps: Vec<(Method, impmap::mapping::JointImpedance<2, 2>)> = Method::ALL
        .iter()
        .map(|&m| (m, map_to_joint(m, &kin, scn.gains.impedance())))
        .collect();

    if args.json {
        let methods = models_json(&maps);
        let v = serde_json::json!({
            "robot": scn.robot_kind.name(),
            "link_lengths": scn.robot.link_lengths(),
            "q_deg": q_deg,
            "q_rad": [q[0], q[1]],
            "qd": [qd[0], qd[1]],
            "force": [f[0], f[1]],
            "x": [kin.x[0], kin.x[1]],
            "jacobian": rows(&kin.j),
            "singularity_measure": measure,
            "models": methods.clone(),
            // Deprecated alias of `models`, kept for one release.
            "methods": methods,
        });
        return pretty_json(&v);
    }

    let mut out = format!(
        "{} at θ = ({}°, {}°), θ̇ = ({}, {}) rad/s, F = ({}, {}) N: X = ({:.6}, {:.6}) m, |sin θ2| = {:.4}{}\n\n",
        scn.robot_kind.name(),
        q_deg[0],
        q_deg[1],
        qd[0],
        qd[1],
        args.fx,
        args.fy,
        kin.x[0],
        kin.x[1],
        measure,
        if measure <= scn.singularity_threshold {
            " (singular: the joint laws would stop here)"
        } else {
            ""
        }
    );
    let mut t = vec![vec![
        "method".to_string(),
        "matrix".into(),
        "unit".into(),
        "(1,1)".into(),
        "(1,2)".into(),
        "(2,1)".into(),
        "(2,2)".into(),
    ]];
    for (m, imp) in &maps {
        let (kname, kunit, k) = match imp.stiffness {
            JointStiffness::Joint(k) => ("K_θ", "N·m/rad", k),
            JointStiffness::Quasi(k) => ("K'_θ = Jᵀ K_x", "N", k),
        };
        for (i, (name, unit, a)) in [
            ("M_θ", "kg·m²", imp.mass),
            ("D_θ", "N·m·s/rad", imp.damping),
            (kname, kunit, k),
        ]
        .into_iter()
        .enumerate()
        {
            t.push(vec![
                if i == 0 {
                    m.label().to_string()
                } else {
                    String::new()
                },
                name.to_string(),
                unit.to_string(),
                crate::render::text::sig6(a[(0, 0)]),
                crate::render::text::sig6(a[(0, 1)]),
                crate::render::text::sig6(a[(1, 0)]),
                crate::render::text::sig6(a[(1, 1)]),
            ]);
        }
    }
    out.push_str(&crate::render::text::render(&t, 3));
    Ok(out)
}
