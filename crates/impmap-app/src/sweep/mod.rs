//! `impmap sweep`: workspace error maps. A sweep file is a planar scenario plus `[sweep]`
//! axes ([`spec`]); every cell runs the full comparison on the summary-only path ([`run`]), in
//! parallel; the outputs are `sweep.csv` ([`table`]), `summary.json` ([`summary`]), the
//! figures ([`figures`]) and `report.html` ([`report`]), staged and moved into the output
//! folder together, with its manifest and lock ([`crate::io::output::Staged`]).
//!
//! - Deterministic: results are kept by cell index, every output is a function of them and of
//!   the sweep file only (no dates, durations or thread counts), so the outputs are
//!   byte-identical whatever the number of threads.
//! - Interruptible: on Ctrl-C (or `--max-cells K`) the finished cells are written, whole or
//!   not at all, to [`table::PARTIAL_FILE`] in the output folder, and `--resume` continues
//!   from them; a checkpoint of it is also written every [`CHECKPOINT_SECONDS`].
//! - Shardable: `--shard I/N` runs the cells whose index is `I` modulo `N` (`I` from 0, as
//!   Slurm's `SLURM_ARRAY_TASK_ID` of `--array=0-(N-1)`) and writes their rows, the summary of
//!   the shard and the sweep file; [`merge`] joins the shards' folders into exactly the output
//!   of the unsharded run.
//!
//! The machinery above (cells, resume, shards, merge, the table's round trip) is written once
//! over [`Job`]: the planar sweep ([`spec::Sweep`]) and the sweep of a URDF arm's pose task
//! ([`chain::ChainSweep`]) implement it with their own cells, columns, summary and figures.

pub mod chain;
pub mod figures;
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod report;
pub mod run;
pub mod spec;
pub mod summary;
pub mod table;

use crate::error::{AppError, AppResult};
use crate::io::output::{
    refuse_overwriting_inputs, write_atomic, CooperativeInterrupt, Manifest, Staged, MANIFEST_FILE,
};
use crate::io::provenance::sha256_hex;
use crate::render::figure::Figure;
use run::CellResult;
use spec::{Cell, Sweep};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// A kind of sweep: its cells, how they run, their table columns, summary, figures and
/// report. The command, resume, shards and merge are written once over it.
pub trait Job: Sync + Sized {
    /// One runnable cell.
    type Cell: Clone + Send + Sync;
    /// What one cell gave.
    type Result: Clone + Send + Sync;

