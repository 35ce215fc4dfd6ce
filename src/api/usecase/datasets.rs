//! The service's datasets: the bundled ones and those uploaded with `POST /v1/datasets`
//! (checked by the dataset format's own validation, kept in the job store's
//! [`DatasetStore`]), listed, described and deleted; and [`StoredDatasets`], the
//! [`DatasetSource`] the sweeps of the service read, at submission and when they run.
//!
//! Limits of an upload: [`MAX_UPLOAD_VIEWS`] views, [`MAX_UPLOAD_TRACKS`] tracks, the id as
//! [`is_valid_dataset_id`], and the request body within `--max-body-bytes` (413).
//!
//! Deleting an uploaded dataset is allowed while jobs name it: such a job that has not
//! finished fails when it next reads the dataset, its error saying the dataset was deleted.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tokio::runtime::Handle;

use crate::api::dto::dataset::{DatasetDto, DatasetOrigin, DatasetSummaryDto, DatasetUploadDto};
use crate::api::error::{ApiError, InvalidKind, internal};
use crate::datasets::format::tracks_to_json;
use crate::datasets::{
    BundledDatasets, Dataset, DatasetError, DatasetFile, DatasetSource, TracksFile, bundled,
    bundled_ids,
};
use crate::jobs::{
    DatasetEntry, DatasetStore, MAX_DATASET_ID_LEN, RETRY_AFTER_S, STORAGE_RETRY_S, StoreError,
    StoredDataset, is_valid_dataset_id,
};

/// Most views of an uploaded dataset: the largest bundled scene, castle-P19, has 19. A
/// sweep's default subsets are every combination of `views_per_subset` views (as many as
/// 167960, for 9 of 20), each checked for shared tracks.
pub const MAX_UPLOAD_VIEWS: usize = 20;

/// Most tracks of an uploaded dataset (Fountain-P11 has 6484).
pub const MAX_UPLOAD_TRACKS: usize = 50_000;

/// The datasets of the service: bundled, then uploaded into `store`.
#[derive(Debug, Clone)]
pub struct Datasets {
    store: Arc<dyn DatasetStore>,
    /// The runtime the store's futures run on, for [`StoredDatasets`] on blocking threads.
    runtime: Handle,
}

/// What a valid upload is stored as.
struct Checked {
    description: DatasetDto,
    dataset_json: String,
    tracks_json: String,
}

fn not_found(id: &str) -> ApiError {
    ApiError::NotFound(format!("no dataset with id '{id}' (see GET /v1/datasets)"))
}

fn store_error(error: StoreError) -> ApiError {
    match error {
        StoreError::Full(cause) => {
            tracing::warn!(%cause, "dataset store full");
            ApiError::InsufficientStorage {
                what: "the dataset",
                retry_after_s: STORAGE_RETRY_S,
            }
        }
        StoreError::Unavailable(cause) => {
            tracing::warn!(%cause, "dataset store unavailable");
            ApiError::StoreUnavailable {
                retry_after_s: RETRY_AFTER_S,
            }
        }
        other => internal("dataset store", other),
    }
}

fn is_bundled(id: &str) -> bool {
    bundled_ids().contains(&id)
}

fn bundled_dto(id: &str) -> Result<DatasetDto, ApiError> {
    bundled(id)
        .map(DatasetDto::from)
        .map_err(|e| internal("loading a bundled dataset", e))
}

/// The description stored with an uploaded dataset.
fn described(entry: &DatasetEntry) -> Result<DatasetDto, ApiError> {
    serde_json::from_str(&entry.description).map_err(|e| {
        internal(
            "reading a stored dataset description",
            format!("{}: {e}", entry.id),
        )
    })
}

/// The pointer into the upload body of a field named by the format's validation
/// (`/views/3` of `dataset.json`, `tracks.json/tracks/12/observations/0`).
fn upload_pointer(field: &str) -> String {
    match field.strip_prefix("tracks.json") {
        Some(rest) => format!("/tracks{rest}"),
        None if field == "/" => "/dataset".to_owned(),
        None => format!("/dataset{field}"),
    }
}

/// Checks an upload as the dataset format does, with the upload's own limits.
fn check(upload: DatasetUploadDto) -> Result<Checked, ApiError> {
    let id = upload.dataset.id.clone();
    if !is_valid_dataset_id(&id) {
        return Err(ApiError::invalid(
            InvalidKind::Dataset,
            "/dataset/id",
            format!(
                "'{id}' is not a dataset id: 1 to {MAX_DATASET_ID_LEN} lowercase letters, \
                 digits and '-', starting and ending with a letter or digit"
            ),
        ));
    }
    if is_bundled(&id) {
        return Err(ApiError::Conflict(format!(
            "dataset {id} exists (bundled with trilab)"
        )));
    }
    let views = upload.dataset.views.len();
    if !(2..=MAX_UPLOAD_VIEWS).contains(&views) {
        return Err(ApiError::invalid(
            InvalidKind::Limit,
            "/dataset/views",
            format!("an uploaded dataset has 2 to {MAX_UPLOAD_VIEWS} views, got {views}"),
        ));
    }
    let tracks = upload.tracks.tracks.len();
    if tracks > MAX_UPLOAD_TRACKS {
        return Err(ApiError::invalid(
            InvalidKind::Limit,
            "/tracks/tracks",
            format!("{tracks} tracks exceed the limit of {MAX_UPLOAD_TRACKS}"),
        ));
    }
    let file = DatasetFile::from(upload.dataset);
    let tracks = TracksFile::from(upload.tracks);
    let dataset_json = serde_json::to_string_pretty(&file)
        .map_err(|e| internal("writing an uploaded dataset.json", e))?;
    let tracks_json =
        tracks_to_json(&tracks).map_err(|e| internal("writing an uploaded tracks.json", e))?;
    let dataset = Dataset::from_json(&dataset_json, &tracks_json).map_err(|error| match error {
        DatasetError::Invalid { field, reason, .. } => {
            ApiError::invalid(InvalidKind::Dataset, upload_pointer(&field), reason)
        }
        other => internal("checking an uploaded dataset", other),
    })?;
    Ok(Checked {
        description: DatasetDto {
            origin: DatasetOrigin::Uploaded,
            ..DatasetDto::from(&dataset)
        },
        dataset_json,
        tracks_json,
    })
}

