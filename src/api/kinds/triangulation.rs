//! Batch triangulation as a job: the body of `POST /v1/triangulate`, run in chunks with
//! progress and cancellation, for requests too large to wait for.

use crate::api::config::Limits;
use crate::api::dto::triangulate::{
    MethodResultDto, PreparedRequest, TriangulateRequest, TriangulateResponse, point_error,
    prepare, requested_point_dto, summarise,
};
use crate::api::error::ApiError;
use crate::jobs::{JobFailure, JobKind, JobOutput, JobProgress};
use crate::triangulation::triangulate_tracks_with_uncertainty;

/// Points triangulated between two progress reports and cancellation checks.
pub const CHUNK: usize = 1024;

/// The `triangulation` job kind.
#[derive(Debug, Clone, Copy)]
pub struct TriangulationJob {
    pub limits: Limits,
}

impl TriangulationJob {
    pub const NAME: &'static str = "triangulation";

    /// Everything `run` checks, done at submission so errors are 422s with pointers.
    pub fn validate(&self, request: &TriangulateRequest) -> Result<(), ApiError> {
        prepare(request, &self.limits).map(drop)
    }
}

impl JobKind for TriangulationJob {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn run(
        &self,
        input: &serde_json::Value,
        progress: &dyn JobProgress,
    ) -> Result<JobOutput, JobFailure> {
        let failed = |e: ApiError| JobFailure::Failed(e.to_string());
        let request: TriangulateRequest = serde_json::from_value(input.clone())
            .map_err(|e| JobFailure::Failed(format!("stored input does not parse: {e}")))?;
        let PreparedRequest {
            cameras,
            tracks,
            uncertainties,
            options,
        } = prepare(&request, &self.limits).map_err(failed)?;
        progress.set_total((tracks.len() * request.methods.len()) as u64);
        let mut results = Vec::with_capacity(request.methods.len());
        for &method in &request.methods {
            let mut points = Vec::with_capacity(tracks.len());
            for (c, (chunk, dtos)) in tracks
                .chunks(CHUNK)
                .zip(request.points.chunks(CHUNK))
                .enumerate()
            {
                if progress.is_cancelled() {
                    return Err(JobFailure::Cancelled);
                }
                let uncertainty = uncertainties.batch(c * CHUNK, chunk.len());
                let results = triangulate_tracks_with_uncertainty(
                    &cameras,
                    chunk,
                    &uncertainty,
                    method.0,
                    &options,
                );
                for (k, (result, dto)) in results.into_iter().zip(dtos).enumerate() {
                    let result = result.map_err(|e| failed(point_error(c * CHUNK + k, e)))?;
                    points.push(requested_point_dto(dto.id.clone(), result, &options));
                }
                progress.advance(chunk.len() as u64);
            }
            let summary = summarise(&points);
            results.push(MethodResultDto {
                method,
                points,
                summary,
            });
        }
        let result = serde_json::to_value(TriangulateResponse { results })
            .map_err(|e| JobFailure::Failed(e.to_string()))?;
        Ok(JobOutput {
            result,
            figures: Vec::new(),
        })
    }
}