    /// The sweep's name.
    fn name(&self) -> &str;
    /// The sweep file's full text.
    fn text(&self) -> &str;
    /// The runnable cells, numbered from 0, and the number of cells skipped (poses outside
    /// the workspace or unreachable).
    fn cells(&self) -> (Vec<Self::Cell>, usize);
    /// The index of `cell` among the runnable cells.
    fn cell_index(cell: &Self::Cell) -> usize;
    /// Model-steps of `cell`: its integration steps times (methods + 1, for CIC).
    fn model_steps(&self, cell: &Self::Cell) -> u64;
    /// Runs `cells` in parallel on the current rayon pool, results in the order of `cells`,
    /// `None` for a cell not started because `stop` was set; `done(n)` after each finishes.
    ///
    /// # Errors
    /// The first error of a cell, in cell order.
    fn run_cells(
        &self,
        cells: &[Self::Cell],
        stop: &AtomicBool,
        done: &(dyn Fn(u64) + Sync),
    ) -> AppResult<Vec<Option<Self::Result>>>;
    /// The header of `sweep.csv`.
    fn header(&self) -> Vec<String>;
    /// The row of `cell` with its result, one text per [`Job::header`] column.
    fn row(&self, cell: &Self::Cell, r: &Self::Result) -> Vec<String>;
    /// The result of a row read back (the inverse of [`Job::row`]).
    ///
    /// # Errors
    /// [`AppError::Csv`] naming the file, line and column of a bad value.
    fn parse_row(&self, row: &table::Row<'_>) -> AppResult<Self::Result>;
    /// `summary.json` of the finished cells (`shard` for a shard's own summary).
    fn summary(
        &self,
        sha: &str,
        cells: &[Self::Cell],
        results: &[Option<Self::Result>],
        skipped: usize,
        shard: Option<(usize, usize)>,
    ) -> serde_json::Value;
    /// Renders the figures into `dir`.
    ///
    /// # Errors
    /// [`AppError::Io`], [`AppError::Plot`].
    fn figures(
        &self,
        cells: &[Self::Cell],
        results: &[Option<Self::Result>],
        dir: &Path,
    ) -> AppResult<Vec<Figure>>;
    /// Whether the reference failed and whether some joint model failed, in `r`.
    fn failures(r: &Self::Result) -> (bool, bool);
    /// What the skipped cells are, for the closing line ("outside the workspace").
    fn skipped_what(&self) -> &'static str;
}

impl Job for Sweep {
    type Cell = Cell;
    type Result = CellResult;
    fn name(&self) -> &str {
        &self.name
    }
    fn text(&self) -> &str {
        &self.toml
    }
    fn cells(&self) -> (Vec<Cell>, usize) {
        Sweep::cells(self)
    }
    fn cell_index(cell: &Cell) -> usize {
        cell.index
    }
    fn model_steps(&self, cell: &Cell) -> u64 {
        run::model_steps(self, cell)
    }
    fn run_cells(
        &self,
        cells: &[Cell],
        stop: &AtomicBool,
        done: &(dyn Fn(u64) + Sync),
    ) -> AppResult<Vec<Option<CellResult>>> {
        run::run_cells(self, cells, stop, done)
    }
    fn header(&self) -> Vec<String> {
        table::header(&self.base.methods)
    }
    fn row(&self, cell: &Cell, r: &CellResult) -> Vec<String> {
        table::planar_row(self, cell, r)
    }
    fn parse_row(&self, row: &table::Row<'_>) -> AppResult<CellResult> {
        table::planar_result(self.base.methods.len(), row)
    }
    fn summary(
        &self,
        sha: &str,
        cells: &[Cell],
        results: &[Option<CellResult>],
        skipped: usize,
        shard: Option<(usize, usize)>,
    ) -> serde_json::Value {
        summary::build(self, sha, cells, results, skipped, shard)
    }
    fn figures(&self, cells: &[Cell], results: &[Option<CellResult>], dir: &Path) -> AppResult<Vec<Figure>> {
        figures::write_figures(self, cells, results, dir)
    }
    fn failures(r: &CellResult) -> (bool, bool) {
        (
            r.cic_failure.is_some(),
            r.models.iter().any(|m| m.failure.is_some()),
        )
    }
    fn skipped_what(&self) -> &'static str {
        "outside the workspace"
    }
}

/// The fixed output files of `sweep` (figures and the report aside).
/// `sweep.parquet` is listed whether or not this build writes it (feature `parquet`), so no
/// build overwrites an input file of that name.
pub const OUTPUTS: &[&str] = &[
    table::CSV_FILE,
    "summary.json",
    SWEEP_FILE,
    table::PARTIAL_FILE,
    "sweep.parquet",
];
/// The copy of the sweep file in the output folder.
pub const SWEEP_FILE: &str = "sweep.toml";
/// Seconds between two checkpoints of the partial results during a run.
pub const CHECKPOINT_SECONDS: f64 = 10.0;

/// How `impmap sweep FILE` runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// The output folder.
    pub out: PathBuf,
    /// `Some((index, count))`: run only the cells whose index is `index` modulo `count`.
    pub shard: Option<(usize, usize)>,
    /// Continue from the output folder's partial results.
    pub resume: bool,
    /// Start over, ignoring the output folder's partial results (they are replaced by this
    /// run's). Without it, or `resume`, partial results in the folder refuse the run.
    pub discard_partial: bool,
    /// Run at most this many new cells, then keep them as partial results.
    pub max_cells: Option<usize>,
    /// Worker threads (`None`: rayon's default, all cores or `RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
    /// No progress bar.
    pub quiet: bool,
}

