//! The noise model told to the `uncertainty` series of a synthetic reconstruction: the
//! cameras are estimated, so their pose noise has to be stated.

use nalgebra::{Matrix2, Matrix6, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::noise::perturb_pixel;
use super::scene::{MAX_DRAWS, RigCamera, sample_visible};
use super::stream::trial_rng;
use super::{ExperimentError, ReconstructionSpec, UncertaintyPose};
use crate::geometry::rotation::log;
use crate::sfm::{EstimatedCamera, ReconstructionInput, reconstruct};
use crate::triangulation::noise::{DEFAULT_PIXEL_SIGMA, pose_covariance_from_sigmas};
use crate::triangulation::{Observation, Track};

/// The `configuration` index of the pilot's random streams (the runs use 0).
const PILOT_STREAM: usize = 1;

/// Isotropic pose sigmas of one camera.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct PoseSigmas {
    /// Centre, world units of the estimate, per axis.
    pub position_sigma: f64,
    /// Rotation vector (`R_est = R_true exp([w]x)`), degrees, per axis.
    pub rotation_sigma_deg: f64,
}

/// The noise model the `uncertainty` series of a reconstruction was told.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct ToldNoise {
    /// Per image coordinate, px (the spec's `pixel_sigma_px`; the library default of 1 px
    /// when that is 0, which only scales the cost then).
    pub pixel_sigma_px: f64,
    /// How the pose sigmas were obtained.
    pub pose: UncertaintyPose,
    /// One per camera, in rig order (all zero for `exact`).
    pub cameras: Vec<PoseSigmas>,
    /// Pilot reconstructions that succeeded and entered the sigmas (0 for `exact`).
    pub pilot_runs: usize,
}

impl ToldNoise {
    /// The model of `spec` for its rig `cameras`, running the pilot when calibrated.
    ///
    /// # Errors
    /// A rig that sees no point of the region ([`ExperimentError::NoVisiblePoint`]).
    pub fn of(spec: &ReconstructionSpec, cameras: &[RigCamera]) -> Result<Self, ExperimentError> {
        let pixel_sigma_px = if spec.pixel_sigma_px > 0.0 {
            spec.pixel_sigma_px
        } else {
            DEFAULT_PIXEL_SIGMA
        };
        let zero = PoseSigmas {
            position_sigma: 0.0,
            rotation_sigma_deg: 0.0,
        };
        let mut told = Self {
            pixel_sigma_px,
            pose: spec.uncertainty_pose,
            cameras: vec![zero; cameras.len()],
            pilot_runs: 0,
        };
        if spec.uncertainty_pose == UncertaintyPose::Exact {
            return Ok(told);
        }
        let errors: Vec<Option<Vec<(f64, f64)>>> = (0..spec.trials)
            .into_par_iter()
            .map(|run| pilot_run(spec, cameras, run))
            .collect::<Result<_, _>>()?;
        let mut sums = vec![(0.0, 0.0); cameras.len()];
        for run in errors.iter().flatten() {
            told.pilot_runs += 1;
            for (sum, (w, n)) in sums.iter_mut().zip(run) {
                sum.0 += w;
                sum.1 += n;
            }
        }
        let runs = told.pilot_runs.max(1) as f64;
        // Camera 0 is the gauge, exact by definition (its sums are rounding only).
        for (sigmas, (w, n)) in told.cameras.iter_mut().zip(sums).skip(1) {
            sigmas.rotation_sigma_deg = (w / (3.0 * runs)).sqrt().to_degrees();
            sigmas.position_sigma = (n / (3.0 * runs)).sqrt();
        }
        Ok(told)
    }

    /// Pose covariances per camera (`None` where the sigmas are zero).
    pub fn pose_covariances(&self) -> Vec<Option<Matrix6<f64>>> {
        self.cameras
            .iter()
            .map(|s| {
                (s.position_sigma > 0.0 || s.rotation_sigma_deg > 0.0).then(|| {
                    pose_covariance_from_sigmas(s.position_sigma, s.rotation_sigma_deg.to_radians())
                })
            })
            .collect()
    }

    /// The pixel covariance of every observation of `tracks`.
    pub fn pixel_covariances(&self, tracks: &[Track]) -> Vec<Vec<Option<Matrix2<f64>>>> {
        let covariance = Matrix2::identity() * self.pixel_sigma_px.powi(2);
        tracks
            .iter()
            .map(|t| vec![Some(covariance); t.observations.len()])
            .collect()
    }
}

