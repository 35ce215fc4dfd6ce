//! The full synthetic reconstruction of figs 6 to 11: poses estimated from noisy pixels.

use rand::RngExt;

use super::scene::RigCamera;
use super::spec_checks::parse_methods;
use super::stream::trial_rng;
use super::told_noise::{ToldNoise, draw_run};
use super::{
    Certified, ExperimentError, PoseError, ReconstructionRun, ReconstructionSpec, RunPose,
    RunSummary, Series, Statistics, adjusted_id,
};
use crate::geometry::Camera;
use crate::sfm::{
    EstimatedCamera, GroundTruth, Reconstruction, ReconstructionInput, ReconstructionOptions,
    SfmError, adjust_reconstruction, evaluate_points, reconstruct,
};
use crate::triangulation::{
    BatchUncertainty, Method, PointResult, Track, triangulate_tracks_with_uncertainty,
};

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
/// and take every point's error. The `uncertainty` method is told the pixel noise and the
/// pose noise of [`ToldNoise::of`] (exact poses unless `uncertainty_pose` is `calibrated`);
/// its series carries that model (`told`). With `options.bundle_adjustment`, every
/// method's points and the estimated cameras are then bundle-adjusted together and the
/// refined points evaluated the same way: one more series per method (`<method>+ba`, after
/// the methods' own), its runs carrying what each adjustment did.
///
/// # Reference
/// Nasiri, Hosseini, Moradi, section "Full Reconstruction Procedure on Synthetic
/// Datasets", steps 1 to 8, with its open parameters fixed as in docs/experiments.md.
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
    told: ToldNoise,
}

impl<'a> ReconstructionSweep<'a> {
    pub(super) fn new(spec: &'a ReconstructionSpec) -> Result<Self, ExperimentError> {
        let cameras = spec.rig.cameras()?;
        Ok(Self {
            spec,
            methods: parse_methods(&spec.methods),
            told: ToldNoise::of(spec, &cameras)?,
            cameras,
        })
    }

    /// Work unit `run`: the summary of every method's point errors in that run.
    pub(super) fn unit(&self, run: usize) -> Result<ReconstructionRun, ExperimentError> {
        run_once(self.spec, &self.cameras, &self.methods, &self.told, run)
    }

    /// Run `run`'s tracks, options and pipeline output (every method but `uncertainty`).
    pub(super) fn reconstruction(&self, run: usize) -> Result<Pipeline, ExperimentError> {
        reconstruct_run(self.spec, &self.cameras, &self.methods, run)
    }

    /// The pose quality of every run, given in run order.
    pub(super) fn poses(&self, runs: &[ReconstructionRun]) -> Vec<RunPose> {
        runs.iter()
            .enumerate()
            .map(|(run, r)| RunPose {
                configuration: self.spec.rig.name(),
                run,
                pose_error: r.pose_error,
            })
            .collect()
    }

    /// The series of every run's outcome, given in run order: one per method, then with
    /// bundle adjustment one per method after it.
    pub(super) fn series(&self, runs: &[ReconstructionRun]) -> Vec<Series> {
        let mut series: Vec<Series> = self
            .methods
            .iter()
            .enumerate()
            .map(|(m, method)| {
                let runs: Vec<RunSummary> = runs.iter().map(|r| r.methods[m].clone()).collect();
                let certified = (*method == Method::L2)
                    .then(|| Certified::sum(runs.iter().filter_map(|r| r.certified.as_ref())));
                Series {
                    told: (*method == Method::Uncertainty).then(|| self.told.clone()),
                    certified,
                    ..self.one_series(method.id().to_owned(), runs)
                }
            })
            .collect();
        if self.spec.options.bundle_adjustment.is_some() {
            for (m, method) in self.methods.iter().enumerate() {
                let adjusted = runs
                    .iter()
                    .map(|r| r.adjusted_summary(m, self.spec.num_points))
                    .collect();
                series.push(self.one_series(adjusted_id(method.id()), adjusted));
            }
        }
        series
    }

    fn one_series(&self, method: String, runs: Vec<RunSummary>) -> Series {
        let values: Vec<Option<f64>> = runs.iter().map(RunSummary::value).collect();
        Series {
            configuration: self.spec.rig.name(),
            level: self.spec.pixel_sigma_px,
            method,
            statistics: Statistics::of(&values),
            values,
            runs,
            told: None,
            certified: None,
        }
    }
}

/// A run's input, its options and what the pipeline made of them.
pub(super) type Pipeline = (
    ReconstructionInput,
    ReconstructionOptions,
    Result<Reconstruction, SfmError>,
);

