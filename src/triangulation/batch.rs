use nalgebra::{Matrix2, Matrix6, Vector2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    Estimate, Method, Midpoint, PointColumns, PointResult, TriangulationError,
    TriangulationOptions, View, triangulate_point,
};
use crate::geometry::Camera;

/// Below this many tracks a batch runs on the calling thread (rayon's overhead would
/// dominate); above it, on rayon's pool.
pub const PARALLEL_THRESHOLD: usize = 512;

/// A pixel observation of a track in one camera of a camera set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Index into the camera set.
    pub camera: usize,
    pub pixel: Vector2<f64>,
}

/// All observations of one 3D point, in any subset of the cameras.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Track {
    pub observations: Vec<Observation>,
}

/// Triangulates every track against one camera set; results are in input order.
///
/// Runs in parallel (rayon) above [`PARALLEL_THRESHOLD`] tracks.
pub fn triangulate_tracks(
    cameras: &[Camera],
    tracks: &[Track],
    method: Method,
    options: &TriangulationOptions,
) -> Vec<Result<PointResult, TriangulationError>> {
    map_tracks(cameras, tracks, None, |views| {
        triangulate_point(method, views, options)
    })
}

/// [`triangulate_tracks`] for callers that need every track to succeed: the point results,
/// or the first track (in input order) with an input error and that error. Below
/// [`PARALLEL_THRESHOLD`] tracks it stops at that track, and the results are written once
/// (no `Result` per point to unwrap).
pub fn try_triangulate_tracks(
    cameras: &[Camera],
    tracks: &[Track],
    method: Method,
    options: &TriangulationOptions,
) -> Result<Vec<PointResult>, (usize, TriangulationError)> {
    if tracks.len() >= PARALLEL_THRESHOLD {
        return triangulate_tracks(cameras, tracks, method, options)
            .into_iter()
            .enumerate()
            .map(|(track, result)| result.map_err(|error| (track, error)))
            .collect();
    }
    let mut views = Vec::new();
    let mut points = Vec::with_capacity(tracks.len());
    for (index, track) in tracks.iter().enumerate() {
        let point = collect_views(cameras, track, &mut views)
            .and_then(|()| triangulate_point(method, &views, options))
            .map_err(|error| (index, error))?;
        points.push(point);
    }
    Ok(points)
}

/// The uncertainties of a batch (see [`View`] for the conventions and defaults).
#[derive(Debug, Clone, Copy, Default)]
pub struct BatchUncertainty<'a> {
    /// One per camera of the set; a missing entry or `None` is an exact pose.
    pub pose_covariances: &'a [Option<Matrix6<f64>>],
    /// One list per track with one entry per observation (px^2); a missing entry or
    /// `None` is the default 1 px isotropic.
    pub pixel_covariances: &'a [Vec<Option<Matrix2<f64>>>],
}

impl BatchUncertainty<'_> {
    /// Every pose exact and every pixel at the default: attaching it changes no view.
    pub fn is_empty(&self) -> bool {
        self.pose_covariances.iter().all(Option::is_none) && self.pixel_covariances.is_empty()
    }
}

/// [`triangulate_tracks`] with the cameras' pose covariances and the observations' pixel
/// covariances attached to the views (used by the `uncertainty` method and by
/// `options.covariance`).
pub fn triangulate_tracks_with_uncertainty(
    cameras: &[Camera],
    tracks: &[Track],
    uncertainty: &BatchUncertainty<'_>,
    method: Method,
    options: &TriangulationOptions,
) -> Vec<Result<PointResult, TriangulationError>> {
    map_tracks(cameras, tracks, Some(uncertainty), |views| {
        triangulate_point(method, views, options)
    })
}

/// [`triangulate_tracks_with_uncertainty`] appended to `columns`, for callers that need
/// every track to succeed: the points with their diagnostics, or the first track (in input
/// order) with an input error and that error (`columns` then holds an unspecified part of
/// the batch).
///
/// Above [`PARALLEL_THRESHOLD`] tracks, runs of half that many are triangulated on rayon's
/// pool into columns of their own, then appended in order: a run's results stay in its
/// worker's cache and no vector per point is built.
pub fn try_triangulate_tracks_into_columns(
    cameras: &[Camera],
    tracks: &[Track],
    uncertainty: &BatchUncertainty<'_>,
    method: Method,
    options: &TriangulationOptions,
    columns: &mut PointColumns,
) -> Result<(), (usize, TriangulationError)> {
    let attach = !uncertainty.is_empty();
    let run = |first: usize, run: &[Track], columns: &mut PointColumns| {
        let mut views = Vec::new();
        for (k, track) in run.iter().enumerate() {
            let index = first + k;
            collect_views(cameras, track, &mut views)
                .and_then(|()| {
                    if attach {
                        attach_uncertainty(uncertainty, index, track, &mut views);
                    }
                    columns.push_triangulated(method, &views, options)
                })
                .map_err(|error| (index, error))?;
        }
        Ok(())
    };
    if tracks.len() < PARALLEL_THRESHOLD {
        return run(0, tracks, columns);
    }
    let size = PARALLEL_THRESHOLD / 2;
    let parts: Vec<_> = tracks
        .par_chunks(size)
        .enumerate()
        .map(|(i, chunk)| {
            let views = chunk[0].observations.len();
            let mut part = PointColumns::with_capacity(chunk.len(), views);
            run(i * size, chunk, &mut part).map(|()| part)
        })
        .collect();
    for part in parts {
        columns.append(&part?);
    }
    Ok(())
}

