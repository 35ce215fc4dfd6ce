//! Relative-pose accuracy of the two-view estimators on random scenes: the essential-matrix
//! solver (five-point, eight-point) with and without RANSAC, on the seeded scenes of the
//! sfm tests (`tests/common/sfm_scenes.rs`), 1 px pixel noise. Prints, per configuration, the median,
//! 99th percentile and largest rotation error of camera 1 and how many scenes exceed 10 and
//! 45 degrees.
//!
//! Run: `cargo run --release --example pose_accuracy [scenes]` (default 2000).

#[path = "../tests/common/sfm_scenes.rs"]
mod sfm_scenes;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use trilab::sfm::{
    EssentialSolver, EstimationOptions, RansacOptions, ReconstructionOptions, reconstruct,
};

fn main() {
    let scenes: u64 = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("scenes: a positive integer"))
        .unwrap_or(2000);
    println!("| points | solver | RANSAC | median | p99 | max | > 10 deg | > 45 deg |");
    println!("|---|---|---|---|---|---|---|---|");
    for points in [20, 50] {
        for (solver, name) in [
            (EssentialSolver::FivePoint, "five-point"),
            (EssentialSolver::EightPoint, "eight-point"),
        ] {
            for ransac in [None, Some(RansacOptions::default())] {
                let mut rng = ChaCha8Rng::seed_from_u64(7);
                let mut errors: Vec<f64> = (0..scenes)
                    .map(|seed| {
                        let input = sfm_scenes::scene(&mut rng, 2, points, 1.0).input(vec![]);
                        let options = ReconstructionOptions {
                            estimation: EstimationOptions {
                                solver,
                                threshold_px: 2.0,
                                ransac,
                            },
                            seed,
                            ..Default::default()
                        };
                        reconstruct(&input, &options)
                            .ok()
                            .and_then(|r| r.camera_errors)
                            .map_or(f64::INFINITY, |e| e[0].rotation_error_deg)
                    })
                    .collect();
                errors.sort_by(f64::total_cmp);
                let n = errors.len();
                let over = |limit: f64| errors.iter().filter(|&&e| e > limit).count();
                println!(
                    "| {points} | {name} | {} | {:.2} | {:.2} | {:.1} | {} | {} |",
                    if ransac.is_some() {
                        "MSAC"
                    } else {
                        "all points"
                    },
                    errors[n / 2],
                    errors[n * 99 / 100],
                    errors[n - 1],
                    over(10.0),
                    over(45.0),
                );
            }
        }
    }
}
