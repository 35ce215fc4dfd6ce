//! Experiment sweeps as jobs: a resolved [`ExperimentSpec`] in, the
//! [`crate::experiments::ExperimentResult`] document and its SVG figures out. On a queue
//! shared by replicas the sweep runs as its shards ([`experiments::shards`]), assembled into
//! the same document. A real dataset is read from the service's datasets (bundled or
//! uploaded, [`Datasets`]) wherever the job, a shard or the assembly runs.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::api::usecase::datasets::{Datasets, StoredDatasets};
use crate::datasets::{DatasetError, DatasetSource};
use crate::experiments::{
    self, ExperimentError, ExperimentResult, ExperimentSpec, Progress, ShardKey, ShardOutput,
};
use crate::jobs::{
    Document, Figure, JobFailure, JobKind, JobOutput, JobProgress, ShardPlan, ShardedKind,
};

/// The `experiment` job kind.
#[derive(Debug, Clone)]
pub struct ExperimentJob {
    pub datasets: Datasets,
}

impl ExperimentJob {
    pub const NAME: &'static str = "experiment";
}

/// The job's progress seen through the experiments' [`Progress`] interface: the stage is
/// `simulating` until every trial is done, then `summarising` (the statistics and figures).
struct Adapter<'a> {
    progress: &'a dyn JobProgress,
    total: AtomicU64,
    done: AtomicU64,
}

impl<'a> Adapter<'a> {
    fn new(progress: &'a dyn JobProgress) -> Self {
        progress.set_stage("simulating");
        Self {
            progress,
            total: AtomicU64::new(0),
            done: AtomicU64::new(0),
        }
    }
}

impl Progress for Adapter<'_> {
    fn set_total(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
        self.progress.set_total(total);
    }
    fn advance(&self, done: u64) {
        let so_far = self.done.fetch_add(done, Ordering::Relaxed) + done;
        self.progress.advance(done);
        let total = self.total.load(Ordering::Relaxed);
        if total > 0 && so_far >= total {
            self.progress.set_stage("summarising");
        }
    }
    fn is_cancelled(&self) -> bool {
        self.progress.is_cancelled()
    }
}

impl JobKind for ExperimentJob {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn run(&self, input: &Document, progress: &dyn JobProgress) -> Result<JobOutput, JobFailure> {
        let (spec, datasets) = self.parse(input)?;
        output(experiments::run_with(&spec, &datasets, &Adapter::new(progress)).map_err(failure)?)
    }

    fn sharded(&self) -> Option<&dyn ShardedKind> {
        Some(self)
    }
}

impl ExperimentJob {
    /// The stored spec and the datasets to run it on; fails when the uploaded dataset it
    /// names was deleted since the job was submitted.
    fn parse(&self, input: &Document) -> Result<(ExperimentSpec, StoredDatasets), JobFailure> {
        let spec: ExperimentSpec = input
            .parse_json()
            .map_err(|e| JobFailure::Failed(format!("stored spec does not parse: {e}")))?;
        let datasets = self.datasets.source();
        if let ExperimentSpec::RealReconstruction(real) = &spec {
            match datasets.dataset(&real.dataset) {
                Err(DatasetError::Unknown(id)) => {
                    return Err(JobFailure::Failed(format!(
                        "dataset {id} no longer exists: it was deleted after the job was \
                         submitted"
                    )));
                }
                Err(other) => return Err(JobFailure::Failed(other.to_string())),
                Ok(_) => {}
            }
        }
        Ok((spec, datasets))
    }
}

fn failure(error: ExperimentError) -> JobFailure {
    match error {
        ExperimentError::Cancelled => JobFailure::Cancelled,
        other => JobFailure::Failed(other.to_string()),
    }
}

/// The result document and its figures.
fn output(result: ExperimentResult) -> Result<JobOutput, JobFailure> {
    let figures = experiments::figures(&result)
        .into_iter()
        .map(|f| Figure {
            name: f.name,
            svg: f.svg,
        })
        .collect();
    let result = serde_json::to_value(&result)
        .map(|value| Document::from_json(&value))
        .map_err(|e| JobFailure::Failed(e.to_string()))?;
    Ok(JobOutput { result, figures })
}

/// Shard keys, shard outputs and assembly of [`crate::experiments::shards`] as JSON.
impl ShardedKind for ExperimentJob {
    fn plan(&self, input: &Document) -> Result<ShardPlan, JobFailure> {
        let (spec, datasets) = self.parse(input)?;
        let keys = experiments::shards_with(&spec, &datasets).map_err(failure)?;
        let keys = keys
            .iter()
            .map(|k| serde_json::to_value(k).map_err(|e| JobFailure::Failed(e.to_string())))
            .collect::<Result<_, _>>()?;
        Ok(ShardPlan {
            keys,
            total: spec.with_defaults_with(&datasets).work(),
        })
    }

    fn run_shard(
        &self,
        input: &Document,
        key: &serde_json::Value,
        progress: &dyn JobProgress,
    ) -> Result<String, JobFailure> {
        let (spec, datasets) = self.parse(input)?;
        let key: ShardKey = serde_json::from_value(key.clone())
            .map_err(|e| JobFailure::Failed(format!("stored shard key does not parse: {e}")))?;
        let output = experiments::run_shard_with(&spec, &datasets, &key, &Adapter::new(progress))
            .map_err(failure)?;
        serde_json::to_string(&output).map_err(|e| JobFailure::Failed(e.to_string()))
    }

    fn assemble(&self, input: &Document, outputs: Vec<String>) -> Result<JobOutput, JobFailure> {
        let (spec, datasets) = self.parse(input)?;
        let outputs = outputs
            .iter()
            .map(|o| serde_json::from_str::<ShardOutput>(o))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| JobFailure::Failed(format!("stored shard output does not parse: {e}")))?;
        output(experiments::assemble_with(&spec, &datasets, outputs).map_err(failure)?)
    }
}
