//! The `uncertainty` method and the point covariances: special cases against the
//! closed forms and costs they reduce to, stationarity of the estimate, and calibration of
//! the covariances by Monte Carlo under the stated noise model.

#[allow(clippy::collapsible_if)]
mod common;

use common::scenes::{random_scene, unit_vector};
use nalgebra::{DMatrix, Matrix2, Matrix3, Matrix6, SMatrix, SVector, Vector2, Vector3};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use trilab::geometry::rotation::exp;
use trilab::geometry::{Camera, Intrinsics, Pose};
use trilab::triangulation::noise::rotation_sigma_per_axis;
use trilab::triangulation::{
    Method, Midpoint, TriangulationOptions, Triangulator, Uncertainty, View, fisher_covariance,
    point_covariance, propagated_covariance, triangulate_point, uncertainty_cost,
};

/// 95 % quantile of the chi-square distribution with 3 degrees of freedom.
const CHI2_3_95: f64 = 7.814727903251178;

fn gaussian<const N: usize>(rng: &mut impl Rng) -> SVector<f64, N> {
    SVector::from_fn(|_, _| StandardNormal.sample(rng))
}

/// A sample of `N(0, covariance)` (semi-definite allowed).
fn sample<const N: usize>(rng: &mut impl Rng, covariance: &SMatrix<f64, N, N>) -> SVector<f64, N> {
    let eigen = DMatrix::from_column_slice(N, N, covariance.as_slice()).symmetric_eigen();
    let root =
        &eigen.eigenvectors * DMatrix::from_diagonal(&eigen.eigenvalues.map(|e| e.max(0.0).sqrt()));
    let z = gaussian::<N>(rng);
    SVector::from_fn(|i, _| (0..N).map(|j| root[(i, j)] * z[j]).sum())
}

/// A random covariance `L L^T` with entries of `L` ~ N(0, scale^2), plus a floor.
fn random_covariance<const N: usize>(rng: &mut impl Rng, scale: f64) -> SMatrix<f64, N, N> {
    let l = SMatrix::<f64, N, N>::from_fn(|_, _| StandardNormal.sample(rng)) * scale;
    l * l.transpose() + SMatrix::identity() * (0.1 * scale * scale)
}

/// The given camera of the model: the true one with `R exp([w]x)` and centre `c + n`.
fn perturbed(camera: &Camera, w: &Vector3<f64>, n: &Vector3<f64>) -> Camera {
    Camera::new(
        *camera.intrinsics(),
        Pose::from_center(
            camera.cam_from_world().rotation * exp(w),
            camera.center() + n,
        ),
    )
    .unwrap()
}

fn mahalanobis(error: &Vector3<f64>, covariance: &Matrix3<f64>) -> f64 {
    (error.transpose() * covariance.try_inverse().unwrap() * error)[0]
}

