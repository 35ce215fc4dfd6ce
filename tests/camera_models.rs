//! Camera models against independent references, and their contracts.
//!
//! The fixtures in tests/fixtures/camera_models/ come from scripts/camera_model_fixtures.py
//! (pycolmap's Camera.img_from_cam / cam_from_img for COLMAP's models, OpenCV's
//! projectPoints / undistortPoints for the `distortion` form, cv2.fisheye for
//! OPENCV_FISHEYE, pycolmap's Rotation3d and cv2.Rodrigues for rotations); no Python runs
//! here. Each record pairs the oracle's ray of a grid pixel with the oracle's own pixel of
//! that ray, so projection is held to 1e-9 px and unprojection to 1e-12 on unit rays
//! against the same model. Both oracles stop their undistortion early (COLMAP once a Newton
//! step is below 1e-5, about 1e-8 px), so on the grid pixels themselves the oracle's ray is
//! only as good as its own round trip: that difference is printed, not asserted at 1e-12
//! (run with `--nocapture` to see the table).

use std::path::PathBuf;

use nalgebra::{Matrix3, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use trilab::geometry::camera_model::ROUND_TRIP_TOLERANCE_PX;
use trilab::geometry::{
    CameraModel, CameraModelError, CameraModelId, Intrinsics, ProjectionError, UndistortionError,
    rotation,
};

const PROJECTION_TOLERANCE_PX: f64 = 1e-9;
const RAY_TOLERANCE: f64 = 1e-12;

#[derive(Debug, Deserialize)]
struct IntrinsicsRecord {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
}

#[derive(Debug, Deserialize)]
struct Fixture {
    oracle: String,
    model: Option<String>,
    width: u64,
    height: u64,
    params: Option<Vec<f64>>,
    intrinsics: Option<IntrinsicsRecord>,
    distortion: Option<Vec<f64>>,
    grid_pixels: Vec<[f64; 2]>,
    oracle_rays: Vec<[f64; 2]>,
    oracle_pixels: Vec<[f64; 2]>,
    grid_residual_px: f64,
}

fn fixture_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/camera_models")
        .join(name)
}

fn load(name: &str) -> Fixture {
    let path = fixture_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"))
}

fn model_of(fixture: &Fixture) -> CameraModel {
    match (&fixture.model, &fixture.intrinsics) {
        (Some(name), _) => CameraModel::from_colmap(
            name,
            fixture.params.as_ref().unwrap(),
            fixture.width,
            fixture.height,
        )
        .unwrap(),
        (None, Some(k)) => CameraModel::from_opencv(
            Intrinsics::new(k.fx, k.fy, k.cx, k.cy),
            fixture.distortion.as_ref().unwrap(),
        )
        .unwrap(),
        (None, None) => panic!("fixture names neither a model nor intrinsics"),
    }
}

fn unit_ray(normalized: &[f64; 2]) -> Vector3<f64> {
    Vector3::new(normalized[0], normalized[1], 1.0).normalize()
}

/// The largest errors of one fixture, in the units of the assertions.
#[derive(Debug)]
struct Agreement {
    projection_px: f64,
    ray: f64,
    grid_ray: f64,
    our_round_trip_px: f64,
}

