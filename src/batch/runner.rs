//! Running a sweep: one World per case, cases in parallel (rayon), each finished case appended to
//! the journal at once, a failing or panicking case recorded and the sweep going on.

use super::cases::{Sampler, case_count, case_values, shard_ids};
use super::identity::SweepIdentity;
use super::results::{
    CaseResult, Figures, Status, read_journal, write_csv, write_csv_from_journal,
};
use super::spec::SweepSpec;
use crate::App;
use crate::output::{OutputLock, RunFolder};
use crate::scene::Scene;
use crate::sim::Simulation;
use std::collections::{HashMap, HashSet};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::time::Instant;

/// Options of a sweep run.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads.
    pub jobs: usize,
    /// This run's shard `(index, count)`.
    pub shard: (usize, usize),
    /// Skip cases the journal already holds.
    pub resume: bool,
    /// Print progress.
    pub progress: bool,
    /// Set (by a Ctrl-C handler) to stop starting new cases; finished ones are kept.
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// What a sweep run did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Cases of this shard.
    pub cases: usize,
    /// Cases run now (the rest came from the journal).
    pub ran: usize,
    /// Cases of this shard with a row (all of them unless interrupted).
    pub finished: usize,
    /// Cases that failed or panicked.
    pub failed: usize,
    /// Wall time, s.
    pub seconds: f64,
    /// The results file.
    pub results: PathBuf,
    /// The sweep was stopped before every case ran (`--resume` finishes it).
    pub interrupted: bool,
}

impl SweepReport {
    /// True when cases finished and every one of them failed: then the sweep has no result to
    /// use, and must not end as a success.
    pub fn all_failed(&self) -> bool {
        self.finished > 0 && self.failed == self.finished
    }
}

/// The copy of the spec a sweep folder keeps, so that `merge` and `--resume` know its columns and
/// can refuse folders of another sweep.
pub fn spec_path(out: &Path) -> PathBuf {
    out.join("spec.json")
}

fn write_spec(out: &Path, spec: &SweepSpec) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(spec).map_err(std::io::Error::other)?;
    crate::output::write_atomically(&spec_path(out), |w| w.write_all(text.as_bytes()))
}

/// Reads the spec a sweep folder was run with.
pub fn read_folder_spec(out: &Path) -> std::io::Result<SweepSpec> {
    let text = std::fs::read_to_string(spec_path(out))?;
    serde_json::from_str(&text).map_err(std::io::Error::other)
}

/// Writes a whole journal through a temporary file, synced, then renamed over `path`.
fn write_journal(path: &Path, rows: &[CaseResult]) -> std::io::Result<()> {
    crate::output::write_atomically_synced(path, |f| {
        for r in rows {
            writeln!(
                f,
                "{}",
                serde_json::to_string(r).map_err(std::io::Error::other)?
            )?;
        }
        Ok(())
    })
}

/// The journal of a sweep folder.
pub fn journal_path(out: &Path) -> PathBuf {
    out.join("journal.jsonl")
}

/// Runs one case: set the parameters, build, simulate, summarise. Never panics.
pub fn run_case(
    app: &App,
    base: &Scene,
    spec: &SweepSpec,
    id: usize,
    trace_dir: Option<&Path>,
) -> CaseResult {
    run_case_with(app, base, spec, id, case_values(spec, id), trace_dir)
}

/// [`run_case`] with the case's parameter values already drawn.
fn run_case_with(
    app: &App,
    base: &Scene,
    spec: &SweepSpec,
    id: usize,
    params: Vec<f64>,
    trace_dir: Option<&Path>,
) -> CaseResult {
    guarded(id, params.clone(), || {
        let scene = crate::scene::paths::set(app.kinds(), base, &spec.assignments(&params))?;
        let loaded = app.rebuild(&scene).map_err(|e| e.to_string())?;
        let scene = loaded.scene;
        let mut sim = Simulation::new(loaded.resolved);
        // The case's folder (inside the locked sweep folder) when its trace is kept.
        let mut folder = trace_dir
            .map(|dir| RunFolder::prepare_inside_locked(&dir.join(id.to_string())))
            .transpose()
            .map_err(|e| e.to_string())?;
        match folder.as_mut() {
            None => sim = sim.without_trace(),
            Some(f) if scene.solver.stream_trace => {
                f.stream(&mut sim, false).map_err(|e| e.to_string())?
            }
            Some(_) => {}
        }
        let result = sim.run();
        let mut summary = match folder {
            Some(f) => {
                app.write_run_into(f, &scene, &result, false)
                    .map_err(|e| e.to_string())?
                    .0
            }
            None => app.summary(&scene, &result),
        };
        summary.score_shift(spec.shift.map_or(0, |n| n.saturating_sub(1)));
        Ok((Figures::from_summary(&summary), result.error))
    })
}

/// What a case body gives: its figures and the run's error, or why it could not run.
type CaseOutcome = Result<(Figures, Option<String>), String>;

