//! Uploaded datasets in the file store: `<data_dir>/datasets/<id>/` holds `entry.json`
//! (id and creation time), `description.json`, `dataset.json` and `tracks.json`.
//!
//! A dataset appears and disappears at once: its files are written (each fsynced) into a
//! hidden temporary directory that is then renamed to `<id>`; a deletion renames `<id>` to
//! a hidden name before removing it. Hidden entries (a crash mid-way) are never listed and
//! are cleared at start-up; a directory without `entry.json` does not count as a dataset.

use std::fs;
use std::path::{Path, PathBuf};

use futures::future::BoxFuture;
use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use uuid::Uuid;

use super::dataset_store::{DatasetEntry, DatasetStore, StoredDataset, is_valid_dataset_id};
use super::file_store::{io, read_optional, sync_dir};
use super::{FileStore, StoreError, StoreResult, write_atomically};

const ENTRY: &str = "entry.json";
const DESCRIPTION: &str = "description.json";
const DATASET: &str = "dataset.json";
const TRACKS: &str = "tracks.json";

/// `entry.json`.
#[derive(Debug, Serialize, Deserialize)]
struct EntryFile {
    id: String,
    #[serde(with = "time::serde::rfc3339")]
    created_at: OffsetDateTime,
}

fn hidden(dir: &Path, id: &str, what: &str) -> PathBuf {
    dir.join(format!(".{id}.{}.{what}", Uuid::new_v4().simple()))
}

fn read_text(path: &Path) -> StoreResult<Option<String>> {
    read_optional(path)?
        .map(|bytes| {
            String::from_utf8(bytes)
                .map_err(|e| StoreError::Corrupt(format!("{}: {e}", path.display())))
        })
        .transpose()
}

/// The entry of the dataset in `dir`, `None` when it is not a complete dataset.
fn read_entry(dir: &Path) -> StoreResult<Option<DatasetEntry>> {
    let Some(entry) = read_optional(&dir.join(ENTRY))? else {
        return Ok(None);
    };
    let entry: EntryFile = serde_json::from_slice(&entry)
        .map_err(|e| StoreError::Corrupt(format!("{}: {e}", dir.join(ENTRY).display())))?;
    let description = read_text(&dir.join(DESCRIPTION))?
        .ok_or_else(|| StoreError::Corrupt(format!("{}: missing", DESCRIPTION)))?;
    Ok(Some(DatasetEntry {
        id: entry.id,
        created_at: entry.created_at,
        description,
    }))
}

impl FileStore {
    fn dataset_dir(&self, id: &str) -> Option<PathBuf> {
        is_valid_dataset_id(id).then(|| self.datasets_dir().join(id))
    }

    /// Removes what an interrupted insert or deletion left (hidden directories).
    pub(super) fn clear_dataset_leftovers(&self) -> StoreResult<()> {
        let dir = self.datasets_dir();
        for entry in fs::read_dir(dir).map_err(|e| io(e, dir))? {
            let path = entry.map_err(|e| io(e, dir))?.path();
            let hidden = path
                .file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with('.'));
            if hidden && path.is_dir() {
                fs::remove_dir_all(&path).map_err(|e| io(e, &path))?;
            }
        }
        Ok(())
    }
}

