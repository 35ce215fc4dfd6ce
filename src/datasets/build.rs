//! Builds a dataset's tracks and reference points from images and ground-truth cameras.

use std::path::Path;
use std::time::Instant;

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::Serialize;

use super::DatasetError;
use super::format::TrackRecord;
use crate::features::{
    Features, GrayImage, KeypointTrack, PairMatches, SiftOptions, TrackStats, build_tracks,
    extract_sift, fundamental_from_cameras, match_features,
};
use crate::geometry::{Camera, sampson_residual};
use crate::triangulation::{
    Method, Observation, Status, Track, TriangulationOptions, triangulate_tracks,
};

/// Settings of a build; every threshold is stated in the dataset's provenance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildOptions {
    /// Feature extraction.
    pub sift: SiftOptions,
    /// Lowe's ratio of the putative matches.
    pub ratio: f32,
    /// A match is kept when its ground-truth Sampson residual is at most this (pixels).
    pub sampson_threshold_px: f64,
    /// A track is kept when every observation reprojects within this of its reference
    /// point (pixels).
    pub reprojection_threshold_px: f64,
    /// Method of the reference points (over every view of a track).
    pub reference_method: Method,
    /// Pixels are rounded to this many decimals before the reference points are computed.
    pub pixel_decimals: i32,
}

/// One view to build from: its name, image file and ground-truth camera.
#[derive(Debug, Clone)]
pub struct BuildView<'a> {
    /// Name (`0001`).
    pub name: String,
    /// Image file.
    pub image: &'a Path,
    /// Ground-truth camera.
    pub camera: Camera,
}

/// What a build measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BuildReport {
    /// Per view: name, keypoints, seconds.
    pub views: Vec<ViewReport>,
    /// Per pair of views.
    pub pairs: Vec<PairReport>,
    /// Robust std of the signed Sampson residual of the verified matches of neighbouring
    /// views (`1.4826 * median |r|`), pixels.
    pub sampson_sigma_neighbours_px: f64,
    /// Connected components of the match graph.
    pub track_candidates: usize,
    /// Components with two keypoints in one view, dropped.
    pub tracks_inconsistent: usize,
    /// Tracks dropped by the reprojection rule (or not triangulated in front).
    pub tracks_reprojection_dropped: usize,
    /// Tracks kept.
    pub tracks: usize,
    /// `track_length_histogram[n]` = number of kept tracks seen in `n` views.
    pub track_length_histogram: Vec<usize>,
    /// Median and maximum reprojection error over every kept observation, pixels.
    pub reprojection_median_px: f64,
    pub reprojection_max_px: f64,
    /// Seconds spent extracting, matching, and in total.
    pub extraction_seconds: f64,
    pub matching_seconds: f64,
    pub total_seconds: f64,
}

/// Per-view figures of a build.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewReport {
    pub name: String,
    pub keypoints: usize,
    pub seconds: f64,
}

/// Per-pair figures of a build.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairReport {
    pub views: [usize; 2],
    /// Ratio-test and mutual matches.
    pub putative: usize,
    /// Matches within the Sampson threshold.
    pub verified: usize,
    /// Median `|r|` of the verified matches, pixels.
    pub median_sampson_px: f64,
    /// Kept tracks seen in both views.
    pub tracks: usize,
}