/// Nelder-Mead minimisation of `f` from `start` with initial simplex size `size`.
fn nelder_mead(f: impl Fn(&Vector3<f64>) -> f64, start: Vector3<f64>, size: f64) -> Vector3<f64> {
    let mut simplex: Vec<(Vector3<f64>, f64)> = (0..4)
        .map(|k| {
            let mut p = start;
            if k > 0 {
                p[k - 1] += size;
            }
            (p, f(&p))
        })
        .collect();
    for _ in 0..20_000 {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let spread = (simplex[3].0 - simplex[0].0).norm();
        if spread < 1e-13 * (1.0 + simplex[0].0.norm()) {
            break;
        }
        let centroid = (simplex[0].0 + simplex[1].0 + simplex[2].0) / 3.0;
        let worst = simplex[3];
        let reflect = centroid + (centroid - worst.0);
        let fr = f(&reflect);
        if fr < simplex[0].1 {
            let expand = centroid + (centroid - worst.0) * 2.0;
            let fe = f(&expand);
            simplex[3] = if fe < fr { (expand, fe) } else { (reflect, fr) };
        } else if fr < simplex[2].1 {
            simplex[3] = (reflect, fr);
        } else {
            let contract = centroid + (worst.0 - centroid) * 0.5;
            let fc = f(&contract);
            if fc < worst.1 {
                simplex[3] = (contract, fc);
            } else {
                let best = simplex[0].0;
                for vertex in simplex.iter_mut().skip(1) {
                    let p = best + (vertex.0 - best) * 0.5;
                    *vertex = (p, f(&p));
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    simplex[0].0
}

fn noisy_scene(
    rng: &mut ChaCha8Rng,
    n: usize,
    sigma_px: f64,
) -> (Vec<Camera>, Vector3<f64>, Vec<Vector2<f64>>) {
    let (cameras, point) = random_scene(rng, n);
    let pixels = common::scenes::observe(rng, &cameras, &point, sigma_px);
    (cameras, point, pixels)
}

#[test]
fn pure_centre_noise_gives_the_midpoint() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for trial in 0..50 {
        let (cameras, _, pixels) = noisy_scene(&mut rng, 2 + trial % 4, 3.0);
        let views: Vec<View> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| {
                View::new(c, *p)
                    .with_pixel_sigma(0.0)
                    .with_pose_sigmas(0.05, 0.0)
            })
            .collect();
        let got = Uncertainty::default().triangulate(&views).unwrap();
        let midpoint = Midpoint.triangulate(&views).unwrap().point;
        assert!(got.converged);
        assert!(
            (got.point - midpoint).norm() < 1e-9 * (1.0 + midpoint.norm()),
            "trial {trial}"
        );
    }
}

/// Weighted mid-point with `W_i = pinv(P_i Sigma_i P_i)`, `P_i = I - d_i d_i^T`: the
/// estimate and covariance for centre noise of covariance `Sigma_i`, in closed form.
fn centre_noise_closed_form(
    views: &[View],
    centre_covariances: &[Matrix3<f64>],
) -> (Vector3<f64>, Matrix3<f64>) {
    let mut information = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for (view, sigma) in views.iter().zip(centre_covariances) {
        let d = view.camera.direction_in_world(&view.pixel);
        let p = Matrix3::identity() - d * d.transpose();
        let w = (p * sigma * p).pseudo_inverse(1e-12).unwrap();
        information += w;
        b += w * view.camera.center();
    }
    let covariance = information.try_inverse().unwrap();
    (covariance * b, covariance)
}

#[test]
fn anisotropic_centre_noise_matches_the_closed_form_estimate_and_covariance() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for trial in 0..30 {
        let (cameras, _, pixels) = noisy_scene(&mut rng, 2 + trial % 3, 2.0);
        let centre_covariances: Vec<Matrix3<f64>> = cameras
            .iter()
            .map(|_| random_covariance(&mut rng, 0.03))
            .collect();
        let views: Vec<View> = cameras
            .iter()
            .zip(&pixels)
            .zip(&centre_covariances)
            .map(|((c, p), s)| {
                let mut pose = Matrix6::zeros();
                pose.fixed_view_mut::<3, 3>(3, 3).copy_from(s);
                View::new(c, *p)
                    .with_pixel_sigma(0.0)
                    .with_pose_covariance(pose)
            })
            .collect();
        let (point, covariance) = centre_noise_closed_form(&views, &centre_covariances);
        let got = Uncertainty::default().triangulate(&views).unwrap().point;
        assert!(
            (got - point).norm() < 1e-8 * (1.0 + point.norm()),
            "trial {trial}: {got} vs {point}"
        );
        let fisher = fisher_covariance(&views, &got).unwrap();
        assert!(
            (fisher - covariance).norm() < 1e-8 * covariance.norm(),
            "trial {trial}"
        );
        // The estimator is linear in the centres here, so propagation is exact too.
        let propagated = propagated_covariance(
            Method::Uncertainty,
            &views,
            &TriangulationOptions::default(),
        )
        .unwrap();
        assert!(
            (propagated - covariance).norm() < 1e-5 * covariance.norm(),
            "trial {trial}: {propagated} vs {covariance}"
        );
    }
}

#[test]
fn midpoint_covariance_under_isotropic_centre_noise_is_the_closed_form() {
    // Mid-point X = (sum A_i)^-1 sum A_i c_i is linear in the centres: with centre noise
    // sc^2 I its covariance is sc^2 (sum A_i)^-1 (A_i^2 = A_i).
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let sc = 0.04;
    for trial in 0..20 {
        let (cameras, _, pixels) = noisy_scene(&mut rng, 2 + trial % 4, 1.0);
        let views: Vec<View> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| {
                View::new(c, *p)
                    .with_pixel_sigma(0.0)
                    .with_pose_sigmas(sc, 0.0)
            })
            .collect();
        let a: Matrix3<f64> = views
            .iter()
            .map(|v| {
                let d = v.camera.direction_in_world(&v.pixel);
                Matrix3::identity() - d * d.transpose()
            })
            .sum();
        let expected = a.try_inverse().unwrap() * (sc * sc);
        let got = propagated_covariance(Method::Midpoint, &views, &TriangulationOptions::default())
            .unwrap();
        assert!(
            (got - expected).norm() < 1e-6 * expected.norm(),
            "trial {trial}"
        );
    }
}

