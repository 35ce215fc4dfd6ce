//! The key of one shard of an experiment: which block of its work units it is.

use std::fmt;

use serde::{Deserialize, Serialize};

/// One shard of a spec: work units `[start, end)`, the `index`-th block of [`super::shards`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ShardKey {
    pub index: usize,
    /// First work unit, inclusive.
    pub start: u64,
    /// Last work unit, exclusive.
    pub end: u64,
}

impl ShardKey {
    /// Units of work of the shard (what it adds to the job's progress).
    pub fn work(&self) -> u64 {
        self.end - self.start
    }
}

impl fmt::Display for ShardKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "shard {} (units {}..{})",
            self.index, self.start, self.end
        )
    }
}
