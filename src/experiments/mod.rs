//! Experiments: the paper's synthetic sweeps (figs 3 to 11) and custom ones, as serde
//! specs run deterministically in parallel, with JSON results and SVG figures.
//!
//! [`run`] takes an [`ExperimentSpec`] (tagged by `kind`) and a [`Progress`] sink and
//! returns an [`ExperimentResult`] ([`run_with`] also takes the
//! [`DatasetSource`](crate::datasets::DatasetSource) a real-data sweep reads, the bundled
//! datasets by default); [`shards`], [`run_shard`] and [`assemble`] split the
//! same run across processes with a byte-identical result; [`presets`] lists one spec per
//! paper figure; [`figures`] draws a result as SVG.

mod adjusted_presets;
mod adjustment_claims;
pub mod claims;
pub mod comparison;
mod error;
pub mod figures;
mod l2_optimality;
mod noise;
mod paper_claims;
mod preset;
mod presets;
mod progress;
pub mod ranking;
mod real_reconstruction;
mod reconstruction;
mod reproduction;
mod result;
mod robust_presets;
mod run;
mod scene;
mod sensitivity;
mod shard;
mod shard_key;
mod spec;
mod spec_checks;
mod statistics;
mod stream;
mod sweep;
mod told_noise;

pub use adjusted_presets::{
    ADJUSTED_BASES, ADJUSTED_PRESET_SUFFIX, adjustment_settings, is_adjusted,
};
pub use adjustment_claims::{
    ADJUSTMENT_IMPROVES_CLAIM, AFTER_ADJUSTMENT_CLAIM, AdjustmentMeasure, AdjustmentRow,
    adjustment_claims, adjustment_convergence, adjustment_values,
};
pub use error::{ExperimentError, SpecError};
pub use figures::{Figure, figures};
pub use l2_optimality::{BEATEN_RELATIVE_DECREASE, FAR_FACTOR, L2Optimality, l2_optimality};
pub use noise::{NoiseSpec, perturb_camera, perturb_pixel};
pub use paper_claims::{
    CERTIFIED_L2_CLAIM, certified_l2_claims, paper_claims, three_view_summaries,
};
pub use preset::Preset;
pub use presets::{preset, presets};
pub use progress::{AtomicProgress, NoProgress, Progress};
pub use real_reconstruction::{ALL_SUBSETS, RealReconstructionSpec, subset_label};
pub use reproduction::{L2OptimalityRow, Reproduction, reproduce, run_presets};
pub use result::{
    ADJUSTED_SUFFIX, Certified, ExperimentResult, PoseError, ReconstructionRun, RunPose,
    RunSummary, SCHEMA_VERSION, Series, adjusted_id,
};
pub use robust_presets::{MSAC_SUFFIX, msac_options};
pub use run::{run, run_with};
pub use scene::{
    CameraSpec, CustomRig, IntrinsicsSpec, PAPER_IMAGE_SIZE, PAPER_INTRINSICS, Region, Rig,
    RigCamera,
};
pub use sensitivity::metric_error;
pub use shard::{
    MAX_SHARDS, ShardOutput, UNITS_PER_SHARD, assemble, assemble_with, run_shard, run_shard_with,
    shards, shards_with,
};
pub use shard_key::ShardKey;
pub use spec::{
    ExperimentSpec, MAX_CONFIGURATIONS, MAX_LEVELS, MAX_POINTS, Metric, ReconstructionSpec,
    SensitivitySpec, SpecOverrides, UncertaintyPose,
};
pub use spec_checks::{MAX_TRIALS, default_methods};
pub use statistics::Statistics;
pub use stream::trial_rng;
pub use sweep::Outcomes;
pub use told_noise::{PoseSigmas, ToldNoise, pose_errors};
