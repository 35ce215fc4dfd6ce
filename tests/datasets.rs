//! The bundled scenes (Fountain-P11, Herz-Jesus-P8, castle-P19): they parse, hold the views
//! of their definition and the counts their build report states, their tracks are
//! consistent with the ground-truth cameras, and they agree with the source data in
//! `../shared/data` (or `$TRILAB_SHARED_DATA`): the camera files read have the SHA-256 of
//! the source's SHA256SUMS and give the bundled cameras. Without the source data those
//! comparisons fail, unless `TRILAB_SKIP_SHARED_DATA_TESTS=1` opts out of them.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde_json::Value;
use sha2::{Digest, Sha256};
use trilab::datasets::strecha_folder::{camera_path, read_camera};
use trilab::datasets::{
    CASTLE_P19_ID, Dataset, FOUNTAIN_P11_ID, FOUNTAIN_P11_VIEWS, HERZ_JESUS_P8_ID, bundled,
    bundled_ids, known_scene,
};
use trilab::experiments::{ExperimentSpec, preset, presets};
use trilab::geometry::rotation::angle_between;

/// The build rule: every kept observation reprojects within this of its reference point.
const REPROJECTION_THRESHOLD_PX: f64 = 2.0;

/// The stored point is rounded to 1e-6 m; at 2760 px focal length and >= 2 m depth that
/// moves its image by < 2e-3 px.
const POINT_ROUNDING_PX: f64 = 2e-3;

/// The real experiment draws this many correspondences per subset of views.
const CORRESPONDENCES_PER_RUN: usize = 20;

/// Opts out of the comparison with the source data, for a checkout without it.
const SKIP_VAR: &str = "TRILAB_SKIP_SHARED_DATA_TESTS";

/// Each bundled scene and the folder of its source in the shared data.
const SCENES: [(&str, &str); 3] = [
    (FOUNTAIN_P11_ID, "fountain-P11"),
    (HERZ_JESUS_P8_ID, "Herz-Jesus-P8"),
    (CASTLE_P19_ID, "castle-P19"),
];

/// The source folder of a scene, `FOLDER` in `$TRILAB_SHARED_DATA` or else in
/// `../shared/data`; `None` when opted out. Panics naming the missing folder otherwise.
fn shared_scene(folder: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("TRILAB_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data")))
        .join(folder);
    let sums = dir.join("SHA256SUMS");
    if dir.join("gt_dense_cameras").is_dir() && sums.is_file() {
        return Some(dir);
    }
    if std::env::var(SKIP_VAR).is_ok_and(|v| v == "1") {
        eprintln!("{SKIP_VAR}=1: not comparing with {}", dir.display());
        return None;
    }
    panic!(
        "{} (gt_dense_cameras/ and SHA256SUMS) is missing: set TRILAB_SHARED_DATA to the \
         folder holding {folder} (or set {SKIP_VAR}=1 to skip the comparison with the source \
         data)",
        dir.display()
    );
}

/// `SHA256SUMS` of a source folder: relative path (without `./`) to lowercase hex digest.
fn sha256sums(dir: &Path) -> HashMap<String, String> {
    let text = std::fs::read_to_string(dir.join("SHA256SUMS")).unwrap();
    text.lines()
        .filter_map(|line| line.split_once("  "))
        .map(|(digest, path)| {
            let path = path.trim().trim_start_matches("./").to_string();
            (path, digest.trim().to_lowercase())
        })
        .collect()
}