fn agreement(name: &str) -> Agreement {
    let fixture = load(name);
    let model = model_of(&fixture);
    assert!(
        fixture.grid_pixels.len() >= 200,
        "{name}: a grid over the image"
    );
    let mut worst = Agreement {
        projection_px: 0.0,
        ray: 0.0,
        grid_ray: 0.0,
        our_round_trip_px: 0.0,
    };
    for ((grid, ray), pixel) in fixture
        .grid_pixels
        .iter()
        .zip(&fixture.oracle_rays)
        .zip(&fixture.oracle_pixels)
    {
        let (grid, oracle_pixel) = (Vector2::from(*grid), Vector2::from(*pixel));
        let projected = model
            .img_from_normalized(&Vector2::from(*ray))
            .unwrap_or_else(|e| panic!("{name}: ray {ray:?}: {e}"));
        worst.projection_px = worst.projection_px.max((projected - oracle_pixel).norm());
        let ours = model
            .cam_from_img(&oracle_pixel)
            .unwrap_or_else(|e| panic!("{name}: pixel {pixel:?}: {e}"));
        worst.ray = worst.ray.max((ours - unit_ray(ray)).norm());
        let on_grid = model
            .cam_from_img(&grid)
            .unwrap_or_else(|e| panic!("{name}: grid pixel {grid}: {e}"));
        worst.grid_ray = worst.grid_ray.max((on_grid - unit_ray(ray)).norm());
        let back = model.img_from_cam(&on_grid).unwrap();
        worst.our_round_trip_px = worst.our_round_trip_px.max((back - grid).norm());
    }
    eprintln!(
        "{name:34} projection {:8.1e} px  ray {:8.1e}  | grid: ours vs oracle ray {:8.1e}, \
         round trip ours {:8.1e} px, oracle {:8.1e} px  ({})",
        worst.projection_px,
        worst.ray,
        worst.grid_ray,
        worst.our_round_trip_px,
        fixture.grid_residual_px,
        fixture.oracle
    );
    assert!(
        worst.projection_px <= PROJECTION_TOLERANCE_PX,
        "{name}: projection off by {:e} px",
        worst.projection_px
    );
    assert!(
        worst.ray <= RAY_TOLERANCE,
        "{name}: ray off by {:e}",
        worst.ray
    );
    assert!(worst.our_round_trip_px <= ROUND_TRIP_TOLERANCE_PX);
    worst
}

#[test]
fn every_colmap_model_agrees_with_pycolmap() {
    for id in CameraModelId::COLMAP {
        let worst = agreement(&format!("colmap_{}.json", id.name()));
        if id == CameraModelId::SimplePinhole || id == CameraModelId::Pinhole {
            // No iteration on either side: the grid rays agree too.
            assert!(worst.grid_ray <= RAY_TOLERANCE, "{}", id.name());
        }
    }
}

#[test]
fn the_opencv_distortion_form_agrees_with_opencv() {
    for count in [4, 5, 8, 12] {
        let worst = agreement(&format!("opencv_{count}.json"));
        // 1000 fixed-point iterations leave OpenCV at rounding: the grid rays agree too.
        assert!(worst.grid_ray <= RAY_TOLERANCE, "{count} coefficients");
    }
}

#[test]
fn opencv_fisheye_agrees_with_cv2_fisheye() {
    let worst = agreement("opencv_fisheye.json");
    assert!(worst.grid_ray <= RAY_TOLERANCE);
}

#[test]
fn opencv_and_colmap_distortions_of_the_same_lens_agree() {
    // OPENCV and OpenCV's 4 coefficients, FULL_OPENCV and OpenCV's 8: the same model.
    let k = Intrinsics::new(812.4, 815.1, 638.7, 361.2);
    let four = [-0.283, 0.092, 0.00121, -0.00083];
    let eight = [
        -0.21, 0.061, 0.00092, -0.00061, -0.0062, 0.044, 0.0081, -0.0012,
    ];
    let mut colmap_four = vec![k.fx, k.fy, k.cx, k.cy];
    colmap_four.extend(four);
    let mut colmap_eight = vec![k.fx, k.fy, k.cx, k.cy];
    colmap_eight.extend(eight);
    let pairs = [
        (
            CameraModel::from_colmap("OPENCV", &colmap_four, 1280, 720).unwrap(),
            CameraModel::from_opencv(k, &four).unwrap(),
        ),
        (
            CameraModel::from_colmap("FULL_OPENCV", &colmap_eight, 1280, 720).unwrap(),
            CameraModel::from_opencv(k, &eight).unwrap(),
        ),
    ];
    for (colmap, opencv) in pairs {
        for pixel in [Vector2::new(3.0, 7.0), Vector2::new(1200.0, 700.0)] {
            let (a, b) = (
                colmap.cam_from_img(&pixel).unwrap(),
                opencv.cam_from_img(&pixel).unwrap(),
            );
            assert!((a - b).norm() < 1e-15, "{a} vs {b}");
        }
    }
}

#[derive(Debug, Deserialize)]
struct QuaternionRecord {
    wxyz: [f64; 4],
    matrix: [[f64; 3]; 3],
}

