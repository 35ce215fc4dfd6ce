//! Running a spec in one process: every shard of it in parallel, then assembled.

use rayon::prelude::*;

use super::shard::{assemble_planned, plan, run_planned};
use super::sweep::Sweep;
use super::{ExperimentError, ExperimentResult, ExperimentSpec, Progress};
use crate::datasets::{BundledDatasets, DatasetSource};

/// Validates and runs an experiment, reporting progress and honouring cancellation.
///
/// Runs the shards of [`super::shards`] in parallel on rayon's current pool (their
/// trials too) and assembles them as [`super::assemble`] does, so the result does not
/// depend on the number of threads, and equals a run of the same shards spread over
/// several processes.
///
/// # Errors
/// [`ExperimentError::InvalidSpec`] before any work, [`ExperimentError::Cancelled`] soon
/// after `progress.is_cancelled()` turns true, [`ExperimentError::NoVisiblePoint`] when
/// a custom rig and region share (almost) no visible point.
pub fn run(
    spec: &ExperimentSpec,
    progress: &dyn Progress,
) -> Result<ExperimentResult, ExperimentError> {
    run_with(spec, &BundledDatasets, progress)
}

/// [`run`] with the real datasets of `datasets` (looked up on the calling thread).
///
/// # Errors
/// As [`run`]; a dataset that `datasets` cannot give is an invalid spec (`/dataset`).
pub fn run_with(
    spec: &ExperimentSpec,
    datasets: &dyn DatasetSource,
    progress: &dyn Progress,
) -> Result<ExperimentResult, ExperimentError> {
    spec.validate_with(datasets)?;
    let spec = spec.with_defaults_with(datasets);
    progress.set_total(spec.work());
    let sweep = Sweep::new(&spec, datasets)?;
    let plan = plan(&spec);
    let outputs = plan
        .par_iter()
        .map(|key| run_planned(&sweep, key, progress))
        .collect::<Result<Vec<_>, _>>()?;
    assemble_planned(&sweep, &plan, outputs)
}
