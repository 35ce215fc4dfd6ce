//! Measures the `uncertainty` method against mid-point and L2 under the paper's camera-pose
//! noise (docs/paper-protocol.md, sensitivity experiments), with the ratio of position to
//! orientation noise varied and with the method told wrong sigmas.
//!
//! Run: `cargo run --example uncertainty_sweep`. Prints markdown tables of the
//! mean position error per configuration, noise setting and method (400 trials each, seeded;
//! the paired difference of `uncertainty` minus each classic method with its standard error),
//! and the 95 % ellipsoid coverage of the `uncertainty` covariance when told the truth.

use nalgebra::{Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use trilab::geometry::rotation::exp;
use trilab::geometry::{Camera, Intrinsics, Pose};
use trilab::triangulation::noise::rotation_sigma_per_axis;
use trilab::triangulation::{Method, TriangulationOptions, View, fisher_covariance};

const TRIALS: u64 = 400;
const SEED: u64 = 20261214;
const CHI2_3_95: f64 = 7.814727903251178;

fn configurations() -> Vec<(&'static str, Vec<Camera>)> {
    let k = Intrinsics::new(300.0, 300.0, 320.0, 240.0);
    let at_origin = |c: [f64; 3]| {
        Camera::look_at(k, Vector3::from(c), Vector3::zeros(), Vector3::z()).expect("valid camera")
    };
    let along_x = |c: [f64; 3]| {
        let c = Vector3::from(c);
        Camera::look_at(k, c, c + Vector3::x(), Vector3::z()).expect("valid camera")
    };
    vec![
        (
            "conf 1",
            vec![at_origin([-5.0, -1.0, 0.0]), at_origin([-5.0, 1.0, 0.0])],
        ),
        (
            "conf 2",
            vec![at_origin([-12.0, 0.0, 0.0]), at_origin([-2.0, 0.0, 0.0])],
        ),
        (
            "conf 3",
            vec![along_x([-10.0, 2.0, -1.0]), along_x([-5.0, -2.0, 1.0])],
        ),
    ]
}

fn unit_vector(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
        if v.norm() > 1e-6 {
            return v.normalize();
        }
    }
}

/// Noise actually applied (`s_c` world units, `s_r` radians of the protocol's angle) and
/// the sigmas the `uncertainty` method is told (position, rotation per axis).
#[derive(Clone, Copy)]
struct Setting {
    s_c: f64,
    s_r: f64,
    told_position: f64,
    told_rotation: f64,
    /// Draw `w ~ N(0, (s_r^2 / 3) I)` instead of the protocol's uniform-axis rotation.
    gaussian: bool,
}

/// What one setting measured.
struct Outcome {
    /// Mean position error of midpoint, l2, uncertainty.
    means: [f64; 3],
    /// Mean and standard error of the paired differences uncertainty - midpoint and
    /// uncertainty - l2.
    differences: [(f64, f64); 2],
    /// Fraction of trials inside the reported 95 % ellipsoid.
    coverage: f64,
    /// Trials where some method failed (excluded from every mean).
    failed: u64,
}

/// Mean position error of each method (midpoint, l2, uncertainty) and the coverage of the
/// uncertainty covariance, over `TRIALS` seeded trials.
fn run(cameras: &[Camera], setting: Setting, stream: u64) -> Outcome {
    let options = TriangulationOptions::default();
    let mut errors: Vec<[f64; 3]> = Vec::new();
    let mut inside = 0;
    let mut failed = 0;
    for trial in 0..TRIALS {
        let mut rng = ChaCha8Rng::seed_from_u64(SEED ^ (stream << 20) ^ trial);
        let point = unit_vector(&mut rng) * (0.25 * rng.random::<f64>().cbrt());
        let pixels: Vec<Vector2<f64>> = cameras
            .iter()
            .map(|c| c.project(&point).expect("visible"))
            .collect();
        let given: Vec<Camera> = cameras
            .iter()
            .map(|camera| {
                let n = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng)) * setting.s_c;
                let w = if setting.gaussian {
                    Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng))
                        * rotation_sigma_per_axis(setting.s_r)
                } else {
                    let theta: f64 = StandardNormal.sample(&mut rng);
                    unit_vector(&mut rng) * (theta * setting.s_r)
                };
                Camera::new(
                    *camera.intrinsics(),
                    Pose::from_center(
                        camera.cam_from_world().rotation * exp(&w),
                        camera.center() + n,
                    ),
                )
                .expect("valid camera")
            })
            .collect();
        let views: Vec<View> = given
            .iter()
            .zip(&pixels)
            .map(|(c, p)| {
                View::new(c, *p)
                    .with_pixel_sigma(0.0)
                    .with_pose_sigmas(setting.told_position, setting.told_rotation)
            })
            .collect();
        let estimates: Vec<_> = [Method::Midpoint, Method::L2, Method::Uncertainty]
            .iter()
            .map(|method| method.triangulate(&views, &options).map(|e| e.point))
            .collect();
        let [Ok(midpoint), Ok(l2), Ok(uncertainty)] = estimates[..] else {
            failed += 1;
            continue;
        };
        errors.push([midpoint, l2, uncertainty].map(|x| (x - point).norm()));
        if let Some(information) = fisher_covariance(&views, &uncertainty)
            .ok()
            .and_then(|c| c.try_inverse())
        {
            let e = uncertainty - point;
            inside += u32::from((e.transpose() * information * e)[0] <= CHI2_3_95);
        }
    }
    let n = errors.len().max(1) as f64;
    let means = [0, 1, 2].map(|m| errors.iter().map(|e| e[m]).sum::<f64>() / n);
    let differences = [0, 1].map(|m| {
        let d: Vec<f64> = errors.iter().map(|e| e[2] - e[m]).collect();
        let mean = d.iter().sum::<f64>() / n;
        let variance = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        (mean, (variance / n).sqrt())
    });
    Outcome {
        means,
        differences,
        coverage: f64::from(inside) / n,
        failed,
    }
}