#[derive(Debug, Deserialize)]
struct RotationVectorRecord {
    rvec: [f64; 3],
    matrix: [[f64; 3]; 3],
}

#[derive(Debug, Deserialize)]
struct RotationsFixture {
    quaternions: Vec<QuaternionRecord>,
    rotation_vectors: Vec<RotationVectorRecord>,
}

fn matrix(rows: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| rows[i][j])
}

#[test]
fn quaternions_and_rotation_vectors_agree_with_pycolmap_and_opencv() {
    let text = std::fs::read_to_string(fixture_path("rotations.json")).unwrap();
    let fixture: RotationsFixture = serde_json::from_str(&text).unwrap();
    let mut worst_q: f64 = 0.0;
    for record in &fixture.quaternions {
        let r = rotation::from_unit_quaternion(record.wxyz).unwrap();
        worst_q = worst_q.max((r - matrix(&record.matrix)).norm());
    }
    let mut worst_v: f64 = 0.0;
    for record in &fixture.rotation_vectors {
        let r = rotation::from_rotation_vector(record.rvec).unwrap();
        worst_v = worst_v.max((r - matrix(&record.matrix)).norm());
    }
    eprintln!(
        "rotations: quaternion vs pycolmap {worst_q:.1e}, rvec vs cv2.Rodrigues {worst_v:.1e}"
    );
    assert!(worst_q <= 1e-15, "quaternions off by {worst_q:e}");
    assert!(worst_v <= 1e-15, "rotation vectors off by {worst_v:e}");
}

/// A model of every kind with the fixtures' coefficients.
fn every_model() -> Vec<CameraModel> {
    let mut models: Vec<CameraModel> = CameraModelId::COLMAP
        .iter()
        .map(|id| model_of(&load(&format!("colmap_{}.json", id.name()))))
        .collect();
    for count in [4, 5, 8, 12] {
        models.push(model_of(&load(&format!("opencv_{count}.json"))));
    }
    // OpenCV's K may carry a skew; it applies after the distortion.
    let skewed = Intrinsics {
        skew: 1.5,
        ..Intrinsics::new(812.4, 815.1, 638.7, 361.2)
    };
    models.push(CameraModel::from_opencv(skewed, &[-0.283, 0.092, 0.00121, -0.00083]).unwrap());
    models
}

#[test]
fn pixels_round_trip_through_their_rays_over_the_image_and_beyond() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for model in every_model() {
        let (width, height) = model.image_size().unwrap_or((1280, 720));
        let (w, h) = (width as f64, height as f64);
        let mut failed_beyond = 0;
        for _ in 0..2000 {
            // Up to 10 % beyond every border.
            let pixel = Vector2::new(
                rng.random_range(-0.1 * w..1.1 * w),
                rng.random_range(-0.1 * h..1.1 * h),
            );
            let inside = (0.0..=w).contains(&pixel.x) && (0.0..=h).contains(&pixel.y);
            let ray = match model.cam_from_img(&pixel) {
                Ok(ray) => ray,
                // Beyond the image a fitted lens may fold (the rational fixtures flatten
                // out near 70 degrees): an error, never a ray that misses the pixel.
                Err(
                    UndistortionError::Fold
                    | UndistortionError::OutsideValidField { .. }
                    | UndistortionError::NotConverged { .. },
                ) if !inside => {
                    failed_beyond += 1;
                    continue;
                }
                Err(e) => panic!("{:?} {pixel}: {e}", model.id()),
            };
            assert!((ray.norm() - 1.0).abs() < 1e-15);
            let back = model.img_from_cam(&(ray * 3.7)).unwrap();
            assert!(
                (back - pixel).norm() <= ROUND_TRIP_TOLERANCE_PX,
                "{:?} {pixel}: back at {back}",
                model.id()
            );
            match model.normalized_from_img(&pixel) {
                Ok(normalized) => {
                    let again = Vector3::new(normalized.x, normalized.y, 1.0).normalize();
                    assert!((again - ray).norm() < 1e-14);
                }
                Err(UndistortionError::NotInFront) => assert!(ray.z <= 1e-15),
                Err(e) => panic!("{:?} {pixel}: {e}", model.id()),
            }
        }
        if failed_beyond > 0 {
            eprintln!(
                "{:?}: {failed_beyond} of 2000 pixels beyond the image have no ray",
                model.id()
            );
        }
        assert!(
            failed_beyond < 200,
            "{:?}: {failed_beyond} of 2000 failed",
            model.id()
        );
    }
}

