//! Subsets of a dataset's views and the random correspondences of one real-data run.

use nalgebra::Vector3;
use rand::Rng;

use super::{Dataset, DatasetError};
use crate::geometry::{Intrinsics, Pose};
use crate::triangulation::{Observation, Track};

/// Every `k`-subset of `0..n`, each sorted, in lexicographic order (36 pairs and 84 triples
/// of 9 views).
pub fn all_subsets(n: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut current = Vec::with_capacity(k);
    fn extend(
        start: usize,
        n: usize,
        k: usize,
        current: &mut Vec<usize>,
        out: &mut Vec<Vec<usize>>,
    ) {
        if current.len() == k {
            out.push(current.clone());
            return;
        }
        for i in start..n {
            if n - i < k - current.len() {
                break;
            }
            current.push(i);
            extend(i + 1, n, k, current, out);
            current.pop();
        }
    }
    if k > 0 {
        extend(0, n, k, &mut current, &mut out);
    }
    out
}

/// The input of one real-data run: some tracks seen in every view of a subset, re-indexed
/// to the subset's cameras, with their reference points and the ground-truth poses.
#[derive(Debug, Clone, PartialEq)]
pub struct SubsetSample {
    /// The subset's view indices in the dataset.
    pub views: Vec<usize>,
    /// The chosen tracks' indices in the dataset, in draw order.
    pub track_ids: Vec<usize>,
    /// Intrinsics of the subset's cameras (subset order).
    pub intrinsics: Vec<Intrinsics>,
    /// Ground-truth `cam_from_world` poses of the subset's cameras.
    pub cam_from_world: Vec<Pose>,
    /// The chosen tracks, observations indexing the subset's cameras (`0..views.len()`).
    pub tracks: Vec<Track>,
    /// Reference point of each chosen track.
    pub reference_points: Vec<Vector3<f64>>,
}

impl Dataset {
    /// Draws `correspondences` distinct tracks, uniformly among those seen in every view of
    /// `views`, and restricts them to those views.
    ///
    /// # Errors
    /// [`DatasetError::Invalid`] for a view out of range or repeated, fewer than two views,
    /// or fewer common tracks than `correspondences`.
    pub fn sample_subset(
        &self,
        views: &[usize],
        correspondences: usize,
        rng: &mut impl Rng,
    ) -> Result<SubsetSample, DatasetError> {
        let invalid = |reason: String| DatasetError::Invalid {
            dataset: self.info.id.clone(),
            field: "views".into(),
            reason,
        };
        if views.len() < 2 {
            return Err(invalid(format!(
                "need at least 2 views, got {}",
                views.len()
            )));
        }
        if let Some(v) = views.iter().find(|v| **v >= self.cameras.len()) {
            return Err(invalid(format!(
                "view {v} out of range (the dataset has {})",
                self.cameras.len()
            )));
        }
        let mut sorted = views.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        if sorted.len() != views.len() {
            return Err(invalid(format!("views {views:?} repeat a view")));
        }
        let common = self.tracks_seen_in_all(views);
        if common.len() < correspondences {
            return Err(invalid(format!(
                "views {views:?} share {} tracks, fewer than the {correspondences} asked for",
                common.len()
            )));
        }
        let track_ids: Vec<usize> = rand::seq::index::sample(rng, common.len(), correspondences)
            .into_iter()
            .map(|i| common[i])
            .collect();
        let tracks = track_ids
            .iter()
            .map(|&t| Track {
                observations: views
                    .iter()
                    .enumerate()
                    .filter_map(|(local, &view)| {
                        Some(Observation {
                            camera: local,
                            pixel: self.tracks[t].pixel_in(view)?,
                        })
                    })
                    .collect(),
            })
            .collect();
        Ok(SubsetSample {
            views: views.to_vec(),
            reference_points: track_ids.iter().map(|&t| self.tracks[t].point).collect(),
            track_ids,
            intrinsics: views
                .iter()
                .map(|&v| *self.cameras[v].intrinsics())
                .collect(),
            cam_from_world: views
                .iter()
                .map(|&v| *self.cameras[v].cam_from_world())
                .collect(),
            tracks,
        })
    }
}

