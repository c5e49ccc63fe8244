//! Running many simulations at once: a rayon map over the jobs, in a pool of the requested size.
//! Results keep the order of the jobs. The library draws nothing: a front end that wants a
//! progress bar passes a [`Progress`] and is told about each finished job.

use crate::error::{Error, Result};
use rayon::prelude::*;
use std::fmt;
use std::sync::Arc;

/// Told when a batch of jobs starts, when each job ends and when the batch is done.
pub trait Progress: Send + Sync {
    /// A batch of `total` jobs starts.
    fn start(&self, _total: usize) {}
    /// The job named `label` ended, with or without an error; called from the worker threads,
    /// in the order the jobs end.
    fn job_done(&self, _label: &str) {}
    /// Every job of the batch has ended.
    fn finish(&self) {}
}

/// A shared progress reporter, optional in every batch configuration.
#[derive(Clone, Default)]
pub struct ProgressHandle(pub Option<Arc<dyn Progress>>);

impl ProgressHandle {
    /// A handle that reports to `p`.
    pub fn new(p: impl Progress + 'static) -> Self {
        ProgressHandle(Some(Arc::new(p)))
    }
}

impl fmt::Debug for ProgressHandle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0.is_some() {
            "Progress(on)"
        } else {
            "Progress(off)"
        })
    }
}

/// Jobs a streamed map ([`map_range`]) holds at once: its memory is that of the finished runs
/// and one chunk, never that of the requested count.
const CHUNK: usize = 1024;

/// Maps `work` over `jobs` in parallel and returns the results in job order. `threads` asks
/// for a pool of that many worker threads (at least 1); `None` uses the current rayon pool.
/// `label` names a finished job for the progress reporter. Fails when the pool cannot be
/// started, or with the first error in job order (every job still runs).
pub fn map_jobs<J, T, F, L>(
    jobs: &[J],
    threads: Option<usize>,
    progress: &ProgressHandle,
    work: F,
    label: L,
) -> Result<Vec<T>>
where
    J: Sync,
    T: Send,
    F: Fn(&J) -> Result<T> + Sync,
    L: Fn(&J) -> String + Sync,
{
    let results = in_batch(jobs.len(), threads, progress, |report| {
        jobs.par_iter()
            .map(|j| told(report, work(j), || label(j)))
            .collect::<Vec<Result<T>>>()
    })?;
    results.into_iter().collect()
}

/// [`map_jobs`] over the indices of `range`, streamed: the indices are handed out a chunk of 1024
/// at a time, so that a huge range costs memory only for what has run. Fails with the
/// first error in index order; the chunk that holds it still runs to its end, later ones do not
/// start.
pub fn map_range<T, F, L>(
    range: std::ops::Range<usize>,
    threads: Option<usize>,
    progress: &ProgressHandle,
    work: F,
    label: L,
) -> Result<Vec<T>>
where
    T: Send,
    F: Fn(usize) -> Result<T> + Sync,
    L: Fn(usize) -> String + Sync,
{
    in_batch(range.len(), threads, progress, |report| {
        let mut out = Vec::new();
        let mut at = range.start;
        while at < range.end {
            let end = at.saturating_add(CHUNK).min(range.end);
            let chunk: Vec<Result<T>> = (at..end)
                .into_par_iter()
                .map(|i| told(report, work(i), || label(i)))
                .collect();
            for r in chunk {
                out.push(r?);
            }
            at = end;
        }
        Ok(out)
    })?
}

/// Runs `body` in the pool of [`in_pool`] as one batch of `total` jobs: the reporter is told
/// of its start and, once the pool has run it, of its end; `body` tells it of each job.
pub(crate) fn in_batch<R: Send>(
    total: usize,
    threads: Option<usize>,
    progress: &ProgressHandle,
    body: impl FnOnce(Option<&dyn Progress>) -> R + Send,
) -> Result<R> {
    let report = progress.0.as_deref();
    if let Some(p) = report {
        p.start(total);
    }
    let results = in_pool(threads, || body(report))?;
    if let Some(p) = report {
        p.finish();
    }
    Ok(results)
}

/// Tells the reporter that the job `label` names has ended, and passes its result on.
pub(crate) fn told<T>(
    report: Option<&dyn Progress>,
    result: T,
    label: impl FnOnce() -> String,
) -> T {
    if let Some(p) = report {
        p.job_done(&label());
    }
    result
}

/// Runs `f` in a pool of `threads` worker threads (at least 1), or in the current pool.
fn in_pool<R: Send>(threads: Option<usize>, f: impl FnOnce() -> R + Send) -> Result<R> {
    match threads {
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| Error::Other(format!("cannot start {n} worker threads: {e}")))?
            .install(f)),
        None => Ok(f()),
    }
}
