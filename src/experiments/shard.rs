//! Sharding an experiment: its work units split into blocks that any process can run in
//! any order, and the result assembled from their outputs, byte-identical to [`super::run`].
//!
//! A shard is a contiguous block `[start, end)` of the spec's work units in their flat
//! order (see [`super::sweep`]): the trials of one (configuration, level) and the next,
//! or the runs of one subset and the next. A unit's random stream is
//! [`trial_rng`](super::trial_rng)`(seed, c, l, t)` with `(c, l, t)` derived from its
//! position alone, so a shard's output depends on the spec and the key only: whichever
//! process runs it, on however many threads, and whatever ran before.
//!
//! # Shard sizes
//! A shard holds [`UNITS_PER_SHARD`] units of its kind (the last one fewer), more when
//! that would make over [`MAX_SHARDS`] shards: about 0.1 s of one core each, measured on
//! the paper's presets (CPU time of `trilab run --threads 1`, this repository's dev
//! profile): sensitivity trials take 13 to 45 us, synthetic runs 0.3 to 0.4 ms, real runs
//! 0.36 to 0.43 ms. That is long against the few milliseconds a worker spends claiming a
//! shard and storing its output, and short enough that a large sweep spreads over every
//! replica and a replica that dies loses little work:
//! - sensitivity: 5000 trials (figs 3 to 5, 3000 trials, are one shard; 100 000 trials of
//!   10 levels of 3 rigs are 600);
//! - synthetic_reconstruction: 250 runs;
//! - real_reconstruction: 250 runs (fig 12, 36 subsets of 10 runs, is 2 shards; fig 14, 84
//!   subsets, is 4).
//!
//! The paper's own sweeps take well under a second of one core: sharding pays off for the
//! large ones.

use serde::{Deserialize, Serialize};

use super::sweep::{Outcomes, Sweep};
use super::{ExperimentError, ExperimentResult, ExperimentSpec, Progress, ShardKey};
use crate::datasets::{BundledDatasets, DatasetSource};

/// Work units per shard, by kind: (sensitivity trials, synthetic_reconstruction runs,
/// real_reconstruction runs); see the module documentation.
pub const UNITS_PER_SHARD: (u64, u64, u64) = (5000, 250, 250);

/// Most shards of one spec; larger specs get larger shards.
pub const MAX_SHARDS: u64 = 10_000;

/// What one shard measured: its key and the outcome of each of its units, in unit order.
/// Serialises to JSON losslessly (serde_json's `float_roundtrip`), for storing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardOutput {
    pub key: ShardKey,
    pub outcomes: Outcomes,
}

/// The shards of `spec`, in index order; their [`ShardKey::work`] sums to the spec's
/// work (the progress total of [`super::run`]).
///
/// # Errors
/// [`ExperimentError::InvalidSpec`].
pub fn shards(spec: &ExperimentSpec) -> Result<Vec<ShardKey>, ExperimentError> {
    shards_with(spec, &BundledDatasets)
}

/// [`shards`] with the real datasets of `datasets`.
///
/// # Errors
/// [`ExperimentError::InvalidSpec`].
pub fn shards_with(
    spec: &ExperimentSpec,
    datasets: &dyn DatasetSource,
) -> Result<Vec<ShardKey>, ExperimentError> {
    spec.validate_with(datasets)?;
    Ok(plan(&spec.with_defaults_with(datasets)))
}

/// Runs one shard of `spec` on rayon's current pool.
///
/// Reports `progress.advance(1)` per unit and never calls `set_total` (the job's total
/// is the spec's work, of which the shard is [`ShardKey::work`]).
///
/// # Errors
/// [`ExperimentError::InvalidSpec`]; [`ExperimentError::UnknownShard`] for a key that is
/// not one of [`shards`]; [`ExperimentError::Cancelled`] soon after
/// `progress.is_cancelled()` turns true; [`ExperimentError::NoVisiblePoint`].
pub fn run_shard(
    spec: &ExperimentSpec,
    key: &ShardKey,
    progress: &dyn Progress,
) -> Result<ShardOutput, ExperimentError> {
    run_shard_with(spec, &BundledDatasets, key, progress)
}

/// [`run_shard`] with the real datasets of `datasets`.
///
/// # Errors
/// As [`run_shard`].
pub fn run_shard_with(
    spec: &ExperimentSpec,
    datasets: &dyn DatasetSource,
    key: &ShardKey,
    progress: &dyn Progress,
) -> Result<ShardOutput, ExperimentError> {
    spec.validate_with(datasets)?;
    let spec = spec.with_defaults_with(datasets);
    let plan = plan(&spec);
    if plan.get(key.index) != Some(key) {
        return Err(ExperimentError::UnknownShard {
            key: *key,
            shards: plan.len(),
        });
    }
    run_planned(&Sweep::new(&spec, datasets)?, key, progress)
}