#[test]
fn rays_round_trip_through_their_pixels() {
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    for model in every_model() {
        for _ in 0..2000 {
            // Within 35 degrees of the axis: inside every fixture model's valid field.
            let angle = rng.random_range(0.0..35f64.to_radians());
            let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
            let ray = Vector3::new(
                angle.sin() * azimuth.cos(),
                angle.sin() * azimuth.sin(),
                angle.cos(),
            );
            let pixel = model.img_from_cam(&ray).unwrap();
            let back = model.cam_from_img(&pixel).unwrap();
            assert!(
                (back - ray).norm() < 1e-13,
                "{:?} {ray}: {back}",
                model.id()
            );
        }
    }
}

#[test]
fn projection_jacobians_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    for model in every_model() {
        for _ in 0..200 {
            let angle = rng.random_range(0.0..35f64.to_radians());
            let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
            let depth = rng.random_range(0.5..20.0);
            let point = Vector3::new(
                angle.sin() * azimuth.cos(),
                angle.sin() * azimuth.sin(),
                angle.cos(),
            ) * depth;
            let (pixel, jacobian) = model.img_from_cam_with_jacobian(&point).unwrap();
            assert_eq!(pixel, model.img_from_cam(&point).unwrap());
            let h = 1e-5 * depth;
            for j in 0..3 {
                let mut e = Vector3::zeros();
                e[j] = h;
                let numeric = (model.img_from_cam(&(point + e)).unwrap()
                    - model.img_from_cam(&(point - e)).unwrap())
                    / (2.0 * h);
                let error = (jacobian.column(j) - numeric).norm();
                assert!(
                    error <= 1e-6 * (1.0 + numeric.norm()),
                    "{:?} {point} column {j}: {error:e}",
                    model.id()
                );
            }
        }
    }
}

#[test]
fn a_wide_fisheye_images_and_unprojects_beyond_ninety_degrees() {
    // 200-degree lens: theta = pi * 100 / 180 at the image border of 1000 px radius.
    let f = 1000.0 / (100f64.to_radians() * (1.0 + 0.01 * 100f64.to_radians().powi(2)));
    let model = CameraModel::from_colmap(
        "RADIAL_FISHEYE",
        &[f, 1000.0, 1000.0, 0.01, 0.0],
        2000,
        2000,
    )
    .unwrap();
    let behind = Vector3::new(1.0, 0.5, -0.3);
    let pixel = model.img_from_cam(&behind).unwrap();
    let ray = model.cam_from_img(&pixel).unwrap();
    assert!((ray - behind.normalize()).norm() < 1e-14);
    assert_eq!(
        model.normalized_from_img(&pixel),
        Err(UndistortionError::NotInFront)
    );
    assert_eq!(
        model.img_from_cam(&Vector3::new(0.0, 0.0, -1.0)),
        Err(ProjectionError::OutsideValidField)
    );
    // A perspective model does not image z <= 0.
    let pinhole =
        CameraModel::from_colmap("PINHOLE", &[500.0, 500.0, 320.0, 240.0], 640, 480).unwrap();
    assert_eq!(
        pinhole.img_from_cam(&behind),
        Err(ProjectionError::NotInFront)
    );
    assert_eq!(
        pinhole.img_from_cam(&Vector3::zeros()),
        Err(ProjectionError::NotInFront)
    );
}

