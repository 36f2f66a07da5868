//! `impmap sweep`: a cell equals a single `simulate` run of its scenario, the outputs do not
//! depend on the thread count, shards merge into the unsharded output, a stopped sweep resumes
//! into it, SMM and CCT follow the A² law at small loads, bad sweep files are refused with
//! file, line and key, and (feature `parquet`) `sweep.parquet` holds the rows of `sweep.csv`.

use crate::common::{impmap, listing, no_staging_left, stderr, stdout};
use std::path::Path;

/// A small sweep: the FUM SCARA with the paper's gains, one 0.4 s sin² pulse, 0.5 s at
/// h = 1e-3 s, and the `[sweep]` table `sweep`.
fn sweep_text(sweep: &str) -> String {
    format!(
        r#"name = "small"
[robot]
kind = "fum-scara"
[equilibrium]
unit = "deg"
joints = [0.0, 90.0]
[gains]
mass = [10.0, 10.0]
damping = [100.0, 100.0]
stiffness = [100.0, 100.0]
[force]
[[force.segments]]
shape = "sin2"
start = 0.0
duration = 0.4
amplitude = 20.0
direction = [0.0, -1.0]
[simulation]
solver = "ode3"
step = 1e-3
end_time = 0.5
methods = ["smm", "cct", "ldmm"]
[sweep]
{sweep}
"#
    )
}

/// A Cartesian grid over the workspace, two amplitudes and two directions (some targets lie
/// outside the reach and are skipped).
const GRID: &str = "pose = \"cartesian\"\nx = [-0.6, 0.6, 4]\ny = [-0.6, 0.6, 4]\namplitudes = [5.0, 30.0]\ndirections = [0.0, 90.0]";

/// Runs `impmap sweep` on `text` (written as `sweep.toml` in `dir`) with `args`; returns the
/// output.
fn run(dir: &Path, text: &str, args: &[&str]) -> std::process::Output {
    std::fs::write(dir.join("sweep.toml"), text).unwrap();
    let mut all = vec!["sweep", "sweep.toml", "-q"];
    all.extend_from_slice(args);
    impmap(dir, &all)
}

/// Every file of `a` equals the file of the same name in `b` (the manifest, which carries the
/// date, aside); both hold the same names.
fn same_outputs(a: &Path, b: &Path) {
    let names: Vec<String> = listing(a).into_iter().filter(|n| n != "manifest.json").collect();
    let other: Vec<String> = listing(b).into_iter().filter(|n| n != "manifest.json").collect();
    assert_eq!(names, other, "{} vs {}", a.display(), b.display());
    for n in &names {
        let (x, y) = (
            std::fs::read(a.join(n)).unwrap(),
            std::fs::read(b.join(n)).unwrap(),
        );
        assert!(x == y, "{n} differs between {} and {}", a.display(), b.display());
    }
}

fn rows(dir: &Path) -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_path(dir.join("sweep.csv")).unwrap();
    r.records().map(Result::unwrap).collect()
}

fn header(dir: &Path) -> Vec<String> {
    let mut r = csv::Reader::from_path(dir.join("sweep.csv")).unwrap();
    r.headers().unwrap().iter().map(str::to_string).collect()
}

