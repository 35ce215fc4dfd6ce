//! The embedded job store: JSON files in a data directory, written atomically.
//!
//! Layout: `<data_dir>/jobs/<id>/job.json` (the record), the input and the result named by
//! their media type (`input.json` or `input.arrow`, `result.json` or `result.arrow`: see
//! [`FILE_TYPES`]) and `figures/<name>.svg`; uploaded datasets in `<data_dir>/datasets/<id>/` (see
//! [`super::file_datasets`]). Every file is written to a hidden temporary file in the same
//! directory, flushed to disk, renamed over the target and the directory flushed, so a crash
//! leaves either the old or the new version, never a torn one. A new job is assembled in a
//! hidden directory renamed into place once its input and record are on disk, and a deleted
//! one is renamed to a hidden name before its files go: a job appears and disappears whole.
//! Whatever is hidden (a leading `.`) is never read as data and is removed at start-up.
//! The records are also kept in memory for listings, and for idempotency keys: an insert
//! with a key checks the records and the keys of the inserts under way, so that of two
//! inserts with one key only one stores a job (one process owns the directory).

use std::collections::HashMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, RwLock};
use std::time::Duration;

use futures::FutureExt;
use futures::future::BoxFuture;
use time::OffsetDateTime;
use uuid::Uuid;

use super::idempotency::{PendingKeys, live_key};
use super::store::{JobFilter, JobPage, JobStore, StoreError, StoreResult, is_storage_full};
use super::{
    DeliveryState, Document, Figure, Insertion, JobRecord, JobStatus, Notification,
    is_valid_figure_name,
};

/// A [`JobStore`] on a directory.
#[derive(Debug, Clone)]
pub struct FileStore {
    inner: Arc<Inner>,
}

#[derive(Debug)]
struct Inner {
    jobs_dir: PathBuf,
    index: RwLock<HashMap<Uuid, JobRecord>>,
    /// Idempotency keys of jobs being inserted.
    pending_keys: PendingKeys,
    datasets_dir: PathBuf,
    /// Held while a dataset is inserted or deleted (one process owns the directory).
    datasets_lock: Mutex<()>,
}

/// Bytes the readiness probe writes: less room than this left counts as full.
const PROBE_BYTES: usize = 64 * 1024;

/// The file name extension of each media type a job document may have.
const FILE_TYPES: [(&str, &str); 2] = [
    ("json", super::JSON),
    ("arrow", "application/vnd.apache.arrow.stream"),
];

/// `<stem>.<extension>` of a document of `media_type`.
fn document_file(stem: &str, media_type: &str) -> StoreResult<String> {
    FILE_TYPES
        .iter()
        .find(|(_, media)| *media == media_type)
        .map(|(extension, _)| format!("{stem}.{extension}"))
        .ok_or_else(|| StoreError::Corrupt(format!("no file name for a {media_type} document")))
}

/// The document `<stem>.<extension>` of `dir`, whichever of [`FILE_TYPES`] is there.
fn read_document(dir: &Path, stem: &str) -> StoreResult<Option<Document>> {
    for (extension, media_type) in FILE_TYPES {
        if let Some(bytes) = read_optional(&dir.join(format!("{stem}.{extension}")))? {
            return Ok(Some(Document::new(media_type, bytes)));
        }
    }
    Ok(None)
}

/// A store error for an I/O error on `path`: [`StoreError::Full`] for a full device or quota.
pub(super) fn io(error: std::io::Error, path: &Path) -> StoreError {
    let message = format!("{}: {error}", path.display());
    if is_storage_full(&error) {
        StoreError::Full(message)
    } else {
        StoreError::Io(message)
    }
}

/// Flushes the entries of `dir` (a rename or removal in it) to disk.
pub(super) fn sync_dir(dir: &Path) -> StoreResult<()> {
    fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| io(e, dir))
}

/// True for a name the store only writes before a rename or after a deletion.
fn is_hidden(name: &std::ffi::OsStr) -> bool {
    name.to_str().is_none_or(|n| n.starts_with('.'))
}

