//! Every method of an experiment run one after another and written as it goes, so that memory
//! stays flat whatever the run's length: `timeseries.csv` is streamed
//! ([`super::export::TimeseriesParts`]), the statistics are folded over every cycle
//! ([`StatsFold`]), and each run keeps a thinned copy of its series for the figures and the
//! report (every sample up to [`FIGURE_SAMPLES`], else every k-th and the last).

use super::config::Experiment;
use super::export::TimeseriesParts;
use super::run::{run_mode_streamed, ForceSource, RunSeries};
use super::summary::{RunStats, StatsFold};
use crate::error::AppResult;
use crate::simulate::export::FIGURE_SAMPLES;
use impmap::control::Mode;
use impmap_sim::operator::{ForceSensor, Hand};
use std::path::Path;

/// One run of a streamed experiment.
#[derive(Debug)]
pub struct StreamedRun {
    /// The run's series for the figures: every `every`-th sample and the last, with the run's
    /// counters, failure and integration time.
    pub series: RunSeries,
    /// Its statistics, over every control cycle.
    pub stats: RunStats,
    /// The thinning of `series` (1: every sample).
    pub every: usize,
}

/// The figure thinning of a run of `samples` samples: the smallest `k` that keeps at most
/// [`FIGURE_SAMPLES`] of them (with the last).
#[must_use]
pub fn figure_every(samples: usize) -> usize {
    samples.saturating_sub(1).div_ceil(FIGURE_SAMPLES - 1).max(1)
}

/// Runs every method of `exp` (each with its own operator and a sensor from the same seed)
/// and writes `timeseries.csv` to `csv` as it goes; `progress(control cycles done over every
/// run)` as in [`super::run::run_experiment_observed`].
///
/// # Errors
/// [`impmap::Error`] (as an app error) when a controller or robot cannot be built; an
/// [`crate::error::AppError::Io`] naming `csv` when it cannot be written. Nothing is left at
/// `csv` on error.
pub fn run_and_write(
    exp: &Experiment,
    csv: &Path,
    progress: &mut dyn FnMut(u64),
) -> AppResult<Vec<StreamedRun>> {
    let cycles = exp.cycles();
    let every = figure_every(cycles + 1);
    let u = exp.hand.direction;
    let mut parts = TimeseriesParts::new(csv, exp.output_stride());
    let stride = parts.stride();
    let mut runs = Vec::with_capacity(exp.methods.len());
    for (i, &m) in exp.methods.iter().enumerate() {
        let mode = Mode::Joint(m);
        let mut part = parts.begin_run(mode)?;
        let mut kept = RunSeries::empty(mode, (cycles + 1).min(FIGURE_SAMPLES));
        let mut fold: Option<StatsFold> = None;
        let mut error = None;
        let imp = |r: &RunSeries, i: usize| {
            r.impedance(i, &exp.robot, exp.gains.impedance())
                .map(|[k, d, m]| [m, d, k])
        };
        // Hands the first `n` samples of `r` on: rows, statistics, the figures' copy.
        let mut hand_on = |r: &RunSeries, n: usize, part: &mut super::export::RunPart| {
            let first = part.seen();
            if error.is_none() {
                error = part.take(r, n, stride, imp).err();
            }
            fold.get_or_insert_with(|| StatsFold::new(&u, r.x_twin[0]))
                .add(r, n);
            for j in 0..n.min(r.len()) {
                if (first + j).is_multiple_of(every) {
                    kept.push_sample_of(r, j);
                }
            }
        };
        let source = ForceSource::Operator {
            hand: Hand::new(exp.hand),
            sensor: ForceSensor::new(exp.sensor),
        };
        let offset = (i * cycles) as u64;
        let series = run_mode_streamed(
            exp,
            mode,
            source,
            cycles,
            &mut |done| progress(offset + done),
            &mut |r| hand_on(r, r.len() - 1, &mut part),
        )?;
        let n = series.len();
        hand_on(&series, n, &mut part);
        if let Some(e) = error {
            return Err(e);
        }
        // The last sample is always kept.
        if n > 0 && !(part.seen() - 1).is_multiple_of(every) {
            kept.push_sample_of(&series, n - 1);
        }
        parts.end_run(part)?;
        kept.take_counters_of(&series);
        let fold = fold.unwrap_or_else(|| StatsFold::new(&u, series.x_twin[0]));
        runs.push(StreamedRun {
            stats: fold.finish(&series),
            series: kept,
            every,
        });
    }
    parts.finish()?;
    Ok(runs)
}

#[cfg(test)]
mod tests {
    //! The streamed experiment writes the bytes and statistics of the whole runs, keeps a
    //! thinned copy for the figures, and holds as much memory for a long run as for a short one.

    use super::*;
    use crate::experiment::export::write_timeseries_csv;
    use crate::experiment::impedances;
    use crate::experiment::run::{run_experiment, run_mode};
    use crate::experiment::summary::stats;
    use impmap::mapping::Method;

    /// The paper experiment with its text edited (`from` → `to`, each once).
    fn edited(edits: &[(&str, &str)]) -> Experiment {
        let mut t = crate::experiment::config::PAPER_TOML.to_string();
        for (from, to) in edits {
            assert!(t.contains(from), "{from:?} not in the paper experiment");
            t = t.replacen(from, to, 1);
        }
        Experiment::parse(&t, "edited.toml").unwrap()
    }