/// Runs a case's body so that nothing it does can end the sweep: an error makes a failed row, a
/// panic a panicked row with the panic's message.
fn guarded(id: usize, params: Vec<f64>, body: impl FnOnce() -> CaseOutcome) -> CaseResult {
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(body));
    match outcome {
        Ok(Ok((figures, None))) => CaseResult {
            id,
            params,
            status: Status::Ok,
            error: None,
            figures,
        },
        Ok(Ok((figures, Some(e)))) => CaseResult {
            id,
            params,
            status: Status::Failed,
            error: Some(e),
            figures,
        },
        Ok(Err(e)) => CaseResult {
            id,
            params,
            status: Status::Failed,
            error: Some(e),
            figures: Figures::missing(),
        },
        Err(panic) => CaseResult {
            id,
            params,
            status: Status::Panicked,
            error: Some(panic_message(panic.as_ref())),
            figures: Figures::missing(),
        },
    }
}

/// A caught panic's message (its `String` or `&str` payload), for a panicked row.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "panic".into())
}

/// Checks what can be checked of a sweep before it starts (and before its folder is made): the
/// spec (one built in memory has not been through `load_spec`'s checks) and its paths into `base`.
pub fn check_sweep(base: &Scene, spec: &SweepSpec) -> std::io::Result<()> {
    spec.validate()
        .map_err(|m| std::io::Error::new(std::io::ErrorKind::InvalidInput, m))?;
    let paths = spec.set.iter().map(|s| s.path.as_str());
    crate::scene::paths::check_paths(
        base,
        paths.chain(spec.all_parameters().map(|p| p.path.as_str())),
    )
    .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))
}

/// Runs the sweep `spec` over `base`, writing `journal.jsonl` as cases finish and `results.csv`
/// (and with the `parquet` feature `results.parquet`) at the end. The output folder is locked
/// for the sweep: another writer into it stops at once.
pub fn run_sweep(
    app: &App,
    base: &Scene,
    spec: &SweepSpec,
    opts: &SweepOptions,
) -> std::io::Result<SweepReport> {
    check_sweep(base, spec)?;
    let folder = OutputLock::acquire(&opts.out)?;
    run_sweep_in(app, base, spec, opts, &folder)
}

/// [`run_sweep`] into `folder`, the lock of `opts.out` that the caller holds (and keeps while it
/// writes the plots and the gain table after the sweep).
pub fn run_sweep_in(
    app: &App,
    base: &Scene,
    spec: &SweepSpec,
    opts: &SweepOptions,
    folder: &OutputLock,
) -> std::io::Result<SweepReport> {
    let started = Instant::now();
    debug_assert_eq!(folder.dir(), opts.out.as_path());
    check_sweep(base, spec)?;
    let total = case_count(spec);
    let identity = SweepIdentity::new(base, spec, opts.shard, total);
    super::identity::claim(&opts.out, &identity, opts.resume)?;
    write_spec(&opts.out, spec)?;
    let journal = journal_path(&opts.out);
    let ids = shard_ids(total, opts.shard.0, opts.shard.1);
    // Case id → it finished ok. Only this is kept per case: rows go to the journal as they come
    // and results.csv is written from the journal, so memory stays flat as the case count grows.
    let mut finished: HashMap<usize, bool> = HashMap::new();
    // Rewrite the journal from its complete lines (resume) or start it empty, so that a cut-off
    // last line (a kill during a write) is gone before new lines are appended.
    crate::output::write_atomically_synced(&journal, |out| {
        if opts.resume && journal.exists() {
            use std::io::BufRead;
            let reader = std::io::BufReader::new(std::fs::File::open(&journal)?);
            for line in reader.lines() {
                let line = line?;
                if let Ok(r) = serde_json::from_str::<CaseResult>(&line)
                    && !finished.contains_key(&r.id)
                {
                    finished.insert(r.id, r.status == Status::Ok);
                    writeln!(out, "{line}")?;
                }
            }
        }
        Ok(())
    })?;
    let pending: Vec<usize> = ids
        .iter()
        .copied()
        .filter(|id| !finished.contains_key(id))
        .collect();
    let trace_dir = spec.keep_traces.then(|| opts.out.join("cases"));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(std::io::Error::other)?;
    let (tx, rx) = mpsc::channel::<CaseResult>();
    let mut file = crate::output::files::open_append(&journal)?;
    let progress = Progress::new(pending.len(), opts.progress);
    let mut ran = 0;
    std::thread::scope(|scope| -> std::io::Result<()> {
        let pending = &pending;
        let trace_dir = trace_dir.as_deref();
        scope.spawn(move || {
            pool.install(|| {
                use rayon::prelude::*;
                let sampler = Sampler::new(spec);
                pending.par_iter().for_each_with(tx, |tx, &id| {
                    let stopped = opts
                        .stop
                        .as_ref()
                        .is_some_and(|s| s.load(Ordering::Relaxed));
                    if !stopped {
                        let params = sampler.values(id);
                        let _ = tx.send(run_case_with(app, base, spec, id, params, trace_dir));
                    }
                });
            });
        });
        for r in rx {
            // One write of the whole line: a kill leaves at most one cut-off last line, which
            // reading the journal ignores.
            let mut line = serde_json::to_string(&r).map_err(std::io::Error::other)?;
            line.push('\n');
            file.write_all(line.as_bytes())?;
            file.flush()?;
            ran += 1;
            progress.tick(ran);
            finished.insert(r.id, r.status == Status::Ok);
        }
        Ok(())
    })?;
    file.sync_all()?;
    progress.finish(ran);
    let mine: HashSet<usize> = ids.iter().copied().collect();
    let finished_here = ids.iter().filter(|id| finished.contains_key(id)).count();
    let failed = ids
        .iter()
        .filter(|id| finished.get(id) == Some(&false))
        .count();
    let results = opts.out.join("results.csv");
    write_csv_from_journal(&journal, |id| mine.contains(&id), &results, &spec.columns())?;
    #[cfg(feature = "parquet")]
    super::parquet::write_parquet_from_journal(
        &journal,
        |id| mine.contains(&id),
        &opts.out.join("results.parquet"),
        &spec.columns(),
    )?;
    Ok(SweepReport {
        cases: ids.len(),
        ran,
        finished: finished_here,
        failed,
        seconds: started.elapsed().as_secs_f64(),
        results,
        interrupted: finished_here < ids.len(),
    })
}