/// Removes the hidden files of `dir` (temporary files of interrupted writes).
fn clear_temporary_files(dir: &Path) -> StoreResult<usize> {
    let mut removed = 0;
    let entries = match fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(error) => return Err(io(error, dir)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| io(e, dir))?;
        if is_hidden(&entry.file_name()) && !entry.path().is_dir() {
            fs::remove_file(entry.path()).map_err(|e| io(e, &entry.path()))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Removes a file or a directory tree.
fn remove_any(path: &Path) -> StoreResult<()> {
    let removed = if path.is_dir() {
        fs::remove_dir_all(path)
    } else {
        fs::remove_file(path)
    };
    removed.map_err(|e| io(e, path))
}

/// Writes `bytes` to `path` atomically: a hidden temporary file in the same directory,
/// fsync, rename over `path`, fsync of the directory.
///
/// # Errors
/// [`StoreError::Full`] when the device or quota is full (the temporary file is removed).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> StoreResult<()> {
    let dir = path
        .parent()
        .ok_or_else(|| StoreError::Io(format!("{}: no parent directory", path.display())))?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let temporary = dir.join(format!(".{name}.{}.tmp", Uuid::new_v4().simple()));
    let result = (|| {
        let mut file = fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        fs::rename(&temporary, path)
    })();
    if let Err(error) = result {
        let _ = fs::remove_file(&temporary);
        return Err(io(error, path));
    }
    sync_dir(dir)
}

impl FileStore {
    /// Opens (creating if needed) the store in `data_dir` and loads every job record.
    ///
    /// What an interrupted write left is removed first: hidden entries of the jobs
    /// directory (a submission being assembled, a deletion under way, a readiness probe),
    /// temporary files in the job directories, and job directories without a record
    /// (never acknowledged). A record that does not parse is skipped with a warning; what an
    /// interrupted dataset upload or deletion left is removed.
    pub fn open(data_dir: &Path) -> StoreResult<Self> {
        let jobs_dir = data_dir.join("jobs");
        fs::create_dir_all(&jobs_dir).map_err(|e| io(e, &jobs_dir))?;
        let datasets_dir = data_dir.join("datasets");
        fs::create_dir_all(&datasets_dir).map_err(|e| io(e, &datasets_dir))?;
        let mut index = HashMap::new();
        let mut cleared = 0;
        for entry in fs::read_dir(&jobs_dir).map_err(|e| io(e, &jobs_dir))? {
            let entry = entry.map_err(|e| io(e, &jobs_dir))?;
            let dir = entry.path();
            if is_hidden(&entry.file_name()) || !dir.is_dir() {
                remove_any(&dir)?;
                cleared += 1;
                continue;
            }
            cleared += clear_temporary_files(&dir)? + clear_temporary_files(&dir.join("figures"))?;
            let path = dir.join("job.json");
            let bytes = match read_optional(&path)? {
                Some(bytes) => bytes,
                None => {
                    remove_any(&dir)?;
                    cleared += 1;
                    continue;
                }
            };
            match serde_json::from_slice::<JobRecord>(&bytes) {
                Ok(record) => {
                    index.insert(record.id, record);
                }
                Err(error) => tracing::warn!(path = %path.display(), %error, "skipping a job"),
            }
        }
        if cleared > 0 {
            sync_dir(&jobs_dir)?;
            tracing::info!(
                entries = cleared,
                "removed what interrupted writes left in the job store"
            );
        }
        let store = Self {
            inner: Arc::new(Inner {
                jobs_dir,
                index: RwLock::new(index),
                pending_keys: PendingKeys::default(),
                datasets_dir,
                datasets_lock: Mutex::new(()),
            }),
        };
        store.clear_dataset_leftovers()?;
        Ok(store)
    }

    /// `<data_dir>/datasets`.
    pub(super) fn datasets_dir(&self) -> &Path {
        &self.inner.datasets_dir
    }

    /// Serialises the inserts and deletions of datasets.
    pub(super) fn lock_datasets(&self) -> MutexGuard<'_, ()> {
        self.inner
            .datasets_lock
            .lock()
            .unwrap_or_else(|e| e.into_inner())
    }

    fn job_dir(&self, id: Uuid) -> PathBuf {
        self.inner.jobs_dir.join(id.to_string())
    }

    fn read_index(&self) -> std::sync::RwLockReadGuard<'_, HashMap<Uuid, JobRecord>> {
        self.inner.index.read().unwrap_or_else(|e| e.into_inner())
    }

    /// The job holding the live idempotency key `key`.
    fn holder_of(&self, key: &str, now: OffsetDateTime) -> Option<JobRecord> {
        self.read_index()
            .values()
            .find(|record| live_key(record, now) == Some(key))
            .cloned()
    }

    fn write_record(&self, record: &JobRecord) -> StoreResult<()> {
        let bytes =
            serde_json::to_vec_pretty(record).map_err(|e| StoreError::Corrupt(e.to_string()))?;
        write_atomically(&self.job_dir(record.id).join("job.json"), &bytes)?;
        self.inner
            .index
            .write()
            .unwrap_or_else(|e| e.into_inner())
            .insert(record.id, record.clone());
        Ok(())
    }

    /// Runs blocking file work on tokio's blocking pool.
    pub(super) fn blocking<T: Send + 'static>(
        &self,
        work: impl FnOnce(FileStore) -> StoreResult<T> + Send + 'static,
    ) -> BoxFuture<'static, StoreResult<T>> {
        let store = self.clone();
        tokio::task::spawn_blocking(move || work(store))
            .map(|joined| joined.unwrap_or_else(|e| Err(StoreError::Io(e.to_string()))))
            .boxed()
    }
}

