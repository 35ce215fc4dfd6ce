//! irmp ends at its fixed point and (almost always) lowers its cost, the sum of squared
//! sines of the angular errors, below the mid-point it starts from.

mod common;

use common::scenes::{observe, random_scene};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trilab::triangulation::{Irmp, Method, TriangulationOptions, Triangulator, View};

const CASES: usize = 1000;

/// `sum_i sin^2` of the angle at centre `i` between the observed ray and the point.
fn cost(views: &[View<'_>], point: &Vector3<f64>) -> f64 {
    views
        .iter()
        .map(|v| {
            let d = v.camera.direction_in_world(&v.pixel);
            let r = point - v.camera.center();
            d.cross(&r).norm_squared() / r.norm_squared()
        })
        .sum()
}

#[test]
fn irmp_stops_at_its_fixed_point_and_lowers_the_midpoint_cost() {
    let options = TriangulationOptions::default();
    let irmp = Irmp::new(&options);
    let mut rng = ChaCha8Rng::seed_from_u64(0x1e3e_0001);
    let (mut worst_step, mut worst_increase, mut rises) = (0.0f64, f64::NEG_INFINITY, 0);
    for case in 0..CASES {
        let n = 2 + case % 9;
        let (cameras, point) = random_scene(&mut rng, n);
        let sigma = rng.random_range(0.5..5.0);
        let pixels = observe(&mut rng, &cameras, &point, sigma);
        let views: Vec<View<'_>> = cameras
            .iter()
            .zip(&pixels)
            .map(|(c, p)| View::new(c, *p))
            .collect();
        let estimate = irmp.triangulate(&views).unwrap();
        assert!(estimate.converged, "case {case} hit the iteration cap");
        let next = Irmp::step(&views, &estimate.point).unwrap();
        let nearest = cameras
            .iter()
            .map(|c| (estimate.point - c.center()).norm())
            .fold(f64::INFINITY, f64::min);
        let step = (next - estimate.point).norm() / nearest;
        assert!(
            step <= options.tolerance,
            "case {case}: one more step moves {step:e}"
        );
        worst_step = worst_step.max(step);
        let start = Method::Midpoint
            .triangulate(&views, &options)
            .unwrap()
            .point;
        let (before, after) = (cost(&views, &start), cost(&views, &estimate.point));
        rises += usize::from(after > before);
        worst_increase = worst_increase.max((after - before) / before);
    }
    println!(
        "irmp: largest extra step {worst_step:.2e}; cost above the mid-point's in {rises} of \
         {CASES} cases, by at most {worst_increase:.2e} relative"
    );
    // The fixed point of the reweighting is not exactly the minimiser of sum sin^2 (the
    // weights' own gradient is ignored), so a rise is possible; measured: 3 of 1000, at
    // most 1.4e-3 relative. Asserted with margin.
    assert!(
        rises * 100 <= CASES,
        "cost rose in {rises} of {CASES} cases"
    );
    assert!(worst_increase <= 1e-2, "cost rose by {worst_increase:e}");
}

#[test]
fn irmp_reports_the_iteration_cap() {
    let options = TriangulationOptions {
        max_iterations: 1,
        tolerance: 0.0,
        ..TriangulationOptions::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (cameras, point) = random_scene(&mut rng, 3);
    let pixels = observe(&mut rng, &cameras, &point, 2.0);
    let views: Vec<View<'_>> = cameras
        .iter()
        .zip(&pixels)
        .map(|(c, p)| View::new(c, *p))
        .collect();
    let estimate = Method::Irmp.triangulate(&views, &options).unwrap();
    assert!(!estimate.converged);
}
