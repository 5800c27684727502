//! Where the parallel work runs.

/// Run `f` on a worker thread of the global rayon pool (directly if already on one), so that
/// the parallel loops inside it start from a worker instead of handing each call over from
/// an outside thread and blocking on it. That hand-over costs two thread wake-ups per
/// parallel call (tens of µs on a virtual machine): measured 2026-12-21 on one thread
/// (`benches/polymer_step.rs`, one point, 10 000 Hookean dumbbells, Euler), 3/4 of the
/// wall time of a 110 µs step (2.1e7 → 8.9e7 spring-updates/s on a pool worker).
/// `rayon::scope` runs its body on a worker of the current (or global) pool; nothing is
/// spawned in the scope.
pub fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| f())
}