pub(super) fn read_optional(path: &Path) -> StoreResult<Option<Vec<u8>>> {
    match fs::read(path) {
        Ok(bytes) => Ok(Some(bytes)),
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(error) => Err(io(error, path)),
    }
}

impl JobStore for FileStore {
    fn insert(&self, record: JobRecord, input: Document) -> BoxFuture<'_, StoreResult<Insertion>> {
        self.blocking(move |store| {
            let now = OffsetDateTime::now_utc();
            // Held until the job is in the index, where the next submission finds it.
            let _held = match &record.idempotency {
                Some(key) => match store
                    .inner
                    .pending_keys
                    .hold(&key.key, || store.holder_of(&key.key, now))
                {
                    Ok(held) => Some(held),
                    Err(found) => return Ok(found),
                },
                None => None,
            };
            let input_file = document_file("input", &input.media_type)?;
            let bytes = serde_json::to_vec_pretty(&record)
                .map_err(|e| StoreError::Corrupt(e.to_string()))?;
            let jobs_dir = &store.inner.jobs_dir;
            let staging = jobs_dir.join(format!(".{}.{}.new", record.id, Uuid::new_v4().simple()));
            let dir = store.job_dir(record.id);
            // Assembled aside and renamed into place: the job exists whole or not at all.
            let written = (|| {
                fs::create_dir(&staging).map_err(|e| io(e, &staging))?;
                write_atomically(&staging.join(&input_file), &input.bytes)?;
                write_atomically(&staging.join("job.json"), &bytes)?;
                fs::rename(&staging, &dir).map_err(|e| io(e, &dir))?;
                sync_dir(jobs_dir)
            })();
            if let Err(error) = written {
                let _ = fs::remove_dir_all(&staging);
                let _ = fs::remove_dir_all(&dir);
                return Err(error);
            }
            store
                .inner
                .index
                .write()
                .unwrap_or_else(|e| e.into_inner())
                .insert(record.id, record);
            Ok(Insertion::Stored)
        })
    }

    fn by_idempotency_key(&self, key: String) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        let record = self.holder_of(&key, OffsetDateTime::now_utc());
        async move { Ok(record) }.boxed()
    }

    fn update(&self, mut record: JobRecord) -> BoxFuture<'_, StoreResult<()>> {
        self.blocking(move |store| {
            let Some(stored) = store.read_index().get(&record.id).cloned() else {
                return Err(StoreError::NotFound(record.id));
            };
            record.notify = stored.notify;
            store.write_record(&record)
        })
    }

    fn get(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        let record = self.read_index().get(&id).cloned();
        async move { Ok(record) }.boxed()
    }

    fn list(&self, filter: JobFilter) -> BoxFuture<'_, StoreResult<JobPage>> {
        let mut jobs: Vec<JobRecord> = self
            .read_index()
            .values()
            .filter(|r| filter.matches(r))
            .cloned()
            .collect();
        jobs.sort_by(|a, b| b.created_at.cmp(&a.created_at).then(b.id.cmp(&a.id)));
        let total = jobs.len();
        let jobs = jobs
            .into_iter()
            .filter(|r| filter.is_after_keyset(r))
            .skip(filter.offset)
            .take(filter.limit)
            .collect();
        async move { Ok(JobPage { jobs, total }) }.boxed()
    }

    fn finished_before(&self, cutoff: OffsetDateTime) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
        let ids = self
            .read_index()
            .values()
            .filter(|r| r.status.is_finished() && r.finished_at.is_some_and(|t| t < cutoff))
            .map(|r| r.id)
            .collect();
        async move { Ok(ids) }.boxed()
    }

    fn unfinished(&self) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>> {
        let mut jobs: Vec<JobRecord> = self
            .read_index()
            .values()
            .filter(|r| !r.status.is_finished())
            .cloned()
            .collect();
        jobs.sort_by(|a, b| a.created_at.cmp(&b.created_at).then(a.id.cmp(&b.id)));
        async move { Ok(jobs) }.boxed()
    }

    fn counts(&self) -> BoxFuture<'_, StoreResult<Vec<(JobStatus, usize)>>> {
        let index = self.read_index();
        let counts = JobStatus::ALL
            .into_iter()
            .map(|s| (s, index.values().filter(|r| r.status == s).count()))
            .collect();
        async move { Ok(counts) }.boxed()
    }

    fn input(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Document>> {
        self.blocking(move |store| {
            read_document(&store.job_dir(id), "input")?.ok_or(StoreError::NotFound(id))
        })
    }

    fn put_result(
        &self,
        id: Uuid,
        result: Document,
        figures: Vec<Figure>,
    ) -> BoxFuture<'_, StoreResult<()>> {
        self.blocking(move |store| {
            let dir = store.job_dir(id);
            let figures_dir = dir.join("figures");
            let result_file = document_file("result", &result.media_type)?;
            let written = (|| {
                fs::create_dir_all(&figures_dir).map_err(|e| io(e, &figures_dir))?;
                for figure in &figures {
                    if !is_valid_figure_name(&figure.name) {
                        return Err(StoreError::Corrupt(format!(
                            "invalid figure name '{}'",
                            figure.name
                        )));
                    }
                    write_atomically(
                        &figures_dir.join(format!("{}.svg", figure.name)),
                        figure.svg.as_bytes(),
                    )?;
                }
                write_atomically(&dir.join(&result_file), &result.bytes)
            })();
            if written.is_err() {
                // No half of an output: the figures go with the result that failed.
                let _ = fs::remove_dir_all(&figures_dir);
            }
            written
        })
    }

    fn result(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Document>>> {
        self.blocking(move |store| read_document(&store.job_dir(id), "result"))
    }

    fn figure(&self, id: Uuid, name: String) -> BoxFuture<'_, StoreResult<Option<String>>> {
        self.blocking(move |store| {
            if !is_valid_figure_name(&name) {
                return Ok(None);
            }
            let path = store
                .job_dir(id)
                .join("figures")
                .join(format!("{name}.svg"));
            read_optional(&path)?
                .map(|bytes| {
                    String::from_utf8(bytes).map_err(|e| StoreError::Corrupt(e.to_string()))
                })
                .transpose()
        })
    }

    fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
        self.blocking(move |store| {
            if !store.read_index().contains_key(&id) {
                return Ok(false);
            }
            let dir = store.job_dir(id);
            let jobs_dir = &store.inner.jobs_dir;
            // Renamed to a hidden name first: a crash mid-way leaves no job with part of
            // its files, and the start-up removes the rest.
            let doomed = jobs_dir.join(format!(".{id}.{}.deleted", Uuid::new_v4().simple()));
            match fs::rename(&dir, &doomed) {
                Ok(()) => {}
                Err(error) if error.kind() == std::io::ErrorKind::NotFound => return Ok(false),
                Err(error) => return Err(io(error, &dir)),
            }
            let removed = store
                .inner
                .index
                .write()
                .unwrap_or_else(|e| e.into_inner())
                .remove(&id)
                .is_some();
            sync_dir(jobs_dir)?;
            fs::remove_dir_all(&doomed).map_err(|e| io(e, &doomed))?;
            Ok(removed)
        })
    }

    fn claim_due_notifications(
        &self,
        now: OffsetDateTime,
        lease: Duration,
        limit: usize,
    ) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>> {
        let mut index = self.inner.index.write().unwrap_or_else(|e| e.into_inner());
        let due_at = |record: &JobRecord| match &record.notify {
            Some(notify)
                if record.status.is_finished() && notify.state == DeliveryState::Pending =>
            {
                let due = notify.next_attempt_at.unwrap_or(record.created_at);
                (due <= now).then_some(due)
            }
            _ => None,
        };
        let mut due: Vec<(OffsetDateTime, Uuid)> = index
            .values()
            .filter_map(|record| due_at(record).map(|at| (at, record.id)))
            .collect();
        due.sort();
        let claimed = due
            .into_iter()
            .take(limit)
            .filter_map(|(_, id)| {
                let record = index.get_mut(&id)?;
                let claimed = record.clone();
                // The lease lives in memory: after a restart every pending one is due.
                if let Some(notify) = &mut record.notify {
                    notify.next_attempt_at = Some(now + lease);
                }
                Some(claimed)
            })
            .collect();
        async move { Ok(claimed) }.boxed()
    }

    fn set_notification(&self, id: Uuid, notify: Notification) -> BoxFuture<'_, StoreResult<()>> {
        self.blocking(move |store| {
            let Some(mut record) = store.read_index().get(&id).cloned() else {
                return Err(StoreError::NotFound(id));
            };
            record.notify = Some(notify);
            store.write_record(&record)
        })
    }

    fn check_writable(&self) -> BoxFuture<'_, StoreResult<()>> {
        self.blocking(|store| {
            let probe = store.inner.jobs_dir.join(".ready-probe");
            let written = write_atomically(&probe, &[b'.'; PROBE_BYTES]);
            let _ = fs::remove_file(&probe);
            written
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn records_inputs_results_and_figures_survive_reopening() {
        let dir = tempfile::tempdir().unwrap();
        let store = FileStore::open(dir.path()).unwrap();
        let mut record = JobRecord::new("triangulation");
        let input = Document::json(br#"{"points": []}"#.to_vec());
        store.insert(record.clone(), input.clone()).await.unwrap();
        record.status = JobStatus::Succeeded;
        store.update(record.clone()).await.unwrap();
        let figure = Figure {
            name: "top-view".to_owned(),
            svg: "<svg/>".to_owned(),
        };
        let result = Document::json(b"{\"ok\":true}".to_vec());
        store
            .put_result(record.id, result.clone(), vec![figure])
            .await
            .unwrap();

        let reopened = FileStore::open(dir.path()).unwrap();
        assert_eq!(reopened.get(record.id).await.unwrap(), Some(record.clone()));
        assert_eq!(reopened.input(record.id).await.unwrap(), input);
        assert_eq!(reopened.result(record.id).await.unwrap(), Some(result));
        assert_eq!(
            reopened
                .figure(record.id, "top-view".into())
                .await
                .unwrap()
                .as_deref(),
            Some("<svg/>")
        );
        assert_eq!(
            reopened.figure(record.id, "../job".into()).await.unwrap(),
            None
        );
        assert!(reopened.delete(record.id).await.unwrap());
        assert!(!dir.path().join("jobs").join(record.id.to_string()).exists());
        assert_eq!(
            FileStore::open(dir.path())
                .unwrap()
                .get(record.id)
                .await
                .unwrap(),
            None
        );
    }

    #[tokio::test]
    async fn opening_removes_what_interrupted_writes_left_and_keeps_every_job() {
        let dir = tempfile::tempdir().unwrap();
        let store = FileStore::open(dir.path()).unwrap();
        let record = JobRecord::new("triangulation");
        store
            .insert(record.clone(), Document::json(b"{}".to_vec()))
            .await
            .unwrap();
        let jobs = dir.path().join("jobs");
        let job = jobs.join(record.id.to_string());
        fs::write(job.join(".job.json.0123.tmp"), b"{\"id\":").unwrap();
        fs::create_dir_all(job.join("figures")).unwrap();
        fs::write(job.join("figures").join(".a.svg.0123.tmp"), b"<sv").unwrap();
        fs::create_dir(jobs.join(".staged.new")).unwrap();
        fs::write(jobs.join(".staged.new").join("input.json"), b"{}").unwrap();
        fs::write(jobs.join(".ready-probe"), b"..").unwrap();
        let unacknowledged = jobs.join(Uuid::new_v4().to_string());
        fs::create_dir(&unacknowledged).unwrap();
        fs::write(unacknowledged.join("input.json"), b"{}").unwrap();

        let reopened = FileStore::open(dir.path()).unwrap();
        assert_eq!(reopened.get(record.id).await.unwrap(), Some(record));
        let mut left: Vec<String> = fs::read_dir(&jobs)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, vec![job.file_name().unwrap().to_string_lossy()]);
        let mut files: Vec<String> = fs::read_dir(&job)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        assert_eq!(files, ["figures", "input.json", "job.json"]);
        assert_eq!(fs::read_dir(job.join("figures")).unwrap().count(), 0);
    }

    #[tokio::test]
    async fn documents_are_files_named_by_their_media_type() {
        let dir = tempfile::tempdir().unwrap();
        let store = FileStore::open(dir.path()).unwrap();
        let record = JobRecord::new("triangulation");
        let arrow = |bytes: &[u8]| Document::new(FILE_TYPES[1].1, bytes.to_vec());
        store.insert(record.clone(), arrow(b"in")).await.unwrap();
        store
            .put_result(record.id, arrow(b"out"), Vec::new())
            .await
            .unwrap();
        let job = dir.path().join("jobs").join(record.id.to_string());
        assert_eq!(fs::read(job.join("input.arrow")).unwrap(), b"in");
        assert_eq!(fs::read(job.join("result.arrow")).unwrap(), b"out");
        let reopened = FileStore::open(dir.path()).unwrap();
        assert_eq!(reopened.input(record.id).await.unwrap(), arrow(b"in"));
        assert_eq!(
            reopened.result(record.id).await.unwrap(),
            Some(arrow(b"out"))
        );

        let other = JobRecord::new("triangulation");
        let refused = store
            .insert(other.clone(), Document::new("text/csv", b"a,b".to_vec()))
            .await
            .unwrap_err();
        assert_eq!(
            refused,
            StoreError::Corrupt("no file name for a text/csv document".to_owned())
        );
        assert_eq!(store.get(other.id).await.unwrap(), None);
        assert_eq!(reopened.result(Uuid::new_v4()).await.unwrap(), None);
    }

    #[test]
    fn a_full_device_or_quota_is_a_full_store() {
        for code in [28, 122] {
            let error = io(std::io::Error::from_raw_os_error(code), Path::new("x"));
            assert!(matches!(error, StoreError::Full(_)), "{code}: {error}");
        }
        let error = io(std::io::ErrorKind::StorageFull.into(), Path::new("x"));
        assert!(matches!(error, StoreError::Full(_)));
        let error = io(std::io::ErrorKind::PermissionDenied.into(), Path::new("x"));
        assert!(matches!(error, StoreError::Io(_)));
    }

    #[test]
    fn atomic_writes_leave_no_temporary_files() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.json");
        write_atomically(&path, b"1").unwrap();
        write_atomically(&path, b"2").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"2");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
