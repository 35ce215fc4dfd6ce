//! The bundled Fountain-P11 files: they parse, their tracks are consistent with the
//! ground-truth cameras, and they agree with the source data in `../shared/data` (or
//! `$TRILAB_SHARED_DATA`). Without the source data that comparison fails, unless
//! `TRILAB_SKIP_SHARED_DATA_TESTS=1` opts out of it.

use std::path::PathBuf;

use trilab::datasets::{FOUNTAIN_P11_ID, FOUNTAIN_P11_VIEWS, bundled, bundled_ids, fountain};
use trilab::geometry::rotation::angle_between;

/// The build rule: every kept observation reprojects within this of its reference point.
const REPROJECTION_THRESHOLD_PX: f64 = 2.0;

/// The real experiment draws this many correspondences per subset of views.
const CORRESPONDENCES_PER_RUN: usize = 20;

/// Opts out of the comparison with the source data, for a checkout without it.
const SKIP_VAR: &str = "TRILAB_SKIP_SHARED_DATA_TESTS";

/// The source Fountain-P11 folder, `fountain-P11` in `$TRILAB_SHARED_DATA` or else in
/// `../shared/data`; `None` when opted out. Panics naming the missing folder otherwise.
fn shared_fountain() -> Option<PathBuf> {
    let dir = std::env::var_os("TRILAB_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data")))
        .join("fountain-P11");
    let cameras = dir.join("gt_dense_cameras");
    if cameras.is_dir() {
        return Some(dir);
    }
    if std::env::var(SKIP_VAR).is_ok_and(|v| v == "1") {
        eprintln!("{SKIP_VAR}=1: not comparing with {}", cameras.display());
        return None;
    }
    panic!(
        "{} is missing: set TRILAB_SHARED_DATA to the folder holding fountain-P11 \
         (or set {SKIP_VAR}=1 to skip the comparison with the source data)",
        cameras.display()
    );
}

#[test]
fn fountain_p11_is_bundled_with_nine_views() {
    assert!(bundled_ids().contains(&FOUNTAIN_P11_ID));
    let dataset = bundled(FOUNTAIN_P11_ID).unwrap();
    let names: Vec<&str> = dataset.info.views.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, FOUNTAIN_P11_VIEWS);
    assert_eq!(dataset.info.image_size, [3072, 2048]);
    assert!(!dataset.info.citation.is_empty() && dataset.info.citation.contains("Strecha"));
    assert!(bundled("nope").is_err());
}

#[test]
fn every_observation_reprojects_within_the_build_threshold() {
    let dataset = bundled(FOUNTAIN_P11_ID).unwrap();
    assert!(!dataset.tracks.is_empty());
    for (t, track) in dataset.tracks.iter().enumerate() {
        for (view, pixel) in &track.observations {
            let camera = &dataset.cameras[*view];
            let projected = camera
                .project(&track.point)
                .unwrap_or_else(|| panic!("track {t} behind view {view}"));
            let error = (projected - pixel).norm();
            // The stored point is rounded to 1e-6 m; at 2760 px focal and >= 4 m depth that
            // moves its image by < 1e-3 px.
            assert!(
                error <= REPROJECTION_THRESHOLD_PX + 1e-3,
                "track {t} view {view}: {error} px"
            );
        }
    }
}

#[test]
fn every_pair_and_triple_of_views_has_enough_common_tracks_for_a_run() {
    let dataset = bundled(FOUNTAIN_P11_ID).unwrap();
    let n = dataset.cameras.len();
    let mut subsets: Vec<Vec<usize>> = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            subsets.push(vec![a, b]);
            subsets.extend((b + 1..n).map(|c| vec![a, b, c]));
        }
    }
    assert_eq!(subsets.len(), 36 + 84);
    for views in subsets {
        let common = dataset.tracks_seen_in_all(&views).len();
        assert!(
            common >= CORRESPONDENCES_PER_RUN,
            "views {views:?} share {common} tracks"
        );
    }
}

#[test]
fn bundled_cameras_equal_the_source_camera_files() {
    let Some(dir) = shared_fountain() else {
        return;
    };
    let dataset = bundled(FOUNTAIN_P11_ID).unwrap();
    for (name, camera) in FOUNTAIN_P11_VIEWS.iter().zip(&dataset.cameras) {
        let source = fountain::read_camera(&dir.join("gt_dense_cameras"), name).unwrap();
        let k_error = (source.camera.intrinsics().matrix() - camera.intrinsics().matrix()).norm();
        let r_error = angle_between(
            &source.camera.cam_from_world().rotation,
            &camera.cam_from_world().rotation,
        );
        let c_error = (source.camera.center() - camera.center()).norm();
        assert!(
            k_error < 1e-9 && r_error < 1e-12 && c_error < 1e-9,
            "view {name}"
        );
        assert_eq!([source.width, source.height], dataset.info.image_size);
    }
}