fn sha256_hex(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap();
    Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The build report of a bundled scene (`provenance.report` of its dataset.json).
fn report(dataset: &Dataset) -> &Value {
    &dataset.info.provenance.report
}

fn count(value: &Value) -> usize {
    usize::try_from(value.as_u64().unwrap()).unwrap()
}

#[test]
fn every_known_scene_is_bundled_with_the_views_of_its_definition() {
    assert_eq!(bundled_ids(), SCENES.map(|(id, _)| id));
    for (id, _) in SCENES {
        let dataset = bundled(id).unwrap();
        let scene = known_scene(id).unwrap();
        let names: Vec<&str> = dataset.info.views.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, scene.views, "{id}");
        assert_eq!(dataset.cameras.len(), scene.views.len(), "{id}");
        assert_eq!(dataset.info.name, scene.name, "{id}");
        assert_eq!(dataset.info.description, scene.description, "{id}");
        assert_eq!(dataset.info.citation, scene.citation, "{id}");
        assert!(dataset.info.citation.contains("Strecha"), "{id}");
        assert_eq!(dataset.info.image_size, [3072, 2048], "{id}");
    }
    let fountain = bundled(FOUNTAIN_P11_ID).unwrap();
    assert_eq!(fountain.info.views.len(), FOUNTAIN_P11_VIEWS.len());
    assert!(bundled("nope").is_err());
}

#[test]
fn the_tracks_and_views_are_what_the_build_report_says() {
    for (id, _) in SCENES {
        let dataset = bundled(id).unwrap();
        let report = report(dataset);
        let n = dataset.cameras.len();
        let views = report["views"].as_array().unwrap();
        let names: Vec<&str> = views.iter().map(|v| v["name"].as_str().unwrap()).collect();
        let stored: Vec<&str> = dataset.info.views.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, stored, "{id}");
        assert_eq!(count(&report["tracks"]), dataset.tracks.len(), "{id}");
        let mut histogram = vec![0usize; n + 1];
        for track in &dataset.tracks {
            histogram[track.observations.len()] += 1;
        }
        let reported: Vec<usize> = report["track_length_histogram"]
            .as_array()
            .unwrap()
            .iter()
            .map(count)
            .collect();
        assert_eq!(histogram, reported, "{id}");
        let pairs = report["pairs"].as_array().unwrap();
        assert_eq!(pairs.len(), n * (n - 1) / 2, "{id}");
        for pair in pairs {
            let views: Vec<usize> = pair["views"]
                .as_array()
                .unwrap()
                .iter()
                .map(count)
                .collect();
            let common = dataset.tracks_seen_in_all(&views).len();
            assert_eq!(common, count(&pair["tracks"]), "{id} views {views:?}");
        }
    }
}

#[test]
fn every_observation_reprojects_within_the_build_threshold() {
    for (id, _) in SCENES {
        let dataset = bundled(id).unwrap();
        assert!(!dataset.tracks.is_empty(), "{id}");
        let provenance = &dataset.info.provenance.reference_points;
        assert!(
            provenance.contains(&format!("reprojects within {REPROJECTION_THRESHOLD_PX} px")),
            "{id}: {provenance}"
        );
        let max = report(dataset)["reprojection_max_px"].as_f64().unwrap();
        assert!(max <= REPROJECTION_THRESHOLD_PX, "{id}: {max}");
        for (t, track) in dataset.tracks.iter().enumerate() {
            for (view, pixel) in &track.observations {
                let camera = &dataset.cameras[*view];
                let projected = camera
                    .project(&track.point)
                    .unwrap_or_else(|| panic!("{id} track {t} behind view {view}"));
                let error = (projected - pixel).norm();
                assert!(
                    error <= REPROJECTION_THRESHOLD_PX + POINT_ROUNDING_PX,
                    "{id} track {t} view {view}: {error} px"
                );
            }
        }
    }
}