/// The result of `spec` from the outputs of all of its shards, given in any order:
/// byte-identical (as JSON) to [`super::run`] of the spec.
///
/// # Errors
/// [`ExperimentError::InvalidSpec`]; [`ExperimentError::UnknownShard`] for an output
/// whose key is not one of [`shards`]; [`ExperimentError::Assembly`] for a shard missing
/// or given twice, or an output whose outcomes do not fit its key or the spec.
pub fn assemble(
    spec: &ExperimentSpec,
    outputs: Vec<ShardOutput>,
) -> Result<ExperimentResult, ExperimentError> {
    assemble_with(spec, &BundledDatasets, outputs)
}

/// [`assemble`] with the real datasets of `datasets`.
///
/// # Errors
/// As [`assemble`].
pub fn assemble_with(
    spec: &ExperimentSpec,
    datasets: &dyn DatasetSource,
    outputs: Vec<ShardOutput>,
) -> Result<ExperimentResult, ExperimentError> {
    spec.validate_with(datasets)?;
    let spec = spec.with_defaults_with(datasets);
    assemble_planned(&Sweep::new(&spec, datasets)?, &plan(&spec), outputs)
}

/// The shards of a spec with its defaults filled in.
pub(super) fn plan(spec: &ExperimentSpec) -> Vec<ShardKey> {
    let base = match spec {
        ExperimentSpec::Sensitivity(_) => UNITS_PER_SHARD.0,
        ExperimentSpec::SyntheticReconstruction(_) => UNITS_PER_SHARD.1,
        ExperimentSpec::RealReconstruction(_) => UNITS_PER_SHARD.2,
    };
    let total = spec.work();
    let size = base.max(total.div_ceil(MAX_SHARDS));
    (0..total.div_ceil(size))
        .map(|i| ShardKey {
            index: i as usize,
            start: i * size,
            end: ((i + 1) * size).min(total),
        })
        .collect()
}

/// Runs a key of the sweep's plan.
pub(super) fn run_planned(
    sweep: &Sweep,
    key: &ShardKey,
    progress: &dyn Progress,
) -> Result<ShardOutput, ExperimentError> {
    let outcomes = sweep.run(key.start as usize..key.end as usize, progress)?;
    Ok(ShardOutput {
        key: *key,
        outcomes,
    })
}

/// Checks that `outputs` are those of every key of `plan` (the sweep's), once each and
/// of the right shape, and builds the result from them in key order.
pub(super) fn assemble_planned(
    sweep: &Sweep,
    plan: &[ShardKey],
    mut outputs: Vec<ShardOutput>,
) -> Result<ExperimentResult, ExperimentError> {
    outputs.sort_by_key(|o| o.key.index);
    for (i, output) in outputs.iter().enumerate() {
        let key = output.key;
        if plan.get(key.index) != Some(&key) {
            return Err(ExperimentError::UnknownShard {
                key,
                shards: plan.len(),
            });
        }
        if i > 0 && outputs[i - 1].key == key {
            return Err(ExperimentError::Assembly(format!("{key} is given twice")));
        }
        if output.outcomes.len() as u64 != key.work() {
            return Err(ExperimentError::Assembly(format!(
                "{key} holds {} outcomes for its {} units",
                output.outcomes.len(),
                key.work()
            )));
        }
        if let Some((unit, width)) = output.outcomes.misfit(sweep.methods()) {
            return Err(ExperimentError::Assembly(format!(
                "unit {} of {key} has {width} method outcomes, the spec has {} methods",
                key.start + unit as u64,
                sweep.methods()
            )));
        }
    }
    if outputs.len() < plan.len() {
        // `outputs` are distinct keys of `plan` in index order: the first gap is missing.
        let missing = (0..outputs.len())
            .find(|&i| outputs[i].key.index != i)
            .unwrap_or(outputs.len());
        return Err(ExperimentError::Assembly(format!(
            "{} is missing ({} of {} shards given)",
            plan[missing],
            outputs.len(),
            plan.len()
        )));
    }
    let mut all = sweep.no_outcomes();
    for output in outputs {
        all.append(output.outcomes).map_err(|other| {
            ExperimentError::Assembly(format!(
                "{} holds {} outcomes, a {} spec gives {}",
                output.key,
                other.name(),
                sweep.spec().kind(),
                sweep.no_outcomes().name()
            ))
        })?;
    }
    sweep.result(&all)
}