fn sum_of_squared_sines(views: &[View], point: &Vector3<f64>) -> f64 {
    views
        .iter()
        .map(|v| {
            let offset = point - v.camera.center();
            let d = v.camera.direction_in_world(&v.pixel);
            d.cross(&offset).norm_squared() / offset.norm_squared()
        })
        .sum()
}

#[test]
fn pure_orientation_noise_minimises_the_sum_of_squared_sines() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for trial in 0..30 {
        let (cameras, truth, pixels) = noisy_scene(&mut rng, 2 + trial % 4, 3.0);
        let views: Vec<View> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| {
                View::new(c, *p)
                    .with_pixel_sigma(0.0)
                    .with_pose_sigmas(0.0, 1e-3)
            })
            .collect();
        let got = Uncertainty::default().triangulate(&views).unwrap().point;
        let scale = (truth - cameras[0].center()).norm();
        let oracle = nelder_mead(|x| sum_of_squared_sines(&views, x), truth, 0.01 * scale);
        assert!(
            (got - oracle).norm() < 1e-6 * scale,
            "trial {trial}: {got} vs {oracle}"
        );
        assert!(
            sum_of_squared_sines(&views, &got)
                <= sum_of_squared_sines(&views, &oracle) * (1.0 + 1e-9)
        );
    }
}

#[test]
fn two_view_pure_orientation_noise_agrees_with_lee_and_civeras_closed_form_angular_l2() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let angular_l2: Method = "angular-l2".parse().unwrap();
    let options = TriangulationOptions::default();
    for trial in 0..50 {
        let (cameras, truth, pixels) = noisy_scene(&mut rng, 2, 2.0);
        let views: Vec<View> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| {
                View::new(c, *p)
                    .with_pixel_sigma(0.0)
                    .with_pose_sigmas(0.0, 1e-3)
            })
            .collect();
        let got = Uncertainty::default().triangulate(&views).unwrap().point;
        let closed_form = angular_l2.triangulate(&views, &options).unwrap().point;
        let scale = (truth - cameras[0].center()).norm();
        assert!(
            (got - closed_form).norm() < 1e-7 * scale,
            "trial {trial}: {got} vs {closed_form}"
        );
    }
}

/// Views with random full pose covariances and anisotropic pixel covariances.
fn general_views<'a>(
    rng: &mut ChaCha8Rng,
    cameras: &'a [Camera],
    pixels: &[Vector2<f64>],
) -> Vec<View<'a>> {
    cameras
        .iter()
        .zip(pixels)
        .map(|(c, p)| {
            View::new(c, *p)
                .with_pose_covariance(random_covariance::<6>(rng, 0.01))
                .with_pixel_covariance(random_covariance::<2>(rng, 1.0))
        })
        .collect()
}

