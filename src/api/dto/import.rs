//! `POST /v1/imports/colmap`: the documented form of its `multipart/form-data` body (read
//! by [`crate::api::multipart`]; the answer is a
//! [`TriangulateRequest`](super::triangulate::TriangulateRequest)).

use utoipa::ToSchema;

/// The three files of a COLMAP sparse model, each text or binary (told from its bytes); a
/// part's filename names it in errors (else `cameras.txt`, `images.bin`, ... as guessed).
#[derive(Debug, ToSchema)]
#[allow(dead_code)]
pub struct ColmapUploadForm {
    /// `cameras.txt` or `cameras.bin`.
    #[schema(value_type = String, format = Binary)]
    pub cameras: Vec<u8>,
    /// `images.txt` or `images.bin`.
    #[schema(value_type = String, format = Binary)]
    pub images: Vec<u8>,
    /// `points3D.txt` or `points3D.bin`.
    #[schema(value_type = String, format = Binary, rename = "points3D")]
    pub points3d: Vec<u8>,
}
