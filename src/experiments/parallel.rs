//! Running many simulations at once: a rayon map over the jobs, in a pool of the requested size,
//! with a progress bar drawn only on a terminal. Results keep the order of the jobs.

use crate::error::{Error, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;

/// Maps `work` over `jobs` in parallel; the first error (in job order) is returned.
/// `label` names a finished job on the progress bar.
pub fn map_jobs<J, T, F, L>(
    jobs: &[J],
    threads: Option<usize>,
    progress: bool,
    work: F,
    label: L,
) -> Result<Vec<T>>
where
    J: Sync,
    T: Send,
    F: Fn(&J) -> Result<T> + Sync,
    L: Fn(&J) -> String + Sync,
{
    let bar = if progress && std::io::stderr().is_terminal() {
        let b =
            ProgressBar::with_draw_target(Some(jobs.len() as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} runs  {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let run_all = || -> Vec<Result<T>> {
        jobs.par_iter()
            .map(|j| {
                let r = work(j);
                bar.inc(1);
                bar.set_message(label(j));
                r
            })
            .collect()
    };
    let results = match threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| Error::Other(format!("cannot start {n} worker threads: {e}")))?
            .install(run_all),
        None => run_all(),
    };
    bar.finish_and_clear();
    results.into_iter().collect()
}