fn col(h: &[String], name: &str) -> usize {
    h.iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn a_cell_equals_a_simulate_run_of_its_scenario() {
    let dir = tempfile::tempdir().unwrap();
    // A joint grid in radians, so the poses are exact and a scenario can name them exactly.
    let grid = "pose = \"joints\"\nunit = \"rad\"\nq1 = [-0.5, 0.5, 3]\nq2 = [0.75, 1.5, 2]\namplitudes = [8.0, 24.0]\ndirections = [30.0, 200.0]\ngains_scale = [1.0, 2.0]";
    let o = run(dir.path(), &sweep_text(grid), &["--out", "out"]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    let out = dir.path().join("out");
    let h = header(&out);
    let rows = rows(&out);
    assert_eq!(rows.len(), 6 * 2 * 2 * 2);
    let (q1s, q2s) = ([-0.5, 0.0, 0.5], [0.75, 1.5]);
    // A few cells across the axes, including the scaled gains.
    for &k in &[0usize, 13, 30, 47] {
        let r = &rows[k];
        assert_eq!(r[col(&h, "cell")].parse::<usize>().unwrap(), k);
        let pose: usize = r[col(&h, "pose")].parse().unwrap();
        let (q1, q2) = (q1s[pose % 3], q2s[pose / 3]);
        let amplitude: f64 = r[col(&h, "amplitude")].parse().unwrap();
        let deg: f64 = r[col(&h, "direction_deg")].parse().unwrap();
        let s: f64 = r[col(&h, "gains_scale")].parse().unwrap();
        let u = deg.to_radians();
        let scn = sweep_text("")
            .replace("[sweep]\n", "")
            .replace(
                "unit = \"deg\"\njoints = [0.0, 90.0]",
                &format!("unit = \"rad\"\njoints = [{q1:?}, {q2:?}]"),
            )
            .replace("amplitude = 20.0", &format!("amplitude = {amplitude:?}"))
            .replace(
                "direction = [0.0, -1.0]",
                &format!("direction = [{:?}, {:?}]", u.cos(), u.sin()),
            )
            .replace(
                "damping = [100.0, 100.0]",
                &format!("damping = [{0:?}, {0:?}]", 100.0 * s.sqrt()),
            )
            .replace(
                "stiffness = [100.0, 100.0]",
                &format!("stiffness = [{0:?}, {0:?}]", 100.0 * s),
            );
        std::fs::write(dir.path().join("one.toml"), &scn).unwrap();
        let o = impmap(dir.path(), &["simulate", "one.toml", "--out", "one", "-q"]);
        assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
        let sum = crate::common::summary(&dir.path().join("one"));
        for (m, label) in [("smm", "SMM"), ("cct", "CCT"), ("ldmm", "LDMM")] {
            let model = &sum["models"][label];
            for (c, key) in [
                ("max_error", "max_error_norm"),
                ("final_error", "final_error_norm"),
                ("min_singularity", "min_singularity_measure"),
            ] {
                let a: f64 = r[col(&h, &format!("{m}_{c}"))].parse().unwrap();
                let b = model[key].as_f64().unwrap();
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
                    "cell {k} {m}_{c}: sweep {a} vs simulate {b}"
                );
            }
            let failed = !r[col(&h, &format!("{m}_failure_time"))].is_empty();
            assert_eq!(failed, !model["failure"].is_null(), "cell {k} {m}: failure");
        }
        let peak: f64 = r[col(&h, "cic_peak_displacement")].parse().unwrap();
        let want = sum["cic"]["peak_displacement"].as_f64().unwrap_or(f64::NAN);
        assert!(
            (peak - want).abs() <= 1e-12 * want.abs(),
            "cell {k}: CIC peak {peak} vs {want}"
        );
    }
}

#[test]
fn outputs_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let text = sweep_text(GRID);
    let one = run(dir.path(), &text, &["--out", "t1", "--threads", "1"]);
    let two = run(dir.path(), &text, &["--out", "t2", "--threads", "2"]);
    assert_eq!(one.status.code(), two.status.code(), "{}", stderr(&two));
    let out = dir.path().join("t1");
    assert!(out.join("heatmap_smm.png").is_file() && out.join("report.html").is_file());
    // 16 grid targets, 4 of them outside the reach; 4 cells per pose.
    let s = crate::common::summary(&out);
    assert_eq!(s["cells"]["runnable"], 48, "{s}");
    assert_eq!(s["cells"]["skipped_outside_workspace"], 16);
    same_outputs(&out, &dir.path().join("t2"));
}