impl DatasetStore for FileStore {
    fn insert_dataset(&self, dataset: StoredDataset) -> BoxFuture<'_, StoreResult<bool>> {
        self.blocking(move |store| {
            let id = dataset.entry.id.clone();
            let target = store
                .dataset_dir(&id)
                .ok_or_else(|| StoreError::Corrupt(format!("invalid dataset id '{id}'")))?;
            let _guard = store.lock_datasets();
            if target.join(ENTRY).exists() {
                return Ok(false);
            }
            if target.exists() {
                fs::remove_dir_all(&target).map_err(|e| io(e, &target))?;
            }
            let staging = hidden(store.datasets_dir(), &id, "tmp");
            let written = (|| {
                fs::create_dir(&staging).map_err(|e| io(e, &staging))?;
                write_atomically(&staging.join(DATASET), dataset.dataset_json.as_bytes())?;
                write_atomically(&staging.join(TRACKS), dataset.tracks_json.as_bytes())?;
                write_atomically(
                    &staging.join(DESCRIPTION),
                    dataset.entry.description.as_bytes(),
                )?;
                let entry = EntryFile {
                    id: id.clone(),
                    created_at: dataset.entry.created_at,
                };
                let entry =
                    serde_json::to_vec(&entry).map_err(|e| StoreError::Corrupt(e.to_string()))?;
                write_atomically(&staging.join(ENTRY), &entry)?;
                fs::rename(&staging, &target).map_err(|e| io(e, &target))?;
                sync_dir(store.datasets_dir())
            })();
            if written.is_err() {
                let _ = fs::remove_dir_all(&staging);
            }
            written.map(|()| true)
        })
    }

    fn dataset_entries(&self) -> BoxFuture<'_, StoreResult<Vec<DatasetEntry>>> {
        self.blocking(|store| {
            let dir = store.datasets_dir();
            let mut entries = Vec::new();
            for item in fs::read_dir(dir).map_err(|e| io(e, dir))? {
                let item = item.map_err(|e| io(e, dir))?;
                let listed = item.file_name().to_str().is_some_and(is_valid_dataset_id);
                if listed && let Some(entry) = read_entry(&item.path())? {
                    entries.push(entry);
                }
            }
            entries.sort_by(|a, b| a.id.cmp(&b.id));
            Ok(entries)
        })
    }

    fn dataset_entry(&self, id: String) -> BoxFuture<'_, StoreResult<Option<DatasetEntry>>> {
        self.blocking(move |store| match store.dataset_dir(&id) {
            Some(dir) => read_entry(&dir),
            None => Ok(None),
        })
    }

    fn dataset(&self, id: String) -> BoxFuture<'_, StoreResult<Option<StoredDataset>>> {
        self.blocking(move |store| {
            let Some(dir) = store.dataset_dir(&id) else {
                return Ok(None);
            };
            let Some(entry) = read_entry(&dir)? else {
                return Ok(None);
            };
            let file = |name: &str| {
                read_text(&dir.join(name))?
                    .ok_or_else(|| StoreError::Corrupt(format!("dataset {id}: {name} missing")))
            };
            Ok(Some(StoredDataset {
                dataset_json: file(DATASET)?,
                tracks_json: file(TRACKS)?,
                entry,
            }))
        })
    }

    fn delete_dataset(&self, id: String) -> BoxFuture<'_, StoreResult<bool>> {
        self.blocking(move |store| {
            let Some(dir) = store.dataset_dir(&id) else {
                return Ok(false);
            };
            let _guard = store.lock_datasets();
            if !dir.join(ENTRY).exists() {
                return Ok(false);
            }
            let doomed = hidden(store.datasets_dir(), &id, "deleted");
            fs::rename(&dir, &doomed).map_err(|e| io(e, &dir))?;
            sync_dir(store.datasets_dir())?;
            fs::remove_dir_all(&doomed).map_err(|e| io(e, &doomed))?;
            Ok(true)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dataset(id: &str, tracks: &str) -> StoredDataset {
        StoredDataset {
            entry: DatasetEntry {
                id: id.to_owned(),
                created_at: OffsetDateTime::from_unix_timestamp(1_800_000_000).unwrap(),
                description: format!("{{\"id\":\"{id}\"}}"),
            },
            dataset_json: "{\"views\":[]}".to_owned(),
            tracks_json: tracks.to_owned(),
        }
    }

    #[tokio::test]
    async fn datasets_are_stored_once_survive_reopening_and_are_deleted() {
        let dir = tempfile::tempdir().unwrap();
        let store = FileStore::open(dir.path()).unwrap();
        assert!(store.insert_dataset(dataset("b", "1")).await.unwrap());
        assert!(store.insert_dataset(dataset("a", "2")).await.unwrap());
        assert!(!store.insert_dataset(dataset("a", "3")).await.unwrap());

        let reopened = FileStore::open(dir.path()).unwrap();
        let ids: Vec<String> = reopened
            .dataset_entries()
            .await
            .unwrap()
            .into_iter()
            .map(|e| e.id)
            .collect();
        assert_eq!(ids, ["a", "b"]);
        assert_eq!(
            reopened.dataset("a".into()).await.unwrap(),
            Some(dataset("a", "2"))
        );
        assert_eq!(
            reopened.dataset_entry("b".into()).await.unwrap(),
            Some(dataset("b", "1").entry)
        );
        assert_eq!(reopened.dataset("../jobs".into()).await.unwrap(), None);
        assert!(reopened.delete_dataset("a".into()).await.unwrap());
        assert!(!reopened.delete_dataset("a".into()).await.unwrap());
        assert_eq!(reopened.dataset("a".into()).await.unwrap(), None);
        let left: Vec<_> = fs::read_dir(dir.path().join("datasets"))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, ["b"]);
    }

    #[tokio::test]
    async fn an_interrupted_insert_is_neither_listed_nor_kept() {
        let dir = tempfile::tempdir().unwrap();
        let store = FileStore::open(dir.path()).unwrap();
        let datasets = dir.path().join("datasets");
        fs::create_dir(datasets.join(".a.0.tmp")).unwrap();
        fs::create_dir(datasets.join("a")).unwrap();
        fs::write(datasets.join("a").join(DATASET), "{").unwrap();
        assert_eq!(store.dataset_entries().await.unwrap(), Vec::new());
        assert_eq!(store.dataset("a".into()).await.unwrap(), None);
        assert!(store.insert_dataset(dataset("a", "1")).await.unwrap());
        assert_eq!(
            store.dataset("a".into()).await.unwrap(),
            Some(dataset("a", "1"))
        );
        FileStore::open(dir.path()).unwrap();
        assert!(!datasets.join(".a.0.tmp").exists());
    }
}
