//! The build's threads: a rayon pool of the configured size, and fork-join inside it.
//! Work stealing keeps both cores busy on uneven subtrees without oversubscribing them.

/// Below this many primitives a build stays on the calling thread: starting the workers
/// would cost more than they save.
pub const PARALLEL_MIN: usize = 16 * 1024;

/// Runs `f` in a pool of `threads` workers (`f(true)`), or on this thread when `threads`
/// is 1, the work is `items` < PARALLEL_MIN primitives, or no pool can be made
/// (`f(false)`). Inside a pool of that size already, `f` runs there.
pub fn with_pool<R: Send>(threads: usize, items: usize, f: impl FnOnce(bool) -> R + Send) -> R {
    if threads <= 1 || items < PARALLEL_MIN {
        return f(false);
    }
    if rayon::current_thread_index().is_some() && rayon::current_num_threads() == threads {
        return f(true);
    }
    match rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("vkpick-bvh-{i}"))
        .build()
    {
        Ok(pool) => pool.install(|| f(true)),
        // No threads to be had (a resource limit): the same result, on one core.
        Err(_) => f(false),
    }
}

/// Both closures, in parallel when `par` (inside `with_pool`).
pub fn join<A: Send, B: Send>(
    par: bool,
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    if par {
        rayon::join(a, b)
    } else {
        (a(), b())
    }
}

/// `f(i)` for i in 0 .. n, in order; split across the workers when `par`.
pub fn map_indices<U: Send>(par: bool, n: usize, f: impl Fn(usize) -> U + Sync) -> Vec<U> {
    use rayon::prelude::*;
    if par {
        (0..n).into_par_iter().map(&f).collect()
    } else {
        (0..n).map(f).collect()
    }
}

/// `f` of every item, in order; split across the workers when `par`.
pub fn map<T: Sync, U: Send>(par: bool, items: &[T], f: impl Fn(&T) -> U + Sync) -> Vec<U> {
    use rayon::prelude::*;
    if par {
        items.par_iter().map(&f).collect()
    } else {
        items.iter().map(f).collect()
    }
}
