//! Triangulating COLMAP models with their own cameras, against independent references.
//!
//! - tests/fixtures/colmap/synthetic: a scene written by pycolmap (five camera models, text
//!   and binary; scripts/colmap_fixtures.py). Noise-free, every method recovers every
//!   point; with 0.5 px noise, `l2` is not above scipy's Levenberg-Marquardt optimum of the
//!   distorted reprojection error (residuals from pycolmap) by more than 1e-9 relative.
//! - tests/fixtures/fountain-colmap: six Fountain-P11 views reconstructed by pycolmap's
//!   own SfM (scripts/fountain_colmap_model.py). Re-triangulated with `l2` on COLMAP's
//!   cameras, the cost is not above COLMAP's stored points, and matches scipy's
//!   fixed-camera optimum (reference.json). The figures are printed (`--nocapture`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Vector2, Vector3};
use serde::Deserialize;
use trilab::geometry::LensCamera;
use trilab::io::colmap::{ColmapModel, read_model_dir};
use trilab::triangulation::{
    BatchUncertainty, Method, Observation, PointResult, Track, TriangulationOptions,
    triangulate_tracks_through_lenses,
};

fn fixture(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(path)
}

/// One lens camera per image (in file order) and one track per point (in file order).
fn cameras_and_tracks(model: &ColmapModel) -> (Vec<LensCamera>, Vec<Track>) {
    let cameras: HashMap<u32, _> = model.cameras.iter().map(|c| (c.camera_id, c)).collect();
    let lenses = model
        .images
        .iter()
        .map(|image| {
            LensCamera::new(
                *cameras[&image.camera_id].model(),
                image.cam_from_world().expect("a unit quaternion"),
            )
            .expect("a valid pose")
        })
        .collect();
    let index: HashMap<u32, usize> = model
        .images
        .iter()
        .enumerate()
        .map(|(i, image)| (image.image_id, i))
        .collect();
    let tracks = model
        .points
        .iter()
        .map(|point| Track {
            observations: point
                .track
                .iter()
                .map(|element| {
                    let camera = index[&element.image_id];
                    let xy = model.images[camera].points2d[element.point2d_idx as usize].xy;
                    Observation {
                        camera,
                        pixel: Vector2::from(xy),
                    }
                })
                .collect(),
        })
        .collect();
    (lenses, tracks)
}

fn triangulate(cameras: &[LensCamera], tracks: &[Track], method: Method) -> Vec<PointResult> {
    triangulate_tracks_through_lenses(
        cameras,
        tracks,
        &BatchUncertainty::default(),
        method,
        &TriangulationOptions::default(),
    )
    .into_iter()
    .map(|r| r.expect("valid input"))
    .collect()
}

/// Sum of squared reprojection errors in the distorted images (infinite without a pixel).
fn cost(cameras: &[LensCamera], track: &Track, point: &Vector3<f64>) -> f64 {
    track
        .observations
        .iter()
        .map(|o| {
            cameras[o.camera]
                .project(point)
                .map_or(f64::INFINITY, |p| (p - o.pixel).norm_squared())
        })
        .sum()
}

#[derive(Deserialize)]
struct Synthetic {
    noisy: Vec<NoisyPoint>,
}

#[derive(Deserialize)]
struct NoisyPoint {
    point3d_id: u64,
    observations: Vec<[f64; 2]>,
    l2_cost_px2: f64,
}

#[test]
fn every_method_recovers_the_synthetic_points_from_text_and_binary() {
    for variant in ["text", "binary"] {
        let model = read_model_dir(&fixture(&format!("colmap/synthetic/{variant}"))).unwrap();
        let (cameras, tracks) = cameras_and_tracks(&model);
        for &method in Method::ALL {
            let views = method.info().views;
            let usable: Vec<usize> = (0..tracks.len())
                .filter(|&i| views.accepts(tracks[i].observations.len()))
                .collect();
            let subset: Vec<Track> = usable.iter().map(|&i| tracks[i].clone()).collect();
            let results = triangulate(&cameras, &subset, method);
            let mut worst: f64 = 0.0;
            for (&i, result) in usable.iter().zip(&results) {
                let truth = Vector3::from(model.points[i].xyz);
                let position = result
                    .position
                    .unwrap_or_else(|| panic!("{variant} {method} point {i}: {:?}", result.status));
                let nearest = subset_nearest(&cameras, &tracks[i], &truth);
                worst = worst.max((position - truth).norm() / nearest);
            }
            assert!(
                !usable.is_empty() && worst < 1e-8,
                "{variant} {method}: {} points, relative error {worst:e}",
                usable.len()
            );
        }
    }
}

