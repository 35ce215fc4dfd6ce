//! Calibrated reconstruction as a job: the body of `POST /v1/reconstructions` in, the
//! [`ReconstructionResultDto`] document out.

use crate::api::config::Limits;
use crate::api::dto::reconstruction::ReconstructionRequest;
use crate::api::dto::reconstruction_result::ReconstructionResultDto;
use crate::api::error::ApiError;
use crate::jobs::{JobFailure, JobKind, JobOutput, JobProgress};
use crate::sfm::reconstruct;

/// The `reconstruction` job kind.
#[derive(Debug, Clone, Copy)]
pub struct ReconstructionJob {
    pub limits: Limits,
}

impl ReconstructionJob {
    pub const NAME: &'static str = "reconstruction";

    /// Everything `run` checks, done at submission so errors are 422s with pointers.
    pub fn validate(&self, request: &ReconstructionRequest) -> Result<(), ApiError> {
        request.to_input(&self.limits).map(|_| ())
    }
}

impl JobKind for ReconstructionJob {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// One unit of progress: the pipeline runs as a whole. A cancellation that arrives
    /// while it runs is honoured when it returns (the result is discarded).
    fn run(
        &self,
        input: &serde_json::Value,
        progress: &dyn JobProgress,
    ) -> Result<JobOutput, JobFailure> {
        let request: ReconstructionRequest = serde_json::from_value(input.clone())
            .map_err(|e| JobFailure::Failed(format!("stored input does not parse: {e}")))?;
        let (input, options) = request
            .to_input(&self.limits)
            .map_err(|e| JobFailure::Failed(e.to_string()))?;
        progress.set_total(1);
        if progress.is_cancelled() {
            return Err(JobFailure::Cancelled);
        }
        let reconstruction =
            reconstruct(&input, &options).map_err(|e| JobFailure::Failed(e.to_string()))?;
        if progress.is_cancelled() {
            return Err(JobFailure::Cancelled);
        }
        let result = serde_json::to_value(ReconstructionResultDto::new(reconstruction, &request))
            .map_err(|e| JobFailure::Failed(e.to_string()))?;
        progress.advance(1);
        Ok(JobOutput {
            result,
            figures: Vec::new(),
        })
    }
}