/// Like [`triangulate_tracks`] but without the per-point diagnostics: the method's
/// [`Estimate`] (position and convergence) or its error, in input order.
///
/// The lean path for large batches: parallel rays and degenerate geometry stay errors
/// ([`TriangulationError::ParallelRays`], [`TriangulationError::Degenerate`]) instead of
/// becoming a [`super::Status`], and nothing is allocated per point. Two-view tracks with
/// [`Method::Midpoint`] go straight from the cameras to the closed form, without views
/// (same result, bit for bit).
pub fn triangulate_positions(
    cameras: &[Camera],
    tracks: &[Track],
    method: Method,
    options: &TriangulationOptions,
) -> Vec<Result<Estimate, TriangulationError>> {
    let pair = method == Method::Midpoint;
    map_each(tracks, |views, (_, track)| {
        match track.observations.as_slice() {
            [o0, o1] if pair => Midpoint::triangulate_pair(
                (camera(cameras, 0, o0)?, &o0.pixel),
                (camera(cameras, 1, o1)?, &o1.pixel),
            ),
            _ => {
                collect_views(cameras, track, views)?;
                method.triangulate(views, options)
            }
        }
    })
}

/// Applies `solve` to the views of every track, in input order (see [`map_each`]).
fn map_tracks<'c, T: Send>(
    cameras: &'c [Camera],
    tracks: &[Track],
    uncertainty: Option<&BatchUncertainty<'_>>,
    solve: impl Fn(&[View<'c>]) -> Result<T, TriangulationError> + Sync,
) -> Vec<Result<T, TriangulationError>> {
    map_each(tracks, |views, (index, track)| {
        collect_views(cameras, track, views)?;
        if let Some(uncertainty) = uncertainty {
            attach_uncertainty(uncertainty, index, track, views);
        }
        solve(views)
    })
}

/// Applies `one` to every `(index, track)`, in input order, with a buffer reused per
/// worker: on the calling thread below [`PARALLEL_THRESHOLD`] tracks, on rayon's pool above.
pub(crate) fn map_each<B: Default + Send, T: Send>(
    tracks: &[Track],
    one: impl Fn(&mut B, (usize, &Track)) -> T + Sync + Send,
) -> Vec<T> {
    if tracks.len() < PARALLEL_THRESHOLD {
        let mut buffer = B::default();
        tracks
            .iter()
            .enumerate()
            .map(|entry| one(&mut buffer, entry))
            .collect()
    } else {
        tracks
            .par_iter()
            .enumerate()
            .map_init(B::default, one)
            .collect()
    }
}

/// Sets the pose and pixel covariances of track `index`'s views.
pub(crate) fn attach_uncertainty(
    uncertainty: &BatchUncertainty<'_>,
    index: usize,
    track: &Track,
    views: &mut [View<'_>],
) {
    let pixels = uncertainty.pixel_covariances.get(index);
    for (j, (view, observation)) in views.iter_mut().zip(&track.observations).enumerate() {
        view.pose_covariance = uncertainty
            .pose_covariances
            .get(observation.camera)
            .copied()
            .flatten();
        view.pixel_covariance = pixels.and_then(|p| p.get(j)).copied().flatten();
    }
}

/// Fills `views` with the observations of `track`, checking the camera indices.
fn collect_views<'c>(
    cameras: &'c [Camera],
    track: &Track,
    views: &mut Vec<View<'c>>,
) -> Result<(), TriangulationError> {
    // A view has room for its covariances (about 360 bytes): the views of the last track
    // are rewritten in place (camera, pixel, no covariance) rather than copied in anew.
    views.truncate(track.observations.len());
    for (view, observation) in track.observations.iter().enumerate() {
        let camera = camera(cameras, view, observation)?;
        match views.get_mut(view) {
            Some(slot) => {
                slot.camera = camera;
                slot.pixel = observation.pixel;
                slot.pixel_covariance = None;
                slot.pose_covariance = None;
            }
            None => views.push(View::new(camera, observation.pixel)),
        }
    }
    Ok(())
}

/// The camera of observation number `view`, or [`TriangulationError::UnknownCamera`].
fn camera<'c>(
    cameras: &'c [Camera],
    view: usize,
    observation: &Observation,
) -> Result<&'c Camera, TriangulationError> {
    cameras
        .get(observation.camera)
        .ok_or(TriangulationError::UnknownCamera {
            view,
            camera: observation.camera,
            cameras: cameras.len(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Intrinsics, Pose};
    use crate::triangulation::Status;
    use crate::triangulation::triangulator::checked_estimate;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn parallel_and_sequential_batches_agree_and_keep_input_order() {
        let k = Intrinsics::new(100.0, 100.0, 50.0, 50.0);
        let cameras: Vec<Camera> = (0..3)
            .map(|i| {
                Camera::new(
                    k,
                    Pose::from_center(Matrix3::identity(), Vector3::new(i as f64, 0.0, 0.0)),
                )
                .unwrap()
            })
            .collect();
        let tracks: Vec<Track> = (0..2 * PARALLEL_THRESHOLD)
            .map(|i| {
                let point = Vector3::new(0.001 * i as f64, 0.5, 5.0);
                let observations = (0..=(i % 2 + 1))
                    .map(|c| Observation {
                        camera: c,
                        pixel: cameras[c].project(&point).unwrap(),
                    })
                    .collect();
                Track { observations }
            })
            .collect();
        let options = TriangulationOptions::default();
        let all = triangulate_tracks(&cameras, &tracks, Method::Midpoint, &options);
        let first = triangulate_tracks(&cameras, &tracks[..10], Method::Midpoint, &options);
        assert_eq!(&all[..10], &first[..]);
        let positions = triangulate_positions(&cameras, &tracks, Method::Midpoint, &options);
        for (lean, full) in positions.iter().zip(&all) {
            assert_eq!(
                lean.as_ref().unwrap().point,
                full.as_ref().unwrap().position.unwrap()
            );
        }
        for (i, result) in all.iter().enumerate() {
            let position = result.as_ref().unwrap().position.unwrap();
            assert!((position.x - 0.001 * i as f64).abs() < 1e-9);
        }
        let bad = Track {
            observations: vec![Observation {
                camera: 7,
                pixel: Vector2::zeros(),
            }],
        };
        let result = triangulate_tracks(
            &cameras,
            std::slice::from_ref(&bad),
            Method::Midpoint,
            &options,
        );
        let unknown = TriangulationError::UnknownCamera {
            view: 0,
            camera: 7,
            cameras: 3,
        };
        assert_eq!(result[0], Err(unknown.clone()));

        // The fallible batch: the same results when every track succeeds, on both paths, and
        // the first failing track otherwise.
        for count in [10, tracks.len()] {
            let points =
                try_triangulate_tracks(&cameras, &tracks[..count], Method::Midpoint, &options);
            let expected: Vec<PointResult> =
                all[..count].iter().map(|r| r.clone().unwrap()).collect();
            assert_eq!(points, Ok(expected));
            let mut broken = tracks[..count].to_vec();
            broken[3] = bad.clone();
            broken[count - 1] = Track::default();
            let error = try_triangulate_tracks(&cameras, &broken, Method::Midpoint, &options);
            assert_eq!(error, Err((3, unknown.clone())), "{count} tracks");
        }
    }

    #[test]
    fn columns_hold_what_the_per_point_results_hold_and_the_first_failing_track() {
        let k = Intrinsics::new(100.0, 100.0, 50.0, 50.0);
        let cameras: Vec<Camera> = [0.0, 1.0, 1.0, 2.5]
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let center = Vector3::new(x, 0.1 * i as f64, 0.0);
                Camera::new(k, Pose::from_center(Matrix3::identity(), center)).unwrap()
            })
            .collect();
        // Points with pixel noise in two to four views, some behind the cameras, and last
        // one seen twice along the same ray.
        let tracks: Vec<Track> = (0..3 * PARALLEL_THRESHOLD + 7)
            .map(|i| {
                let depth = if i % 97 == 5 {
                    -4.0
                } else {
                    4.0 + (i % 11) as f64
                };
                let point = Vector3::new(0.01 * (i % 50) as f64, 0.3, depth);
                let views = 2 + i % 3;
                let observations = (0..views)
                    .map(|c| {
                        let in_cam = cameras[c].point_in_cam(&point);
                        let mut pixel = cameras[c].intrinsics().project(&in_cam);
                        pixel.x += 0.3 * ((i * 7 + c) % 5) as f64 - 0.6;
                        Observation { camera: c, pixel }
                    })
                    .collect();
                Track { observations }
            })
            .chain(std::iter::once(Track {
                observations: vec![
                    Observation {
                        camera: 0,
                        pixel: Vector2::new(50.0, 50.0),
                    },
                    Observation {
                        camera: 0,
                        pixel: Vector2::new(50.0, 50.0),
                    },
                ],
            }))
            .collect();
        let poses: Vec<Option<Matrix6<f64>>> = (0..cameras.len())
            .map(|c| (c % 2 == 1).then(|| Matrix6::identity() * 1e-6))
            .collect();
        let pixels: Vec<Vec<Option<Matrix2<f64>>>> = tracks
            .iter()
            .enumerate()
            .map(|(i, track)| {
                (0..track.observations.len())
                    .map(|j| ((i + j) % 3 == 0).then(|| Matrix2::identity() * 0.25))
                    .collect()
            })
            .collect();
        let given = BatchUncertainty {
            pose_covariances: &poses,
            pixel_covariances: &pixels,
        };
        let none = BatchUncertainty::default();
        for (method, covariance, uncertainty) in [
            (Method::Midpoint, false, &none),
            (Method::Midpoint, true, &none),
            (Method::L2, false, &none),
            (Method::Dlt, true, &none),
            (Method::Uncertainty, true, &given),
            (Method::Midpoint, true, &given),
        ] {
            let options = TriangulationOptions {
                covariance,
                ..TriangulationOptions::default()
            };
            for count in [40, tracks.len()] {
                let batch = &tracks[..count];
                let expected: PointColumns = triangulate_tracks_with_uncertainty(
                    &cameras,
                    batch,
                    uncertainty,
                    method,
                    &options,
                )
                .into_iter()
                .map(Result::unwrap)
                .collect();
                let mut columns = PointColumns::default();
                try_triangulate_tracks_into_columns(
                    &cameras,
                    batch,
                    uncertainty,
                    method,
                    &options,
                    &mut columns,
                )
                .unwrap();
                assert_eq!(columns, expected, "{method:?}, {count} tracks");
                assert!(columns.statuses.contains(&Status::Ok));
                if count == tracks.len() {
                    assert_eq!(columns.positions.last(), Some(&None), "coincident rays");
                    assert!(columns.statuses.contains(&Status::BehindCamera));
                }

                let mut broken = batch.to_vec();
                let bad = Track {
                    observations: vec![
                        Observation {
                            camera: 9,
                            pixel: Vector2::zeros(),
                        };
                        2
                    ],
                };
                broken[count / 2 + 1] = bad.clone();
                broken[count - 1] = bad;
                let error = try_triangulate_tracks_into_columns(
                    &cameras,
                    &broken,
                    uncertainty,
                    method,
                    &options,
                    &mut PointColumns::default(),
                )
                .unwrap_err();
                assert_eq!(error.0, count / 2 + 1, "{method:?}, {count} tracks");
            }
        }
    }

    #[test]
    fn lean_two_view_midpoint_matches_the_generic_checked_path_including_failures() {
        let k = Intrinsics::new(100.0, 100.0, 50.0, 50.0);
        let at = |x: f64| {
            Camera::new(
                k,
                Pose::from_center(Matrix3::identity(), Vector3::new(x, 0.0, 0.0)),
            )
            .unwrap()
        };
        let cameras = [at(0.0), at(0.0), at(1.0)];
        let track = |a: usize, pa: Vector2<f64>, b: usize, pb: Vector2<f64>| Track {
            observations: vec![
                Observation {
                    camera: a,
                    pixel: pa,
                },
                Observation {
                    camera: b,
                    pixel: pb,
                },
            ],
        };
        let (centre, left) = (Vector2::new(50.0, 50.0), Vector2::new(40.0, 50.0));
        let tracks = [
            track(0, centre, 2, left),
            track(0, centre, 1, left),
            track(0, centre, 2, centre),
            track(0, Vector2::new(f64::NAN, 0.0), 2, left),
            track(0, centre, 2, Vector2::new(0.0, f64::INFINITY)),
            track(0, centre, 9, left),
        ];
        let options = TriangulationOptions::default();
        let lean = triangulate_positions(&cameras, &tracks, Method::Midpoint, &options);
        let mut views = Vec::new();
        for (track, lean) in tracks.iter().zip(&lean) {
            let full = collect_views(&cameras, track, &mut views)
                .and_then(|()| checked_estimate(&Midpoint, &views));
            assert_eq!(lean, &full);
        }
        assert!((lean[0].as_ref().unwrap().point - Vector3::new(0.0, 0.0, 10.0)).norm() < 1e-12);
        assert!(matches!(
            lean[1],
            Err(TriangulationError::Degenerate { .. })
        ));
        assert_eq!(lean[2], Err(TriangulationError::ParallelRays));
        assert_eq!(lean[3], Err(TriangulationError::NonFiniteInput { view: 0 }));
        assert_eq!(lean[4], Err(TriangulationError::NonFiniteInput { view: 1 }));
        assert!(matches!(
            lean[5],
            Err(TriangulationError::UnknownCamera { view: 1, .. })
        ));
    }
}
