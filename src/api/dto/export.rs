//! The query of the result downloads: `?format=csv&method=l2`.

use serde::Deserialize;
use utoipa::IntoParams;

use crate::api::error::ApiError;
use crate::api::usecase::export::Format;

/// Query of `POST /v1/triangulate` and `GET /v1/jobs/{id}/result`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ExportQuery {
    /// `json` (default), `csv`, `ply` (binary little-endian), `ply-ascii` or `colmap` (a zip
    /// of the COLMAP text model); see docs/api.md, Output formats.
    #[param(example = "csv")]
    pub format: Option<String>,
    /// The method whose points a format other than json holds; needed when the result has
    /// several.
    #[param(example = "midpoint")]
    pub method: Option<String>,
}

impl ExportQuery {
    /// The format asked for.
    ///
    /// # Errors
    /// 400 naming `format` and listing the formats.
    pub fn format(&self) -> Result<Format, ApiError> {
        match &self.format {
            None => Ok(Format::Json),
            Some(name) => {
                Format::parse(name).map_err(|e| ApiError::InvalidQuery(format!("format: {e}")))
            }
        }
    }
}
