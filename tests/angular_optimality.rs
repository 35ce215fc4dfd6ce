//! Each angular method is the global minimum of its own cost: compared with a brute-force
//! scan of the pencil of epipolar planes on noisy two-view cases.

mod common;

use common::pencil::{Pencil, PlaneResiduals};
use common::scenes::{observe, random_scene};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trilab::triangulation::{Method, TriangulationOptions, View};

const CASES: usize = 1000;
/// Pencil samples before golden-section refinement.
const SAMPLES: usize = 720;
/// The closed form may not beat the true minimum; the scan finds it to ~1e-12 relative.
const RELATIVE: f64 = 1e-9;
const ABSOLUTE: f64 = 1e-14;

/// Angles (radians) between each observed ray and the line from its centre to `point`.
fn line_angles(views: &[View<'_>], point: &Vector3<f64>) -> [f64; 2] {
    let mut angles = [0.0; 2];
    for (angle, view) in angles.iter_mut().zip(views) {
        let f = view.camera.bearing_in_cam(&view.pixel);
        let v = view.camera.point_in_cam(point);
        *angle = f.cross(&v).norm().atan2(f.dot(&v).abs());
    }
    angles
}

type Cost = fn([f64; 2]) -> f64;

fn check(method: Method, cost: Cost) {
    let mut rng = ChaCha8Rng::seed_from_u64(0xa461_0001);
    let options = TriangulationOptions::default();
    let (mut worst_gap, mut worst_case) = (0.0f64, 0);
    for case in 0..CASES {
        let (cameras, point) = random_scene(&mut rng, 2);
        let sigma = rng.random_range(0.5..10.0);
        let pixels = observe(&mut rng, &cameras, &point, sigma);
        let views = [
            View::new(&cameras[0], pixels[0]),
            View::new(&cameras[1], pixels[1]),
        ];
        let estimate = method.triangulate(&views, &options).unwrap();
        let achieved = cost(line_angles(&views, &estimate.point));
        let pencil = Pencil::new(&views);
        let best = pencil.minimum(SAMPLES, |r: &PlaneResiduals| cost(r.angle));
        assert!(
            achieved <= best * (1.0 + RELATIVE) + ABSOLUTE,
            "{method} case {case}: cost {achieved:e} above the pencil minimum {best:e}"
        );
        assert!(
            achieved >= best * (1.0 - RELATIVE) - ABSOLUTE,
            "{method} case {case}: cost {achieved:e} below the pencil minimum {best:e}: oracle broken"
        );
        let gap = (achieved - best).abs() / best.max(1e-300);
        if gap > worst_gap {
            (worst_gap, worst_case) = (gap, case);
        }
    }
    println!(
        "{method}: worst relative gap to the pencil minimum {worst_gap:.2e} (case {worst_case})"
    );
}

#[test]
fn angular_l1_minimises_the_sum_of_angles() {
    check(Method::AngularL1, |a| a[0] + a[1]);
}

#[test]
fn angular_l2_minimises_the_sum_of_squared_sines() {
    check(Method::AngularL2, |a| {
        a[0].sin().powi(2) + a[1].sin().powi(2)
    });
}

#[test]
fn angular_linf_minimises_the_largest_angle() {
    check(Method::AngularLinf, |a| a[0].max(a[1]));
}

/// lindstrom's reprojection cost against the pencil's exact L2 minimum (sum of squared pixel
/// distances to the epipolar lines), with R != I in every scene. niter2 is not exact: the
/// gap grows with noise / focal (methods.md), so the bound is tight for small noise only,
/// plus a bound on the median.
#[test]
fn lindstrom_reaches_the_l2_minimum_of_the_pencil() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x11d5_0001);
    let options = TriangulationOptions::default();
    let mut gaps = Vec::with_capacity(CASES);
    for case in 0..CASES {
        let (cameras, point) = random_scene(&mut rng, 2);
        let sigma = rng.random_range(0.2..5.0);
        let pixels = observe(&mut rng, &cameras, &point, sigma);
        let views = [
            View::new(&cameras[0], pixels[0]),
            View::new(&cameras[1], pixels[1]),
        ];
        let x = Method::Lindstrom
            .triangulate(&views, &options)
            .unwrap()
            .point;
        let achieved: f64 = views
            .iter()
            .map(|v| {
                (v.camera.intrinsics().project(&v.camera.point_in_cam(&x)) - v.pixel).norm_squared()
            })
            .sum();
        let best =
            Pencil::new(&views).minimum(SAMPLES, |r| r.pixel[0].powi(2) + r.pixel[1].powi(2));
        let gap = (achieved - best) / best;
        let focal = cameras[0].intrinsics().fx.min(cameras[1].intrinsics().fx);
        let bound = if sigma / focal < 0.002 { 1e-7 } else { 1e-4 };
        assert!(
            gap >= -RELATIVE,
            "case {case}: lindstrom {achieved:e} below the minimum {best:e}"
        );
        assert!(
            gap <= bound,
            "case {case}: lindstrom {achieved:e} above the minimum {best:e} ({gap:e})"
        );
        gaps.push(gap.abs());
    }
    gaps.sort_by(f64::total_cmp);
    let median = gaps[CASES / 2];
    println!(
        "lindstrom: relative gap to the L2 minimum: median {median:.2e}, max {:.2e}",
        gaps[CASES - 1]
    );
    assert!(median <= 1e-9, "median gap {median:e}");
}
