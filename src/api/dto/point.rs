//! Points and their observations: the DTOs shared by triangulation and reconstruction
//! requests, and their conversion into [`Track`]s with JSON pointers on errors.

use std::collections::HashMap;

use nalgebra::Vector2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::method::MethodId;
use crate::api::config::Limits;
use crate::api::error::{ApiError, InvalidKind};
use crate::triangulation::{Observation, PARALLEL_THRESHOLD, Track, TriangulationError};

/// Which camera an observation was made in: its index in `cameras`, or its `id`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum CameraRef {
    Index(usize),
    Id(String),
}

// Deserialised by hand: serde's untagged enums buffer every value before trying the
// variants, a large part of parsing big bodies; the error message is untagged's.
impl<'de> Deserialize<'de> for CameraRef {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(CameraRefVisitor)
    }
}

struct CameraRefVisitor;

impl CameraRefVisitor {
    fn mismatch<E: serde::de::Error>() -> E {
        E::custom("data did not match any variant of untagged enum CameraRef")
    }
}

impl<'de> serde::de::Visitor<'de> for CameraRefVisitor {
    type Value = CameraRef;

    fn expecting(&self, formatter: &mut std::fmt::Formatter) -> std::fmt::Result {
        formatter.write_str("a camera index or id")
    }

    fn visit_u64<E: serde::de::Error>(self, index: u64) -> Result<CameraRef, E> {
        usize::try_from(index)
            .map(CameraRef::Index)
            .map_err(|_| Self::mismatch())
    }

    fn visit_i64<E: serde::de::Error>(self, index: i64) -> Result<CameraRef, E> {
        usize::try_from(index)
            .map(CameraRef::Index)
            .map_err(|_| Self::mismatch())
    }

    fn visit_str<E: serde::de::Error>(self, id: &str) -> Result<CameraRef, E> {
        Ok(CameraRef::Id(id.to_owned()))
    }

    fn visit_string<E: serde::de::Error>(self, id: String) -> Result<CameraRef, E> {
        Ok(CameraRef::Id(id))
    }

    fn visit_bool<E: serde::de::Error>(self, _: bool) -> Result<CameraRef, E> {
        Err(Self::mismatch())
    }

    fn visit_f64<E: serde::de::Error>(self, _: f64) -> Result<CameraRef, E> {
        Err(Self::mismatch())
    }

    fn visit_unit<E: serde::de::Error>(self) -> Result<CameraRef, E> {
        Err(Self::mismatch())
    }

    /// Read whole, so that a syntax error inside is reported as one (as untagged did).
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<CameraRef, A::Error> {
        while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {}
        Err(Self::mismatch())
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<CameraRef, A::Error> {
        while map
            .next_entry::<serde::de::IgnoredAny, serde::de::IgnoredAny>()?
            .is_some()
        {}
        Err(Self::mismatch())
    }
}

/// A pixel observation `[u, v]` (pixel (0, 0) is the centre of the top-left pixel), with
/// an optional pixel uncertainty: `pixel_sigma` or `pixel_covariance`, not both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"camera": 0, "pixel": [320.0, 240.0], "pixel_sigma": 0.5}))]
pub struct ObservationDto {
    pub camera: CameraRef,
    pub pixel: [f64; 2],
    /// Isotropic pixel noise, pixels, standard deviation per coordinate (`>= 0`). Used by
    /// the `uncertainty` method and `options.covariance`. Default 1 px.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pixel_sigma: Option<f64>,
    /// 2x2 covariance of the pixel error `[du, dv]`, px^2, row-major, symmetric positive
    /// semi-definite. Default `I` (1 px per coordinate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pixel_covariance: Option<[[f64; 2]; 2]>,
}

/// One 3D point to triangulate from its observations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PointDto {
    /// Echoed in the result.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    pub observations: Vec<ObservationDto>,
}

/// Tracks with camera references resolved to indices; errors point at the observation
/// under `base` (`/points` in a triangulation, `/tracks` in a reconstruction), or at `base`
/// itself for an empty list or one over `max_points`.
pub fn convert_points(
    points: &[PointDto],
    base: &str,
    cameras: usize,
    ids: &HashMap<String, usize>,
    limits: &Limits,
) -> Result<Vec<Track>, ApiError> {
    if points.is_empty() {
        let one = base.trim_start_matches('/').trim_end_matches('s');
        return Err(ApiError::invalid(
            InvalidKind::Schema,
            base,
            format!("must hold at least one {one}"),
        ));
    }
    if points.len() > limits.max_points {
        return Err(ApiError::invalid(
            InvalidKind::Limit,
            base,
            format!(
                "{} {} exceed the limit of {}",
                points.len(),
                base.trim_start_matches('/'),
                limits.max_points
            ),
        ));
    }
    let track = |(i, point): (usize, &PointDto)| {
        if point.observations.len() > limits.max_views_per_point {
            return Err(ApiError::invalid(
                InvalidKind::Limit,
                format!("{base}/{i}/observations"),
                format!(
                    "{} observations exceed the limit of {}",
                    point.observations.len(),
                    limits.max_views_per_point
                ),
            ));
        }
        let observations = point
            .observations
            .iter()
            .enumerate()
            .map(|(j, o)| {
                let at = || format!("{base}/{i}/observations/{j}/camera");
                let camera = match &o.camera {
                    CameraRef::Index(index) if *index < cameras => *index,
                    CameraRef::Index(index) => {
                        return Err(ApiError::invalid(
                            InvalidKind::Observation,
                            at(),
                            format!(
                                "camera index {index} out of range (there are {cameras} cameras)"
                            ),
                        ));
                    }
                    CameraRef::Id(id) => *ids.get(id).ok_or_else(|| {
                        ApiError::invalid(
                            InvalidKind::Observation,
                            at(),
                            format!("no camera with id '{id}'"),
                        )
                    })?,
                };
                Ok(Observation {
                    camera,
                    pixel: Vector2::from(o.pixel),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Track { observations })
    };
    if points.len() < PARALLEL_THRESHOLD {
        return points.iter().enumerate().map(track).collect();
    }
    // In parallel, then the first error in point order, as sequentially.
    let tracks: Vec<Result<Track, ApiError>> = points.par_iter().enumerate().map(track).collect();
    tracks.into_iter().collect()
}

/// Checks every point's view count against every method before any work is done; errors
/// point under `base` (`/points` or `/tracks`).
pub fn check_view_counts(
    tracks: &[Track],
    base: &str,
    methods: &[MethodId],
) -> Result<(), ApiError> {
    for method in methods {
        let expected = method.0.info().views;
        if let Some(i) = tracks
            .iter()
            .position(|t| !expected.accepts(t.observations.len()))
        {
            let error = TriangulationError::WrongViewCount {
                method: method.0,
                expected,
                got: tracks[i].observations.len(),
            };
            return Err(ApiError::invalid(
                InvalidKind::Observation,
                format!("{base}/{i}/observations"),
                error,
            ));
        }
    }
    Ok(())
}