impl Dataset {
    /// The same dataset with every reference point recomputed by `method` from the stored
    /// pixels and the ground-truth cameras (for checking that a result does not hinge on the
    /// reference method).
    ///
    /// # Errors
    /// [`DatasetError::Invalid`] naming the first track `method` cannot triangulate in front
    /// of every camera.
    pub fn with_reference_method(
        &self,
        method: crate::triangulation::Method,
    ) -> Result<Dataset, DatasetError> {
        use crate::triangulation::{TriangulationOptions, triangulate_tracks};
        let tracks: Vec<Track> = self
            .tracks
            .iter()
            .map(|t| Track {
                observations: t
                    .observations
                    .iter()
                    .map(|&(camera, pixel)| Observation { camera, pixel })
                    .collect(),
            })
            .collect();
        let results = triangulate_tracks(
            &self.cameras,
            &tracks,
            method,
            &TriangulationOptions::default(),
        );
        let mut out = self.clone();
        for (i, (track, result)) in out.tracks.iter_mut().zip(results).enumerate() {
            let invalid = |reason: String| DatasetError::Invalid {
                dataset: self.info.id.clone(),
                field: format!("tracks/{i}"),
                reason,
            };
            let result = result.map_err(|e| invalid(e.to_string()))?;
            let in_front = result.views.iter().all(|v| v.depth > 0.0);
            match result.position {
                Some(point) if in_front => track.point = point,
                _ => {
                    return Err(invalid(format!(
                        "method {method} gives no point in front of every camera ({:?})",
                        result.status
                    )));
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::datasets::{FOUNTAIN_P11_ID, bundled};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn subsets_of_nine_views_are_the_36_pairs_and_84_triples() {
        let pairs = all_subsets(9, 2);
        let triples = all_subsets(9, 3);
        assert_eq!((pairs.len(), triples.len()), (36, 84));
        assert_eq!(pairs[0], vec![0, 1]);
        assert_eq!(triples.last().unwrap(), &vec![6, 7, 8]);
        assert!(triples.windows(2).all(|w| w[0] < w[1]));
        assert!(all_subsets(3, 0).is_empty() && all_subsets(2, 3).is_empty());
    }

    #[test]
    fn a_sample_holds_distinct_common_tracks_restricted_to_the_subset() {
        let dataset = bundled(FOUNTAIN_P11_ID).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let sample = dataset.sample_subset(&[0, 4, 8], 20, &mut rng).unwrap();
        assert_eq!(sample.tracks.len(), 20);
        let mut ids = sample.track_ids.clone();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), 20, "tracks drawn twice");
        for (track, &id) in sample.tracks.iter().zip(&sample.track_ids) {
            let cameras: Vec<usize> = track.observations.iter().map(|o| o.camera).collect();
            assert_eq!(cameras, vec![0, 1, 2]);
            for (o, &view) in track.observations.iter().zip(&sample.views) {
                assert_eq!(Some(o.pixel), dataset.tracks[id].pixel_in(view));
            }
        }
        let again = dataset
            .sample_subset(&[0, 4, 8], 20, &mut ChaCha8Rng::seed_from_u64(3))
            .unwrap();
        assert_eq!(again, sample, "same seed, same draw");
    }

    /// The stored method reproduces the stored points (up to their 1e-6 rounding); another
    /// method moves them, but little: a 0.25 px residual at f = 2760 px and 10 m depth is
    /// about 1 mm across the ray, and parallax above 10 degrees stretches it less than 6x
    /// along it, so a median shift above 5 cm would mean a broken recomputation.
    #[test]
    fn reference_points_can_be_recomputed_with_another_method() {
        use crate::triangulation::Method;
        let dataset = bundled(FOUNTAIN_P11_ID).unwrap();
        let stored: Method = dataset
            .info
            .provenance
            .reference_points
            .split_whitespace()
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        let same = dataset.with_reference_method(stored).unwrap();
        let worst_same = same
            .tracks
            .iter()
            .zip(&dataset.tracks)
            .map(|(a, b)| (a.point - b.point).norm())
            .fold(0.0, f64::max);
        // Stored points are rounded to 1e-6.
        assert!(
            worst_same < 1e-5,
            "stored method moved a point by {worst_same}"
        );
        let other = if stored == Method::Midpoint {
            Method::L2
        } else {
            Method::Midpoint
        };
        let moved = dataset.with_reference_method(other).unwrap();
        let mut shifts: Vec<f64> = moved
            .tracks
            .iter()
            .zip(&dataset.tracks)
            .map(|(a, b)| (a.point - b.point).norm())
            .collect();
        shifts.sort_by(f64::total_cmp);
        assert!(shifts[shifts.len() / 2] > 0.0 && shifts[shifts.len() / 2] < 0.05);
    }

    #[test]
    fn bad_subsets_are_rejected_with_the_reason() {
        let dataset = bundled(FOUNTAIN_P11_ID).unwrap();
        let rng = ChaCha8Rng::seed_from_u64(0);
        let err = |views: &[usize], n| {
            dataset
                .sample_subset(views, n, &mut rng.clone())
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            err(&[0], 20),
            "dataset fountain-p11: views: need at least 2 views, got 1"
        );
        assert_eq!(
            err(&[0, 9], 20),
            "dataset fountain-p11: views: view 9 out of range (the dataset has 9)"
        );
        assert_eq!(
            err(&[1, 1], 20),
            "dataset fountain-p11: views: views [1, 1] repeat a view"
        );
        assert!(err(&[0, 8], 100_000).contains("fewer than the 100000 asked for"));
    }
}
