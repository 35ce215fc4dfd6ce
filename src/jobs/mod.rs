//! Asynchronous jobs: records, the store trait and its file implementation, the queue.
//!
//! The queue is generic over the job kind ([`JobKind`]): experiments, reconstructions and
//! batch triangulations plug in as implementations registered by the API.

mod file_store;
mod kind;
mod queue;
mod record;
mod store;

pub use file_store::{FileStore, write_atomically};
pub use kind::{Figure, JobFailure, JobKind, JobOutput, JobProgress, is_valid_figure_name};
pub use queue::{JobQueue, PERSIST_EVERY, QueueError, RETRY_AFTER_S, TICK};
pub use record::{JobRecord, JobStatus, Progress};
pub use store::{JobFilter, JobPage, JobStore, StoreError, StoreResult};
