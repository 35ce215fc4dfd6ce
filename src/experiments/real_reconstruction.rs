//! The `real_reconstruction` sweep (figs 12 to 14): poses and points from 20 random
//! correspondences of a real dataset, per subset of views and run, against the reference
//! points triangulated with the ground-truth cameras.

use std::sync::Arc;

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::spec_checks::{
    default_methods, parse_methods, validate_adjustment, validate_methods, validate_trials,
};
use super::stream::trial_rng;
use super::{
    Certified, ExperimentError, PoseError, ReconstructionRun, RunPose, RunSummary, Series,
    SpecError, Statistics, adjusted_id,
};
use crate::datasets::{BundledDatasets, Dataset, DatasetSource, FOUNTAIN_P11_ID, all_subsets};
use crate::sfm::{
    GroundTruth, Reconstruction, ReconstructionInput, ReconstructionOptions, SfmError, reconstruct,
};
use crate::triangulation::{Method, UnknownMethod};

/// Label of the series that pools every run of every subset (figs 13 and 14).
pub const ALL_SUBSETS: &str = "all";

/// Most views per subset: the N-view pipeline takes any number, the paper uses 2 and 3.
pub const MAX_VIEWS_PER_SUBSET: usize = 9;

/// Full reconstruction on a real dataset: for each subset of views and each run, draw
/// `correspondences` tracks seen in every view of the subset, estimate the poses from
/// them as the synthetic pipeline does (essential matrices from all points, no RANSAC;
/// rotation and translation averaging for 3 or more views), triangulate with every method,
/// align onto the reference points (Umeyama) and record the mean point error of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RealReconstructionSpec {
    /// Dataset id: a bundled dataset or, on the service, an uploaded one (`GET
    /// /v1/datasets`). Default `fountain-p11`.
    pub dataset: String,
    /// Views per subset: 2 (fig 12, 13) or 3 (fig 14). Default 2.
    pub views_per_subset: usize,
    /// Subsets as lists of view indices into the dataset (0-based). Default (empty):
    /// every subset of `views_per_subset` views (36 pairs or 84 triples of 9 views).
    pub subsets: Vec<Vec<usize>>,
    /// Runs per subset. Default 10.
    pub runs: usize,
    /// Correspondences (tracks) drawn per run. Default 20.
    pub correspondences: usize,
    /// Method ids. Default (empty): every method that takes `views_per_subset` views.
    pub methods: Vec<String>,
    /// Seed of the random streams (subset `s`, run `r` draws from stream `(s, 0, r)`).
    /// Default 1.
    pub seed: u64,
    /// Recompute the reference points with this method (from the stored pixels and the
    /// ground-truth cameras) instead of using the stored ones (`l2`); for checking that a
    /// ranking does not hinge on the reference. Default (null): the stored points.
    pub reference_method: Option<String>,
    /// Pipeline settings (solver, RANSAC, rotation averaging, triangulation options);
    /// default: five-point on all points, no RANSAC, chordal rotation averaging. Its
    /// `seed` is replaced per run by a draw from the run's stream, after the sample.
    #[cfg_attr(feature = "service", schema(value_type = Object))]
    pub options: ReconstructionOptions,
}

impl Default for RealReconstructionSpec {
    fn default() -> Self {
        Self {
            dataset: FOUNTAIN_P11_ID.into(),
            views_per_subset: 2,
            subsets: Vec::new(),
            runs: 10,
            correspondences: 20,
            methods: Vec::new(),
            seed: 1,
            reference_method: None,
            options: ReconstructionOptions::default(),
        }
    }
}

impl RealReconstructionSpec {
    /// The spec with the subsets and methods made explicit (on a bundled dataset).
    pub fn with_defaults(&self) -> Self {
        self.with_defaults_with(&BundledDatasets)
    }

    /// The spec with the subsets and methods made explicit, the dataset from `datasets`.
    pub fn with_defaults_with(&self, datasets: &dyn DatasetSource) -> Self {
        let mut spec = self.clone();
        if spec.subsets.is_empty()
            && let Ok(dataset) = datasets.dataset(&spec.dataset)
        {
            spec.subsets = all_subsets(dataset.cameras.len(), spec.views_per_subset);
        }
        if spec.methods.is_empty() {
            spec.methods = default_methods(&[spec.views_per_subset]);
        }
        spec
    }

