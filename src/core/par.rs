//! Fixed-size work chunks: every parallel loop splits its items into chunks of [`CHUNK`] and
//! reduces per chunk, in chunk order, so that no result depends on the thread count.

/// Items handled by one parallel task (fixed, so results never depend on the thread count).
pub const CHUNK: usize = 1024;