#[test]
fn shards_merge_into_the_unsharded_output() {
    let dir = tempfile::tempdir().unwrap();
    let text = sweep_text(GRID);
    let whole = run(dir.path(), &text, &["--out", "whole"]);
    let mut shard_dirs = Vec::new();
    for i in 0..3 {
        let name = format!("shard{i}");
        let o = run(dir.path(), &text, &["--out", &name, "--shard", &format!("{i}/3")]);
        assert!(
            o.status.code().is_some_and(|c| c == 0 || c == 3),
            "{}",
            stderr(&o)
        );
        let n = rows(&dir.path().join(&name)).len();
        assert!(n == 16, "shard {i}: {n} rows");
        shard_dirs.push(name);
    }
    // Any order of the shards.
    let o = impmap(
        dir.path(),
        &[
            "sweep",
            "merge",
            &shard_dirs[2],
            &shard_dirs[0],
            &shard_dirs[1],
            "--out",
            "merged",
        ],
    );
    assert_eq!(o.status.code(), whole.status.code(), "{}", stderr(&o));
    assert!(stdout(&o).contains("merged 3 shards"), "{}", stdout(&o));
    same_outputs(&dir.path().join("whole"), &dir.path().join("merged"));

    // A missing shard, or one given twice, is refused by name.
    let o = impmap(
        dir.path(),
        &["sweep", "merge", &shard_dirs[0], &shard_dirs[1], "--out", "bad"],
    );
    assert!(stderr(&o).contains("shard 2/3 is missing"), "{}", stderr(&o));
    let o = impmap(
        dir.path(),
        &[
            "sweep",
            "merge",
            &shard_dirs[0],
            &shard_dirs[0],
            &shard_dirs[1],
            "--out",
            "bad",
        ],
    );
    assert!(stderr(&o).contains("given twice"), "{}", stderr(&o));
    assert!(!dir.path().join("bad").exists());
    let o = run(dir.path(), &text, &["--out", "x", "--shard", "3/3"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn a_stopped_sweep_resumes_into_the_uninterrupted_output() {
    let dir = tempfile::tempdir().unwrap();
    let text = sweep_text(GRID);
    let whole = run(dir.path(), &text, &["--out", "whole"]);
    let o = run(dir.path(), &text, &["--out", "part", "--max-cells", "7"]);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    let part = dir.path().join("part");
    assert_eq!(listing(&part), ["sweep.partial.csv"]);
    let partial = std::fs::read_to_string(part.join("sweep.partial.csv")).unwrap();
    assert_eq!(partial.lines().count(), 2 + 7, "{partial}");
    // A second stop keeps the first cells and adds more.
    let o = run(
        dir.path(),
        &text,
        &["--out", "part", "--max-cells", "20", "--resume"],
    );
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let partial = std::fs::read_to_string(part.join("sweep.partial.csv")).unwrap();
    assert_eq!(partial.lines().count(), 2 + 27);
    let o = run(
        dir.path(),
        &text,
        &["--out", "part", "--resume", "--threads", "1"],
    );
    assert_eq!(o.status.code(), whole.status.code(), "{}", stderr(&o));
    assert!(stdout(&o).contains("(27 resumed)"), "{}", stdout(&o));
    assert!(!part.join("sweep.partial.csv").exists());
    same_outputs(&dir.path().join("whole"), &part);
    no_staging_left(dir.path());

    // Partial results of another sweep are refused.
    let o = run(dir.path(), &text, &["--out", "other", "--max-cells", "3"]);
    assert_eq!(o.status.code(), Some(5));
    let changed = text.replace("amplitudes = [5.0, 30.0]", "amplitudes = [5.0, 31.0]");
    let o = run(dir.path(), &changed, &["--out", "other", "--resume"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("sweep.partial.csv:1: these partial results belong to another sweep"),
        "{}",
        stderr(&o)
    );
}

/// Ctrl-C keeps the finished cells; `--resume` completes them into the whole output.
#[test]
fn ctrl_c_keeps_the_finished_cells() {
    let dir = tempfile::tempdir().unwrap();
    // About a second of cells on one thread of the batched engine, so the signal lands
    // mid-run.
    let text = sweep_text(GRID).replace("step = 1e-3", "step = 5e-6");
    std::fs::write(dir.path().join("sweep.toml"), &text).unwrap();
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_impmap"))
        .current_dir(dir.path())
        .args(["sweep", "sweep.toml", "-q", "--out", "part", "--threads", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let partial = dir.path().join("part").join("sweep.partial.csv");
    // Wait until the run has started (its staging folder exists in the output folder: the
    // file is read and the cells are about to run), however loaded the machine, then let a
    // cell get under way and interrupt.
    let started = std::time::Instant::now();
    while started.elapsed() < std::time::Duration::from_secs(60)
        && !std::fs::read_dir(dir.path().join("part")).is_ok_and(|mut d| {
            d.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().starts_with(".impmap-staging")))
        })
    {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let pid = child.id().to_string();
    let k = std::process::Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    if o.status.code() != Some(130) {
        // The machine was fast enough to finish first: nothing to resume.
        assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
        return;
    }
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let kept = std::fs::read_to_string(&partial).unwrap();
    assert!(kept.lines().count() >= 2, "{kept}");
    let o = run(dir.path(), &text, &["--out", "part", "--resume"]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    let o = run(dir.path(), &text, &["--out", "whole"]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    same_outputs(&dir.path().join("whole"), &dir.path().join("part"));
}

/// SMM's and CCT's error against CIC is second order in the load: doubling a small amplitude
/// quadruples it (a log–log slope of 2), while LDMM stays at round-off.
#[test]
fn smm_and_cct_follow_the_a_squared_law_at_small_loads() {
    let dir = tempfile::tempdir().unwrap();
    let text = sweep_text("amplitudes = [0.25, 0.5, 1.0]\ndirections = [270.0, 36.87]")
        .replace("duration = 0.4", "duration = 1.5")
        .replace("end_time = 0.5", "end_time = 2.0");
    let o = run(dir.path(), &text, &["--out", "amp"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = dir.path().join("amp");
    assert!(out.join("amplitude.svg").is_file());
    let h = header(&out);
    let rows = rows(&out);
    let value = |r: &csv::StringRecord, c: &str| r[col(&h, c)].parse::<f64>().unwrap();
    for d in 0..2 {
        // Cells: amplitude outer, direction inner.
        let at = |a: usize| &rows[a * 2 + d];
        for m in ["smm", "cct"] {
            let key = format!("{m}_max_error");
            for a in 0..2 {
                let slope = (value(at(a + 1), &key) / value(at(a), &key)).log2();
                assert!(
                    (slope - 2.0).abs() < 0.05,
                    "{m}, direction {d}, amplitudes {a}–{}: slope {slope}",
                    a + 1
                );
            }
        }
        assert!(value(at(2), "ldmm_max_error") < 1e-10);
    }
}

#[test]
fn bad_sweep_files_are_located() {
    let cases: [(&str, &str, &str, &str); 6] = [
        // (edit of the [sweep] table, line of the error, key, message part)
        (
            "pose = \"cartesian\"\nx = [-0.5, 0.5, 0]\ny = [-0.5, 0.5, 3]",
            "x = [-0.5, 0.5, 0]",
            "sweep.x",
            "count 0",
        ),
        (
            "amplitudes = [1.0, -2.0]",
            "amplitudes = [1.0, -2.0]",
            "sweep.amplitudes",
            "-2",
        ),
        ("colour = 3", "colour = 3", "sweep.colour", "unknown field"),
        (
            "pose = \"polar\"",
            "pose = \"polar\"",
            "sweep.pose",
            "unknown pose grid",
        ),
        (
            "pose = \"joints\"\nq1 = [0, 1, 2]\nq2 = [1, 2, 2]",
            "pose = \"joints\"",
            "sweep.unit",
            "needs unit",
        ),
        (
            "steps = [1e-3, 0.0]",
            "steps = [1e-3, 0.0]",
            "sweep.steps",
            "each > 0",
        ),
    ];
    for (table, at, key, says) in cases {
        let text = sweep_text(table);
        crate::common::fails_at(
            "sweep.toml",
            &text,
            &["sweep", "sweep.toml", "--out", "o"],
            at,
            &format!("`{key}`:"),
        );
        let dir = tempfile::tempdir().unwrap();
        let o = run(dir.path(), &text, &["--out", "o"]);
        assert!(stderr(&o).contains(says), "{key}: {}", stderr(&o));
        assert!(!dir.path().join("o").exists(), "{key}: nothing may be written");
    }
    // The scenario part keeps the scenario reader's errors and lines.
    let text = sweep_text(GRID).replace("mass = [10.0, 10.0]", "mass = [10.0, -1.0]");
    crate::common::fails_at(
        "sweep.toml",
        &text,
        &["sweep", "sweep.toml"],
        "mass = [10.0, -1.0]",
        "`gains.mass`:",
    );
    // No [sweep] table at all.
    let text = sweep_text("").replace("[sweep]\n", "");
    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), &text, &[]);
    // It is a scenario file, and is named as one (tests/cli/wrong_kind_files.rs).
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "sweep.toml: this is a scenario file, not a sweep file; use `impmap simulate sweep.toml`"
        ),
        "{}",
        stderr(&o)
    );
}

#[test]
fn check_describes_a_sweep_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("sweep.toml"), sweep_text(GRID)).unwrap();
    let o = impmap(dir.path(), &["check", "sweep.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(
        s.contains("cartesian pose grid 4×4") && s.contains("48 cells to run, 16 skipped"),
        "{s}"
    );
    // 48 cells of 500 steps of 4 models.
    assert!(s.contains("96000 model-steps"), "{s}");
}

/// The shipped sweeps are valid as shipped: the FUM SCARA's 12 × 12 grid keeps the 108 targets
/// inside the annulus 0.1 m ≤ |X| ≤ 0.7 m (8 directions each), the amplitude sweep its 19
/// amplitudes in 2 directions.
#[test]
fn the_shipped_sweeps_are_valid() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let fum = repo.join("scenarios/sweep-fum-scara.toml");
    let o = impmap(&repo, &["check", fum.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The annulus test done here independently of the sweep's inverse kinematics.
    let axis: Vec<f64> = (0..12).map(|i| -0.66 + 1.32 * f64::from(i) / 11.0).collect();
    let inside = axis
        .iter()
        .flat_map(|x| axis.iter().map(move |y| (x * x + y * y).sqrt()))
        .filter(|r| (0.1..=0.7).contains(r))
        .count();
    assert!(
        stdout(&o).contains(&format!(
            "{} cells to run, {} skipped",
            inside * 8,
            (144 - inside) * 8
        )),
        "{inside}: {}",
        stdout(&o)
    );
    let amp = repo.join("scenarios/sweep-amplitude.toml");
    let o = impmap(&repo, &["check", amp.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("38 cells to run, 0 skipped"),
        "{}",
        stdout(&o)
    );
}

/// With the `parquet` feature the command also writes `sweep.parquet`: read back, it holds the
/// rows of `sweep.csv` in the same column order, each cell equal to the CSV's (numbers to the
/// bit, empty CSV cells as nulls), on a sweep with skipped targets.
#[cfg(feature = "parquet")]
#[test]
fn the_parquet_table_equals_the_csv() {
    use arrow_array::{Array, BooleanArray, Float64Array, StringArray, UInt64Array};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), &sweep_text(GRID), &["--out", "out"]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    let out = dir.path().join("out");
    let (h, rows) = (header(&out), rows(&out));
    assert_eq!(rows.len(), 48);
    let file = std::fs::File::open(out.join("sweep.parquet")).unwrap();
    let batches: Vec<_> = ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let names: Vec<String> = batches[0]
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(names, h);
    let (mut n, mut nulls, mut numbers) = (0, 0, 0);
    for b in &batches {
        for r in 0..b.num_rows() {
            for (i, name) in h.iter().enumerate() {
                let (want, c) = (&rows[n][i], b.column(i).as_any());
                let got = if b.column(i).is_null(r) {
                    nulls += 1;
                    String::new()
                } else if let Some(a) = c.downcast_ref::<Float64Array>() {
                    let bits: f64 = want.parse().unwrap();
                    assert_eq!(a.value(r).to_bits(), bits.to_bits(), "{name}, row {n}");
                    numbers += 1;
                    want.to_string()
                } else if let Some(a) = c.downcast_ref::<UInt64Array>() {
                    a.value(r).to_string()
                } else if let Some(a) = c.downcast_ref::<BooleanArray>() {
                    (if a.value(r) { "yes" } else { "no" }).to_string()
                } else if let Some(a) = c.downcast_ref::<StringArray>() {
                    a.value(r).to_string()
                } else {
                    panic!("{name}: unexpected column type {:?}", b.column(i).data_type());
                };
                assert_eq!(got, want, "{name}, row {n}");
            }
            n += 1;
        }
    }
    assert_eq!(n, rows.len());
    // The models that do not fail leave their failure cells empty; every row has numbers.
    assert!(nulls > 0 && numbers > 10 * n, "{nulls} nulls, {numbers} numbers");
}

/// `sweep merge` checks each shard against its manifest: a shard whose `manifest.json` is
/// missing, or whose `sweep.csv` was changed since it was written, is refused by name (exit 1:
/// the input was refused), and nothing is written.
#[test]
fn merge_refuses_a_shard_without_its_manifest_or_changed_since() {
    let dir = tempfile::tempdir().unwrap();
    let text = sweep_text(GRID);
    for i in 0..2 {
        let o = run(
            dir.path(),
            &text,
            &["--out", &format!("shard{i}"), "--shard", &format!("{i}/2")],
        );
        assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    }
    let merge = |out: &str| impmap(dir.path(), &["sweep", "merge", "shard0", "shard1", "--out", out]);
    let o = merge("good");
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));

    let manifest = dir.path().join("shard0/manifest.json");
    let kept = std::fs::read(&manifest).unwrap();
    std::fs::remove_file(&manifest).unwrap();
    let o = merge("bad");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("shard0: manifest.json is missing"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("bad").exists());
    std::fs::write(&manifest, kept).unwrap();

    // A blank line added: the table still reads the same, but it is not what the shard wrote.
    let csv = dir.path().join("shard1/sweep.csv");
    let table = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(&csv, format!("{table}\n")).unwrap();
    let o = merge("bad");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("shard1: sweep.csv does not match its manifest"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("bad").exists());
}

/// A sweep without `--resume` does not discard the partial results left in its output folder:
/// it is refused (exit 2), pointing at `--resume` and `--discard-partial`, and the file is
/// kept byte for byte; `--discard-partial` starts over.
#[test]
fn partial_results_are_not_discarded_without_being_asked() {
    let dir = tempfile::tempdir().unwrap();
    let text = sweep_text(GRID);
    let o = run(dir.path(), &text, &["--out", "part", "--max-cells", "5"]);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let partial = dir.path().join("part/sweep.partial.csv");
    let kept = std::fs::read(&partial).unwrap();
    let o = run(dir.path(), &text, &["--out", "part", "--max-cells", "2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("part/sweep.partial.csv")
            && err.contains("--resume")
            && err.contains("--discard-partial"),
        "{err}"
    );
    assert_eq!(std::fs::read(&partial).unwrap(), kept);
    let o = run(
        dir.path(),
        &text,
        &["--out", "part", "--max-cells", "2", "--discard-partial"],
    );
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let now = std::fs::read_to_string(&partial).unwrap();
    assert_eq!(now.lines().count(), 2 + 2, "{now}");
    let o = impmap(dir.path(), &["sweep", "--help"]);
    assert!(stdout(&o).contains("--discard-partial"), "{}", stdout(&o));
    let o = run(
        dir.path(),
        &text,
        &["--out", "x", "--resume", "--discard-partial"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// The cell cap applies to the whole sweep, sharded or not, so its message does not offer
/// `--shard`; it says how to split.
#[test]
fn the_cell_cap_gives_advice_that_works() {
    let text = sweep_text(
        "pose = \"cartesian\"\nx = [-0.5, 0.5, 1000]\ny = [-0.5, 0.5, 1000]\namplitudes = [1.0, 2.0]",
    );
    crate::common::fails_at(
        "sweep.toml",
        &text,
        &["sweep", "sweep.toml", "--shard", "0/4", "--out", "o"],
        "[sweep]",
        "`sweep`: the axes span 2000000 cells; at most 1000000 fit one sweep (split the axes over several sweep files)",
    );
}

/// A sweep none of whose cells can run (every pose outside the workspace), or a shard that
/// gets no cell, is refused (exit 1, and 2 for the `--shard` value) instead of writing NaN
/// statistics with exit 0.
#[test]
fn a_sweep_with_no_cell_to_run_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = sweep_text("pose = \"cartesian\"\nx = [2.0, 3.0, 2]\ny = [2.0, 3.0, 2]");
    let o = run(dir.path(), &text, &["--out", "res"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("sweep.toml: no cell of this sweep can run: all 4 are skipped"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("res").exists());
    let text = sweep_text("amplitudes = [5.0, 10.0]");
    let o = run(dir.path(), &text, &["--out", "res", "--shard", "3/4"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--shard 3/4: this shard has no cell; the sweep has 2"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("res").exists());
}