#[test]
fn pixels_beyond_the_valid_field_are_errors_not_rays() {
    // Strong barrel distortion: s (1 - 0.4 s^2) folds at s^2 = 1 / 1.2, distorted radius
    // 0.608, 304 px from the centre at f = 500.
    let model =
        CameraModel::from_colmap("SIMPLE_RADIAL", &[500.0, 320.0, 240.0, -0.4], 640, 480).unwrap();
    let far = Vector2::new(320.0 + 2000.0, 240.0 + 1500.0);
    assert!(matches!(
        model.cam_from_img(&far),
        Err(UndistortionError::OutsideValidField { .. })
    ));
    // Just inside the fold the ray is found, however flat the map is there.
    let inside = Vector2::new(320.0 + 303.0, 240.0);
    let ray = model.cam_from_img(&inside).unwrap();
    assert!((model.img_from_cam(&ray).unwrap() - inside).norm() <= ROUND_TRIP_TOLERANCE_PX);
    assert!((model.max_field_angle() - (1.0 / 1.2f64).sqrt().atan()).abs() < 1e-12);
    // A point beyond the fold projects to no pixel (its pixel would lie inside the image).
    assert_eq!(
        model.img_from_cam(&Vector3::new(1.2, 0.0, 1.0)),
        Err(ProjectionError::OutsideValidField)
    );
    // The same lens with tangential terms takes the 2D Newton path: no silent ray either.
    let tangential = CameraModel::from_colmap(
        "OPENCV",
        &[500.0, 500.0, 320.0, 240.0, -0.4, 0.0, 0.001, 0.002],
        640,
        480,
    )
    .unwrap();
    for pixel in [
        far,
        Vector2::new(320.0 - 1e5, 240.0 + 3e4),
        Vector2::new(1e12, 0.0),
    ] {
        let error = tangential.cam_from_img(&pixel).unwrap_err();
        assert!(
            matches!(
                error,
                UndistortionError::Fold | UndistortionError::NotConverged { .. }
            ),
            "{pixel}: {error:?}"
        );
    }
    assert_eq!(
        tangential.cam_from_img(&Vector2::new(f64::NAN, 0.0)),
        Err(UndistortionError::NonFinitePixel)
    );
    // Pincushion never folds, but at absurd coordinates the double arithmetic cannot close
    // the round trip to 1e-9 px: an error too, not an imprecise ray.
    let pincushion =
        CameraModel::from_colmap("SIMPLE_RADIAL", &[500.0, 320.0, 240.0, 0.1], 640, 480).unwrap();
    assert!(
        pincushion
            .cam_from_img(&Vector2::new(2000.0, 240.0))
            .is_ok()
    );
    assert!(matches!(
        pincushion.cam_from_img(&Vector2::new(1e12, 240.0)),
        Err(UndistortionError::RoundTrip { residual_px }) if residual_px > 1e-9
    ));
}

#[test]
fn pinhole_models_take_the_exact_path() {
    let model =
        CameraModel::from_colmap("SIMPLE_PINHOLE", &[800.0, 320.0, 240.0], 640, 480).unwrap();
    assert!(model.is_pinhole());
    let pixel = Vector2::new(1e7, -3e6);
    let normalized = model.normalized_from_img(&pixel).unwrap();
    assert_eq!(
        normalized,
        Vector2::new((1e7 - 320.0) / 800.0, (-3e6 - 240.0) / 800.0)
    );
    assert_eq!(model.undistort_pixel(&pixel), Ok(pixel));
    let k = Intrinsics::new(800.0, 800.0, 320.0, 240.0);
    assert_eq!(model.intrinsics(), &k);
    assert!(CameraModel::from_intrinsics(k).unwrap().is_pinhole());
    // A radial model with zero coefficients has no lens either.
    let zero =
        CameraModel::from_colmap("RADIAL", &[800.0, 320.0, 240.0, 0.0, 0.0], 640, 480).unwrap();
    assert!(zero.is_pinhole());
}

#[test]
fn undistorted_pixels_are_those_of_the_pinhole_part() {
    let model = model_of(&load("colmap_OPENCV.json"));
    let pixel = Vector2::new(17.0, 702.0);
    let undistorted = model.undistort_pixel(&pixel).unwrap();
    let pinhole = CameraModel::from_intrinsics(*model.intrinsics()).unwrap();
    let from_pinhole = pinhole.cam_from_img(&undistorted).unwrap();
    assert!((from_pinhole - model.cam_from_img(&pixel).unwrap()).norm() < 1e-15);
}