fn row(o: &Outcome) -> String {
    let [(dm, sm), (dl, sl)] = o.differences;
    format!(
        "{:.5} | {:.5} | {:.5} | {dm:+.5} +/- {sm:.5} | {dl:+.5} +/- {sl:.5} | {:.1} % | {}",
        o.means[0],
        o.means[1],
        o.means[2],
        100.0 * o.coverage,
        o.failed
    )
}

const HEADER: &str =
    "midpoint | l2 | uncertainty | unc - mid | unc - l2 | coverage 95 % | failed |";
const RULE: &str = "---|---|---|---|---|---|---|";

fn main() {
    let configurations = configurations();
    println!("## Paper levels (s_c = 0.01 L, s_r = 0.1 L deg), told the true sigmas\n");
    println!("| conf | L | {HEADER}\n|---|---|{RULE}");
    for (c, (name, cameras)) in configurations.iter().enumerate() {
        for level in [1, 2, 5, 10] {
            let l = f64::from(level);
            let s_r = (0.1 * l).to_radians();
            let setting = Setting {
                s_c: 0.01 * l,
                s_r,
                told_position: 0.01 * l,
                told_rotation: rotation_sigma_per_axis(s_r),
                gaussian: false,
            };
            let o = run(cameras, setting, (c * 100 + level as usize) as u64);
            println!("| {name} | {level} | {} |", row(&o));
        }
    }
    println!(
        "\n## Ratio of position to orientation noise (level 5 = s_c 0.05, s_r 0.5 deg, scaled), told the truth\n"
    );
    println!("| conf | s_c | s_r (deg) | {HEADER} coverage, Gaussian w |\n|---|---|---|{RULE}---|");
    for (c, (name, cameras)) in configurations.iter().enumerate() {
        for (i, (a, b)) in [(2.0, 0.0), (2.0, 0.25), (1.0, 1.0), (0.25, 2.0), (0.0, 2.0)]
            .iter()
            .enumerate()
        {
            let (s_c, s_r) = (0.05 * a, (0.5f64 * b).to_radians());
            let setting = Setting {
                s_c,
                s_r,
                told_position: s_c,
                told_rotation: rotation_sigma_per_axis(s_r),
                gaussian: false,
            };
            let o = run(cameras, setting, (1000 + c * 100 + i) as u64);
            let g = run(
                cameras,
                Setting {
                    gaussian: true,
                    ..setting
                },
                (1000 + c * 100 + i) as u64,
            );
            println!(
                "| {name} | {s_c:.4} | {:.3} | {} | {:.1} % |",
                s_r.to_degrees(),
                row(&o),
                100.0 * g.coverage
            );
        }
    }
    println!("\n## Mis-specified model (level 5 noise, same draws for every k)\n");
    println!(
        "told position sigma k s_c and rotation sigma s_r / k (the ratio wrong by k^2), then both times k\n"
    );
    println!("| conf | told | k | {HEADER}\n|---|---|---|{RULE}");
    for (c, (name, cameras)) in configurations.iter().enumerate() {
        let s_r = 0.5f64.to_radians();
        let per_axis = rotation_sigma_per_axis(s_r);
        for (told, scale_rotation) in [("ratio", -1.0), ("both", 1.0)] {
            for k in [0.2, 0.5, 1.0, 2.0, 5.0] {
                let told_rotation = per_axis * if scale_rotation < 0.0 { 1.0 / k } else { k };
                let setting = Setting {
                    s_c: 0.05,
                    s_r,
                    told_position: 0.05 * k,
                    told_rotation,
                    gaussian: false,
                };
                let o = run(cameras, setting, (2000 + c * 100) as u64);
                println!("| {name} | {told} | {k} | {} |", row(&o));
            }
        }
    }
}
