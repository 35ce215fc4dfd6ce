//! Degenerate input for every method in `Method::ALL`: each gets its defined status or
//! error, never a panic or a NaN.

use nalgebra::{Matrix3, Vector2, Vector3};
use trilab::geometry::{Camera, Intrinsics, Pose, rotation};
use trilab::triangulation::{
    Method, PointResult, Status, TriangulationError, TriangulationOptions, View, ViewCount,
    triangulate_point,
};

fn k() -> Intrinsics {
    Intrinsics::new(500.0, 480.0, 320.0, 240.0)
}

fn camera(rotation: Matrix3<f64>, center: Vector3<f64>) -> Camera {
    Camera::new(k(), Pose::from_center(rotation, center)).unwrap()
}

fn looking_at_origin(center: Vector3<f64>) -> Camera {
    Camera::look_at(k(), center, Vector3::zeros(), Vector3::z()).unwrap()
}

/// The view counts a method takes, up to four.
fn counts(method: Method) -> Vec<usize> {
    (1..=4)
        .filter(|&n| method.info().views.accepts(n))
        .collect()
}

fn run(method: Method, views: &[View<'_>]) -> Result<PointResult, TriangulationError> {
    let result = triangulate_point(method, views, &TriangulationOptions::default());
    if let Ok(PointResult {
        position: Some(position),
        ..
    }) = &result
    {
        assert!(
            position.iter().all(|x| x.is_finite()),
            "{method}: {position}"
        );
    }
    result
}

/// Pixels of `point` in each camera, also when it is behind (no cheirality check).
fn pixels(cameras: &[Camera], point: &Vector3<f64>) -> Vec<Vector2<f64>> {
    cameras
        .iter()
        .map(|c| c.intrinsics().project(&c.point_in_cam(point)))
        .collect()
}

fn views<'a>(cameras: &'a [Camera], pixels: &[Vector2<f64>]) -> Vec<View<'a>> {
    cameras
        .iter()
        .zip(pixels)
        .map(|(c, p)| View::new(c, *p))
        .collect()
}

#[test]
fn parallel_rays_have_low_parallax_and_no_position() {
    let cameras: Vec<Camera> = (0..4)
        .map(|i| {
            camera(
                Matrix3::identity(),
                Vector3::new(i as f64, 0.3 * i as f64, 0.0),
            )
        })
        .collect();
    let centre = [Vector2::new(320.0, 240.0); 4];
    for &method in Method::ALL {
        for n in counts(method) {
            if n < 2 {
                continue;
            }
            let result = run(method, &views(&cameras[..n], &centre[..n])).unwrap();
            assert_eq!(
                (result.status, result.position),
                (Status::LowParallax, None),
                "{method}, {n} views"
            );
        }
    }
}

#[test]
fn a_point_at_infinity_has_low_parallax_and_no_position() {
    let cameras: Vec<Camera> = [
        (-5.0, -1.0, 0.0),
        (-5.0, 1.0, 0.0),
        (-3.0, 0.0, 2.0),
        (-6.0, 2.0, -1.0),
    ]
    .iter()
    .map(|&(x, y, z)| looking_at_origin(Vector3::new(x, y, z)))
    .collect();
    let direction = Vector3::new(1.0, 0.05, -0.02).normalize();
    let at_infinity: Vec<Vector2<f64>> = cameras
        .iter()
        .map(|c| {
            c.intrinsics()
                .project(&(c.cam_from_world().rotation * direction))
        })
        .collect();
    for &method in Method::ALL {
        for n in counts(method).into_iter().filter(|&n| n >= 2) {
            let result = run(method, &views(&cameras[..n], &at_infinity[..n])).unwrap();
            assert_eq!(
                (result.status, result.position),
                (Status::LowParallax, None),
                "{method}, {n} views"
            );
        }
    }
}

#[test]
fn coincident_centres_are_degenerate() {
    let center = Vector3::new(1.0, -2.0, 0.5);
    let cameras: Vec<Camera> = [0.0, 0.2, -0.3, 0.5]
        .iter()
        .map(|&a| camera(rotation::exp(&Vector3::new(0.1, a, -0.5 * a)), center))
        .collect();
    let point = Vector3::new(1.2, -1.7, 6.0);
    let observed = pixels(&cameras, &point);
    for &method in Method::ALL {
        for n in counts(method).into_iter().filter(|&n| n >= 2) {
            let result = run(method, &views(&cameras[..n], &observed[..n])).unwrap();
            assert_eq!(
                (result.status, result.position),
                (Status::Degenerate, None),
                "{method}, {n} views"
            );
        }
    }
}