    /// `stats` as JSON, without its wall time.
    fn json(s: &RunStats) -> serde_json::Value {
        let mut v = serde_json::to_value(s).unwrap();
        v.as_object_mut().unwrap().remove("integration_seconds");
        v
    }

    fn whole_csv(exp: &Experiment, runs: &[RunSeries], dir: &Path) -> Vec<u8> {
        let imps = impedances(exp, runs);
        let pairs: Vec<(&RunSeries, &[[[f64; 4]; 3]])> =
            runs.iter().zip(&imps).map(|(r, i)| (r, &i[..])).collect();
        let p = dir.join("whole.csv");
        write_timeseries_csv(&pairs, exp.output_stride(), &p).unwrap();
        std::fs::read(p).unwrap()
    }

    #[test]
    fn streamed_experiment_equals_the_whole_runs() {
        // The paper experiment: 20 001 samples per run, several chunks, one row every 10.
        let exp = crate::experiment::config::Experiment::paper().unwrap();
        assert!(exp.cycles() > 4 * crate::experiment::run::STREAM_CHUNK);
        let dir = tempfile::tempdir().unwrap();
        let whole = run_experiment(&exp).unwrap();
        let expected = whole_csv(&exp, &whole, dir.path());
        let path = dir.path().join("timeseries.csv");
        let runs = run_and_write(&exp, &path, &mut |_| {}).unwrap();
        assert!(
            std::fs::read(&path).unwrap() == expected,
            "timeseries.csv differs"
        );
        let x0 = whole[0].x_twin[0];
        for (s, w) in runs.iter().zip(&whole) {
            assert_eq!(json(&s.stats), json(&stats(w, &exp.hand.direction, x0)));
            // Short enough to keep every sample for the figures.
            assert_eq!((s.every, s.series.len()), (1, w.len()));
            assert_eq!(s.series.q_cmd, w.q_cmd);
            assert_eq!(s.series.held_cycles, w.held_cycles);
        }
        // Nothing but the output is left beside it.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }

    #[test]
    fn runs_of_different_lengths_are_joined_with_empty_cells() {
        // A short run first, then a long one, then one in between: every case of the join.
        let exp = crate::experiment::config::Experiment::paper().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let modes = [(Method::Cct, 1500), (Method::Ldmm, 4200), (Method::Smm, 2900)];
        let runs: Vec<RunSeries> = modes
            .iter()
            .map(|&(m, n)| {
                let source = ForceSource::Operator {
                    hand: Hand::new(exp.hand),
                    sensor: ForceSensor::new(exp.sensor),
                };
                run_mode(&exp, Mode::Joint(m), source, n, &mut |_| {}).unwrap()
            })
            .collect();
        let expected = whole_csv(&exp, &runs, dir.path());
        let path = dir.path().join("joined.csv");
        let mut parts = TimeseriesParts::new(&path, exp.output_stride());
        for r in &runs {
            let mut part = parts.begin_run(r.mode).unwrap();
            part.take(r, r.len(), parts.stride(), |r, i| {
                r.impedance(i, &exp.robot, exp.gains.impedance())
                    .map(|[k, d, m]| [m, d, k])
            })
            .unwrap();
            parts.end_run(part).unwrap();
        }
        parts.finish().unwrap();
        let got = std::fs::read(&path).unwrap();
        assert!(got == expected, "the joined file differs");
        // 4200 cycles, one row every 10 samples: 421 rows and the header.
        assert_eq!(got.iter().filter(|b| **b == b'\n').count(), 422);
    }

    #[test]
    fn a_long_run_is_thinned_for_the_figures_and_holds_no_more_memory() {
        let ideal = [("kind = \"dynamic\"", "kind = \"ideal\"")];
        let short = edited(&ideal);
        let long = edited(&[ideal[0], ("end_time = 20.0", "end_time = 100.0")]);
        let dir = tempfile::tempdir().unwrap();
        let (peak_short, _) = crate::test_heap::peak_bytes_in(|| {
            run_and_write(&short, &dir.path().join("short.csv"), &mut |_| {}).unwrap()
        });
        let (peak_long, runs) = crate::test_heap::peak_bytes_in(|| {
            run_and_write(&long, &dir.path().join("long.csv"), &mut |_| {}).unwrap()
        });
        // 100 001 samples: every 5th (the last among them) is kept.
        let whole = run_mode(
            &long,
            Mode::Joint(long.methods[0]),
            ForceSource::Operator {
                hand: Hand::new(long.hand),
                sensor: ForceSensor::new(long.sensor),
            },
            long.cycles(),
            &mut |_| {},
        )
        .unwrap();
        let r = &runs[0];
        assert_eq!(r.every, 5);
        assert!(
            r.series.len() <= FIGURE_SAMPLES,
            "{} samples kept",
            r.series.len()
        );
        for (j, t) in r.series.t.iter().enumerate().take(r.series.len() - 1) {
            assert_eq!(*t, whole.t[5 * j]);
        }
        assert_eq!(r.series.t.last(), whole.t.last());
        assert_eq!(r.series.x_twin.last(), whole.x_twin.last());
        // Five times the cycles, and the figures' copies are as large (20 001 samples): the
        // memory held is that of the copies and the buffers, not of the run. Holding the runs
        // whole would take five times as much.
        eprintln!("peak heap: {peak_short} B for 20 s, {peak_long} B for 100 s");
        assert!(
            (peak_long as f64) < 1.25 * peak_short as f64,
            "peak heap {peak_long} B for 100 s against {peak_short} B for 20 s"
        );
    }
}
