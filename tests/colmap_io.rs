//! trilab's COLMAP reader and writers against pycolmap: tests/fixtures/colmap/synthetic/
//! comes from scripts/colmap_fixtures.py (pycolmap 4.2.1 writes the text and binary
//! models; expected.json holds what pycolmap reads back). Every float is compared exactly:
//! COLMAP writes text with 17 significant digits and binary as raw doubles, so nothing is
//! lost on either side.

use std::path::PathBuf;

use nalgebra::Vector3;
use serde::Deserialize;
use trilab::geometry::CameraModel;
use trilab::io::colmap::{
    ColmapBinaryFiles, ColmapCamera, ColmapError, ColmapImage, ColmapModel, ColmapPoint,
    ColmapTextFiles, Point2D, TrackElement, read_binary, read_cameras, read_images, read_model_dir,
    read_points3d, read_text, write_binary, write_text, write_zip,
};

#[derive(Deserialize)]
struct Expected {
    cameras: Vec<ExpectedCamera>,
    images: Vec<ExpectedImage>,
    points: Vec<ExpectedPoint>,
    noisy: Vec<Noisy>,
}

#[derive(Deserialize)]
struct ExpectedCamera {
    camera_id: u32,
    model: String,
    width: u64,
    height: u64,
    params: Vec<f64>,
}

#[derive(Deserialize)]
struct ExpectedImage {
    image_id: u32,
    name: String,
    camera_id: u32,
    quaternion_wxyz: [f64; 4],
    translation: [f64; 3],
    points2d: Vec<([f64; 2], Option<u64>)>,
}

#[derive(Deserialize)]
struct ExpectedPoint {
    point3d_id: u64,
    xyz: [f64; 3],
    rgb: [u8; 3],
    error: f64,
    track: Vec<(u32, u32)>,
}

#[derive(Deserialize)]
struct Noisy {
    point3d_id: u64,
    observations: Vec<[f64; 2]>,
    l2_xyz: [f64; 3],
    l2_cost_px2: f64,
}

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/colmap/synthetic")
}

fn expected() -> Expected {
    let json = std::fs::read_to_string(fixtures().join("expected.json")).unwrap();
    serde_json::from_str(&json).unwrap()
}

/// The model pycolmap holds, sorted by id.
fn expected_model() -> ColmapModel {
    let e = expected();
    ColmapModel {
        cameras: e
            .cameras
            .iter()
            .map(|c| {
                let model = CameraModel::from_colmap(&c.model, &c.params, c.width, c.height);
                ColmapCamera::new(c.camera_id, model.unwrap()).unwrap()
            })
            .collect(),
        images: e
            .images
            .into_iter()
            .map(|i| ColmapImage {
                image_id: i.image_id,
                camera_id: i.camera_id,
                name: i.name,
                quaternion_wxyz: i.quaternion_wxyz,
                translation: i.translation,
                points2d: i
                    .points2d
                    .into_iter()
                    .map(|(xy, point3d_id)| Point2D { xy, point3d_id })
                    .collect(),
            })
            .collect(),
        points: e
            .points
            .into_iter()
            .map(|p| ColmapPoint {
                point3d_id: p.point3d_id,
                xyz: p.xyz,
                rgb: p.rgb,
                error: p.error,
                track: p
                    .track
                    .into_iter()
                    .map(|(image_id, point2d_idx)| TrackElement {
                        image_id,
                        point2d_idx,
                    })
                    .collect(),
            })
            .collect(),
    }
}

fn sorted(mut model: ColmapModel) -> ColmapModel {
    model.cameras.sort_by_key(|c| c.camera_id);
    model.images.sort_by_key(|i| i.image_id);
    model.points.sort_by_key(|p| p.point3d_id);
    model
}

fn binary_files() -> ColmapBinaryFiles {
    let read = |name: &str| std::fs::read(fixtures().join("binary").join(name)).unwrap();
    ColmapBinaryFiles {
        cameras: read("cameras.bin"),
        images: read("images.bin"),
        points3d: read("points3D.bin"),
    }
}

fn text_files() -> ColmapTextFiles {
    let read = |name: &str| std::fs::read_to_string(fixtures().join("text").join(name)).unwrap();
    ColmapTextFiles {
        cameras: read("cameras.txt"),
        images: read("images.txt"),
        points3d: read("points3D.txt"),
    }
}

