//! Running a core call on a chosen number of threads.

use crate::error::{CoreError, Result};

/// Worker threads per core above which a request is capped: more only add scheduling
/// overhead, and a mistyped count in the hundreds of thousands would spend minutes starting
/// threads. The Python checks (`check_threads`) use the same bound and warn.
pub const THREADS_PER_CORE: usize = 4;

/// The thread count a request of `n` runs on: `n`, at most [`THREADS_PER_CORE`] times the
/// cores this process may use.
pub fn capped(n: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    n.min(THREADS_PER_CORE * cores)
}

/// Run `job` on `threads` worker threads (capped by [`capped`]), or on rayon's global pool
/// when `None`.
///
/// Results never depend on the thread count (every module documents why); this exists so
/// that callers can limit CPU use and tests can prove the invariance.
pub fn with_threads<R: Send>(threads: Option<usize>, job: impl FnOnce() -> R + Send) -> Result<R> {
    match threads {
        None => Ok(job()),
        Some(0) => Err(CoreError::invalid("threads", "at least 1", 0)),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(capped(n))
                .build()
                .map_err(|e| CoreError::Threads(e.to_string()))?;
            Ok(pool.install(job))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_request_runs_on_a_few_threads_per_core() {
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        assert_eq!(capped(1), 1);
        assert_eq!(capped(usize::MAX), THREADS_PER_CORE * cores);
        let seen = with_threads(Some(1_000_000), rayon::current_num_threads).unwrap();
        assert_eq!(seen, THREADS_PER_CORE * cores);
    }

    #[test]
    fn zero_threads_is_refused() {
        assert!(with_threads(Some(0), || ()).is_err());
    }
}