#[test]
fn every_pair_and_triple_of_fountain_has_enough_common_tracks_for_a_run() {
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
fn every_subset_of_every_real_preset_has_enough_common_tracks_for_a_run() {
    let mut scenes = Vec::new();
    for preset in presets() {
        let ExperimentSpec::RealReconstruction(spec) = &preset.spec else {
            continue;
        };
        let dataset = bundled(&spec.dataset).unwrap();
        assert!(!spec.subsets.is_empty(), "{}", preset.id);
        for views in &spec.subsets {
            assert_eq!(views.len(), spec.views_per_subset, "{}", preset.id);
            let common = dataset.tracks_seen_in_all(views).len();
            assert!(
                common >= spec.correspondences,
                "{}: views {views:?} share {common} tracks",
                preset.id
            );
        }
        scenes.push(spec.dataset.clone());
    }
    for (id, _) in SCENES {
        assert!(scenes.iter().any(|s| s == id), "no preset runs on {id}");
    }
}

#[test]
fn the_camera_files_read_have_the_digests_of_the_source() {
    for (id, folder) in SCENES {
        let Some(dir) = shared_scene(folder) else {
            return;
        };
        let sums = sha256sums(&dir);
        let dataset = bundled(id).unwrap();
        for view in &dataset.info.views {
            let path = camera_path(&dir.join("gt_dense_cameras"), &view.name).unwrap();
            let relative = path.strip_prefix(&dir).unwrap().to_str().unwrap();
            let listed = sums
                .get(relative)
                .unwrap_or_else(|| panic!("{id}: {relative} is not in SHA256SUMS"));
            assert_eq!(&sha256_hex(&path), listed, "{id}: {relative}");
        }
    }
}

#[test]
fn bundled_cameras_equal_the_source_camera_files() {
    for (id, folder) in SCENES {
        let Some(dir) = shared_scene(folder) else {
            return;
        };
        let dataset = bundled(id).unwrap();
        for (view, camera) in dataset.info.views.iter().zip(&dataset.cameras) {
            let name = &view.name;
            let source = read_camera(&dir.join("gt_dense_cameras"), name).unwrap();
            let k_error =
                (source.camera.intrinsics().matrix() - camera.intrinsics().matrix()).norm();
            let r_error = angle_between(
                &source.camera.cam_from_world().rotation,
                &camera.cam_from_world().rotation,
            );
            let c_error = (source.camera.center() - camera.center()).norm();
            assert!(
                k_error < 1e-9 && r_error < 1e-12 && c_error < 1e-9,
                "{id} view {name}"
            );
            assert_eq!(
                [source.width, source.height],
                dataset.info.image_size,
                "{id}"
            );
        }
    }
}

/// The longest run `start..end` of consecutive views of `dataset` in which every pair and
/// every triple shares at least `needed` tracks; the first on a tie.
fn longest_run_sharing(dataset: &Dataset, needed: usize) -> std::ops::Range<usize> {
    let n = dataset.cameras.len();
    let enough = |views: &[usize]| dataset.tracks_seen_in_all(views).len() >= needed;
    let mut best = 0..0;
    for start in 0..n {
        let mut end = start + 1;
        // Extend while the added view keeps every pair and triple of the run above `needed`.
        'extend: while end < n {
            for a in start..end {
                if !enough(&[a, end]) {
                    break 'extend;
                }
                for b in a + 1..end {
                    if !enough(&[a, b, end]) {
                        break 'extend;
                    }
                }
            }
            end += 1;
        }
        if end - start > best.len() {
            best = start..end;
        }
    }
    best
}

#[test]
fn the_castle_presets_use_the_longest_run_of_views_sharing_enough_tracks() {
    let dataset = bundled(CASTLE_P19_ID).unwrap();
    let run = longest_run_sharing(dataset, CORRESPONDENCES_PER_RUN);
    for id in [
        "fig13-castle-two-view-summary",
        "fig14-castle-three-view-summary",
    ] {
        let ExperimentSpec::RealReconstruction(spec) = preset(id).unwrap().spec else {
            panic!("{id} is not a real reconstruction");
        };
        assert_eq!(spec.dataset, CASTLE_P19_ID);
        let mut views: Vec<usize> = spec.subsets.concat();
        views.sort_unstable();
        views.dedup();
        assert_eq!(views, run.clone().collect::<Vec<_>>(), "{id}");
        let n = run.len();
        let expected = if spec.views_per_subset == 2 {
            n * (n - 1) / 2
        } else {
            n * (n - 1) * (n - 2) / 6
        };
        assert_eq!(
            spec.subsets.len(),
            expected,
            "{id}: every subset of the run"
        );
    }
    let names: Vec<&str> = run.map(|v| dataset.info.views[v].name.as_str()).collect();
    assert_eq!((names[0], names[names.len() - 1]), ("0001", "0010"));
}
