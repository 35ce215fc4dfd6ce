//! Batch triangulation as a job: the body of `POST /v1/triangulate`, run in chunks with
//! progress and cancellation, for requests too large to wait for.

use crate::api::config::Limits;
use crate::api::dto::triangulate::{
    MethodResultDto, TriangulateRequest, TriangulateResponse, check_view_counts, convert_cameras,
    convert_points, point_result_dto, summarise,
};
use crate::api::error::ApiError;
use crate::jobs::{JobFailure, JobKind, JobOutput, JobProgress};
use crate::triangulation::triangulate_tracks;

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
        let (cameras, ids) = convert_cameras(&request.cameras, &self.limits)?;
        let tracks = convert_points(
            &request.points,
            "/points",
            cameras.len(),
            &ids,
            &self.limits,
        )?;
        check_view_counts(&tracks, "/points", &request.methods)?;
        request.options.to_options("/options")?;
        Ok(())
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
        let (cameras, ids) = convert_cameras(&request.cameras, &self.limits).map_err(failed)?;
        let tracks = convert_points(
            &request.points,
            "/points",
            cameras.len(),
            &ids,
            &self.limits,
        )
        .map_err(failed)?;
        check_view_counts(&tracks, "/points", &request.methods).map_err(failed)?;
        let options = request.options.to_options("/options").map_err(failed)?;
        progress.set_total((tracks.len() * request.methods.len()) as u64);
        let mut results = Vec::with_capacity(request.methods.len());
        for &method in &request.methods {
            let mut points = Vec::with_capacity(tracks.len());
            for (chunk, dtos) in tracks.chunks(CHUNK).zip(request.points.chunks(CHUNK)) {
                if progress.is_cancelled() {
                    return Err(JobFailure::Cancelled);
                }
                for (result, dto) in triangulate_tracks(&cameras, chunk, method.0, &options)
                    .into_iter()
                    .zip(dtos)
                {
                    let result = result.map_err(|e| JobFailure::Failed(e.to_string()))?;
                    points.push(point_result_dto(dto.id.clone(), result));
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
