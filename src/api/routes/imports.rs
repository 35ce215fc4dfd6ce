//! `POST /v1/imports/colmap`: a COLMAP sparse model as a triangulation request.

use axum::http::StatusCode;
use axum::response::Response;

use crate::api::dto::import::ColmapUploadForm;
use crate::api::dto::triangulate::TriangulateRequest;
use crate::api::error::{ApiError, internal};
use crate::api::extract::json_bytes;
use crate::api::multipart::ColmapUpload;
use crate::api::problems;
use crate::api::usecase::import::import_colmap_files;

/// Reads the three files of a COLMAP model (`multipart/form-data` parts `cameras`, `images`
/// and `points3D`, each text or binary) and answers the `POST /v1/triangulate` body of it:
/// one camera per image (`id` the image name), one point per 3D point (`id` its
/// `POINT3D_ID`), COLMAP's pixel coordinates kept (docs/api.md, "Importing a COLMAP model").
#[utoipa::path(post, path = "/v1/imports/colmap", tag = "imports",
    request_body(content = ColmapUploadForm, content_type = "multipart/form-data"),
    responses((status = 200, description = "the triangulation request of the model",
               body = TriangulateRequest),
        problems::RejectedMultipart, problems::InvalidColmapUpload, problems::Unauthorized,
        problems::Internal),
    security((), ("bearer" = [])))]
pub async fn import_colmap(upload: ColmapUpload) -> Result<Response, ApiError> {
    let bytes = tokio::task::spawn_blocking(move || {
        let request = import_colmap_files(
            (&upload.cameras.name, &upload.cameras.bytes),
            (&upload.images.name, &upload.images.bytes),
            (&upload.points3d.name, &upload.points3d.bytes),
        )
        .map_err(|e| ApiError::InvalidColmapModel(e.to_string()))?;
        serde_json::to_vec(&request).map_err(|e| internal("serialising an import", e))
    })
    .await
    .map_err(|e| internal("importing a colmap model", e))??;
    Ok(json_bytes(StatusCode::OK, bytes))
}