/// Extracts, matches, verifies, links and triangulates.
///
/// # Method
/// 1. SIFT per image ([`extract_sift`]), once per image.
/// 2. Every pair: ratio-test and mutual nearest-neighbour matches ([`match_features`]).
/// 3. Verification against the ground truth: `F` from the two cameras; a match is kept
///    when `|r| <= sampson_threshold_px`, `r` the signed Sampson residual.
/// 4. Tracks: union-find over the verified matches, a track with two keypoints in one
///    view dropped ([`build_tracks`]).
/// 5. Pixels rounded to `pixel_decimals`; reference point by `reference_method` over every
///    view of the track with the ground-truth cameras; the track is kept when the point is
///    in front of every camera with enough parallax (status `ok`) and every observation
///    reprojects within `reprojection_threshold_px`.
///
/// # Errors
/// Unreadable images, a failing detector, a method that cannot take a track's views.
pub fn build_dataset_tracks(
    views: &[BuildView<'_>],
    options: &BuildOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<(Vec<TrackRecord>, BuildReport), DatasetError> {
    let start = Instant::now();
    let (features, view_reports) = extract_views(views, options, progress)?;
    let extraction_seconds = start.elapsed().as_secs_f64();

    let t_match = Instant::now();
    let matched = match_pairs(views, &features, options, progress)?;
    let matching_seconds = t_match.elapsed().as_secs_f64();

    let (candidates, stats) = link_tracks(&features, &matched.pairs)?;
    let tracks = rounded_tracks(&features, &candidates, options.pixel_decimals);
    let kept = reference_points(views, &tracks, options)?;

    let mut pair_reports = matched.reports;
    for pair in &mut pair_reports {
        pair.tracks = tracks_seen_in_both(&kept.records, pair.views);
    }
    let reprojection_max_px = kept.reprojection_px.iter().copied().fold(0.0, f64::max);
    let report = BuildReport {
        views: view_reports,
        pairs: pair_reports,
        sampson_sigma_neighbours_px: 1.4826
            * median(
                matched
                    .neighbour_residuals
                    .iter()
                    .map(|r| r.abs())
                    .collect(),
            ),
        track_candidates: stats.components,
        tracks_inconsistent: stats.inconsistent,
        tracks_reprojection_dropped: candidates.len() - kept.records.len(),
        tracks: kept.records.len(),
        track_length_histogram: kept.length_histogram,
        reprojection_median_px: median(kept.reprojection_px),
        reprojection_max_px,
        extraction_seconds,
        matching_seconds,
        total_seconds: start.elapsed().as_secs_f64(),
    };
    Ok((kept.records, report))
}

/// Step 1: the SIFT features of every view, in view order, with what each took.
///
/// # Errors
/// An unreadable image or a failing detector ([`DatasetError::Io`] naming the image).
fn extract_views(
    views: &[BuildView<'_>],
    options: &BuildOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<(Vec<Features>, Vec<ViewReport>), DatasetError> {
    let mut features: Vec<Features> = Vec::with_capacity(views.len());
    let mut view_reports = Vec::with_capacity(views.len());
    for view in views {
        let t = Instant::now();
        let image = GrayImage::open(view.image).map_err(|e| io(view.image, e.to_string()))?;
        let found =
            extract_sift(&image, &options.sift).map_err(|e| io(view.image, e.to_string()))?;
        let seconds = t.elapsed().as_secs_f64();
        progress(&format!(
            "view {}: {} keypoints in {seconds:.1} s",
            view.name,
            found.len()
        ));
        view_reports.push(ViewReport {
            name: view.name.clone(),
            keypoints: found.len(),
            seconds,
        });
        features.push(found);
    }
    Ok((features, view_reports))
}

/// The verified matches of every pair of views, as `match_pairs` returns them.
#[derive(Debug)]
struct MatchedPairs {
    /// One per pair `a < b`, in the order `(0, 1), (0, 2), ..., (1, 2), ...`.
    pairs: Vec<PairMatches>,
    /// The same pairs' figures (their `tracks` still 0).
    reports: Vec<PairReport>,
    /// Signed Sampson residuals of the verified matches of neighbouring views (`b = a + 1`).
    neighbour_residuals: Vec<f64>,
}

/// Steps 2 and 3: every pair's putative matches, verified against its ground-truth
/// fundamental matrix.
///
/// # Errors
/// Two views with coincident camera centres (no fundamental matrix).
fn match_pairs(
    views: &[BuildView<'_>],
    features: &[Features],
    options: &BuildOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<MatchedPairs, DatasetError> {
    let mut matched = MatchedPairs {
        pairs: Vec::new(),
        reports: Vec::new(),
        neighbour_residuals: Vec::new(),
    };
    for a in 0..views.len() {
        for b in a + 1..views.len() {
            let putative = match_features(&features[a], &features[b], options.ratio);
            let fundamental = fundamental_from_cameras(&views[a].camera, &views[b].camera)
                .ok_or_else(|| DatasetError::Invalid {
                    dataset: "build".into(),
                    field: format!("views {a} and {b}"),
                    reason: "coincident camera centres".into(),
                })?;
            let (verified, residuals) = verify_matches(
                &fundamental,
                [&features[a], &features[b]],
                &putative,
                options.sampson_threshold_px,
            );
            if b == a + 1 {
                matched.neighbour_residuals.extend_from_slice(&residuals);
            }
            let median_sampson_px = median(residuals.iter().map(|r| r.abs()).collect());
            progress(&format!(
                "pair {}-{}: {} putative, {} verified, median |sampson| {median_sampson_px:.3} px",
                views[a].name,
                views[b].name,
                putative.len(),
                verified.len()
            ));
            matched.reports.push(PairReport {
                views: [a, b],
                putative: putative.len(),
                verified: verified.len(),
                median_sampson_px,
                tracks: 0,
            });
            matched.pairs.push(PairMatches {
                view_a: a,
                view_b: b,
                matches: verified,
            });
        }
    }
    Ok(matched)
}

/// Step 3 for one pair: the matches `(i, j)` (keypoint `i` of the first view, `j` of the
/// second) whose signed Sampson residual `r` under `fundamental` (first view to second)
/// has `|r| <= threshold_px`, in the given order, with their residuals.
fn verify_matches(
    fundamental: &Matrix3<f64>,
    [first, second]: [&Features; 2],
    putative: &[(usize, usize)],
    threshold_px: f64,
) -> (Vec<(usize, usize)>, Vec<f64>) {
    let mut verified = Vec::new();
    let mut residuals = Vec::new();
    for &(i, j) in putative {
        let r = sampson_residual(fundamental, first.positions[i], second.positions[j]);
        if r.abs() <= threshold_px {
            verified.push((i, j));
            residuals.push(r);
        }
    }
    (verified, residuals)
}

/// Step 4: the keypoint tracks of the verified matches, with the link statistics.
///
/// # Errors
/// Matches that name a keypoint a view does not have.
fn link_tracks(
    features: &[Features],
    pairs: &[PairMatches],
) -> Result<(Vec<KeypointTrack>, TrackStats), DatasetError> {
    let counts: Vec<usize> = features.iter().map(Features::len).collect();
    build_tracks(&counts, pairs).map_err(|e| DatasetError::Invalid {
        dataset: "build".into(),
        field: "tracks".into(),
        reason: e.to_string(),
    })
}

/// Step 5, first half: each keypoint track as observed pixels (view index and keypoint
/// position), rounded to `decimals` decimals.
fn rounded_tracks(
    features: &[Features],
    candidates: &[KeypointTrack],
    decimals: i32,
) -> Vec<Track> {
    let scale = 10f64.powi(decimals);
    let round = |x: f64| (x * scale).round() / scale;
    candidates
        .iter()
        .map(|c| Track {
            observations: c
                .observations
                .iter()
                .map(|&(view, k)| {
                    let [u, v] = features[view].positions[k];
                    Observation {
                        camera: view,
                        pixel: Vector2::new(round(u), round(v)),
                    }
                })
                .collect(),
        })
        .collect()
}

/// The tracks `reference_points` keeps, with the figures of their observations.
#[derive(Debug)]
struct KeptTracks {
    /// In the order of the given tracks.
    records: Vec<TrackRecord>,
    /// Reprojection error of every kept observation, pixels.
    reprojection_px: Vec<f64>,
    /// `length_histogram[n]`: kept tracks seen in `n` views.
    length_histogram: Vec<usize>,
}

/// Step 5, second half: each track's reference point by `options.reference_method` with
/// the ground-truth cameras, the track kept when the point has status `ok` and every
/// observation reprojects within `options.reprojection_threshold_px`.
///
/// # Errors
/// A track the method cannot triangulate at all (e.g. too many views for a two-view
/// method).
fn reference_points(
    views: &[BuildView<'_>],
    tracks: &[Track],
    options: &BuildOptions,
) -> Result<KeptTracks, DatasetError> {
    let cameras: Vec<Camera> = views.iter().map(|v| v.camera).collect();
    let results = triangulate_tracks(
        &cameras,
        tracks,
        options.reference_method,
        &TriangulationOptions::default(),
    );
    let mut kept = KeptTracks {
        records: Vec::new(),
        reprojection_px: Vec::new(),
        length_histogram: vec![0usize; views.len() + 1],
    };
    for (track, result) in tracks.iter().zip(results) {
        let result = result.map_err(|e| DatasetError::Invalid {
            dataset: "build".into(),
            field: "reference points".into(),
            reason: e.to_string(),
        })?;
        let Some(point) = result.position.filter(|_| result.status == Status::Ok) else {
            continue;
        };
        let errors: Option<Vec<f64>> = result
            .views
            .iter()
            .map(|v| v.reprojection_error_px)
            .collect();
        let Some(errors) = errors.filter(|e| {
            e.iter()
                .all(|x| x.is_finite() && *x <= options.reprojection_threshold_px)
        }) else {
            continue;
        };
        kept.reprojection_px.extend_from_slice(&errors);
        kept.length_histogram[track.observations.len()] += 1;
        kept.records.push(record(&point, track));
    }
    Ok(kept)
}

/// Kept tracks seen in both views `[a, b]`.
fn tracks_seen_in_both(records: &[TrackRecord], [a, b]: [usize; 2]) -> usize {
    records
        .iter()
        .filter(|t| {
            t.observations.iter().any(|o| o.0 == a) && t.observations.iter().any(|o| o.0 == b)
        })
        .count()
}

/// The stored track; the point is rounded to 1e-6 (micrometres for a scene in metres).
fn record(point: &Vector3<f64>, track: &Track) -> TrackRecord {
    let round = |x: f64| (x * 1e6).round() / 1e6;
    TrackRecord {
        point: [round(point.x), round(point.y), round(point.z)],
        observations: track
            .observations
            .iter()
            .map(|o| (o.camera, o.pixel.x, o.pixel.y))
            .collect(),
    }
}

fn io(path: &Path, reason: String) -> DatasetError {
    DatasetError::Io {
        path: path.display().to_string(),
        reason,
    }
}

/// Median of a list (mean of the two middle values for an even count); `0` when empty.
fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}