impl Datasets {
    /// The datasets of `store`, whose futures run on `runtime`.
    pub fn new(store: Arc<dyn DatasetStore>, runtime: Handle) -> Self {
        Self { store, runtime }
    }

    /// A source for one submission or one run: the bundled datasets, then the uploaded
    /// ones, each read from the store once. Call it on a blocking thread only (it waits
    /// for the store).
    pub fn source(&self) -> StoredDatasets {
        StoredDatasets {
            datasets: self.clone(),
            read: Mutex::new(HashMap::new()),
        }
    }

    /// Checks and stores an upload; its description, as `GET /v1/datasets/{id}` shows it.
    ///
    /// # Errors
    /// 422 with the pointer of the invalid field; 409 when the id is taken.
    pub async fn upload(&self, upload: DatasetUploadDto) -> Result<DatasetDto, ApiError> {
        let checked = tokio::task::spawn_blocking(move || check(upload))
            .await
            .map_err(|e| internal("checking an uploaded dataset", e))??;
        let mut description = checked.description;
        let created_at = OffsetDateTime::now_utc();
        description.uploaded_at = Some(
            created_at
                .format(&Rfc3339)
                .map_err(|e| internal("formatting a time", e))?,
        );
        let text = serde_json::to_string(&description)
            .map_err(|e| internal("writing a dataset description", e))?;
        let stored = StoredDataset {
            entry: DatasetEntry {
                id: description.id.clone(),
                created_at,
                description: text,
            },
            dataset_json: checked.dataset_json,
            tracks_json: checked.tracks_json,
        };
        if !self
            .store
            .insert_dataset(stored)
            .await
            .map_err(store_error)?
        {
            return Err(ApiError::Conflict(format!(
                "dataset {} exists (uploaded): delete it first",
                description.id
            )));
        }
        Ok(description)
    }

    /// Every dataset: the bundled ones, then the uploaded ones by id.
    pub async fn list(&self) -> Result<Vec<DatasetSummaryDto>, ApiError> {
        let mut list = bundled_ids()
            .into_iter()
            .map(|id| bundled_dto(id).map(|d| d.summary()))
            .collect::<Result<Vec<_>, _>>()?;
        for entry in self.store.dataset_entries().await.map_err(store_error)? {
            list.push(described(&entry)?.summary());
        }
        Ok(list)
    }

    /// One dataset's description.
    ///
    /// # Errors
    /// 404 for an unknown id.
    pub async fn describe(&self, id: &str) -> Result<DatasetDto, ApiError> {
        if is_bundled(id) {
            return bundled_dto(id);
        }
        match self
            .store
            .dataset_entry(id.to_owned())
            .await
            .map_err(store_error)?
        {
            Some(entry) => described(&entry),
            None => Err(not_found(id)),
        }
    }

    /// Deletes an uploaded dataset (jobs naming it fail when they next read it).
    ///
    /// # Errors
    /// 409 for a bundled dataset, 404 for an unknown id.
    pub async fn delete(&self, id: &str) -> Result<(), ApiError> {
        if is_bundled(id) {
            return Err(ApiError::Conflict(format!(
                "dataset {id} is bundled with trilab and cannot be deleted"
            )));
        }
        if self
            .store
            .delete_dataset(id.to_owned())
            .await
            .map_err(store_error)?
        {
            Ok(())
        } else {
            Err(not_found(id))
        }
    }
}

/// The bundled datasets, then the uploaded ones (see [`Datasets::source`]).
#[derive(Debug)]
pub struct StoredDatasets {
    datasets: Datasets,
    /// The uploaded datasets read so far.
    read: Mutex<HashMap<String, Arc<Dataset>>>,
}

impl DatasetSource for StoredDatasets {
    fn dataset(&self, id: &str) -> Result<Arc<Dataset>, DatasetError> {
        match BundledDatasets.dataset(id) {
            Err(DatasetError::Unknown(_)) => {}
            found => return found,
        }
        let read = || self.read.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(dataset) = read().get(id) {
            return Ok(Arc::clone(dataset));
        }
        let store = &self.datasets.store;
        let stored = self
            .datasets
            .runtime
            .block_on(store.dataset(id.to_owned()))
            .map_err(|error| {
                tracing::error!(%error, id, "reading an uploaded dataset");
                DatasetError::Io {
                    path: format!("dataset {id}"),
                    reason: "the dataset store cannot be read".to_owned(),
                }
            })?
            .ok_or_else(|| DatasetError::Unknown(id.to_owned()))?;
        let dataset = Arc::new(Dataset::from_json(
            &stored.dataset_json,
            &stored.tracks_json,
        )?);
        read().insert(id.to_owned(), Arc::clone(&dataset));
        Ok(dataset)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_fields_become_pointers_into_the_upload() {
        assert_eq!(upload_pointer("/views/3"), "/dataset/views/3");
        assert_eq!(upload_pointer("/format"), "/dataset/format");
        assert_eq!(upload_pointer("/"), "/dataset");
        assert_eq!(upload_pointer("tracks.json"), "/tracks");
        assert_eq!(
            upload_pointer("tracks.json/tracks/12/observations/0"),
            "/tracks/tracks/12/observations/0"
        );
    }
}