/// The points of one run and their noisy tracks (the run's first draws from `rng`).
pub(super) fn draw_run(
    spec: &ReconstructionSpec,
    cameras: &[RigCamera],
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<Vector3<f64>>, Vec<Track>), ExperimentError> {
    let mut points = Vec::with_capacity(spec.num_points);
    let mut tracks = Vec::with_capacity(spec.num_points);
    for _ in 0..spec.num_points {
        let (point, pixels) =
            sample_visible(&spec.points, cameras, rng).ok_or(ExperimentError::NoVisiblePoint {
                pointer: "/rig".into(),
                attempts: MAX_DRAWS,
            })?;
        let observations = pixels
            .iter()
            .enumerate()
            .map(|(camera, pixel)| Observation {
                camera,
                pixel: perturb_pixel(pixel, spec.pixel_sigma_px, rng),
            })
            .collect();
        points.push(point);
        tracks.push(Track { observations });
    }
    Ok((points, tracks))
}

/// One pilot reconstruction (cameras only): per camera `(|w|^2, |n|^2)` of its pose
/// error, or `None` when the pipeline failed.
fn pilot_run(
    spec: &ReconstructionSpec,
    cameras: &[RigCamera],
    run: usize,
) -> Result<Option<Vec<(f64, f64)>>, ExperimentError> {
    let mut rng = trial_rng(spec.seed, PILOT_STREAM, 0, run);
    let (_, tracks) = draw_run(spec, cameras, &mut rng)?;
    let mut options = spec.options;
    options.seed = rng.random();
    let input = ReconstructionInput {
        intrinsics: cameras.iter().map(|c| *c.camera.intrinsics()).collect(),
        tracks,
        methods: Vec::new(),
        ground_truth: None,
    };
    Ok(reconstruct(&input, &options).ok().map(|r| {
        pose_errors(&r.cameras, cameras)
            .iter()
            .map(|(w, n)| (w.norm_squared(), n.norm_squared()))
            .collect()
    }))
}

/// The pose errors `(w, n)` of estimated cameras in the estimate's gauge.
///
/// # Method
/// The estimate has camera 0 at `[I | 0]` and an arbitrary scale. The true cameras are
/// moved into camera 0's frame (`R_i' = R_i R_0^T`, `c_i' = R_0 c_i + t_0`) and scaled by
/// the least-squares `s = sum c_est,i . c_i' / sum |c_i'|^2`; then
/// `w_i = log(R_i'^T R_est,i)` (so `R_est = R_true exp([w]x)`) and `n_i = c_est,i - s c_i'`.
pub fn pose_errors(
    estimated: &[EstimatedCamera],
    truth: &[RigCamera],
) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let gauge = truth[0].camera.cam_from_world();
    let moved: Vec<_> = truth
        .iter()
        .map(|c| {
            let pose = c.camera.cam_from_world();
            (
                pose.rotation * gauge.rotation.transpose(),
                gauge.transform(c.camera.center()),
            )
        })
        .collect();
    let centres: Vec<Vector3<f64>> = estimated
        .iter()
        .map(|e| e.cam_from_world.center())
        .collect();
    let (dot, norm) = centres
        .iter()
        .zip(&moved)
        .fold((0.0, 0.0), |(d, n), (c, (_, m))| {
            (d + c.dot(m), n + m.norm_squared())
        });
    let scale = if norm > 0.0 { dot / norm } else { 1.0 };
    estimated
        .iter()
        .zip(&moved)
        .zip(&centres)
        .map(|((e, (rotation, centre)), c)| {
            (
                log(&(rotation.transpose() * e.cam_from_world.rotation)),
                c - centre * scale,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::Rig;
    use crate::geometry::Pose;
    use crate::geometry::rotation::exp;

    #[test]
    fn pose_errors_are_zero_for_the_truth_in_any_gauge_and_recover_a_perturbation() {
        let truth = Rig::ThreeCamera.cameras().unwrap();
        let gauge = truth[0].camera.cam_from_world();
        let w = Vector3::new(0.01, -0.02, 0.005);
        let n = Vector3::new(0.03, 0.0, -0.01);
        // The truth in camera 0's frame at scale 0.5, camera 2 perturbed by (w, n).
        let estimated: Vec<EstimatedCamera> = truth
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let pose = c.camera.cam_from_world();
                let mut rotation = pose.rotation * gauge.rotation.transpose();
                let mut centre = gauge.transform(c.camera.center()) * 0.5;
                if i == 2 {
                    rotation *= exp(&w);
                    centre += n;
                }
                EstimatedCamera {
                    intrinsics: *c.camera.intrinsics(),
                    cam_from_world: Pose::from_center(rotation, centre),
                }
            })
            .collect();
        let errors = pose_errors(&estimated, &truth);
        assert!(errors[0].0.norm() < 1e-12 && errors[0].1.norm() < 1e-12);
        assert!(errors[1].0.norm() < 1e-12);
        assert!((errors[2].0 - w).norm() < 1e-12, "{:?}", errors[2]);
        // The fitted scale absorbs part of n; the rest remains.
        assert!(errors[2].1.norm() > 0.5 * n.norm() && errors[2].1.norm() < 1.5 * n.norm());
    }
}
