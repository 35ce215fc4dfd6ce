//! The retention sweep: a job finished longer ago than the retention is deleted with
//! everything stored with it (`trilab serve --job-retention`). Unfinished jobs are never
//! touched. On a shared database every replica sweeps; deleting a job another replica
//! deleted first is a no-op.

use std::sync::Arc;
use std::time::Duration;

use time::OffsetDateTime;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

use super::{JobStore, StoreResult};

/// Longest pause between two sweeps.
const MAX_PERIOD: Duration = Duration::from_secs(60);
/// Shortest pause between two sweeps.
const MIN_PERIOD: Duration = Duration::from_millis(50);

/// How often a retention of `retention` is swept: a quarter of it, within 50 ms and 60 s,
/// so that a job outlives its retention by at most a quarter of it (or a minute).
pub fn sweep_period(retention: Duration) -> Duration {
    (retention / 4).clamp(MIN_PERIOD, MAX_PERIOD)
}

/// Deletes the jobs of `store` finished before `now - retention`; how many it deleted.
///
/// # Errors
/// The store's, from the listing or a deletion (the jobs deleted before it stay deleted).
pub async fn sweep(store: &dyn JobStore, retention: Duration) -> StoreResult<usize> {
    let cutoff = OffsetDateTime::now_utc() - retention;
    let mut deleted = 0;
    for id in store.finished_before(cutoff).await? {
        if store.delete(id).await? {
            deleted += 1;
        }
    }
    Ok(deleted)
}

/// The sweep running in the background.
#[derive(Debug)]
pub struct RetentionSweep {
    stop: oneshot::Sender<()>,
    handle: JoinHandle<()>,
}

impl RetentionSweep {
    /// Sweeps `store` every [`sweep_period`] until [`RetentionSweep::stop`].
    pub fn start(store: Arc<dyn JobStore>, retention: Duration) -> Self {
        let (stop, mut stopped) = oneshot::channel::<()>();
        let handle = tokio::spawn(async move {
            let mut interval = tokio::time::interval(sweep_period(retention));
            interval.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                tokio::select! {
                    _ = interval.tick() => {}
                    _ = &mut stopped => return,
                }
                match sweep(&*store, retention).await {
                    Ok(0) => {}
                    Ok(deleted) => tracing::info!(deleted, "deleted jobs past their retention"),
                    Err(error) => tracing::warn!(%error, "sweeping jobs past their retention"),
                }
            }
        });
        Self { stop, handle }
    }

    /// Stops sweeping and waits for a sweep under way to end.
    pub async fn stop(self) {
        let _ = self.stop.send(());
        let _ = self.handle.await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jobs::{FileStore, JobRecord, JobStatus};

    #[test]
    fn the_period_is_a_quarter_of_the_retention_within_bounds() {
        assert_eq!(sweep_period(Duration::from_secs(3600)), MAX_PERIOD);
        assert_eq!(sweep_period(Duration::from_secs(8)), Duration::from_secs(2));
        assert_eq!(sweep_period(Duration::from_millis(10)), MIN_PERIOD);
    }

    #[tokio::test]
    async fn only_jobs_finished_before_the_retention_are_deleted() {
        let dir = tempfile::tempdir().unwrap();
        let store = FileStore::open(dir.path()).unwrap();
        let now = OffsetDateTime::now_utc();
        let mut old = JobRecord::new("triangulation");
        let mut recent = JobRecord::new("triangulation");
        let mut unfinished = JobRecord::new("triangulation");
        for record in [&old, &recent, &unfinished] {
            store
                .insert(record.clone(), crate::jobs::Document::json(b"{}".to_vec()))
                .await
                .unwrap();
        }
        old.status = JobStatus::Succeeded;
        old.finished_at = Some(now - time::Duration::hours(2));
        recent.status = JobStatus::Failed;
        recent.finished_at = Some(now - time::Duration::minutes(30));
        unfinished.status = JobStatus::Running;
        unfinished.created_at = now - time::Duration::hours(3);
        for record in [&old, &recent, &unfinished] {
            store.update(record.clone()).await.unwrap();
        }
        assert_eq!(sweep(&store, Duration::from_secs(3600)).await.unwrap(), 1);
        assert_eq!(store.get(old.id).await.unwrap(), None);
        assert!(store.get(recent.id).await.unwrap().is_some());
        assert!(store.get(unfinished.id).await.unwrap().is_some());
        assert_eq!(sweep(&store, Duration::from_secs(3600)).await.unwrap(), 0);
    }
}
