//! Asynchronous jobs: records, the store trait with its file and PostgreSQL implementations,
//! the one-process queue and the queue shared by replicas on PostgreSQL.
//!
//! The queue is generic over the job kind ([`JobKind`]): experiments, reconstructions and
//! batch triangulations plug in as implementations registered by the API.

mod error;
mod file_store;
mod kind;
mod pg_claims;
mod pg_store;
mod progress;
mod queue;
mod queue_core;
mod record;
mod service;
mod shared_queue;
mod store;

pub use error::QueueError;
pub use file_store::{FileStore, write_atomically};
pub use kind::{
    Figure, JobFailure, JobKind, JobOutput, JobProgress, ShardPlan, ShardedKind,
    is_valid_figure_name,
};
pub use pg_store::PgStore;
pub use queue::{JobQueue, PERSIST_EVERY, RETRY_AFTER_S, TICK};
pub use record::{JobRecord, JobStatus, Progress};
pub use service::JobService;
pub use shared_queue::{SharedQueue, SharedQueueConfig};
pub use store::{JobFilter, JobPage, JobStore, StoreError, StoreResult};