#[test]
fn estimate_is_a_stationary_point_and_a_minimum_of_its_cost() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for trial in 0..30 {
        let (cameras, _, pixels) = noisy_scene(&mut rng, 2 + trial % 4, 2.0);
        let views = general_views(&mut rng, &cameras, &pixels);
        let estimate = Uncertainty::default().triangulate(&views).unwrap();
        assert!(estimate.converged, "trial {trial}");
        let x = estimate.point;
        let covariance = fisher_covariance(&views, &x).unwrap();
        let std = covariance.diagonal().map(f64::sqrt);
        let f = |p: &Vector3<f64>| uncertainty_cost(&views, p).unwrap();
        let gradient_at = |p: &Vector3<f64>| {
            Vector3::from_fn(|k, _| {
                let h = 1e-4 * std[k];
                let mut e = Vector3::zeros();
                e[k] = h;
                (f(&(p + e)) - f(&(p - e))) / (2.0 * h) * std[k]
            })
        };
        // In units of one standard deviation, the cost's gradient is ~2 one sigma away.
        let at_estimate = gradient_at(&x).norm();
        let nearby = gradient_at(&(x + std.component_mul(&unit_vector(&mut rng)))).norm();
        assert!(
            at_estimate < 1e-4 * nearby,
            "trial {trial}: {at_estimate} vs {nearby}"
        );
        for _ in 0..10 {
            let step = std.component_mul(&unit_vector(&mut rng)) * 0.1;
            assert!(f(&(x + step)) > f(&x), "trial {trial}");
        }
    }
}

#[test]
fn default_uncertainty_is_first_order_l2_reprojection() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let (mut difference, mut error) = (0.0, 0.0);
    for trial in 0..40 {
        let (cameras, truth, pixels) = noisy_scene(&mut rng, 2 + trial % 3, 1.0);
        let views: Vec<View> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| View::new(c, *p))
            .collect();
        let got = Uncertainty::default().triangulate(&views).unwrap().point;
        let reprojection = |x: &Vector3<f64>| -> f64 {
            views
                .iter()
                .map(|v| {
                    let q = v.camera.point_in_cam(x);
                    (v.camera.intrinsics().project(&q) - v.pixel).norm_squared()
                })
                .sum()
        };
        let scale = (truth - cameras[0].center()).norm();
        let l2 = nelder_mead(reprojection, got, 0.001 * scale);
        difference += (got - l2).norm();
        error += (l2 - truth).norm();
    }
    assert!(
        difference < 0.02 * error,
        "difference {difference} vs error {error}"
    );
}

#[test]
fn fisher_covariance_equals_the_propagated_covariance_on_exact_data() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for trial in 0..20 {
        let (cameras, _, pixels) = noisy_scene(&mut rng, 2 + trial % 4, 0.0);
        let views = general_views(&mut rng, &cameras, &pixels);
        let x = Uncertainty::default().triangulate(&views).unwrap().point;
        let fisher = fisher_covariance(&views, &x).unwrap();
        let propagated = propagated_covariance(
            Method::Uncertainty,
            &views,
            &TriangulationOptions::default(),
        )
        .unwrap();
        assert!(
            (fisher - propagated).norm() < 1e-4 * fisher.norm(),
            "trial {trial}: {fisher} vs {propagated}"
        );
    }
}