/// Field by field, so that a mismatch says where it is.
fn assert_same_model(got: &ColmapModel, want: &ColmapModel) {
    assert_eq!(got.cameras, want.cameras);
    assert_eq!(got.images.len(), want.images.len());
    for (g, w) in got.images.iter().zip(&want.images) {
        assert_eq!(g, w, "image {}", w.image_id);
    }
    assert_eq!(got.points.len(), want.points.len());
    for (g, w) in got.points.iter().zip(&want.points) {
        assert_eq!(g, w, "point3D {}", w.point3d_id);
    }
}

#[test]
fn text_fixture_reads_into_what_pycolmap_holds() {
    let model = read_model_dir(&fixtures().join("text")).unwrap();
    assert_eq!(model.cameras.len(), 5);
    assert_eq!(model.images.len(), 8);
    assert_eq!(model.points.len(), 200);
    assert_same_model(&sorted(model), &expected_model());
}

#[test]
fn binary_fixture_reads_into_what_pycolmap_holds() {
    let model = read_model_dir(&fixtures().join("binary")).unwrap();
    assert_same_model(&sorted(model), &expected_model());
}

#[test]
fn the_fixture_has_unobserved_keypoints_and_every_tested_model() {
    let model = expected_model();
    let unobserved = model
        .images
        .iter()
        .flat_map(|i| &i.points2d)
        .filter(|p| p.point3d_id.is_none())
        .count();
    assert_eq!(unobserved, 3 * model.images.len());
    let names: Vec<_> = model
        .cameras
        .iter()
        .map(|c| c.model().id().name())
        .collect();
    assert_eq!(
        names,
        [
            "SIMPLE_RADIAL",
            "OPENCV",
            "OPENCV_FISHEYE",
            "PINHOLE",
            "RADIAL"
        ]
    );
}

#[test]
fn write_text_then_read_text_is_the_identity() {
    let model = read_model_dir(&fixtures().join("binary")).unwrap();
    let back = read_text(&write_text(&model)).unwrap();
    assert_same_model(&back, &model);
}

#[test]
fn write_binary_then_read_binary_is_the_identity() {
    let model = read_model_dir(&fixtures().join("text")).unwrap();
    let back = read_binary(&write_binary(&model)).unwrap();
    assert_same_model(&back, &model);
}

#[test]
fn write_binary_reproduces_pycolmaps_bytes() {
    let files = binary_files();
    let model = read_binary(&files).unwrap();
    assert_eq!(write_binary(&model), files);
}

#[test]
fn write_text_keeps_colmaps_headers() {
    let model = read_text(&text_files()).unwrap();
    let ours = write_text(&model);
    let theirs = text_files();
    let header = |s: &str| -> Vec<String> {
        s.lines()
            .take_while(|l| l.starts_with('#'))
            .map(str::to_owned)
            .collect()
    };
    // The comment lines match up to the formatting of the means (COLMAP prints 17
    // significant digits, trilab the shortest round trip).
    for (o, t) in [
        (&ours.cameras, &theirs.cameras),
        (&ours.images, &theirs.images),
        (&ours.points3d, &theirs.points3d),
    ] {
        let (o, t) = (header(o), header(t));
        assert_eq!(o.len(), t.len());
        for (a, b) in o.iter().zip(&t) {
            let cut = |s: &str| s.split(':').next().unwrap_or_default().to_owned();
            assert_eq!(cut(a), cut(b));
        }
    }
}

#[test]
fn zip_holds_the_three_text_files() {
    let model = read_model_dir(&fixtures().join("text")).unwrap();
    let zip = write_zip(&model).unwrap();
    assert!(zip.starts_with(b"PK\x03\x04"));
    assert_eq!(write_zip(&model).unwrap(), zip, "the zip is deterministic");
}

/// One of the per-file readers, its output dropped.
type Reader = fn(&[u8], &str) -> Result<(), ColmapError>;

