//! The viewing graph: relative poses of every camera pair that shares enough tracks, and
//! the global camera poses they determine.

use std::ops::ControlFlow;

use nalgebra::{Matrix3, Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{
    CenterDirection, Correspondences, EstimationOptions, RelativeRotation, RotationAveraging,
    SfmError, TwoViewEstimate, average_rotations, centers_from_directions, estimate_two_view,
    unreached_from_first,
};
use crate::geometry::{Intrinsics, Pose};
use crate::triangulation::Track;

/// One estimated edge of the viewing graph (`first < second`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairEdge {
    pub first: usize,
    pub second: usize,
    /// Indices of the tracks seen by both cameras, in the order of the estimate's inliers.
    pub tracks: Vec<usize>,
    /// Essential matrix and `cam_second_from_cam_first` pose.
    pub estimate: TwoViewEstimate,
}

/// A camera pair left out of the graph, and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SkippedPair {
    pub first: usize,
    pub second: usize,
    pub reason: String,
}

/// Estimates the relative pose of every pair of cameras sharing at least the solver's
/// sample size of tracks. Pair `(i, j)` draws from its own random stream
/// `(seed, i * cameras + j)`, so results do not depend on the order of evaluation.
///
/// `on_pair(first, second)` is told each pair once it is estimated or skipped.
///
/// # Errors
/// [`SfmError::Stopped`] when `on_pair` breaks (the remaining pairs are not estimated).
pub fn estimate_pairs(
    intrinsics: &[Intrinsics],
    tracks: &[Track],
    options: &EstimationOptions,
    seed: u64,
    on_pair: &mut dyn FnMut(usize, usize) -> ControlFlow<()>,
) -> Result<(Vec<PairEdge>, Vec<SkippedPair>), SfmError> {
    let cameras = intrinsics.len();
    let mut pixel_of: Vec<Vec<Option<Vector2<f64>>>> = vec![vec![None; tracks.len()]; cameras];
    for (t, track) in tracks.iter().enumerate() {
        for observation in &track.observations {
            if let Some(slot) = pixel_of.get_mut(observation.camera) {
                slot[t] = Some(observation.pixel);
            }
        }
    }
    let (mut edges, mut skipped) = (Vec::new(), Vec::new());
    for first in 0..cameras {
        for second in first + 1..cameras {
            let shared: Vec<usize> = (0..tracks.len())
                .filter(|&t| pixel_of[first][t].is_some() && pixel_of[second][t].is_some())
                .collect();
            let pixels = |camera: usize| -> Vec<Vector2<f64>> {
                shared.iter().filter_map(|&t| pixel_of[camera][t]).collect()
            };
            let needed = options.solver.sample_size();
            let result = if shared.len() < needed {
                Err(SfmError::TooFewSharedTracks {
                    first,
                    second,
                    needed,
                    got: shared.len(),
                })
            } else {
                Correspondences::new(
                    [intrinsics[first], intrinsics[second]],
                    pixels(first),
                    pixels(second),
                )
                .and_then(|correspondences| {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream((first * cameras + second) as u64);
                    estimate_two_view(&correspondences, options, &mut rng)
                })
            };
            match result {
                Ok(estimate) => edges.push(PairEdge {
                    first,
                    second,
                    tracks: shared,
                    estimate,
                }),
                Err(error) => skipped.push(SkippedPair {
                    first,
                    second,
                    reason: error.to_string(),
                }),
            }
            if on_pair(first, second).is_break() {
                return Err(SfmError::Stopped);
            }
        }
    }
    Ok((edges, skipped))
}

/// Global `cam_from_world` poses from the edges: camera 0 is `[I | 0]`.
///
/// # Method
/// Two cameras: `[I | 0]` and `[R | t]` of the single edge, `|t| = 1`. Three or more:
/// rotations by [`average_rotations`] (`R_ij` of each edge), then centres by
/// [`centers_from_directions`] with the world direction of each edge
/// `c_j - c_i ~ -R_j^T t_ij` (from `t_ij = t_j - R_ij t_i = -R_j (c_j - c_i)`).
///
/// # Errors
/// A camera not reached from camera 0, failed rotation averaging, undetermined centres.
pub fn global_poses(
    cameras: usize,
    edges: &[PairEdge],
    rotation_averaging: RotationAveraging,
) -> Result<Vec<Pose>, SfmError> {
    if cameras < 2 {
        return Err(SfmError::TooFewCameras { got: cameras });
    }
    let unreached = unreached_from_first(cameras, edges.iter().map(|e| (e.first, e.second)));
    if !unreached.is_empty() {
        return Err(SfmError::DisconnectedGraph { unreached });
    }
    if cameras == 2 {
        let pose = &edges[0].estimate.pose;
        return Ok(vec![
            Pose::identity(),
            Pose::new(pose.rotation, pose.translation),
        ]);
    }
    let relative: Vec<RelativeRotation> = edges
        .iter()
        .map(|e| RelativeRotation {
            first: e.first,
            second: e.second,
            rotation: e.estimate.pose.rotation,
        })
        .collect();
    let rotations: Vec<Matrix3<f64>> = average_rotations(cameras, &relative, rotation_averaging)?;
    let directions: Vec<CenterDirection> = edges
        .iter()
        .map(|e| CenterDirection {
            first: e.first,
            second: e.second,
            direction: -(rotations[e.second].transpose() * e.estimate.pose.translation),
        })
        .collect();
    let centers: Vec<Vector3<f64>> = centers_from_directions(cameras, &directions)?;
    Ok(rotations
        .into_iter()
        .zip(centers)
        .map(|(r, c)| Pose::from_center(r, c))
        .collect())
}
