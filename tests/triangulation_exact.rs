//! Oracles for the exact methods `l2` and `l1`: brute-force minimisation of their own cost
//! over the epipolar pencil, stationarity of N-view `l2`, and the TheiaSfM and COLMAP
//! fixtures.

mod common;

use common::pencil::Pencil;
use common::scenes::{observe, random_scene};
use nalgebra::{Matrix3, UnitQuaternion, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trilab::geometry::{Camera, Intrinsics, Pose, rotation};
use trilab::triangulation::{
    Method, Status, TriangulationError, TriangulationOptions, View, triangulate_point,
};

/// Pencil scan resolution; golden-section refinement makes the minimum exact to rounding.
const PENCIL_SAMPLES: usize = 720;

fn pixel_errors(views: &[View<'_>], point: &Vector3<f64>) -> Vec<f64> {
    views
        .iter()
        .map(|v| {
            let point_in_cam = v.camera.point_in_cam(point);
            (v.camera.intrinsics().project(&point_in_cam) - v.pixel).norm()
        })
        .collect()
}

fn l2_cost(views: &[View<'_>], point: &Vector3<f64>) -> f64 {
    pixel_errors(views, point).iter().map(|e| e * e).sum()
}

fn l1_cost(views: &[View<'_>], point: &Vector3<f64>) -> f64 {
    pixel_errors(views, point).iter().sum()
}

/// Reprojection-based costs carry an absolute rounding error of about 1e-12 px (pixel
/// coordinates near 1e3, a triangulated point of condition up to ~1e3): costs are compared
/// relatively with an absolute floor, in pixels (square roots for the squared L2 cost).
const RELATIVE: f64 = 1e-9;
const FLOOR_PX: f64 = 1e-10;

/// `cost` and `reference` (both in pixels) agree to [`RELATIVE`] with a [`FLOOR_PX`] floor.
fn agrees(cost: f64, reference: f64) -> bool {
    (cost - reference).abs() <= RELATIVE * reference + FLOOR_PX
}

/// Noise of 0.1 to 10 px, log-uniform.
fn noise(rng: &mut ChaCha8Rng) -> f64 {
    0.1 * 100f64.powf(rng.random::<f64>())
}

fn triangulate(method: Method, views: &[View<'_>]) -> Result<Vector3<f64>, TriangulationError> {
    method
        .triangulate(views, &TriangulationOptions::default())
        .map(|e| e.point)
}

#[test]
fn two_view_l2_and_l1_are_the_global_minima_of_their_costs_over_the_pencil() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let cases = 1200;
    let (mut worst_l2, mut worst_l1) = (0.0f64, 0.0f64);
    let (mut l1_at_single_correction, mut compared) = (0usize, 0usize);
    for case in 0..cases {
        let (cameras, point) = random_scene(&mut rng, 2);
        let sigma = noise(&mut rng);
        let pixels = observe(&mut rng, &cameras, &point, sigma);
        let views: Vec<View<'_>> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| View::new(c, *p))
            .collect();
        let pencil = Pencil::new(&views);

        let l2 = triangulate(Method::L2, &views).unwrap();
        let cost = l2_cost(&views, &l2);
        let oracle = pencil.minimum(PENCIL_SAMPLES, |r| {
            r.pixel[0] * r.pixel[0] + r.pixel[1] * r.pixel[1]
        });
        let excess = (cost.sqrt() - oracle.sqrt()).abs() / oracle.sqrt();
        assert!(
            agrees(cost.sqrt(), oracle.sqrt()),
            "case {case} (sigma {sigma:.2}): l2 cost {cost:e}, pencil minimum {oracle:e}"
        );
        worst_l2 = worst_l2.max(excess);

        let l1 = triangulate(Method::L1, &views).unwrap();
        let cost = l1_cost(&views, &l1);
        let oracle = pencil.minimum(PENCIL_SAMPLES, |r| r.pixel[0] + r.pixel[1]);
        let excess = (cost - oracle).abs() / oracle;
        assert!(
            agrees(cost, oracle),
            "case {case} (sigma {sigma:.2}): l1 cost {cost:e}, pencil minimum {oracle:e}"
        );
        worst_l1 = worst_l1.max(excess);

        // The two single-point corrections: move one observation onto the epipolar line of
        // the other (its distance to that line is the whole L1 cost).
        let cheaper = single_point_corrections(&views)
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        compared += 1;
        if agrees(cost, cheaper) {
            l1_at_single_correction += 1;
        }
        assert!(
            cost <= cheaper * (1.0 + RELATIVE) + FLOOR_PX,
            "case {case}: l1 cost {cost:e} above a single-point correction {cheaper:e} (pencil {oracle:e})"
        );
    }
    let fraction = l1_at_single_correction as f64 / compared as f64;
    println!(
        "pencil oracle over {cases} cases: max |sqrt(l2) - sqrt(min)| / sqrt(min) = {worst_l2:.2e}, \
         max |l1 - min| / min = {worst_l1:.2e}; l1 at the cheaper single-point correction \
         in {l1_at_single_correction} / {compared} = {:.1} %",
        100.0 * fraction
    );
    // Measured 100 % on this seed (see docs/triangulation-exact.md); Hartley & Sturm note
    // the L1 optimum is almost always one of the two single-point corrections.
    assert!(
        fraction >= 0.97,
        "l1 at a single-point correction in only {fraction}"
    );
}

/// L1 costs of correcting only one observation: the pixel distance from observation i to
/// the epipolar line of the other observation in image i.
fn single_point_corrections(views: &[View<'_>]) -> [f64; 2] {
    let (p0, p1) = (
        views[0].camera.cam_from_world(),
        views[1].camera.cam_from_world(),
    );
    let r01 = p1.rotation * p0.rotation.transpose();
    let t01 = p1.translation - r01 * p0.translation;
    let f =
        views[1].camera.k_inv().transpose() * rotation::skew(&t01) * r01 * views[0].camera.k_inv();
    let x0 = Vector3::new(views[0].pixel.x, views[0].pixel.y, 1.0);
    let x1 = Vector3::new(views[1].pixel.x, views[1].pixel.y, 1.0);
    let line_in_1 = f * x0;
    let line_in_0 = f.transpose() * x1;
    [
        line_in_0.dot(&x0).abs() / line_in_0.xy().norm(),
        line_in_1.dot(&x1).abs() / line_in_1.xy().norm(),
    ]
}

#[test]
fn sideways_motion_puts_the_epipoles_at_infinity_without_nan() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..200 {
        let k = Intrinsics::new(rng.random_range(300.0..1500.0), 800.0, 320.0, 240.0);
        let r = rotation::exp(&Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ));
        let c0 = Vector3::new(rng.random_range(-1.0..1.0), 0.0, 0.0);
        // The baseline along the cameras' shared x axis: e = K t01 has a zero last entry.
        let c1 = c0 + r.row(0).transpose() * rng.random_range(0.2..2.0);
        let cameras = [
            Camera::new(k, Pose::from_center(r, c0)).unwrap(),
            Camera::new(k, Pose::from_center(r, c1)).unwrap(),
        ];
        let point = c0 + r.row(2).transpose() * rng.random_range(3.0..30.0);
        let sigma = noise(&mut rng);
        let pixels = observe(&mut rng, &cameras, &point, sigma);
        let views = [
            View::new(&cameras[0], pixels[0]),
            View::new(&cameras[1], pixels[1]),
        ];
        let pencil = Pencil::new(&views);
        for method in [Method::L2, Method::L1] {
            let x = triangulate(method, &views).unwrap();
            assert!(x.iter().all(|v| v.is_finite()), "case {case} {method}: {x}");
            let (cost, oracle) = if method == Method::L2 {
                (
                    l2_cost(&views, &x),
                    pencil.minimum(PENCIL_SAMPLES, |r| r.pixel[0].powi(2) + r.pixel[1].powi(2)),
                )
            } else {
                (
                    l1_cost(&views, &x),
                    pencil.minimum(PENCIL_SAMPLES, |r| r.pixel[0] + r.pixel[1]),
                )
            };
            let (cost, oracle) = if method == Method::L2 {
                (cost.sqrt(), oracle.sqrt())
            } else {
                (cost, oracle)
            };
            assert!(
                agrees(cost, oracle),
                "case {case} {method}: cost {cost:e} vs pencil {oracle:e}"
            );
        }
        // Noise-free: the exact point.
        let exact: Vec<Vector2<f64>> = cameras.iter().map(|c| c.project(&point).unwrap()).collect();
        let views = [
            View::new(&cameras[0], exact[0]),
            View::new(&cameras[1], exact[1]),
        ];
        let x = triangulate(Method::L2, &views).unwrap();
        assert!(
            (x - point).norm() <= 1e-9 * point.norm().max(1.0),
            "case {case}: {x} vs {point}"
        );
    }
}

/// Numerical gradient and Hessian of the reprojection cost (central differences).
fn numerical_newton_decrement(views: &[View<'_>], x: &Vector3<f64>) -> (f64, Vector3<f64>) {
    let h = 1e-5 * x.norm().max(1.0);
    let cost = |p: &Vector3<f64>| l2_cost(views, p);
    let e = |i: usize| Vector3::ith(i, h);
    let gradient = Vector3::from_fn(|i, _| (cost(&(x + e(i))) - cost(&(x - e(i)))) / (2.0 * h));
    let hessian = Matrix3::from_fn(|i, j| {
        (cost(&(x + e(i) + e(j))) - cost(&(x + e(i) - e(j))) - cost(&(x - e(i) + e(j)))
            + cost(&(x - e(i) - e(j))))
            / (4.0 * h * h)
    });
    let step = hessian
        .cholesky()
        .map(|c| c.solve(&gradient))
        .unwrap_or_else(Vector3::zeros);
    (gradient.dot(&step), gradient)
}

#[test]
fn n_view_l2_ends_at_a_stationary_point_never_above_its_linear_start() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut worst_decrement = 0.0f64;
    for case in 0..300 {
        let n = rng.random_range(3..=10);
        let (cameras, point) = random_scene(&mut rng, n);
        let sigma = noise(&mut rng);
        let pixels = observe(&mut rng, &cameras, &point, sigma);
        let views: Vec<View<'_>> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| View::new(c, *p))
            .collect();
        let estimate = Method::L2
            .triangulate(&views, &TriangulationOptions::default())
            .unwrap();
        assert!(estimate.converged, "case {case}: not converged");
        let cost = l2_cost(&views, &estimate.point);
        let start = l2_cost(&views, &triangulate(Method::Midpoint, &views).unwrap());
        assert!(
            cost <= start,
            "case {case}: {cost} above the midpoint start {start}"
        );
        // Newton decrement g^T H^-1 g: the cost a Newton step could still remove.
        let (decrement, gradient) = numerical_newton_decrement(&views, &estimate.point);
        let relative = decrement / cost.max(1e-12);
        assert!(
            relative < 1e-9,
            "case {case}: newton decrement {decrement:e} of cost {cost:e}, gradient {gradient}"
        );
        worst_decrement = worst_decrement.max(relative);
    }
    println!("n-view l2: max newton decrement / cost = {worst_decrement:.2e}");
}

#[test]
fn n_view_l2_recovers_noise_free_points_and_reports_the_iteration_cap() {
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    for case in 0..200 {
        let n = rng.random_range(2..=10);
        let (cameras, point) = random_scene(&mut rng, n);
        let pixels = observe(&mut rng, &cameras, &point, 0.0);
        let views: Vec<View<'_>> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| View::new(c, *p))
            .collect();
        let x = triangulate(Method::L2, &views).unwrap();
        assert!(
            (x - point).norm() <= 1e-9 * point.norm().max(1.0),
            "case {case} ({n} views): {x} vs {point}"
        );
    }
    // One iteration cannot converge from a midpoint start on noisy data.
    let (cameras, point) = random_scene(&mut rng, 4);
    let pixels = observe(&mut rng, &cameras, &point, 5.0);
    let views: Vec<View<'_>> = cameras
        .iter()
        .zip(&pixels)
        .map(|(c, p)| View::new(c, *p))
        .collect();
    let capped = TriangulationOptions {
        max_iterations: 1,
        ..TriangulationOptions::default()
    };
    let result = triangulate_point(Method::L2, &views, &capped).unwrap();
    assert_eq!(result.status, Status::NotConverged);
    assert!(result.position.is_some());
}

fn normalized_camera(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Camera {
    Camera::new(
        Intrinsics::new(1.0, 1.0, 0.0, 0.0),
        Pose::new(rotation, translation),
    )
    .unwrap()
}

#[test]
fn l2_and_l1_meet_the_theia_reprojection_bounds_with_and_without_noise() {
    // TheiaSfM triangulation_test.cc, BasicTest and NoiseTest: pose1 = [R | normalize(t)],
    // R = AngleAxis(0.15, y), t = (-3, 1.5, 11); pose2 = identity; normalised image
    // coordinates; squared reprojection error <= 1e-12 noise-free and <= 1e-5 with
    // noise of 1/512.
    let r = rotation::from_axis_angle(&Vector3::y(), 0.15);
    let t = Vector3::new(-3.0, 1.5, 11.0).normalize();
    let cameras = [
        normalized_camera(r, t),
        normalized_camera(Matrix3::identity(), Vector3::zeros()),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(512);
    for point in [
        Vector3::new(5.0, 20.0, 23.0),
        Vector3::new(-6.0, 16.0, 33.0),
    ] {
        for sigma in [0.0, 1.0 / 512.0] {
            let pixels = observe(&mut rng, &cameras, &point, sigma);
            let views = [
                View::new(&cameras[0], pixels[0]),
                View::new(&cameras[1], pixels[1]),
            ];
            let tolerance = if sigma == 0.0 { 1e-12 } else { 1e-5 };
            for method in [Method::L2, Method::L1] {
                let x = triangulate(method, &views).unwrap();
                for e in pixel_errors(&views, &x) {
                    assert!(e * e <= tolerance, "{method} sigma {sigma}: {e}");
                }
                if sigma == 0.0 {
                    assert!((x - point).norm() < 1e-9 * point.norm(), "{method}: {x}");
                }
            }
        }
    }
}

#[test]
fn l2_and_l1_recover_the_colmap_points_and_flag_its_parallel_and_behind_camera_rays() {
    // COLMAP triangulation_test.cc, TriangulatePoint.Nominal: cam1 = identity, cam2 with
    // quaternion (w, x, y, z) = (0.2, 0.3, 0.4, z / 5) (normalised) and t = (tx, 2, 3),
    // tx in 0, 2, .., 8; noise-free points recovered to 1e-10.
    let points = [
        Vector3::new(0.0, 0.1, 0.1),
        Vector3::new(0.0, 1.0, 3.0),
        Vector3::new(0.0, 1.0, 2.0),
        Vector3::new(0.01, 0.2, 3.0),
        Vector3::new(-1.0, 0.1, 1.0),
        Vector3::new(0.1, 0.1, 0.2),
    ];
    let cam1 = normalized_camera(Matrix3::identity(), Vector3::zeros());
    for z in 0..5 {
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            0.2,
            0.3,
            0.4,
            z as f64 / 5.0,
        ));
        for tx in (0..10).step_by(2) {
            let cam2 = normalized_camera(
                q.to_rotation_matrix().into_inner(),
                Vector3::new(tx as f64, 2.0, 3.0),
            );
            let q3 = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                0.21,
                0.31,
                0.41,
                z as f64 / 5.0,
            ));
            let cam3 = normalized_camera(
                q3.to_rotation_matrix().into_inner(),
                Vector3::new(tx as f64, 2.1, 3.1),
            );
            for point in &points {
                let pixel = |c: &Camera| c.intrinsics().project(&c.point_in_cam(point));
                let two = [
                    View::new(&cam1, pixel(&cam1)),
                    View::new(&cam2, pixel(&cam2)),
                ];
                for method in [Method::L2, Method::L1] {
                    let x = triangulate(method, &two).unwrap();
                    assert!(
                        (x - point).norm() < 1e-10,
                        "{method} z {z} tx {tx}: {x} vs {point}"
                    );
                }
                // TriangulateMultiViewPoint.Nominal: a third camera, N-view l2.
                let three = [two[0], two[1], View::new(&cam3, pixel(&cam3))];
                let x = triangulate(Method::L2, &three).unwrap();
                assert!(
                    (x - point).norm() < 1e-10,
                    "3-view z {z} tx {tx}: {x} vs {point}"
                );
            }
        }
    }
    // TriangulatePoint.ParallelRays: cam2 translated by (1, 0, 0), both observations at the
    // principal point.
    let cam2 = normalized_camera(Matrix3::identity(), Vector3::new(1.0, 0.0, 0.0));
    let views = [
        View::new(&cam1, Vector2::zeros()),
        View::new(&cam2, Vector2::zeros()),
    ];
    for method in [Method::L2, Method::L1] {
        assert_eq!(
            triangulate(method, &views),
            Err(TriangulationError::ParallelRays)
        );
        let result = triangulate_point(method, &views, &TriangulationOptions::default()).unwrap();
        assert_eq!(
            (result.status, result.position),
            (Status::LowParallax, None)
        );
    }
    // TriangulateMidPoint.BehindCameras: rays (0.1, 0, 1) from camera 1 and (-0.1, 0, 1)
    // from camera 2 (cam2_from_cam1 = translation (1, 0, 0)) diverge: the intersection is
    // behind both cameras.
    let views = [
        View::new(&cam1, Vector2::new(0.1, 0.0)),
        View::new(&cam2, Vector2::new(-0.1, 0.0)),
    ];
    for method in [Method::L2, Method::L1] {
        let result = triangulate_point(method, &views, &TriangulationOptions::default()).unwrap();
        assert_eq!(result.status, Status::BehindCamera, "{method}");
    }
}

#[test]
fn coincident_centres_and_observations_at_the_epipole_are_degenerate() {
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0);
    let c0 = Camera::new(k, Pose::from_center(Matrix3::identity(), Vector3::zeros())).unwrap();
    let c1 = Camera::new(
        k,
        Pose::from_center(
            rotation::exp(&Vector3::new(0.0, 0.2, 0.0)),
            Vector3::zeros(),
        ),
    )
    .unwrap();
    let views = [
        View::new(&c0, Vector2::new(300.0, 200.0)),
        View::new(&c1, Vector2::new(310.0, 220.0)),
    ];
    for method in [Method::L2, Method::L1] {
        assert!(matches!(
            triangulate(method, &views),
            Err(TriangulationError::Degenerate { .. })
        ));
    }
    // Forward motion: the epipole is the principal point; an observation there lies on
    // the baseline.
    let c1 = Camera::new(k, Pose::from_center(Matrix3::identity(), Vector3::z())).unwrap();
    let views = [
        View::new(&c0, Vector2::new(320.0, 240.0)),
        View::new(&c1, Vector2::new(330.0, 250.0)),
    ];
    for method in [Method::L2, Method::L1] {
        let result = triangulate_point(method, &views, &TriangulationOptions::default()).unwrap();
        assert_eq!(
            (result.status, result.position),
            (Status::Degenerate, None),
            "{method}"
        );
    }
}