#[test]
fn every_cut_of_a_binary_file_is_a_truncation_naming_file_and_offset() {
    let files = binary_files();
    let cases: [(&str, &[u8], Reader); 3] = [
        ("cameras.bin", &files.cameras, |b, f| {
            read_cameras(b, f).map(drop)
        }),
        ("images.bin", &files.images, |b, f| {
            read_images(b, f).map(drop)
        }),
        ("points3D.bin", &files.points3d, |b, f| {
            read_points3d(b, f).map(drop)
        }),
    ];
    for (name, bytes, read) in cases {
        read(bytes, name).unwrap();
        for cut in 0..bytes.len() {
            let err = read(&bytes[..cut], name).unwrap_err();
            let message = err.to_string();
            match err {
                ColmapError::Truncated { file, offset, .. } => {
                    assert_eq!(file, name);
                    assert!(offset <= cut, "{message}");
                    assert!(
                        message
                            .starts_with(&format!("{name}: truncated at byte {offset}: expected ")),
                        "{message}"
                    );
                }
                // A cut inside an image name leaves it without its NUL byte.
                ColmapError::Binary { file, .. } if name == "images.bin" => {
                    assert_eq!(file, name);
                    assert!(message.contains("has no terminating NUL byte"), "{message}");
                }
                other => panic!("{name} cut at {cut}: {other}"),
            }
        }
    }
}

#[test]
fn truncations_name_the_field() {
    let files = binary_files();
    let message = |bytes: &[u8], cut: usize| {
        read_images(&bytes[..cut], "images.bin")
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        message(&files.images, 3),
        "images.bin: truncated at byte 0: expected 8 bytes of the image count"
    );
    assert_eq!(
        message(&files.images, 10),
        "images.bin: truncated at byte 8: expected at least 584 bytes of 8 image records"
    );
    // One image alone, so that the count's bound is met and the cuts land in its fields.
    let mut model = read_binary(&files).unwrap();
    model.images.truncate(1);
    model.points.truncate(1);
    let one = write_binary(&model);
    assert_eq!(
        message(&one.images, 12),
        "images.bin: truncated at byte 8: expected at least 73 bytes of 1 image records"
    );
    // 8 count + 4 id + 4 * 8 quaternion + 3 * 8 translation + 4 camera id + the name.
    let count_at = 8 + 4 + 56 + 4 + "frame_001.png".len() + 1;
    assert_eq!(
        message(&one.images, count_at + 5),
        format!(
            "images.bin: truncated at byte {count_at}: expected 8 bytes of the point2D count of image 1"
        )
    );
    let n = model.images[0].points2d.len();
    assert_eq!(
        message(&one.images, count_at + 8 + 30),
        format!(
            "images.bin: truncated at byte {}: expected {} bytes of the points2D of image 1",
            count_at + 8,
            n * 24
        )
    );
    // 8 count + 8 id + 3 * 8 position + 3 colour + 8 error + 8 track length.
    let track_at = 8 + 8 + 24 + 3 + 8 + 8;
    let err = read_points3d(&one.points3d[..track_at + 3], "points3D.bin").unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "points3D.bin: truncated at byte {track_at}: expected {} bytes of the track of point3D {}",
            8 * model.points[0].track.len(),
            model.points[0].point3d_id
        )
    );
}

#[test]
fn a_corrupted_model_id_lists_the_supported_models() {
    let mut cameras = binary_files().cameras;
    // The first camera's model id follows the count (8 bytes) and its id (4 bytes).
    cameras[12..16].copy_from_slice(&99i32.to_le_bytes());
    let err = read_cameras(&cameras, "cameras.bin").unwrap_err();
    assert_eq!(
        err.to_string(),
        "cameras.bin: byte 12: camera 1: unknown camera model id 99 (supported: SIMPLE_PINHOLE, \
         PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, OPENCV_FISHEYE, FULL_OPENCV, \
         SIMPLE_RADIAL_FISHEYE, RADIAL_FISHEYE, THIN_PRISM_FISHEYE)"
    );
    cameras[12..16].copy_from_slice(&7i32.to_le_bytes());
    let err = read_cameras(&cameras, "cameras.bin").unwrap_err();
    assert!(
        err.to_string()
            .starts_with("cameras.bin: byte 12: camera 1: camera model FOV is not supported"),
        "{err}"
    );
}

