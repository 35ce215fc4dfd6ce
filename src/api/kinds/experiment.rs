//! Experiment sweeps as jobs: a resolved [`ExperimentSpec`] in, the
//! [`crate::experiments::ExperimentResult`] document and its SVG figures out.

use crate::experiments::{self, ExperimentError, ExperimentSpec, Progress};
use crate::jobs::{Figure, JobFailure, JobKind, JobOutput, JobProgress};

/// The `experiment` job kind.
#[derive(Debug, Clone, Copy, Default)]
pub struct ExperimentJob;

impl ExperimentJob {
    pub const NAME: &'static str = "experiment";
}

/// The job's progress seen through the experiments' [`Progress`] interface.
struct Adapter<'a>(&'a dyn JobProgress);

impl Progress for Adapter<'_> {
    fn set_total(&self, total: u64) {
        self.0.set_total(total);
    }
    fn advance(&self, done: u64) {
        self.0.advance(done);
    }
    fn is_cancelled(&self) -> bool {
        self.0.is_cancelled()
    }
}

impl JobKind for ExperimentJob {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn run(
        &self,
        input: &serde_json::Value,
        progress: &dyn JobProgress,
    ) -> Result<JobOutput, JobFailure> {
        let spec: ExperimentSpec = serde_json::from_value(input.clone())
            .map_err(|e| JobFailure::Failed(format!("stored spec does not parse: {e}")))?;
        let result = experiments::run(&spec, &Adapter(progress)).map_err(|e| match e {
            ExperimentError::Cancelled => JobFailure::Cancelled,
            other => JobFailure::Failed(other.to_string()),
        })?;
        let figures = experiments::figures(&result)
            .into_iter()
            .map(|f| Figure {
                name: f.name,
                svg: f.svg,
            })
            .collect();
        let result =
            serde_json::to_value(&result).map_err(|e| JobFailure::Failed(e.to_string()))?;
        Ok(JobOutput { result, figures })
    }
}
