//! Uploaded datasets in PostgreSQL: the `datasets` table (`migrations/`), one row each.

use futures::FutureExt;
use futures::future::BoxFuture;
use sqlx::Row;
use sqlx::postgres::PgRow;

use super::dataset_store::{DatasetEntry, DatasetStore, StoredDataset, is_valid_dataset_id};
use super::pg_store::db;
use super::{PgStore, StoreResult};

const ENTRY_COLUMNS: &str = "id, created_at, description";

fn entry_from_row(row: &PgRow) -> StoreResult<DatasetEntry> {
    Ok(DatasetEntry {
        id: row.try_get("id").map_err(db)?,
        created_at: row.try_get("created_at").map_err(db)?,
        description: row.try_get("description").map_err(db)?,
    })
}

impl DatasetStore for PgStore {
    fn insert_dataset(&self, dataset: StoredDataset) -> BoxFuture<'_, StoreResult<bool>> {
        async move {
            let inserted = sqlx::query(
                "INSERT INTO datasets (id, created_at, description, dataset_json, tracks_json) \
                 VALUES ($1, $2, $3, $4, $5) ON CONFLICT (id) DO NOTHING",
            )
            .bind(&dataset.entry.id)
            .bind(dataset.entry.created_at)
            .bind(&dataset.entry.description)
            .bind(&dataset.dataset_json)
            .bind(&dataset.tracks_json)
            .execute(self.pool())
            .await
            .map_err(db)?;
            Ok(inserted.rows_affected() == 1)
        }
        .boxed()
    }

    fn dataset_entries(&self) -> BoxFuture<'_, StoreResult<Vec<DatasetEntry>>> {
        async move {
            let rows = sqlx::query(&format!(
                "SELECT {ENTRY_COLUMNS} FROM datasets ORDER BY id COLLATE \"C\""
            ))
            .fetch_all(self.pool())
            .await
            .map_err(db)?;
            rows.iter().map(entry_from_row).collect()
        }
        .boxed()
    }

    fn dataset_entry(&self, id: String) -> BoxFuture<'_, StoreResult<Option<DatasetEntry>>> {
        async move {
            if !is_valid_dataset_id(&id) {
                return Ok(None);
            }
            let row = sqlx::query(&format!(
                "SELECT {ENTRY_COLUMNS} FROM datasets WHERE id = $1"
            ))
            .bind(&id)
            .fetch_optional(self.pool())
            .await
            .map_err(db)?;
            row.as_ref().map(entry_from_row).transpose()
        }
        .boxed()
    }

    fn dataset(&self, id: String) -> BoxFuture<'_, StoreResult<Option<StoredDataset>>> {
        async move {
            if !is_valid_dataset_id(&id) {
                return Ok(None);
            }
            let row = sqlx::query(&format!(
                "SELECT {ENTRY_COLUMNS}, dataset_json, tracks_json FROM datasets WHERE id = $1"
            ))
            .bind(&id)
            .fetch_optional(self.pool())
            .await
            .map_err(db)?;
            row.map(|row| {
                Ok(StoredDataset {
                    entry: entry_from_row(&row)?,
                    dataset_json: row.try_get("dataset_json").map_err(db)?,
                    tracks_json: row.try_get("tracks_json").map_err(db)?,
                })
            })
            .transpose()
        }
        .boxed()
    }

    fn delete_dataset(&self, id: String) -> BoxFuture<'_, StoreResult<bool>> {
        async move {
            let deleted = sqlx::query("DELETE FROM datasets WHERE id = $1")
                .bind(&id)
                .execute(self.pool())
                .await
                .map_err(db)?;
            Ok(deleted.rows_affected() > 0)
        }
        .boxed()
    }
}