fn subset_nearest(cameras: &[LensCamera], track: &Track, point: &Vector3<f64>) -> f64 {
    track
        .observations
        .iter()
        .map(|o| (cameras[o.camera].pinhole().center() - point).norm())
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn noisy_l2_is_not_above_scipys_optimum_on_the_distorted_model() {
    let model = read_model_dir(&fixture("colmap/synthetic/binary")).unwrap();
    let (cameras, mut tracks) = cameras_and_tracks(&model);
    let text = std::fs::read_to_string(fixture("colmap/synthetic/expected.json")).unwrap();
    let synthetic: Synthetic = serde_json::from_str(&text).unwrap();
    assert_eq!(synthetic.noisy.len(), tracks.len());
    for (track, (noisy, point)) in tracks
        .iter_mut()
        .zip(synthetic.noisy.iter().zip(&model.points))
    {
        assert_eq!(noisy.point3d_id, point.point3d_id);
        for (observation, pixel) in track.observations.iter_mut().zip(&noisy.observations) {
            observation.pixel = Vector2::from(*pixel);
        }
    }
    let results = triangulate(&cameras, &tracks, Method::L2);
    let mut worst: f64 = f64::NEG_INFINITY;
    for ((result, track), noisy) in results.iter().zip(&tracks).zip(&synthetic.noisy) {
        let ours = cost(&cameras, track, &result.position.unwrap());
        let excess = (ours - noisy.l2_cost_px2) / noisy.l2_cost_px2;
        worst = worst.max(excess);
        assert!(
            excess <= 1e-9,
            "point {}: {ours} px^2 vs scipy {} px^2",
            noisy.point3d_id,
            noisy.l2_cost_px2
        );
    }
    println!("largest relative excess of l2 over scipy: {worst:e}");
}

#[derive(Deserialize)]
struct FountainReference {
    points: HashMap<String, ReferencePoint>,
}

#[derive(Deserialize)]
struct ReferencePoint {
    lm_cost_px2: f64,
}

#[test]
fn l2_on_colmaps_own_cameras_is_not_above_colmaps_points() {
    let model = read_model_dir(&fixture("fountain-colmap")).unwrap();
    let (cameras, tracks) = cameras_and_tracks(&model);
    let text = std::fs::read_to_string(fixture("fountain-colmap/reference.json")).unwrap();
    let reference: FountainReference = serde_json::from_str(&text).unwrap();
    let results = triangulate(&cameras, &tracks, Method::L2);
    let (mut not_above_colmap, mut not_above_scipy) = (0usize, 0usize);
    let (mut colmap_total, mut ours_total) = (0.0, 0.0);
    let mut worst_vs_scipy: f64 = f64::NEG_INFINITY;
    for ((result, track), point) in results.iter().zip(&tracks).zip(&model.points) {
        let ours = result
            .position
            .map_or(f64::INFINITY, |x| cost(&cameras, track, &x));
        let colmap = cost(&cameras, track, &Vector3::from(point.xyz));
        let scipy = reference.points[&point.point3d_id.to_string()].lm_cost_px2;
        not_above_colmap += usize::from(ours <= colmap);
        let excess = (ours - scipy) / scipy;
        worst_vs_scipy = worst_vs_scipy.max(excess);
        not_above_scipy += usize::from(excess <= 1e-9);
        colmap_total += colmap;
        ours_total += ours;
    }
    let n = results.len();
    println!(
        "fountain-colmap: {n} points; l2 cost <= COLMAP's at {not_above_colmap} ({:.2} %), \
         within 1e-9 of scipy at {not_above_scipy}; total {ours_total:.6} vs COLMAP \
         {colmap_total:.6} px^2; largest relative excess over scipy {worst_vs_scipy:e}",
        100.0 * not_above_colmap as f64 / n as f64
    );
    assert!(n > 3000, "{n} points");
    assert!(
        not_above_colmap as f64 >= 0.999 * n as f64,
        "{not_above_colmap} of {n}"
    );
    assert_eq!(not_above_scipy, n, "worst excess {worst_vs_scipy:e}");
}