    /// Checks every field against a bundled dataset.
    pub fn validate(&self) -> Result<(), SpecError> {
        self.validate_with(&BundledDatasets)
    }

    /// Checks every field against the dataset `datasets` gives for `dataset`.
    pub fn validate_with(&self, datasets: &dyn DatasetSource) -> Result<(), SpecError> {
        let dataset = datasets
            .dataset(&self.dataset)
            .map_err(|e| SpecError::new("/dataset", e.to_string()))?;
        if !(2..=MAX_VIEWS_PER_SUBSET.min(dataset.cameras.len())).contains(&self.views_per_subset) {
            return Err(SpecError::new(
                "/views_per_subset",
                format!(
                    "must be between 2 and {}, got {}",
                    MAX_VIEWS_PER_SUBSET.min(dataset.cameras.len()),
                    self.views_per_subset
                ),
            ));
        }
        for (i, subset) in self.subsets.iter().enumerate() {
            let pointer = format!("/subsets/{i}");
            if let Some(v) = subset.iter().find(|v| **v >= dataset.cameras.len()) {
                return Err(SpecError::new(
                    pointer,
                    format!(
                        "view {v} out of range (the dataset has {})",
                        dataset.cameras.len()
                    ),
                ));
            }
            if (1..subset.len()).any(|k| subset[..k].contains(&subset[k])) {
                return Err(SpecError::new(
                    pointer,
                    format!("views {subset:?} repeat a view"),
                ));
            }
            if subset.len() != self.views_per_subset {
                return Err(SpecError::new(
                    pointer,
                    format!(
                        "has {} views, views_per_subset is {}",
                        subset.len(),
                        self.views_per_subset
                    ),
                ));
            }
            let common = dataset.tracks_seen_in_all(subset).len();
            if common < self.correspondences {
                return Err(SpecError::new(
                    pointer,
                    format!(
                        "views {subset:?} share {common} tracks, fewer than correspondences ({})",
                        self.correspondences
                    ),
                ));
            }
        }
        if self.subsets.is_empty() {
            for views in all_subsets(dataset.cameras.len(), self.views_per_subset) {
                let common = dataset.tracks_seen_in_all(&views).len();
                if common < self.correspondences {
                    return Err(SpecError::new(
                        "/correspondences",
                        format!(
                            "{} exceeds the {common} tracks shared by views {views:?}",
                            self.correspondences
                        ),
                    ));
                }
            }
        }
        validate_trials("/runs", self.runs)?;
        self.options
            .estimation
            .validate()
            .map_err(|e| SpecError::new("/options/estimation", e.to_string()))?;
        validate_adjustment(&self.options)?;
        if self.correspondences < 8 {
            return Err(SpecError::new(
                "/correspondences",
                format!(
                    "must be at least 8 (the eight-point baseline), got {}",
                    self.correspondences
                ),
            ));
        }
        if let Some(id) = &self.reference_method {
            id.parse::<Method>()
                .map_err(|e| SpecError::new("/reference_method", e.to_string()))?;
        }
        validate_methods(&self.methods, &[self.views_per_subset])
    }

    /// Units of work: subsets times runs.
    pub fn work(&self) -> u64 {
        (self.subsets.len() * self.runs) as u64
    }
}

/// Label of a subset: its view names joined by `-` (`0001-0002`).
pub fn subset_label(dataset: &Dataset, views: &[usize]) -> String {
    views
        .iter()
        .map(|&v| dataset.info.views[v].name.as_str())
        .collect::<Vec<_>>()
        .join("-")
}

/// A validated spec with its defaults filled in, ready to run: one work unit per (subset,
/// run), in that nesting order.
///
/// Its series: one per (subset, method) whose values are the run means and whose `level`
/// is the subset's 1-based number, then one per method labelled [`ALL_SUBSETS`] (level 0)
/// pooling every run mean.
#[derive(Debug)]
pub(super) struct RealReconstructionSweep<'a> {
    spec: &'a RealReconstructionSpec,
    /// The named dataset, or a copy with its reference points recomputed.
    dataset: Arc<Dataset>,
    methods: Vec<Method>,
}