#[test]
fn lindstrom_equals_exact_l2_up_to_its_noise_dependent_accuracy() {
    // methods.md: niter2 agrees with the exact optimum to ~1e-10 at 1 px, but is not exact:
    // at noise / focal near 0.01 it can sit ~1e-6 from the optimum. So: a tolerance that
    // grows with noise / focal, and a tight bound on the median.
    let mut rng = ChaCha8Rng::seed_from_u64(2010);
    let mut deviations = Vec::new();
    let mut worst_small_noise = 0.0f64;
    for case in 0..1500 {
        let (cameras, point) = random_scene(&mut rng, 2);
        let sigma = rng.random_range(0.1..5.0);
        let pixels = observe(&mut rng, &cameras, &point, sigma);
        let views: Vec<View<'_>> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| View::new(c, *p))
            .collect();
        let rotation_angle = rotation::angle_between(
            &cameras[0].cam_from_world().rotation,
            &cameras[1].cam_from_world().rotation,
        );
        assert!(
            rotation_angle > 1e-3,
            "case {case}: the scenes must have R != I"
        );
        let exact = triangulate(Method::L2, &views).unwrap();
        let lindstrom = triangulate(Method::Lindstrom, &views).unwrap();
        // Relative to the point's distance from the cameras.
        let scale = (exact - cameras[1].center()).norm();
        let deviation = (lindstrom - exact).norm() / scale;
        let focal = cameras
            .iter()
            .map(|c| c.intrinsics().mean_focal())
            .fold(f64::INFINITY, f64::min);
        let ratio = sigma / focal;
        let tolerance = if ratio < 0.002 { 1e-7 } else { 1e-4 };
        assert!(
            deviation <= tolerance,
            "case {case}: lindstrom {deviation:e} from exact l2 (noise / focal {ratio:.4})"
        );
        if ratio < 0.002 {
            worst_small_noise = worst_small_noise.max(deviation);
        }
        deviations.push(deviation);
    }
    deviations.sort_by(f64::total_cmp);
    let median = deviations[deviations.len() / 2];
    println!(
        "lindstrom vs exact l2 (1500 cases, 0.1-5 px): median {median:.2e}, \
         max {:.2e}, max where noise / focal < 0.002: {worst_small_noise:.2e}",
        deviations[deviations.len() - 1]
    );
    assert!(median < 1e-8, "median deviation {median:e}");
}