#[test]
fn options_covariance_attaches_a_covariance_only_when_asked() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (cameras, _, pixels) = noisy_scene(&mut rng, 3, 1.0);
    let views: Vec<View> = cameras
        .iter()
        .zip(&pixels)
        .map(|(c, p)| View::new(c, *p))
        .collect();
    let mut options = TriangulationOptions::default();
    for method in [Method::Midpoint, Method::Uncertainty] {
        assert_eq!(
            triangulate_point(method, &views, &options)
                .unwrap()
                .covariance,
            None
        );
    }
    options.covariance = true;
    for method in [Method::Midpoint, Method::Uncertainty] {
        let result = triangulate_point(method, &views, &options).unwrap();
        let expected =
            point_covariance(method, &views, &options, &result.position.unwrap()).unwrap();
        assert_eq!(result.covariance, Some(expected));
        assert!(expected.symmetric_eigenvalues().iter().all(|&e| e > 0.0));
    }
    let bad = [views[0].with_pixel_sigma(f64::INFINITY), views[1]];
    assert_eq!(
        triangulate_point(Method::Midpoint, &bad, &options)
            .unwrap_err()
            .to_string(),
        "observation 0: pixel_covariance is not finite"
    );
}

/// Three cameras of the paper's synthetic reconstruction, K = 300 px, looking at the origin.
fn paper_cameras() -> Vec<Camera> {
    let k = Intrinsics::new(300.0, 300.0, 320.0, 240.0);
    [[-7.0, 3.0, 0.0], [-10.0, -3.0, 1.0], [-8.0, 0.0, -2.0]]
        .iter()
        .map(|c| Camera::look_at(k, Vector3::from(*c), Vector3::zeros(), Vector3::z()).unwrap())
        .collect()
}

/// How the pose errors of a calibration trial are drawn.
#[derive(Clone, Copy)]
enum PoseDraw {
    /// `(w, n) ~ N(0, Sigma_pose)`: exactly the stated model.
    Gaussian,
    /// The paper's protocol: `w = theta a`, `a` uniform, `theta ~ N(0, 3 sr^2)`, which has
    /// the per-axis variance `sr^2` but is not Gaussian.
    Protocol,
}

/// Per camera: the pixel covariance and the pose covariance of a trial.
type ViewModels = dyn Fn(
    &mut ChaCha8Rng,
    &[Camera],
    &[Vector2<f64>],
) -> Vec<(Matrix2<f64>, Option<Matrix6<f64>>)>;

/// Fraction of trials whose true point lies inside the reported 95 % ellipsoid.
fn coverage(
    seed: u64,
    trials: usize,
    method: Method,
    draw: PoseDraw,
    make_views: &ViewModels,
) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let truths = paper_cameras();
    let options = TriangulationOptions::default();
    let mut inside = 0;
    for _ in 0..trials {
        let point = Vector3::new(
            rng.random_range(-1.5..1.5),
            rng.random_range(-4.0..4.0),
            rng.random_range(-3.0..3.0),
        );
        let exact: Vec<Vector2<f64>> = truths.iter().map(|c| c.project(&point).unwrap()).collect();
        let models = make_views(&mut rng, &truths, &exact);
        let given: Vec<Camera> = truths
            .iter()
            .zip(&models)
            .map(|(camera, (_, pose))| {
                let e = pose.map_or_else(SVector::<f64, 6>::zeros, |p| match draw {
                    PoseDraw::Gaussian => sample(&mut rng, &p),
                    PoseDraw::Protocol => {
                        let sr = p[(0, 0)].sqrt();
                        let theta: f64 = StandardNormal.sample(&mut rng);
                        let w = unit_vector(&mut rng) * (theta * sr * 3f64.sqrt());
                        let n = sample(&mut rng, &p.fixed_view::<3, 3>(3, 3).into_owned());
                        SVector::<f64, 6>::from_iterator(w.iter().chain(n.iter()).copied())
                    }
                });
                perturbed(
                    camera,
                    &e.fixed_rows::<3>(0).into_owned(),
                    &e.fixed_rows::<3>(3).into_owned(),
                )
            })
            .collect();
        let views: Vec<View> = given
            .iter()
            .zip(&exact)
            .zip(&models)
            .map(|((camera, pixel), (pixel_covariance, pose))| {
                let view = View::new(camera, pixel + sample(&mut rng, pixel_covariance))
                    .with_pixel_covariance(*pixel_covariance);
                match pose {
                    Some(p) => view.with_pose_covariance(*p),
                    None => view,
                }
            })
            .collect();
        let estimate = method.triangulate(&views, &options).unwrap().point;
        let covariance = point_covariance(method, &views, &options, &estimate).unwrap();
        if mahalanobis(&(estimate - point), &covariance) <= CHI2_3_95 {
            inside += 1;
        }
    }
    inside as f64 / trials as f64
}

