//! The query of the result downloads: `?format=csv&method=l2`.

use serde::Deserialize;
use utoipa::IntoParams;

use crate::api::error::ApiError;

/// Query of `POST /v1/triangulate` and `GET /v1/jobs/{id}/result`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ExportQuery {
    /// `json` (default), `csv`, `ply` (binary little-endian), `ply-ascii`, `colmap` (a zip
    /// of the COLMAP text model) or `arrow` (an Arrow IPC stream of every method); see
    /// docs/api.md, Output formats. Without it, `Accept` chooses between json and arrow.
    #[param(example = "csv")]
    pub format: Option<String>,
    /// The method whose points a format other than json holds; needed when the result has
    /// several (for arrow, it keeps that method's batch alone).
    #[param(example = "midpoint")]
    pub method: Option<String>,
    /// The per-point fields of the result, comma separated (`position,status`); the same
    /// as `options.fields` of the request (400 when both give them).
    #[param(example = "position,status")]
    pub fields: Option<String>,
}

impl ExportQuery {
    /// The format asked for.
    ///
    /// # Errors
    /// 400 naming `format` and listing the formats.
    pub fn format(&self) -> Result<Format, ApiError> {
        Ok(self.format_given()?.unwrap_or(Format::Json))
    }

    /// The format `format` names, if it names one.
    ///
    /// # Errors
    /// 400 naming `format` and listing the formats.
    pub fn format_given(&self) -> Result<Option<Format>, ApiError> {
        self.format
            .as_deref()
            .map(|name| {
                Format::parse(name).map_err(|e| ApiError::InvalidQuery(format!("format: {e}")))
            })
            .transpose()
    }

    /// The format asked for: `format`, else json or arrow as `Accept` prefers, of the
    /// media types in `offered` (json first).
    ///
    /// # Errors
    /// 400 for an unknown `format`, 406 for an `Accept` that takes none of `offered`.
    pub fn negotiate(
        &self,
        headers: &axum::http::HeaderMap,
        offered: &[Format],
    ) -> Result<Format, ApiError> {
        if let Some(format) = self.format_given()? {
            return Ok(format);
        }
        let media: Vec<&'static str> = offered.iter().map(|f| f.content_type()).collect();
        let chosen = crate::api::accept::negotiate(headers, &media)?;
        Ok(offered
            .iter()
            .copied()
            .find(|f| f.content_type() == chosen)
            .unwrap_or(Format::Json))
    }
}

/// A download format of a triangulation result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Json,
    Csv,
    Ply,
    PlyAscii,
    Colmap,
    Arrow,
}

impl Format {
    pub const ALL: [Self; 6] = [
        Self::Json,
        Self::Csv,
        Self::Ply,
        Self::PlyAscii,
        Self::Colmap,
        Self::Arrow,
    ];

    /// The name of `format=` and `--format`.
    pub const fn id(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::Csv => "csv",
            Self::Ply => "ply",
            Self::PlyAscii => "ply-ascii",
            Self::Colmap => "colmap",
            Self::Arrow => "arrow",
        }
    }

    pub const fn content_type(self) -> &'static str {
        match self {
            Self::Json => "application/json",
            Self::Csv => "text/csv; charset=utf-8",
            Self::Ply | Self::PlyAscii => "application/x-ply",
            Self::Colmap => "application/zip",
            Self::Arrow => crate::io::arrow::ARROW_STREAM,
        }
    }

    /// The file name extension of a download.
    pub const fn extension(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::Csv => "csv",
            Self::Ply | Self::PlyAscii => "ply",
            Self::Colmap => "zip",
            Self::Arrow => "arrows",
        }
    }

    /// Binary formats, not for a terminal.
    pub const fn is_binary(self) -> bool {
        matches!(self, Self::Ply | Self::Colmap | Self::Arrow)
    }

    /// The format of a name.
    ///
    /// # Errors
    /// An unknown name: the message lists the formats.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|f| f.id() == name)
            .ok_or_else(|| format!("unknown format '{name}': give one of {}", Self::list()))
    }

    fn list() -> String {
        Self::ALL.map(Self::id).join(", ")
    }
}