impl<'a> RealReconstructionSweep<'a> {
    pub(super) fn new(
        spec: &'a RealReconstructionSpec,
        datasets: &dyn DatasetSource,
    ) -> Result<Self, ExperimentError> {
        let stored = datasets
            .dataset(&spec.dataset)
            .map_err(|e| SpecError::new("/dataset", e.to_string()))?;
        let dataset = match &spec.reference_method {
            None => stored,
            Some(id) => {
                let method: Method = id.parse().map_err(|e: UnknownMethod| {
                    SpecError::new("/reference_method", e.to_string())
                })?;
                Arc::new(
                    stored
                        .with_reference_method(method)
                        .map_err(|e| SpecError::new("/reference_method", e.to_string()))?,
                )
            }
        };
        Ok(Self {
            spec,
            dataset,
            methods: parse_methods(&spec.methods),
        })
    }

    /// Work unit `unit`: every method's mean point error in run `unit % runs` of subset
    /// `unit / runs`.
    pub(super) fn unit(&self, unit: usize) -> ReconstructionRun {
        let (subset, run) = (unit / self.spec.runs, unit % self.spec.runs);
        let views = &self.spec.subsets[subset];
        one_run(&self.dataset, views, self.spec, &self.methods, subset, run)
    }

    /// Work unit `unit`'s tracks and pipeline output; `Err` when it cannot be sampled.
    pub(super) fn reconstruction(
        &self,
        unit: usize,
    ) -> Result<(ReconstructionInput, Result<Reconstruction, SfmError>), String> {
        let (subset, run) = (unit / self.spec.runs, unit % self.spec.runs);
        reconstruct_run(
            &self.dataset,
            &self.spec.subsets[subset],
            self.spec,
            &self.methods,
            subset,
            run,
        )
    }

    /// The pose quality of every work unit, given in unit order.
    pub(super) fn poses(&self, runs: &[ReconstructionRun]) -> Vec<RunPose> {
        runs.iter()
            .enumerate()
            .map(|(unit, r)| RunPose {
                configuration: subset_label(
                    &self.dataset,
                    &self.spec.subsets[unit / self.spec.runs],
                ),
                run: unit % self.spec.runs,
                pose_error: r.pose_error,
            })
            .collect()
    }

    /// The series of every work unit's outcome, given in unit order.
    pub(super) fn series(&self, runs: &[ReconstructionRun]) -> Vec<Series> {
        let spec = self.spec;
        let columns = self.columns();
        let mut series = Vec::new();
        for (s, views) in spec.subsets.iter().enumerate() {
            let label = subset_label(&self.dataset, views);
            for (id, column) in &columns {
                let summaries: Vec<RunSummary> = (0..spec.runs)
                    .map(|r| column(&runs[s * spec.runs + r]))
                    .collect();
                let values: Vec<Option<f64>> = summaries.iter().map(RunSummary::value).collect();
                let certified = (id == Method::L2.id())
                    .then(|| Certified::sum(summaries.iter().filter_map(|r| r.certified.as_ref())));
                series.push(Series {
                    configuration: label.clone(),
                    level: (s + 1) as f64,
                    method: id.clone(),
                    statistics: Statistics::of(&values),
                    values,
                    runs: summaries,
                    told: None,
                    certified,
                });
            }
        }
        for (id, column) in &columns {
            let summaries: Vec<RunSummary> = runs.iter().map(column).collect();
            let values: Vec<Option<f64>> = summaries.iter().map(RunSummary::value).collect();
            series.push(Series {
                configuration: ALL_SUBSETS.into(),
                level: 0.0,
                method: id.clone(),
                statistics: Statistics::of(&values),
                values,
                runs: Vec::new(),
                told: None,
                certified: (id == Method::L2.id())
                    .then(|| Certified::sum(summaries.iter().filter_map(|r| r.certified.as_ref()))),
            });
        }
        series
    }

