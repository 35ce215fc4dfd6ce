//! Batch triangulation as a job: [`crate::api::usecase::triangulate`] run in chunks with
//! progress and cancellation, for requests too large to wait for. The input is the request
//! as JSON or as an Arrow IPC stream, and the result has the input's media type
//! ([`crate::api::usecase::triangulation_documents`]).

use crate::api::config::Limits;
use crate::api::dto::triangulate::TriangulateRequest;
use crate::api::dto::triangulate_columns::{MethodColumns, TriangulatedColumns};
use crate::api::error::ApiError;
use crate::api::usecase::triangulate::prepare;
use crate::api::usecase::triangulation_documents::{read_request, result_document};
use crate::jobs::{Document, JobFailure, JobKind, JobOutput, JobProgress};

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

    fn run(&self, input: &Document, progress: &dyn JobProgress) -> Result<JobOutput, JobFailure> {
        let failed = |e: ApiError| JobFailure::Failed(e.to_string());
        let request = read_request(input, &self.limits)
            .map_err(|e| JobFailure::Failed(format!("stored input does not parse: {e}")))?;
        let prepared = prepare(&request, &self.limits).map_err(failed)?;
        let covariance = request
            .options
            .to_options("/options")
            .map_err(failed)?
            .covariance;
        let count = request.points.len();
        progress.set_total((count * request.methods.len()) as u64);
        progress.set_stage("triangulating");
        let ids = prepared.ids();
        let mut results = Vec::with_capacity(request.methods.len());
        for &method in &request.methods {
            let mut points = prepared.empty_columns();
            for first in (0..count).step_by(CHUNK) {
                if progress.is_cancelled() {
                    return Err(JobFailure::Cancelled);
                }
                let chunk = first..count.min(first + CHUNK);
                let done = chunk.len() as u64;
                prepared
                    .append_columns(method, chunk, &mut points)
                    .map_err(failed)?;
                progress.advance(done);
            }
            results.push(MethodColumns::new(method, points, &ids, covariance));
        }
        drop(prepared);
        let columns = TriangulatedColumns {
            ids,
            covariance,
            results,
        };
        let views = columns.views();
        let methods = columns.methods(&views);
        let fields = request.options.fields;
        let result = result_document(&methods, fields, &input.media_type).map_err(failed)?;
        drop(methods);
        drop(views);
        // Freeing a large request and result takes a while: not on the job's path.
        rayon::spawn(move || drop((request, columns)));
        Ok(JobOutput {
            result,
            figures: Vec::new(),
        })
    }
}
