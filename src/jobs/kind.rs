//! What a job does: the [`JobKind`] trait that experiments, reconstructions and batch
//! triangulations implement, and the progress interface they report through.

use serde::{Deserialize, Serialize};

use super::Document;

/// Progress and cancellation, seen from the CPU-bound work (called from a blocking thread).
pub trait JobProgress: Sync {
    /// Sets the number of work units (may be called again when it becomes known better).
    fn set_total(&self, total: u64);
    /// Marks `units` more work units done.
    fn advance(&self, units: u64);
    /// Names what the job does from now on, in a few lowercase words (`triangulating`).
    fn set_stage(&self, _stage: &'static str) {}
    /// True once the job was cancelled or the server is shutting down: stop soon and
    /// return [`JobFailure::Cancelled`].
    fn is_cancelled(&self) -> bool;
}

/// An SVG figure produced by a job, served at `/v1/jobs/{id}/figures/{name}.svg`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// Lowercase letters, digits, `-` and `_` only.
    pub name: String,
    pub svg: String,
}

/// What a finished job leaves behind.
#[derive(Debug, Clone, PartialEq)]
pub struct JobOutput {
    /// Stored as it is, and served as the job's result.
    pub result: Document,
    pub figures: Vec<Figure>,
}

/// Why a job did not produce an output.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JobFailure {
    #[error("cancelled")]
    Cancelled,
    #[error("{0}")]
    Failed(String),
}

/// A kind of job. `run` must be deterministic in its input: an interrupted job is run
/// again from the start after a restart and must give the same result.
pub trait JobKind: Send + Sync + 'static {
    /// Stable kind name, stored with each job.
    fn name(&self) -> &'static str;
    /// Runs the job on a blocking thread; `input` is the document stored at submission.
    fn run(&self, input: &Document, progress: &dyn JobProgress) -> Result<JobOutput, JobFailure>;
    /// The kind's split into shards, when it has one: a queue shared by several replicas
    /// then runs the shards anywhere and assembles the output (the one-process queue always
    /// calls [`JobKind::run`]).
    fn sharded(&self) -> Option<&dyn ShardedKind> {
        None
    }
}

/// The shards of a job: keys planned at submission, run independently (on any replica, again
/// after a lost lease), assembled into the output [`JobKind::run`] would give, exactly.
pub trait ShardedKind: Send + Sync {
    /// The shard keys (opaque JSON) of `input` and the job's total work units.
    fn plan(&self, input: &Document) -> Result<ShardPlan, JobFailure>;
    /// Runs one shard; `advance` counts its units, `set_total` is not called. The output is
    /// serialised JSON, stored as is and given back to [`ShardedKind::assemble`].
    fn run_shard(
        &self,
        input: &Document,
        key: &serde_json::Value,
        progress: &dyn JobProgress,
    ) -> Result<String, JobFailure>;
    /// The job's output from every shard's output, in plan order.
    fn assemble(&self, input: &Document, outputs: Vec<String>) -> Result<JobOutput, JobFailure>;
}

/// What [`ShardedKind::plan`] gives.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardPlan {
    pub keys: Vec<serde_json::Value>,
    /// Work units of the whole job (the progress total).
    pub total: u64,
}

/// True for names usable as a figure file name.
pub fn is_valid_figure_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 100
        && name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_')
}
