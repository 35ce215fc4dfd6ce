//! Asynchronous jobs: records, the store trait with its file and PostgreSQL implementations,
//! the one-process queue and the queue shared by replicas on PostgreSQL; and, in the same
//! stores, the uploaded documents a job may name ([`DatasetStore`]).
//!
//! The queue is generic over the job kind ([`JobKind`]): experiments, reconstructions and
//! batch triangulations plug in as implementations registered by the API.

mod dataset_store;
mod document;
mod error;
mod file_datasets;
mod file_store;
mod idempotency;
mod kind;
mod pg_claims;
mod pg_datasets;
mod pg_store;
mod progress;
mod queue;
mod queue_core;
mod record;
mod retention;
mod service;
mod shared_queue;
mod store;
mod timings;

pub use dataset_store::{
    DatasetEntry, DatasetStore, MAX_DATASET_ID_LEN, StoredDataset, is_valid_dataset_id,
};
pub use document::{Document, JSON};
pub use error::QueueError;
pub use file_store::{FileStore, write_atomically};
pub use idempotency::Insertion;
pub use kind::{
    Figure, JobFailure, JobKind, JobOutput, JobProgress, ShardPlan, ShardedKind,
    is_valid_figure_name,
};
pub use pg_store::PgStore;
pub use queue::{JobQueue, PERSIST_EVERY, RETRY_AFTER_S, STORAGE_RETRY_S, TICK};
pub use record::{
    DeliveryAttempt, DeliveryState, IdempotencyKey, JobRecord, JobStatus, Notification, Progress,
};
pub use retention::{RetentionSweep, sweep, sweep_period};
pub use service::{JobService, Submission};
pub use shared_queue::{SharedQueue, SharedQueueConfig};
pub use store::{JobFilter, JobPage, JobStore, StoreError, StoreResult, is_storage_full};
pub use timings::{DurationHistogram, JOB_BUCKETS_S, JobTimings};
