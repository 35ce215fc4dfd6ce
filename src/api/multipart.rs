//! The `multipart/form-data` body of `POST /v1/imports/colmap`: the three files of a
//! COLMAP model, each a named part, each rejection an [`ApiError`].

use std::time::Duration;

use axum::extract::multipart::MultipartError;
use axum::extract::{FromRequest, Multipart, Request};
use axum::http::{StatusCode, header};

use super::error::{ApiError, InvalidKind};
use super::extract::{BodyLimit, BodyReadTimeout, is_body_timeout};
use crate::io::colmap::looks_like_text;

/// One uploaded file: the name errors call it by, and its bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Upload {
    pub name: String,
    pub bytes: Vec<u8>,
}

/// The parts `cameras`, `images` and `points3D`, each exactly once and nothing else.
#[derive(Debug, Clone, PartialEq)]
pub struct ColmapUpload {
    pub cameras: Upload,
    pub images: Upload,
    pub points3d: Upload,
}

/// The part names, in the order the model's files are read.
const PARTS: [&str; 3] = ["cameras", "images", "points3D"];

impl<S: Send + Sync> FromRequest<S> for ColmapUpload {
    type Rejection = ApiError;

    async fn from_request(request: Request, state: &S) -> Result<Self, Self::Rejection> {
        if !is_multipart(request.headers()) {
            return Err(ApiError::NotMultipart);
        }
        let limit = request
            .extensions()
            .get::<BodyLimit>()
            .map_or(0, |limit| limit.0);
        let timeout = BodyReadTimeout::of(&request);
        let mut multipart = Multipart::from_request(request, state)
            .await
            .map_err(|rejection| ApiError::MalformedMultipart(rejection.body_text()))?;
        let mut found: [Option<Upload>; 3] = [None, None, None];
        while let Some(field) = multipart
            .next_field()
            .await
            .map_err(|e| multipart_error(e, limit, timeout))?
        {
            let part = field.name().unwrap_or("").to_owned();
            let Some(slot) = PARTS.iter().position(|p| *p == part) else {
                return Err(part_error(
                    &part,
                    format!("unknown part '{part}': expected cameras, images and points3D"),
                ));
            };
            if found[slot].is_some() {
                return Err(part_error(&part, format!("duplicate part '{part}'")));
            }
            let file_name = field
                .file_name()
                .filter(|name| !name.is_empty())
                .map(str::to_owned);
            let bytes = field
                .bytes()
                .await
                .map_err(|e| multipart_error(e, limit, timeout))?
                .to_vec();
            let name = file_name.unwrap_or_else(|| {
                let ext = if looks_like_text(&bytes) {
                    "txt"
                } else {
                    "bin"
                };
                format!("{part}.{ext}")
            });
            found[slot] = Some(Upload { name, bytes });
        }
        let [cameras, images, points3d] = found;
        let missing = |slot: usize| {
            let part = PARTS[slot];
            part_error(part, format!("missing part '{part}'"))
        };
        Ok(Self {
            cameras: cameras.ok_or_else(|| missing(0))?,
            images: images.ok_or_else(|| missing(1))?,
            points3d: points3d.ok_or_else(|| missing(2))?,
        })
    }
}

fn is_multipart(headers: &axum::http::HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|essence| essence.trim().eq_ignore_ascii_case("multipart/form-data"))
}

/// A 422 naming the part (its pointer is `/<part>`).
fn part_error(part: &str, reason: String) -> ApiError {
    ApiError::invalid(InvalidKind::Schema, format!("/{part}"), reason)
}

fn multipart_error(error: MultipartError, limit: usize, timeout: Duration) -> ApiError {
    if error.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::PayloadTooLarge { limit }
    } else if is_body_timeout(&error) {
        ApiError::RequestTimeout {
            seconds: timeout.as_secs_f64(),
        }
    } else {
        ApiError::MalformedMultipart(error.body_text())
    }
}
