//! Thread sizing: a requested thread count resolved against the machine (0 = all cores).

/// Resolved threads (0 = all cores).
pub fn resolve_threads(t: usize) -> usize {
    if t == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        t
    }
}
