//! The query of the result downloads: `?format=csv&method=l2`.

use serde::Deserialize;
use utoipa::IntoParams;

use crate::api::error::ApiError;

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

/// A download format of a triangulation result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Json,
    Csv,
    Ply,
    PlyAscii,
    Colmap,
}

impl Format {
    pub const ALL: [Self; 5] = [
        Self::Json,
        Self::Csv,
        Self::Ply,
        Self::PlyAscii,
        Self::Colmap,
    ];

    /// The name of `format=` and `--format`.
    pub const fn id(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::Csv => "csv",
            Self::Ply => "ply",
            Self::PlyAscii => "ply-ascii",
            Self::Colmap => "colmap",
        }
    }

    pub const fn content_type(self) -> &'static str {
        match self {
            Self::Json => "application/json",
            Self::Csv => "text/csv; charset=utf-8",
            Self::Ply | Self::PlyAscii => "application/x-ply",
            Self::Colmap => "application/zip",
        }
    }

    /// The file name extension of a download.
    pub const fn extension(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::Csv => "csv",
            Self::Ply | Self::PlyAscii => "ply",
            Self::Colmap => "zip",
        }
    }

    /// Binary formats, not for a terminal.
    pub const fn is_binary(self) -> bool {
        matches!(self, Self::Ply | Self::Colmap)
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