/// Parses `I/N` of `--shard` (`0 ≤ I < N`).
///
/// # Errors
/// [`AppError::Usage`] for anything else.
pub fn parse_shard(s: &str) -> AppResult<(usize, usize)> {
    let bad = || {
        AppError::Usage(format!(
            "--shard {s}: expected I/N with 0 <= I < N (e.g. --shard 0/4 … --shard 3/4; Slurm: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)"
        ))
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n) = (
        i.trim().parse::<usize>().map_err(|_| bad())?,
        n.trim().parse::<usize>().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Writes the outputs of the finished cells into `dir`: `sweep.csv` (and `sweep.parquet` with
/// the feature `parquet`), `sweep.toml` and
/// `summary.json`, and for a whole (unsharded) sweep the figures and `report.html`. Returns
/// the summary and the number of figures.
fn write_outputs<J: Job>(
    job: &J,
    sha: &str,
    cells: &[J::Cell],
    results: &[Option<J::Result>],
    skipped: usize,
    shard: Option<(usize, usize)>,
    dir: &Path,
) -> AppResult<(serde_json::Value, usize)> {
    write_atomic(
        &dir.join(table::CSV_FILE),
        &table::render(job, cells, results, None)?,
    )?;
    #[cfg(feature = "parquet")]
    write_atomic(
        &dir.join(parquet::PARQUET_FILE),
        &parquet::render(job, cells, results)?,
    )?;
    write_atomic(&dir.join(SWEEP_FILE), job.text().as_bytes())?;
    let value = job.summary(sha, cells, results, skipped, shard);
    let json = crate::commands::pretty_json(&value)?;
    let mut n = 0;
    if shard.is_none() {
        let figs = job.figures(cells, results, dir)?;
        n = figs.len();
        report::write_report(&value, &figs, &json, job.text(), dir)?;
    }
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    Ok((value, n))
}

/// The exit code of finished cells: [`crate::verdict::exit_code`] over all of them.
fn exit_code<J: Job>(results: &[Option<J::Result>]) -> u8 {
    let (cic, model) = results
        .iter()
        .flatten()
        .map(J::failures)
        .fold((false, false), |a, b| (a.0 | b.0, a.1 | b.1));
    crate::verdict::exit_code(cic, model)
}

/// The closing lines a finished sweep prints: each model's worst and median cells.
fn print_summary(v: &serde_json::Value) {
    if let Some(models) = v["models"].as_object() {
        let mut t = vec![vec![
            "model".to_string(),
            "worst max error [m]".into(),
            "median max error [m]".into(),
            "failed cells".into(),
            "no equilibrium".into(),
        ]];
        for (m, s) in models {
            t.push(vec![
                m.to_uppercase(),
                crate::render::text::sig6(s["worst"]["max_error"].as_f64().unwrap_or(f64::NAN)),
                crate::render::text::sig6(s["median"]["max_error"].as_f64().unwrap_or(f64::NAN)),
                s["failed_cells"].to_string(),
                s["no_equilibrium_cells"].to_string(),
            ]);
        }
        print!("{}", crate::render::text::render(&t, 1));
    }
}

/// Reads and validates the sweep file at `path` (named after its stem when it has no
/// `name`); a step beyond the stability limit is refused unless `allow_unstable`.
///
/// # Errors
/// [`AppError::Io`] when it cannot be read; the located errors of [`Sweep::parse`].
pub fn load(path: &Path, allow_unstable: bool) -> AppResult<Sweep> {
    crate::io::toml_util::load_named(
        path,
        |src, label, dir| Sweep::parse_with(src, label, dir, allow_unstable),
        |s| &mut s.name,
    )
}

/// What `impmap check` says about a valid sweep file: its axes, cell counts and an estimate
/// of the run time on one core.
#[must_use]
pub fn check_summary(sweep: &Sweep) -> String {
    let (cells, skipped) = sweep.cells();
    let steps: u64 = cells.iter().map(|c| run::model_steps(sweep, c)).sum();
    let (cols, rows) = sweep.grid.shape();
    format!(
        "OK: {}: sweep `{}`: {} pose grid {cols}×{rows}, {} amplitude(s), {} direction(s), {} gain scale(s), {} step(s): {} cells to run, {skipped} skipped outside the workspace; {} model-steps, ≈ {:.1} s on one core\n",
        sweep.file,
        sweep.name,
        sweep.grid.name(),
        sweep.amplitudes.as_ref().map_or(1, Vec::len),
        sweep.directions.as_ref().map_or(1, Vec::len),
        sweep.gains_scale.len(),
        sweep.steps.len(),
        cells.len(),
        steps,
        steps as f64 * crate::progress::PLANAR_MODEL_STEP
    )
}

/// `impmap sweep FILE`: runs the sweep at `file` with `opts`; returns the exit code: 0, 3 or
/// 4 as for `simulate` over all cells ([`crate::verdict`]), [`crate::verdict::EXIT_INCOMPLETE`]
/// after `--max-cells`, [`crate::verdict::EXIT_INTERRUPTED`] after Ctrl-C (the finished cells
/// kept in both cases).
///
/// # Errors
/// The sweep file's located errors; partial results of another sweep with `--resume`; write
/// errors.
pub fn command(file: &Path, allow_unstable: bool, opts: &Options) -> AppResult<u8> {
    let started = Instant::now();
    if opts.resume && opts.discard_partial {
        return Err(AppError::Usage(
            "--resume continues from the partial results and --discard-partial ignores them; give one of them".into(),
        ));
    }
    if is_chain_sweep(file)? {
        let job = chain::ChainSweep::load(file, allow_unstable)?;
        refuse_overwriting_inputs(&opts.out, OUTPUTS, &[file, &job.base.urdf])?;
        return run_job(&job, file, opts, started);
    }
    let sweep = load(file, allow_unstable)?;
    refuse_overwriting_inputs(&opts.out, OUTPUTS, &[file])?;
    run_job(&sweep, file, opts, started)
}

/// Whether the sweep file at `path` is one of a URDF arm (its `[robot]` has `urdf`).
///
/// # Errors
/// [`AppError::Io`] when it cannot be read.
pub fn is_chain_sweep(path: &Path) -> AppResult<bool> {
    let text = crate::io::input::read_input_text(path)?;
    Ok(crate::simulate::chain::scenario::ChainScenario::is_urdf_scenario(
        &text,
    ))
}

/// What `impmap check` says about the sweep file at `path`, planar or URDF.
///
/// # Errors
/// The sweep file's located errors.
pub fn check(path: &Path, allow_unstable: bool) -> AppResult<String> {
    if is_chain_sweep(path)? {
        Ok(chain::check_summary(&chain::ChainSweep::load(
            path,
            allow_unstable,
        )?))
    } else {
        Ok(check_summary(&load(path, allow_unstable)?))
    }
}

/// Runs the cells of `job` (all, or this shard's), read from `file`, with `opts` and writes
/// its outputs.
fn run_job<J: Job>(job: &J, file: &Path, opts: &Options, started: Instant) -> AppResult<u8> {
    let sha = sha256_hex(job.text().as_bytes());
    let (cells, skipped) = job.cells();
    if cells.is_empty() {
        return Err(AppError::Input(format!(
            "{}: no cell of this sweep can run: all {skipped} are skipped {}; move the grid where the arm can hold it",
            file.display(),
            job.skipped_what()
        )));
    }
    let shard_of = opts.shard.unwrap_or((0, 1));
    let mine: Vec<usize> = (0..cells.len())
        .filter(|i| i % shard_of.1 == shard_of.0)
        .collect();
    if mine.is_empty() {
        return Err(AppError::Usage(format!(
            "--shard {}/{}: this shard has no cell; the sweep has {} (give at most that many shards)",
            shard_of.0,
            shard_of.1,
            cells.len()
        )));
    }
    // Signals are handled cooperatively from the moment the output folder is staged, so an
    // interruption always leaves the partial results (possibly of no cell) and a clean exit.
    let interrupt = CooperativeInterrupt::new();
    let staged = Staged::new(&opts.out)?;
    let partial_path = opts.out.join(table::PARTIAL_FILE);
    let preamble = table::partial_preamble(&sha, shard_of);
    let mut results: Vec<Option<J::Result>> = vec![None; cells.len()];
    if !opts.resume && !opts.discard_partial && partial_path.is_file() {
        return Err(AppError::Usage(format!(
            "{}: partial results of an earlier run are here; run again with --resume to continue from them, or with --discard-partial to start over (they are then replaced)",
            partial_path.display()
        )));
    }
    if opts.resume && partial_path.is_file() {
        let text = crate::io::input::read_input_text(&partial_path)?;
        results = table::read(
            job,
            &cells,
            &text,
            &partial_path.display().to_string(),
            Some(&preamble),
        )?;
    }
    let resumed = results.iter().flatten().count();
    let mut pending: Vec<J::Cell> = mine
        .iter()
        .filter(|&&i| results[i].is_none())
        .map(|&i| cells[i].clone())
        .collect();
    let limited = opts.max_cells.is_some_and(|k| k < pending.len());
    if let Some(k) = opts.max_cells {
        pending.truncate(k);
    }
    let pool = run::pool(opts.threads)?;
    let threads = pool.current_num_threads();
    let bar = crate::progress::Progress::cells(mine.len() as u64, job.name(), !opts.quiet);
    bar.set(resumed as u64);
    let run_started = Instant::now();
    let mut last_checkpoint = Instant::now();
    let mut new_steps = 0u64;
    let chunk = (16 * threads).max(16);
    let mut done_so_far = resumed as u64;
    for part in pending.chunks(chunk) {
        let base = done_so_far;
        let got = pool.install(|| job.run_cells(part, interrupt.flag(), &|n| bar.set(base + n)))?;
        for (c, r) in part.iter().zip(got) {
            if let Some(r) = r {
                new_steps += job.model_steps(c);
                done_so_far += 1;
                results[J::cell_index(c)] = Some(r);
            }
        }
        if interrupt.interrupted() {
            break;
        }
        if last_checkpoint.elapsed().as_secs_f64() >= CHECKPOINT_SECONDS {
            write_partial(job, &cells, &results, &preamble, &partial_path)?;
            last_checkpoint = Instant::now();
        }
    }
    bar.finish();
    let elapsed = run_started.elapsed().as_secs_f64();
    let done = mine.iter().filter(|&&i| results[i].is_some()).count();
    let rate = |steps: u64| {
        format!(
            "{done} of {} cells done ({resumed} resumed), {:.2} s on {threads} thread(s), {:.1} M model-steps/s",
            mine.len(),
            elapsed,
            steps as f64 / elapsed.max(1e-9) / 1e6
        )
    };
    if done < mine.len() {
        write_partial(job, &cells, &results, &preamble, &partial_path)?;
        drop(staged);
        let code = if interrupt.interrupted() {
            crate::verdict::EXIT_INTERRUPTED
        } else {
            crate::verdict::EXIT_INCOMPLETE
        };
        eprintln!(
            "{}: {}; the finished cells are in {}; run again with --resume to continue",
            if limited && !interrupt.interrupted() {
                "stopped after --max-cells"
            } else {
                "interrupted"
            },
            rate(new_steps),
            partial_path.display()
        );
        return Ok(code);
    }
    // Every cell is done: keep them before the outputs are written, so a signal that ends
    // the run while it writes them loses no cell (--resume then only writes the outputs).
    write_partial(job, &cells, &results, &preamble, &partial_path)?;
    drop(interrupt);
    let (value, nfig) = write_outputs(job, &sha, &cells, &results, skipped, opts.shard, staged.dir())?;
    let has_report = staged.dir().join(crate::render::html::REPORT_FILE).is_file();
    staged.commit()?;
    if partial_path.is_file() {
        std::fs::remove_file(&partial_path).map_err(|source| AppError::Io {
            path: partial_path.clone(),
            source,
        })?;
    }
    print_summary(&value);
    println!(
        "{}; {skipped} cells skipped {}",
        rate(new_steps),
        job.skipped_what()
    );
    println!(
        "wrote {} (sweep.csv, summary.json, sweep.toml{}{}) in {:.2} s",
        opts.out.display(),
        if nfig > 0 {
            format!(", {nfig} figures")
        } else {
            String::new()
        },
        if has_report { ", report.html" } else { "" },
        started.elapsed().as_secs_f64()
    );
    let mine_results: Vec<Option<J::Result>> = mine.iter().map(|&i| results[i].clone()).collect();
    Ok(exit_code::<J>(&mine_results))
}

/// Writes the finished cells as partial results, whole or not at all.
fn write_partial<J: Job>(
    job: &J,
    cells: &[J::Cell],
    results: &[Option<J::Result>],
    preamble: &str,
    path: &Path,
) -> AppResult<()> {
    write_atomic(path, &table::render(job, cells, results, Some(preamble))?)
}

/// `impmap sweep merge DIR…`: joins the output folders of the shards `0/N … N−1/N` of one
/// sweep into `out`, exactly as the unsharded run would have written it (same `sweep.csv`,
/// `summary.json`, figures and report). Returns the exit code over all cells.
///
/// # Errors
/// [`AppError::Input`] naming the shard's folder when its `manifest.json` is missing or one of
/// its files (`sweep.csv`, `sweep.toml`, `summary.json`) no longer matches it;
/// [`AppError::Usage`] when the folders are not the complete, distinct shards of one sweep
/// (naming the folder and what is wrong); the CSV errors of a shard's table (file, line).
pub fn merge(dirs: &[PathBuf], out: Option<&Path>, quiet: bool) -> AppResult<u8> {
    let _ = quiet;
    let started = Instant::now();
    let mut shards = Vec::new();
    for d in dirs {
        let Some(manifest) = Manifest::read(d) else {
            return Err(AppError::Input(format!(
                "{}: {MANIFEST_FILE} is missing (or not a manifest): this folder is not the complete output of a shard; rerun the shard into it",
                d.display()
            )));
        };
        let read = |name: &str| shard_file(d, &manifest, name);
        let text = read(SWEEP_FILE)?;
        let s: serde_json::Value = serde_json::from_str(&read("summary.json")?)
            .map_err(|e| AppError::Usage(format!("{}: summary.json is not JSON: {e}", d.display())))?;
        let shard = (
            s["shard"]["index"].as_u64().map(|v| v as usize),
            s["shard"]["count"].as_u64().map(|v| v as usize),
        );
        let (Some(i), Some(n)) = shard else {
            return Err(AppError::Usage(format!(
                "{}: not the output of a shard (its summary.json has no shard; run the sweep with --shard I/N)",
                d.display()
            )));
        };
        shards.push((d.clone(), text, s, i, n, manifest));
    }
    let Some(first) = shards.first() else {
        return Err(AppError::Usage(
            "sweep merge: give the shards' output folders".into(),
        ));
    };
    let (text, label, name, count) = (
        first.1.clone(),
        first.2["input"]["file"]
            .as_str()
            .unwrap_or("sweep.toml")
            .to_string(),
        first.2["name"].as_str().unwrap_or("sweep").to_string(),
        first.4,
    );
    let mut seen = vec![false; count];
    for (d, t, s, i, n, _) in &shards {
        if *t != text || s["input"]["sha256"] != first.2["input"]["sha256"] {
            return Err(AppError::Usage(format!(
                "{}: a shard of another sweep than {} (its sweep.toml differs)",
                d.display(),
                first.0.display()
            )));
        }
        if *n != count {
            return Err(AppError::Usage(format!(
                "{}: shard {i}/{n}, but {} is one of {count}",
                d.display(),
                first.0.display()
            )));
        }
        if std::mem::replace(&mut seen[*i], true) {
            return Err(AppError::Usage(format!(
                "{}: shard {i}/{n} is given twice",
                d.display()
            )));
        }
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        return Err(AppError::Usage(format!(
            "shard {missing}/{count} is missing; give all {count} shards' folders"
        )));
    }
    if crate::simulate::chain::scenario::ChainScenario::is_urdf_scenario(&text) {
        // The URDF path is relative to the sweep file as it was run.
        let dir = Path::new(&label).parent().map(Path::to_path_buf);
        let mut job = chain::ChainSweep::parse_with(&text, &label, dir.as_deref(), true)?;
        if job.name.is_empty() {
            job.name.clone_from(&name);
        }
        return merge_job(&job, &shards, count, out, dirs, started);
    }
    let mut sweep = Sweep::parse_with(&text, &label, None, true)?;
    if sweep.name.is_empty() {
        sweep.name = name.clone();
        sweep.base.name = name;
    }
    merge_job(&sweep, &shards, count, out, dirs, started)
}

/// A shard's folder, its sweep text, its summary, its `(index, count)` and its manifest.
type ShardDir = (PathBuf, String, serde_json::Value, usize, usize, Manifest);

/// The text of the output `name` of the shard folder `dir`, checked against the shard's
/// `manifest`: it must be listed there and still have the listed size and SHA-256.
///
/// # Errors
/// [`AppError::Input`] naming the folder and the file when it is not listed or was changed
/// since the shard wrote it; the errors of [`crate::io::input::read_input_text`].
fn shard_file(dir: &Path, manifest: &Manifest, name: &str) -> AppResult<String> {
    let text = crate::io::input::read_input_text(&dir.join(name))?;
    let listed = manifest.files.iter().find(|f| f.name == name);
    if !listed.is_some_and(|f| f.bytes == text.len() as u64 && f.sha256 == sha256_hex(text.as_bytes())) {
        return Err(AppError::Input(format!(
            "{}: {name} does not match its manifest (size or SHA-256): it was changed since the shard wrote it; rerun the shard",
            dir.display()
        )));
    }
    Ok(text)
}

/// Joins the checked shards of `job` into `out`.
fn merge_job<J: Job>(
    job: &J,
    shards: &[ShardDir],
    count: usize,
    out: Option<&Path>,
    dirs: &[PathBuf],
    started: Instant,
) -> AppResult<u8> {
    let sha = sha256_hex(job.text().as_bytes());
    let (cells, skipped) = job.cells();
    let mut results: Vec<Option<J::Result>> = vec![None; cells.len()];
    for (d, _, _, i, n, manifest) in shards {
        let path = d.join(table::CSV_FILE);
        let part = table::read(
            job,
            &cells,
            &shard_file(d, manifest, table::CSV_FILE)?,
            &path.display().to_string(),
            None,
        )?;
        for (k, r) in part.into_iter().enumerate() {
            if let Some(r) = r {
                if k % n != *i {
                    return Err(AppError::Usage(format!(
                        "{}: cell {k} does not belong to shard {i}/{n}",
                        path.display()
                    )));
                }
                results[k] = Some(r);
            }
        }
    }
    if let Some(k) = results.iter().position(Option::is_none) {
        return Err(AppError::Usage(format!(
            "cell {k} is in no shard's sweep.csv (shard {}/{count} is incomplete; rerun it with --resume)",
            k % count
        )));
    }
    let out = out.map_or_else(|| PathBuf::from("out").join(job.name()), Path::to_path_buf);
    let inputs: Vec<PathBuf> = dirs
        .iter()
        .flat_map(|d| {
            [
                d.join(table::CSV_FILE),
                d.join(SWEEP_FILE),
                d.join("summary.json"),
            ]
        })
        .collect();
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    refuse_overwriting_inputs(&out, OUTPUTS, &inputs)?;
    let staged = Staged::new(&out)?;
    let (value, nfig) = write_outputs(job, &sha, &cells, &results, skipped, None, staged.dir())?;
    staged.commit()?;
    print_summary(&value);
    println!(
        "merged {count} shards, {} cells, into {} (sweep.csv, summary.json, sweep.toml, {nfig} figures, report.html) in {:.2} s",
        cells.len(),
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(exit_code::<J>(&results))
}
