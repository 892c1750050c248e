//! Threads that synthesize at a lower scheduling priority than the window's.
//!
//! On a software renderer (Mesa's lavapipe, the only one on a GPU-less machine) drawing a frame
//! is CPU work too, done by the renderer's own threads. At equal priority a synthesis that keeps
//! every core busy takes a third of the frame rate away (BENCHMARKS.md, the viewer). Lowering
//! the synthesis threads' nice value gives the renderer the cores whenever it wants them, and the
//! synthesis the rest; on a machine with a GPU there is little to share and nothing changes.

/// How many nice levels the synthesis threads sit below the thread that starts them (CFS gives
/// a thread 10 levels lower about a tenth of the CPU under contention). Not all the way to 19:
/// with other load on the machine a synthesis at the very bottom could wait far longer than its
/// own run time.
const SYNTHESIS_NICE_OFFSET: i32 = 10;

/// The largest nice value Linux has.
const LOWEST_PRIORITY_NICE: i32 = 19;

/// A rayon pool, one thread per core, whose threads run [`SYNTHESIS_NICE_OFFSET`] levels below
/// the caller. Everything the
/// pipeline parallelises (Burn's CPU kernels, the fit's frames) runs on the pool that calls it,
/// so a synthesis inside [`rayon::ThreadPool::install`] stays at that priority throughout.
///
/// # Errors
///
/// When the operating system cannot start the threads.
pub fn synthesis_pool() -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new()
        .thread_name(|i| format!("macs-synthesis-{i}"))
        .start_handler(|_| lower_this_thread())
        .build()
}

/// Lowers the calling thread by [`SYNTHESIS_NICE_OFFSET`] levels. Best effort: where the system
/// refuses (or has no per-thread nice value) the synthesis simply runs at the UI's priority.
fn lower_this_thread() {
    #[cfg(target_os = "linux")]
    if let Some(nice) = this_thread_nice() {
        // Linux keeps a nice value per thread (a new thread inherits its creator's), so this
        // leaves the rest of the process alone.
        let lower = (nice + SYNTHESIS_NICE_OFFSET).min(LOWEST_PRIORITY_NICE);
        let _ = rustix::process::setpriority_process(Some(rustix::thread::gettid()), lower);
    }
}

/// The calling thread's nice value.
#[cfg(target_os = "linux")]
fn this_thread_nice() -> Option<i32> {
    rustix::process::getpriority_process(Some(rustix::thread::gettid())).ok()
}

#[cfg(all(test, target_os = "linux"))]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn the_pool_threads_run_below_the_caller_and_the_caller_is_untouched() {
        let before = this_thread_nice();
        let pool = synthesis_pool().unwrap();
        let inside = pool.install(this_thread_nice);
        // Nested parallel work lands on the pool's threads, which share the priority.
        let nested: Vec<Option<i32>> = pool.install(|| {
            use rayon::prelude::*;
            (0..64)
                .into_par_iter()
                .map(|_| this_thread_nice())
                .collect()
        });
        let expected = before.map(|n| (n + SYNTHESIS_NICE_OFFSET).min(LOWEST_PRIORITY_NICE));
        assert!(expected.is_some(), "this test needs a readable nice value");
        assert_eq!(inside, expected);
        assert!(nested.iter().all(|&n| n == expected));
        assert_eq!(this_thread_nice(), before, "the caller keeps its priority");
    }
}
