//! Running a core call on a chosen number of threads.

use crate::error::{CoreError, Result};

/// Run `job` on `threads` worker threads, or on rayon's global pool when `None`.
///
/// Results never depend on the thread count (every module documents why); this exists so
/// that callers can limit CPU use and tests can prove the invariance.
pub fn with_threads<R: Send>(threads: Option<usize>, job: impl FnOnce() -> R + Send) -> Result<R> {
    match threads {
        None => Ok(job()),
        Some(0) => Err(CoreError::invalid("threads", "at least 1", 0)),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| CoreError::Threads(e.to_string()))?;
            Ok(pool.install(job))
        }
    }
}
