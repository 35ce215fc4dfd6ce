//! The full synthetic reconstruction of figs 6 to 11: poses estimated from noisy pixels.

use nalgebra::Vector3;
use rand::RngExt;

use super::noise::perturb_pixel;
use super::scene::{MAX_DRAWS, RigCamera, sample_visible};
use super::spec::parse_methods;
use super::stream::trial_rng;
use super::{ExperimentError, ReconstructionSpec, RunSummary, Series, Statistics};
use crate::sfm::{GroundTruth, ReconstructionInput, reconstruct};
use crate::triangulation::{Method, Observation, Track};

/// A validated reconstruction spec (methods filled in) ready to run: one work unit per
/// run; one series per method whose values are the runs' mean point errors, with every
/// run's statistics.
///
/// # Method
/// Per run (own random stream): draw `num_points` points uniformly in the region,
/// redrawing any that a camera does not see (behind it or outside its image); add
/// `N(0, s^2)` noise to both coordinates of every observation; run [`reconstruct`]
/// (essential matrix of every pair, relative poses, viewing graph, gauge camera 0 =
/// `[I | 0]` with unit scale) with the intrinsics only; triangulate with every method;
/// align each method's points onto the truth by the least-squares similarity (Umeyama)
/// and take every point's error.
///
/// # Reference
/// Nasiri, Hosseini, Moradi, section "Full Reconstruction Procedure on Synthetic
/// Datasets", steps 1 to 8; paper-protocol.md.
///
/// # Degenerate cases
/// A pipeline error fails the run for every method (the reason is kept); a method that
/// leaves a point untriangulated fails the run for that method. Failed runs are counted
/// in `failures`, never dropped.
#[derive(Debug)]
pub(super) struct ReconstructionSweep<'a> {
    spec: &'a ReconstructionSpec,
    methods: Vec<Method>,
    cameras: Vec<RigCamera>,
}

impl<'a> ReconstructionSweep<'a> {
    pub(super) fn new(spec: &'a ReconstructionSpec) -> Result<Self, ExperimentError> {
        Ok(Self {
            spec,
            methods: parse_methods(&spec.methods),
            cameras: spec.rig.cameras()?,
        })
    }

    /// Work unit `run`: the summary of every method's point errors in that run.
    pub(super) fn unit(&self, run: usize) -> Result<Vec<RunSummary>, ExperimentError> {
        run_once(self.spec, &self.cameras, &self.methods, run)
    }

    /// The series of every run's outcome, given in run order.
    pub(super) fn series(&self, runs: &[Vec<RunSummary>]) -> Vec<Series> {
        self.methods
            .iter()
            .enumerate()
            .map(|(m, method)| {
                let runs: Vec<RunSummary> = runs
                    .iter()
                    .map(|per_method| per_method[m].clone())
                    .collect();
                let values: Vec<Option<f64>> = runs
                    .iter()
                    .map(|r| {
                        (r.error.is_none() && r.statistics.failures == 0)
                            .then_some(r.statistics.mean)
                            .flatten()
                    })
                    .collect();
                Series {
                    configuration: self.spec.rig.name(),
                    level: self.spec.pixel_sigma_px,
                    method: method.id().to_owned(),
                    statistics: Statistics::of(&values),
                    values,
                    runs,
                }
            })
            .collect()
    }
}

/// One run: the summary of every method's point errors.
fn run_once(
    spec: &ReconstructionSpec,
    cameras: &[RigCamera],
    methods: &[Method],
    run: usize,
) -> Result<Vec<RunSummary>, ExperimentError> {
    let mut rng = trial_rng(spec.seed, 0, 0, run);
    let mut points: Vec<Vector3<f64>> = Vec::with_capacity(spec.num_points);
    let mut tracks = Vec::with_capacity(spec.num_points);
    for _ in 0..spec.num_points {
        let (point, pixels) = sample_visible(&spec.points, cameras, &mut rng).ok_or(
            ExperimentError::NoVisiblePoint {
                pointer: "/rig".into(),
                attempts: MAX_DRAWS,
            },
        )?;
        let observations = pixels
            .iter()
            .enumerate()
            .map(|(camera, pixel)| Observation {
                camera,
                pixel: perturb_pixel(pixel, spec.pixel_sigma_px, &mut rng),
            })
            .collect();
        points.push(point);
        tracks.push(Track { observations });
    }
    let mut options = spec.options;
    options.seed = rng.random();
    let input = ReconstructionInput {
        intrinsics: cameras.iter().map(|c| *c.camera.intrinsics()).collect(),
        tracks,
        methods: methods.to_vec(),
        ground_truth: Some(GroundTruth {
            points: Some(points),
            cameras: None,
        }),
    };
    let failed = |error: String| RunSummary {
        statistics: Statistics::of(&vec![None; spec.num_points]),
        error: Some(error),
    };
    Ok(match reconstruct(&input, &options) {
        Err(error) => vec![failed(error.to_string()); methods.len()],
        Ok(reconstruction) => reconstruction
            .methods
            .iter()
            .map(|result| match &result.evaluation {
                Some(evaluation) => RunSummary {
                    statistics: Statistics::of(&evaluation.errors),
                    error: None,
                },
                None => failed(
                    result
                        .evaluation_error
                        .clone()
                        .unwrap_or_else(|| "no evaluation".to_owned()),
                ),
            })
            .collect(),
    })
}