    /// The series ids in order, each with the run summary it takes from a work unit: every
    /// method, then with bundle adjustment every method after it.
    #[allow(clippy::type_complexity)]
    fn columns(&self) -> Vec<(String, Box<dyn Fn(&ReconstructionRun) -> RunSummary + '_>)> {
        let spec = self.spec;
        let mut columns: Vec<(String, Box<dyn Fn(&ReconstructionRun) -> RunSummary + '_>)> =
            Vec::new();
        for (m, id) in spec.methods.iter().enumerate() {
            columns.push((
                id.clone(),
                Box::new(move |run: &ReconstructionRun| run.methods[m].clone()),
            ));
        }
        if spec.options.bundle_adjustment.is_some() {
            for (m, id) in spec.methods.iter().enumerate() {
                columns.push((
                    adjusted_id(id),
                    Box::new(move |run: &ReconstructionRun| {
                        run.adjusted_summary(m, spec.correspondences)
                    }),
                ));
            }
        }
        columns
    }
}

/// The point errors after alignment of each method in one run, and the pose quality; a
/// method's run fails (its value `None`) when the pipeline failed (a degenerate pose, no
/// alignment) or the method left a point untriangulated, the rule of the synthetic
/// reconstructions.
fn one_run(
    dataset: &Dataset,
    views: &[usize],
    spec: &RealReconstructionSpec,
    methods: &[Method],
    subset: usize,
    run: usize,
) -> ReconstructionRun {
    let adjusting = spec.options.bundle_adjustment.is_some();
    let failed = |error: String| ReconstructionRun {
        methods: vec![RunSummary::failed(spec.correspondences, error.clone()); methods.len()],
        adjusted: if adjusting {
            vec![RunSummary::failed(spec.correspondences, error); methods.len()]
        } else {
            Vec::new()
        },
        pose_error: None,
    };
    let reconstruction = match reconstruct_run(dataset, views, spec, methods, subset, run) {
        Ok((_, reconstruction)) => reconstruction,
        Err(error) => return failed(error),
    };
    match reconstruction {
        Ok(reconstruction) => ReconstructionRun {
            methods: reconstruction
                .methods
                .iter()
                .map(|m| {
                    let certified = (m.method == Method::L2).then(|| Certified::of(&m.points));
                    match &m.evaluation {
                        Some(evaluation) => RunSummary {
                            certified,
                            ..RunSummary::evaluated(evaluation)
                        },
                        None => RunSummary {
                            certified,
                            ..RunSummary::failed(
                                spec.correspondences,
                                m.evaluation_error
                                    .clone()
                                    .unwrap_or_else(|| "no evaluation".to_owned()),
                            )
                        },
                    }
                })
                .collect(),
            adjusted: if adjusting {
                reconstruction
                    .methods
                    .iter()
                    .map(|m| {
                        let refined = m.adjustment.as_ref().ok_or_else(|| {
                            m.adjustment_error
                                .clone()
                                .unwrap_or_else(|| "no bundle adjustment".to_owned())
                        });
                        RunSummary::adjusted(spec.correspondences, refined)
                    })
                    .collect()
            } else {
                Vec::new()
            },
            pose_error: reconstruction
                .camera_errors
                .as_deref()
                .and_then(PoseError::worst),
        },
        Err(error) => failed(error.to_string()),
    }
}

/// One run's pipeline: the sampled tracks and truth, and the reconstruction of every
/// method; `Err` when the subset cannot be sampled.
pub(super) fn reconstruct_run(
    dataset: &Dataset,
    views: &[usize],
    spec: &RealReconstructionSpec,
    methods: &[Method],
    subset: usize,
    run: usize,
) -> Result<(ReconstructionInput, Result<Reconstruction, SfmError>), String> {
    let mut rng = trial_rng(spec.seed, subset, 0, run);
    let sample = dataset
        .sample_subset(views, spec.correspondences, &mut rng)
        .map_err(|e| e.to_string())?;
    let input = ReconstructionInput {
        intrinsics: sample.intrinsics,
        tracks: sample.tracks,
        methods: methods.to_vec(),
        ground_truth: Some(GroundTruth {
            points: Some(sample.reference_points),
            cameras: Some(sample.cam_from_world),
        }),
    };
    let mut options = spec.options;
    options.seed = rng.random();
    let reconstruction = reconstruct(&input, &options);
    Ok((input, reconstruction))
}
