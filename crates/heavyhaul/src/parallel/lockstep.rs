//! Helper threads that take a share of the followers' decisions in every control step, in
//! lockstep with the stepping thread.
//!
//! A step's decisions are a fork–join of a few tasks of 20–100 µs. On the virtual machines this
//! runs on, waking an idle core costs tens of µs, so rayon's fork–join (whose idle workers go to
//! sleep between steps) gained only about 1.1× with three followers on two cores; measured on a
//! synthetic step of three 22 µs tasks: 72.9 µs in sequence, 68.9 µs through rayon, 50.6 µs with
//! a helper that waits actively between steps (the ideal is 49.5 µs). The helpers here wait by
//! yielding while the stepping thread does the sequential phases (so that an oversubscribed
//! machine still gets its cores back) and park after `SPIN_LIMIT` without work, so a step costs
//! its longest share. Rayon stays the reference and the path inside a rayon pool (the parallel
//! runs of a study): there waiting helpers would take the cores of the other runs.
//!
//! A job moves its inputs (the followers themselves, boxed) to the helper and back, so no state
//! is shared; the results are the same as on one thread, in the same order. The helpers live as
//! long as their [`Helpers`] (a closed loop that is stepped by hand keeps them between steps);
//! dropping it stops and joins them.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a helper spins for its next job before it parks between checks.
const SPIN_LIMIT: Duration = Duration::from_millis(2);
/// How long a parked helper sleeps before it checks again.
const PARK: Duration = Duration::from_micros(200);

/// One helper's job and result slots and their sequence numbers.
struct Mailbox<J, R> {
    job: Mutex<Option<J>>,
    /// The job's result, or the payload of its panic (re-raised on the stepping thread).
    result: Mutex<Option<std::thread::Result<R>>>,
    posted: AtomicUsize,
    done: AtomicUsize,
}

/// Locks a slot. No lock is held while a job runs (its panic is caught first), so even a
/// poisoned slot guards valid data.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// The stepping thread's side: hands jobs to the helpers and collects their results.
pub struct Helpers<J, R> {
    boxes: Vec<Arc<Mailbox<J, R>>>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
}

impl<J: Send + 'static, R: Send + 'static> Helpers<J, R> {
    /// Starts up to `n` helper threads that apply `work` to the jobs posted to them. Fewer start
    /// when the system refuses a thread (the stepping thread then takes a larger share).
    pub fn start(n: usize, work: impl Fn(J) -> R + Send + Sync + 'static) -> Self {
        let work = Arc::new(work);
        let stop = Arc::new(AtomicBool::new(false));
        let mut boxes = Vec::with_capacity(n);
        let mut threads = Vec::with_capacity(n);
        for i in 0..n {
            let b = Arc::new(Mailbox {
                job: Mutex::new(None),
                result: Mutex::new(None),
                posted: AtomicUsize::new(0),
                done: AtomicUsize::new(0),
            });
            let (bb, w, st) = (Arc::clone(&b), Arc::clone(&work), Arc::clone(&stop));
            let spawned = std::thread::Builder::new()
                .name(format!("follower-helper-{i}"))
                .spawn(move || serve(&bb, &*w, &st));
            match spawned {
                Ok(t) => {
                    boxes.push(b);
                    threads.push(t);
                }
                Err(_) => break,
            }
        }
        Helpers {
            boxes,
            stop,
            threads,
        }
    }
}

impl<J, R> Helpers<J, R> {
    /// Number of helper threads.
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// Hands `job` to helper `i` (which must have returned its previous result).
    pub fn post(&self, i: usize, job: J) {
        let b = &self.boxes[i];
        *lock(&b.job) = Some(job);
        b.posted.fetch_add(1, Ordering::Release);
        self.threads[i].thread().unpark();
    }

    /// Waits for helper `i`'s result of its last job; a panic of the job is resumed here.
    pub fn wait(&self, i: usize) -> R {
        let b = &self.boxes[i];
        let target = b.posted.load(Ordering::Relaxed);
        while b.done.load(Ordering::Acquire) < target {
            std::thread::yield_now();
        }
        let r = lock(&b.result)
            .take()
            .expect("a finished job leaves its result");
        r.unwrap_or_else(|payload| std::panic::resume_unwind(payload))
    }
}

impl<J, R> Drop for Helpers<J, R> {
    /// Stops the helpers (each finishes the job it holds) and joins them.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        for t in &self.threads {
            t.thread().unpark();
        }
        for t in self.threads.drain(..) {
            // A helper whose job panicked has already handed the panic over.
            let _ = t.join();
        }
    }
}

/// A helper's loop: wait (spinning, then parking) for a job, run it, publish the result.
fn serve<J, R>(b: &Mailbox<J, R>, work: &(impl Fn(J) -> R + ?Sized), stop: &AtomicBool) {
    let mut seen = 0usize;
    loop {
        let idle_since = Instant::now();
        let mut spins = 0u32;
        while b.posted.load(Ordering::Acquire) == seen {
            if stop.load(Ordering::Acquire) {
                return;
            }
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(64) && idle_since.elapsed() > SPIN_LIMIT {
                std::thread::park_timeout(PARK);
            } else {
                // Yielding, not pure spinning: on an oversubscribed machine (several runs on
                // their own threads) the waiting helper gives its core away.
                std::thread::yield_now();
            }
        }
        seen += 1;
        let job = lock(&b.job).take().expect("a posted job is in its slot");
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(job)));
        let failed = r.is_err();
        *lock(&b.result) = Some(r);
        b.done.store(seen, Ordering::Release);
        if failed {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_plus(k: usize, v: &[u64]) -> Vec<u64> {
        v.iter().map(|x| x * x + k as u64).collect()
    }

    #[test]
    fn results_come_back_in_order_and_equal_to_one_thread() {
        let h = Helpers::start(2, |(k, v): (usize, Vec<u64>)| square_plus(k, &v));
        assert_eq!(h.len(), 2);
        for k in 0..500usize {
            let base = 10 * k as u64;
            h.post(0, (k, vec![base, base + 1]));
            h.post(1, (k, vec![base + 2]));
            let mine = square_plus(k, &[base + 3]);
            let mut step = h.wait(0);
            step.extend(h.wait(1));
            step.extend(mine);
            assert_eq!(step, square_plus(k, &[base, base + 1, base + 2, base + 3]));
        }
    }

    #[test]
    fn helpers_stop_when_dropped_with_or_without_work() {
        // Dropping must end the helpers (else the join would hang the test), whether they
        // worked, idled, or never started.
        let h = Helpers::start(1, |x: u32| x + 1);
        h.post(0, 1);
        assert_eq!(h.wait(0), 2);
        drop(h);
        drop(Helpers::start(3, |x: u32| x));
        let none = Helpers::start(0, |x: u32| x);
        assert!(none.is_empty());
        let unwound = std::panic::catch_unwind(|| {
            let _h = Helpers::start(1, |x: u32| x);
            panic!("the stepping thread failed");
        });
        assert!(unwound.is_err());
    }

    #[test]
    fn a_panicking_job_panics_the_stepping_thread_instead_of_hanging_it() {
        let unwound = std::panic::catch_unwind(|| {
            let h = Helpers::start(1, |x: u32| if x == 3 { panic!("job failed") } else { x });
            for x in 0..10 {
                h.post(0, x);
                h.wait(0);
            }
        });
        assert!(unwound.is_err());
    }
}