#[test]
fn a_point_behind_a_camera_is_returned_and_flagged() {
    // Camera 0 looks away from the point: the point is behind it, in front of the others.
    let point = Vector3::new(0.2, -0.1, 0.3);
    let cameras = vec![
        Camera::look_at(
            k(),
            Vector3::new(-4.0, 1.0, 0.0),
            Vector3::new(-8.0, 1.5, 0.0),
            Vector3::z(),
        )
        .unwrap(),
        looking_at_origin(Vector3::new(-4.0, -1.5, 0.5)),
        looking_at_origin(Vector3::new(-3.0, 2.0, 1.0)),
        looking_at_origin(Vector3::new(-5.0, 0.0, -1.0)),
    ];
    assert!(cameras[0].depth(&point) < 0.0 && cameras[1].depth(&point) > 0.0);
    let observed = pixels(&cameras, &point);
    for &method in Method::ALL {
        for n in counts(method).into_iter().filter(|&n| n >= 2) {
            let result = run(method, &views(&cameras[..n], &observed[..n])).unwrap();
            assert_eq!(result.status, Status::BehindCamera, "{method}, {n} views");
            let error = (result.position.unwrap() - point).norm();
            assert!(error < 1e-9, "{method}, {n} views: off by {error:e}");
        }
    }
}

#[test]
fn sideways_motion_with_the_epipoles_at_infinity_recovers_the_point() {
    // Same orientation, baseline along the image x axis: both epipoles at infinity.
    let cameras: Vec<Camera> = (0..4)
        .map(|i| camera(Matrix3::identity(), Vector3::new(0.7 * i as f64, 0.0, 0.0)))
        .collect();
    let point = Vector3::new(0.4, -0.3, 5.0);
    let exact = pixels(&cameras, &point);
    let noisy: Vec<Vector2<f64>> = exact
        .iter()
        .enumerate()
        .map(|(i, p)| p + Vector2::new(0.7 * (i as f64 - 1.5), 0.9 - 0.4 * i as f64))
        .collect();
    for &method in Method::ALL {
        for n in counts(method).into_iter().filter(|&n| n >= 2) {
            let result = run(method, &views(&cameras[..n], &exact[..n])).unwrap();
            assert_eq!(result.status, Status::Ok, "{method}, {n} views");
            let error = (result.position.unwrap() - point).norm();
            assert!(
                error < 1e-9,
                "{method}, {n} views: exact data off by {error:e}"
            );
            let result = run(method, &views(&cameras[..n], &noisy[..n])).unwrap();
            assert_eq!(result.status, Status::Ok, "{method}, {n} views, noisy");
            let error = (result.position.unwrap() - point).norm();
            assert!(
                error < 0.1,
                "{method}, {n} views: noisy data off by {error}"
            );
        }
    }
}

#[test]
fn wrong_view_counts_are_typed_errors() {
    let cameras: Vec<Camera> = (0..3)
        .map(|i| looking_at_origin(Vector3::new(-5.0, i as f64, 0.0)))
        .collect();
    let observed = pixels(&cameras, &Vector3::new(0.1, 0.2, 0.3));
    for &method in Method::ALL {
        for n in [0, 1, 3] {
            let expected = method.info().views;
            if expected.accepts(n) {
                continue;
            }
            let err = run(method, &views(&cameras[..n], &observed[..n])).unwrap_err();
            assert_eq!(
                err,
                TriangulationError::WrongViewCount {
                    method,
                    expected,
                    got: n
                },
                "{method}"
            );
            assert_eq!(
                err.to_string(),
                format!("method {method} takes {expected}, got {n}")
            );
        }
        assert!(!method.info().views.accepts(1), "{method} accepts one view");
        if let ViewCount::Exactly(n) = method.info().views {
            assert_eq!(n, 2, "{method}");
        }
    }
}

#[test]
fn non_finite_pixels_are_errors() {
    let cameras: Vec<Camera> = (0..4)
        .map(|i| looking_at_origin(Vector3::new(-5.0, i as f64, 0.0)))
        .collect();
    let observed = pixels(&cameras, &Vector3::new(0.1, 0.2, 0.3));
    for &method in Method::ALL {
        for n in counts(method).into_iter().filter(|&n| n >= 2) {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut corrupted = observed[..n].to_vec();
                corrupted[n - 1].y = bad;
                let err = run(method, &views(&cameras[..n], &corrupted)).unwrap_err();
                assert_eq!(
                    err,
                    TriangulationError::NonFiniteInput { view: n - 1 },
                    "{method}"
                );
            }
        }
    }
}