/// One run's pipeline: the drawn tracks and truth, the options (the run's seed drawn),
/// and the reconstruction of every method but `uncertainty`.
pub(super) fn reconstruct_run(
    spec: &ReconstructionSpec,
    cameras: &[RigCamera],
    methods: &[Method],
    run: usize,
) -> Result<Pipeline, ExperimentError> {
    let mut rng = trial_rng(spec.seed, 0, 0, run);
    let (points, tracks) = draw_run(spec, cameras, &mut rng)?;
    let mut options = spec.options;
    options.seed = rng.random();
    // The pipeline triangulates every method but `uncertainty`, which needs the told noise.
    let input = ReconstructionInput {
        intrinsics: cameras.iter().map(|c| *c.camera.intrinsics()).collect(),
        tracks,
        methods: methods
            .iter()
            .copied()
            .filter(|&m| m != Method::Uncertainty)
            .collect(),
        ground_truth: Some(GroundTruth {
            points: Some(points),
            cameras: Some(cameras.iter().map(|c| *c.camera.cam_from_world()).collect()),
        }),
    };
    let reconstruction = reconstruct(&input, &options);
    Ok((input, options, reconstruction))
}

/// One run: the summary of every method's point errors.
fn run_once(
    spec: &ReconstructionSpec,
    cameras: &[RigCamera],
    methods: &[Method],
    told: &ToldNoise,
    run: usize,
) -> Result<ReconstructionRun, ExperimentError> {
    let (input, options, reconstruction) = reconstruct_run(spec, cameras, methods, run)?;
    let failed = |error: String| RunSummary::failed(spec.num_points, error);
    let reconstruction = match reconstruction {
        Err(error) => {
            let adjusted = if options.bundle_adjustment.is_some() {
                vec![failed(error.to_string()); methods.len()]
            } else {
                Vec::new()
            };
            return Ok(ReconstructionRun {
                methods: vec![failed(error.to_string()); methods.len()],
                adjusted,
                pose_error: None,
            });
        }
        Ok(reconstruction) => reconstruction,
    };
    let truth = input
        .ground_truth
        .as_ref()
        .and_then(|g| g.points.as_deref())
        .unwrap_or_default();
    let truth_cameras = input
        .ground_truth
        .as_ref()
        .and_then(|g| g.cameras.as_deref());
    let mut others = reconstruction.methods.iter();
    let mut adjusted = Vec::new();
    let per_method = methods
        .iter()
        .map(|&method| {
            let mut certified = None;
            let evaluated = if method == Method::Uncertainty {
                let points = told_points(&reconstruction, &input.tracks, told, &options);
                if let Some(settings) = &options.bundle_adjustment {
                    let refined = points.as_ref().map_err(Clone::clone).and_then(|points| {
                        adjust_reconstruction(
                            &reconstruction.cameras,
                            &input.tracks,
                            points,
                            settings,
                            Some(truth),
                            truth_cameras,
                        )
                    });
                    adjusted.push(RunSummary::adjusted(
                        spec.num_points,
                        refined.as_ref().map_err(Clone::clone),
                    ));
                }
                points.and_then(|points| evaluate_points(&points, truth).map_err(|e| e.to_string()))
            } else {
                let result = others.next().expect("one pipeline result per method");
                if method == Method::L2 {
                    certified = Some(Certified::of(&result.points));
                }
                if options.bundle_adjustment.is_some() {
                    let refined = result.adjustment.as_ref().ok_or_else(|| {
                        result
                            .adjustment_error
                            .clone()
                            .unwrap_or_else(|| "no bundle adjustment".to_owned())
                    });
                    adjusted.push(RunSummary::adjusted(spec.num_points, refined));
                }
                result.evaluation.clone().ok_or_else(|| {
                    result
                        .evaluation_error
                        .clone()
                        .unwrap_or_else(|| "no evaluation".to_owned())
                })
            };
            match evaluated {
                Ok(evaluation) => RunSummary {
                    certified,
                    ..RunSummary::evaluated(&evaluation)
                },
                Err(error) => RunSummary {
                    certified,
                    ..failed(error)
                },
            }
        })
        .collect();
    Ok(ReconstructionRun {
        methods: per_method,
        adjusted,
        pose_error: reconstruction
            .camera_errors
            .as_deref()
            .and_then(PoseError::worst),
    })
}

/// The `uncertainty` method's points on the estimated cameras, told `told`.
fn told_points(
    reconstruction: &Reconstruction,
    tracks: &[Track],
    told: &ToldNoise,
    options: &ReconstructionOptions,
) -> Result<Vec<PointResult>, String> {
    let cameras: Vec<Camera> = reconstruction
        .cameras
        .iter()
        .map(EstimatedCamera::camera)
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;
    let (poses, pixels) = (told.pose_covariances(), told.pixel_covariances(tracks));
    let uncertainty = BatchUncertainty {
        pose_covariances: &poses,
        pixel_covariances: &pixels,
    };
    triangulate_tracks_with_uncertainty(
        &cameras,
        tracks,
        &uncertainty,
        Method::Uncertainty,
        &options.triangulation,
    )
    .into_iter()
    .collect::<Result<_, _>>()
    .map_err(|e| e.to_string())
}