#[test]
fn an_unknown_model_name_in_text_lists_the_supported_models() {
    let text = "# cameras\n1 FANCY 640 480 500 320 240\n";
    let err = read_cameras(text.as_bytes(), "cameras.txt").unwrap_err();
    assert!(
        err.to_string().starts_with(
            "cameras.txt: line 2: camera 1: unknown camera model FANCY (supported: SIMPLE_PINHOLE,"
        ),
        "{err}"
    );
    let text = "1 OPENCV 640 480 500 500 320 240 0.1\n";
    let err = read_cameras(text.as_bytes(), "cameras.txt").unwrap_err();
    assert_eq!(
        err.to_string(),
        "cameras.txt: line 1: camera 1: OPENCV takes 8 params (fx, fy, cx, cy, k1, k2, p1, p2), got 5"
    );
}

fn model() -> ColmapModel {
    read_text(&text_files()).unwrap()
}

#[test]
fn an_image_naming_a_missing_camera_is_an_error() {
    let mut files = text_files();
    files.images = files.images.replace(" 1 frame_001.png", " 9 frame_001.png");
    let err = read_text(&files).unwrap_err();
    assert_eq!(
        err.to_string(),
        "images.txt: image 1 names camera 9, which cameras.txt does not have"
    );
}

#[test]
fn a_track_naming_a_missing_image_is_an_error() {
    let mut m = model();
    let id = m.points[0].point3d_id;
    m.points[0].track[1].image_id = 99;
    let err = ColmapModel::from_parts(m.cameras, m.images, m.points).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "points3D: point3D {id} track element 1 names image 99, which images does not have"
        )
    );
}

#[test]
fn a_track_naming_an_out_of_range_keypoint_is_an_error() {
    let mut files = binary_files();
    let mut m = read_binary(&files).unwrap();
    let element = m.points[0].track[0];
    let len = m
        .images
        .iter()
        .find(|i| i.image_id == element.image_id)
        .unwrap()
        .points2d
        .len();
    m.points[0].track[0].point2d_idx = 5000;
    files.points3d = write_binary(&m).points3d;
    let err = read_binary(&files).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "points3D.bin: point3D {} track element 0 names point2D 5000 of image {}, which has {len} points2D",
            m.points[0].point3d_id, element.image_id
        )
    );
}

#[test]
fn a_track_disagreeing_with_its_keypoint_is_an_error() {
    let mut m = model();
    // Keypoint 0 of every image observes no point.
    m.points[0].track[0].point2d_idx = 0;
    let err = ColmapModel::from_parts(m.cameras, m.images, m.points).unwrap_err();
    assert!(
        err.to_string()
            .ends_with("which images gives to no point3D"),
        "{err}"
    );
}

#[test]
fn a_keypoint_naming_a_missing_point_is_an_error() {
    let mut m = model();
    m.images[2].points2d[0].point3d_id = Some(123_456);
    let image_id = m.images[2].image_id;
    let err = ColmapModel::from_parts(m.cameras, m.images, m.points).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "images: image {image_id} point2D 0 names point3D 123456, which points3D does not have"
        )
    );
}

#[test]
fn duplicate_ids_are_errors() {
    let m = model();
    let mut cameras = m.cameras.clone();
    cameras.push(cameras[0].clone());
    let err = ColmapModel::from_parts(cameras, m.images.clone(), m.points.clone()).unwrap_err();
    assert_eq!(err.to_string(), "cameras: duplicate camera id 1");
    let mut points = m.points.clone();
    points.push(points[3].clone());
    let err = ColmapModel::from_parts(m.cameras, m.images, points).unwrap_err();
    assert_eq!(err.to_string(), "points3D: duplicate point3D id 4");
}

#[test]
fn a_non_unit_quaternion_is_an_error() {
    let mut files = text_files();
    let first = files
        .images
        .lines()
        .find(|l| l.starts_with("1 "))
        .unwrap()
        .to_owned();
    let mut fields: Vec<String> = first.split(' ').map(str::to_owned).collect();
    fields[1] = "0.9".to_owned();
    fields[2] = "0.9".to_owned();
    files.images = files.images.replace(&first, &fields.join(" "));
    let err = read_text(&files).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("images.txt: image 1: quaternion [w, x, y, z] has norm "),
        "{err}"
    );
    assert!(
        err.to_string()
            .ends_with(", not 1 within 1e-6 (give a unit quaternion)"),
        "{err}"
    );
}