/// Progress on a terminal (a bar with rate and ETA) or as plain log lines.
struct Progress {
    total: usize,
    enabled: bool,
    tty: bool,
    started: Instant,
}

impl Progress {
    fn new(total: usize, enabled: bool) -> Self {
        Progress {
            total,
            enabled,
            tty: std::io::stderr().is_terminal(),
            started: Instant::now(),
        }
    }

    fn tick(&self, done: usize) {
        if !self.enabled || self.total == 0 {
            return;
        }
        let elapsed = self.started.elapsed().as_secs_f64();
        let rate = done as f64 / elapsed.max(1e-9);
        let eta = (self.total - done.min(self.total)) as f64 / rate.max(1e-9);
        if self.tty {
            let width = 30;
            let filled = done * width / self.total;
            eprint!(
                "\r[{}{}] {done}/{} cases, {rate:.0}/s, ETA {eta:.0} s ",
                "#".repeat(filled),
                "-".repeat(width - filled),
                self.total
            );
        } else {
            let step = (self.total / 10).max(1);
            if done.is_multiple_of(step) || done == self.total {
                eprintln!("{done}/{} cases, {rate:.0}/s, ETA {eta:.0} s", self.total);
            }
        }
    }

    fn finish(&self, done: usize) {
        if self.enabled && self.tty && done > 0 {
            eprintln!();
        }
    }
}

/// Merges the journals of shard folders into `out/results.csv` (and its journal and spec). Every
/// folder must hold the same spec; a case found in several shards is taken once. `out` is locked
/// while it is written.
pub fn merge(shards: &[PathBuf], out: &Path) -> std::io::Result<usize> {
    let folder = OutputLock::acquire(out)?;
    merge_into(shards, &folder)
}

/// [`merge`] into `folder`, an output folder the caller holds.
pub fn merge_into(shards: &[PathBuf], folder: &OutputLock) -> std::io::Result<usize> {
    let out = folder.dir();
    // One sweep's complete shard set, each shard finished.
    let identity = super::identity::check_shard_set(shards)?;
    let first = &shards[0];
    let spec = read_folder_spec(first)
        .map_err(|e| std::io::Error::other(format!("{}: {e}", spec_path(first).display())))?;
    for dir in &shards[1..] {
        let other = read_folder_spec(dir)
            .map_err(|e| std::io::Error::other(format!("{}: {e}", spec_path(dir).display())))?;
        if other != spec {
            return Err(std::io::Error::other(format!(
                "{} was run with another spec than {}",
                dir.display(),
                first.display()
            )));
        }
    }
    write_spec(out, &spec)?;
    identity.write(out)?;
    let mut rows: Vec<CaseResult> = Vec::new();
    let mut seen = HashSet::new();
    for dir in shards {
        for r in read_journal(&journal_path(dir)) {
            if seen.insert(r.id) {
                rows.push(r);
            }
        }
    }
    rows.sort_by_key(|r| r.id);
    write_journal(&journal_path(out), &rows)?;
    let columns = spec.columns();
    write_csv(&out.join("results.csv"), &columns, &rows)?;
    #[cfg(feature = "parquet")]
    super::parquet::write_parquet(&out.join("results.parquet"), &columns, &rows)?;
    Ok(rows.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_case_becomes_a_panicked_row_and_the_next_case_runs() {
        let row = guarded(7, vec![1.5], || panic!("solver exploded at case {}", 7));
        assert_eq!(row.status, Status::Panicked);
        assert_eq!(row.id, 7);
        assert_eq!(row.params, vec![1.5]);
        assert_eq!(row.error.as_deref(), Some("solver exploded at case 7"));
        assert!(row.figures.jerk_shift.is_nan());
        let row = guarded(8, vec![], || Err("invalid parameter".into()));
        assert_eq!(
            (row.status, row.error.as_deref()),
            (Status::Failed, Some("invalid parameter"))
        );
        let row = guarded(9, vec![], || Ok((Figures::missing(), None)));
        assert_eq!(row.status, Status::Ok);
    }
}