#[test]
fn bad_models_and_param_counts_get_specific_errors() {
    let error =
        CameraModel::from_colmap("OPENCV", &[1.0, 1.0, 0.0, 0.0, 0.1], 640, 480).unwrap_err();
    assert_eq!(
        error.to_string(),
        "OPENCV takes 8 params (fx, fy, cx, cy, k1, k2, p1, p2), got 5"
    );
    let error = CameraModel::from_colmap("FOO", &[1.0], 640, 480).unwrap_err();
    assert_eq!(
        error.to_string(),
        "unknown camera model FOO (supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, \
         OPENCV, OPENCV_FISHEYE, FULL_OPENCV, SIMPLE_RADIAL_FISHEYE, RADIAL_FISHEYE, \
         THIN_PRISM_FISHEYE)"
    );
    assert!(matches!(
        CameraModel::from_colmap("opencv", &[1.0; 8], 640, 480),
        Err(CameraModelError::UnknownModel { .. })
    ));
    let error = CameraModel::from_colmap("FOV", &[1.0; 5], 640, 480).unwrap_err();
    assert!(
        error
            .to_string()
            .starts_with("camera model FOV is not supported (supported: ")
    );
    let error = CameraModel::from_colmap("SIMPLE_RADIAL", &[800.0, 320.0, f64::NAN, 0.1], 640, 480)
        .unwrap_err();
    assert_eq!(
        error,
        CameraModelError::NonFiniteParam {
            model: "SIMPLE_RADIAL",
            index: 2,
            name: "cy"
        }
    );
    assert_eq!(
        error.to_string(),
        "SIMPLE_RADIAL param cy (index 2) is not a finite number"
    );
    let error =
        CameraModel::from_colmap("PINHOLE", &[500.0, 0.0, 320.0, 240.0], 640, 480).unwrap_err();
    assert_eq!(
        error.to_string(),
        "PINHOLE focal length fy must be positive, got 0"
    );
    assert_eq!(
        CameraModel::from_colmap("PINHOLE", &[500.0, 500.0, 320.0, 240.0], 0, 480),
        Err(CameraModelError::EmptyImage {
            width: 0,
            height: 480
        })
    );
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0);
    for count in [0, 3, 6, 7, 9, 14] {
        let error = CameraModel::from_opencv(k, &vec![0.0; count]).unwrap_err();
        assert_eq!(
            error.to_string(),
            format!(
                "distortion takes 4, 5, 8 or 12 coefficients (k1, k2, p1, p2[, k3[, k4, k5, k6[, \
                 s1, s2, s3, s4]]]), got {count}"
            )
        );
    }
    assert_eq!(
        CameraModel::from_opencv(k, &[0.1, 0.0, 0.0, 0.0, f64::INFINITY]),
        Err(CameraModelError::NonFiniteParam {
            model: "opencv distortion",
            index: 4,
            name: "k3"
        })
    );
    for (id, count) in [
        (CameraModelId::SimplePinhole, 3),
        (CameraModelId::Pinhole, 4),
        (CameraModelId::SimpleRadial, 4),
        (CameraModelId::Radial, 5),
        (CameraModelId::OpenCv, 8),
        (CameraModelId::OpenCvFisheye, 8),
        (CameraModelId::FullOpenCv, 12),
        (CameraModelId::SimpleRadialFisheye, 4),
        (CameraModelId::RadialFisheye, 5),
        (CameraModelId::ThinPrismFisheye, 12),
    ] {
        assert_eq!(id.param_names().len(), count, "{}", id.name());
        let params: Vec<f64> = (0..count + 1)
            .map(|i| if i < 2 { 500.0 } else { 0.0 })
            .collect();
        assert!(matches!(
            CameraModel::new(id, &params, 640, 480),
            Err(CameraModelError::ParamCount { got, .. }) if got == count + 1
        ));
        assert!(CameraModel::new(id, &params[..count], 640, 480).is_ok());
        assert_eq!(
            CameraModelId::from_colmap_id(id.colmap_id().unwrap()),
            Ok(id)
        );
        assert_eq!(CameraModelId::from_colmap_name(id.name()), Ok(id));
    }
    assert!(matches!(
        CameraModelId::from_colmap_id(99),
        Err(CameraModelError::UnknownModelId { id: 99 })
    ));
}
