//! Progress reporting without printing: the library calls an observer; the CLI draws bars.

/// Receives progress from long computations. Calls may come from several threads at once.
pub trait Observer: Sync {
    /// A stage of `total` units of work begins.
    fn begin(&self, _stage: &str, _total: u64) {}
    /// `n` more units are done.
    fn advance(&self, _n: u64) {}
    /// The current stage is over.
    fn end(&self) {}
}

/// Ignores everything.
pub struct Silent;

impl Observer for Silent {}