/// 2000 trials: the binomial standard error of a 95 % coverage is 0.49 %, so the accepted
/// band [93 %, 97 %] is about 4 standard errors wide on each side.
const TRIALS: usize = 2000;

fn isotropic(
    _: &mut ChaCha8Rng,
    cameras: &[Camera],
    _: &[Vector2<f64>],
) -> Vec<(Matrix2<f64>, Option<Matrix6<f64>>)> {
    let sr = rotation_sigma_per_axis(0.2f64.to_radians());
    cameras
        .iter()
        .map(|_| {
            (
                Matrix2::identity() * 0.25,
                Some(trilab::triangulation::noise::pose_covariance_from_sigmas(
                    0.02, sr,
                )),
            )
        })
        .collect()
}

fn full(
    rng: &mut ChaCha8Rng,
    cameras: &[Camera],
    _: &[Vector2<f64>],
) -> Vec<(Matrix2<f64>, Option<Matrix6<f64>>)> {
    cameras
        .iter()
        .map(|_| {
            let mut pose = random_covariance::<6>(rng, 0.01);
            // Rotation block in radians: scale it to ~1e-3 rad.
            for i in 0..6 {
                for j in 0..6 {
                    pose[(i, j)] *= if i < 3 { 0.15 } else { 1.0 } * if j < 3 { 0.15 } else { 1.0 };
                }
            }
            (random_covariance::<2>(rng, 0.7), Some(pose))
        })
        .collect()
}

fn pixels_only(
    _: &mut ChaCha8Rng,
    cameras: &[Camera],
    _: &[Vector2<f64>],
) -> Vec<(Matrix2<f64>, Option<Matrix6<f64>>)> {
    cameras
        .iter()
        .map(|_| (Matrix2::identity(), None))
        .collect()
}

fn assert_calibrated(name: &str, fraction: f64) {
    println!("{name}: 95 % ellipsoid coverage {:.2} %", 100.0 * fraction);
    assert!(
        (0.93..=0.97).contains(&fraction),
        "{name}: coverage {fraction}"
    );
}

#[test]
fn uncertainty_covariance_is_calibrated_under_isotropic_pose_and_pixel_noise() {
    assert_calibrated(
        "uncertainty, isotropic",
        coverage(
            10,
            TRIALS,
            Method::Uncertainty,
            PoseDraw::Gaussian,
            &isotropic,
        ),
    );
}

#[test]
fn uncertainty_covariance_is_calibrated_under_full_correlated_covariances() {
    assert_calibrated(
        "uncertainty, full",
        coverage(11, TRIALS, Method::Uncertainty, PoseDraw::Gaussian, &full),
    );
}

#[test]
fn midpoint_covariance_is_calibrated_under_pixel_noise_and_under_pose_noise() {
    assert_calibrated(
        "midpoint, pixels",
        coverage(
            12,
            TRIALS,
            Method::Midpoint,
            PoseDraw::Gaussian,
            &pixels_only,
        ),
    );
    assert_calibrated(
        "midpoint, isotropic",
        coverage(13, TRIALS, Method::Midpoint, PoseDraw::Gaussian, &isotropic),
    );
}

#[test]
fn uncertainty_covariance_is_calibrated_under_the_papers_non_gaussian_orientation_noise() {
    // The point error sums several independent non-Gaussian terms, close enough to Gaussian
    // for the same band to hold (measured, not assumed).
    let fraction = coverage(
        14,
        TRIALS,
        Method::Uncertainty,
        PoseDraw::Protocol,
        &isotropic,
    );
    assert_calibrated("uncertainty, protocol rotation noise", fraction);
}