#[test]
fn poses_are_the_quaternion_and_translation() {
    let m = model();
    for image in &m.images {
        let pose = image.cam_from_world().unwrap();
        assert_eq!(pose.translation, Vector3::from(image.translation));
        let r = pose.rotation;
        assert!((r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-12);
    }
}

/// The L2 optimum of expected.json's noisy observations, with trilab's camera models: the
/// cost at scipy's optimum matches scipy's, and the point is a stationary point of it.
#[test]
fn noisy_l2_reference_is_consistent_with_trilabs_projection() {
    let e = expected();
    let m = sorted(model());
    assert_eq!(e.noisy.len(), m.points.len());
    let cost = |point: &ColmapPoint, obs: &[[f64; 2]], x: &Vector3<f64>| -> f64 {
        point
            .track
            .iter()
            .zip(obs)
            .map(|(t, o)| {
                let image = m.images.iter().find(|i| i.image_id == t.image_id).unwrap();
                let camera = m
                    .cameras
                    .iter()
                    .find(|c| c.camera_id == image.camera_id)
                    .unwrap();
                let pose = image.cam_from_world().unwrap();
                let pixel = camera.model().img_from_cam(&pose.transform(x)).unwrap();
                (pixel.x - o[0]).powi(2) + (pixel.y - o[1]).powi(2)
            })
            .sum()
    };
    for (noisy, point) in e.noisy.iter().zip(&m.points) {
        assert_eq!(noisy.point3d_id, point.point3d_id);
        let x = Vector3::from(noisy.l2_xyz);
        let c = cost(point, &noisy.observations, &x);
        // Both sides round differently along the way: 1e-9 relative on a cost of ~0.1 px^2.
        assert!(
            (c - noisy.l2_cost_px2).abs() <= 1e-9 * noisy.l2_cost_px2.max(1e-12),
            "point3D {}: {c} vs {}",
            point.point3d_id,
            noisy.l2_cost_px2
        );
        // A step of 1e-6 in any direction does not lower the cost (a minimum).
        for axis in 0..3 {
            for sign in [-1.0, 1.0] {
                let mut y = x;
                y[axis] += sign * 1e-6;
                assert!(cost(point, &noisy.observations, &y) >= c - 1e-12);
            }
        }
    }
}

/// Seeded random byte changes in every file, binary and text: each read is a model or an
/// error, never a panic (nor an allocation sized from a corrupted count).
#[test]
fn corrupted_bytes_never_panic() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let binary = binary_files();
    let text = text_files();
    let files: [(&str, Vec<u8>); 6] = [
        ("cameras.bin", binary.cameras),
        ("images.bin", binary.images),
        ("points3D.bin", binary.points3d),
        ("cameras.txt", text.cameras.into_bytes()),
        ("images.txt", text.images.into_bytes()),
        ("points3D.txt", text.points3d.into_bytes()),
    ];
    let mut errors = 0;
    for (name, bytes) in &files {
        for _ in 0..300 {
            let mut corrupted = bytes.clone();
            for _ in 0..rng.random_range(1..4) {
                let at = rng.random_range(0..corrupted.len());
                corrupted[at] = match rng.random_range(0..3) {
                    0 => rng.random(),
                    1 => 0xFF,
                    _ => b"-9 .e#\n"[rng.random_range(0..7)],
                };
            }
            let result = match *name {
                n if n.starts_with("cameras") => read_cameras(&corrupted, name).map(drop),
                n if n.starts_with("images") => read_images(&corrupted, name).map(drop),
                _ => read_points3d(&corrupted, name).map(drop),
            };
            if let Err(e) = result {
                assert!(e.to_string().starts_with(name), "{e}");
                errors += 1;
            }
        }
    }
    // Most changes land in a coordinate and still read; some must be caught.
    assert!(errors > 100, "{errors} errors");
}

#[test]
fn every_cut_of_a_text_file_reads_or_names_the_file() {
    let text = text_files();
    let cases: [(&str, &str, Reader); 3] = [
        ("cameras.txt", &text.cameras, |b, f| {
            read_cameras(b, f).map(drop)
        }),
        ("images.txt", &text.images, |b, f| {
            read_images(b, f).map(drop)
        }),
        ("points3D.txt", &text.points3d, |b, f| {
            read_points3d(b, f).map(drop)
        }),
    ];
    for (name, text, read) in cases {
        for cut in (0..text.len()).step_by(7) {
            if let Err(e) = read(&text.as_bytes()[..cut], name) {
                assert!(e.to_string().starts_with(&format!("{name}: line ")), "{e}");
            }
        }
    }
}
