//! Triangulating one point with the library: two calibrated cameras, the pixels where they
//! see a known point (moved by a fraction of a pixel, as a detector would report them), and
//! two methods, mid-point and optimal L2 (Hartley-Sturm), with their diagnostics.
//!
//! Run: `cargo run --example triangulate`.

use std::error::Error;

use nalgebra::{Matrix3, Vector2, Vector3};
use trilab::geometry::{Camera, Intrinsics, Pose};
use trilab::triangulation::{Method, TriangulationOptions, View, triangulate_point};

fn main() -> Result<(), Box<dyn Error>> {
    // Two cameras 1 unit apart, both looking down +z (`x_cam = R X + t`, R = I), with the
    // synthetic experiments' intrinsics: f = 300 px, principal point (320, 240).
    let k = Intrinsics::new(300.0, 300.0, 320.0, 240.0);
    let left = Camera::new(k, Pose::from_center(Matrix3::identity(), Vector3::zeros()))?;
    let right = Camera::new(k, Pose::from_center(Matrix3::identity(), Vector3::x()))?;

    // The true point, and where each camera sees it, off by up to 0.3 px.
    let truth = Vector3::new(0.4, -0.2, 5.0);
    let pixel = |camera: &Camera, offset: Vector2<f64>| -> Result<Vector2<f64>, Box<dyn Error>> {
        Ok(camera
            .project(&truth)
            .ok_or("the point is behind a camera")?
            + offset)
    };
    let views = [
        View::new(&left, pixel(&left, Vector2::new(0.3, -0.2))?),
        View::new(&right, pixel(&right, Vector2::new(-0.1, 0.25))?),
    ];

    let options = TriangulationOptions::default();
    println!("true point: {:.4?}", truth.as_slice());
    for method in [Method::Midpoint, "l2".parse()?] {
        // `Method::triangulate` returns the bare estimate; `triangulate_point` adds the
        // status, the per-view errors and depths, and the parallax.
        let result = triangulate_point(method, &views, &options)?;
        let position = result.position.ok_or("no position (parallel rays)")?;
        let reprojection: Vec<f64> = result
            .views
            .iter()
            .filter_map(|v| v.reprojection_error_px)
            .collect();
        println!(
            "{:>9}: {:.4?}  status {:?}, error {:.2e}, reprojection {:.3?} px, parallax {:.2} deg",
            method.id(),
            position.as_slice(),
            result.status,
            (position - truth).norm(),
            reprojection,
            result.parallax_deg.unwrap_or(f64::NAN),
        );
    }

    // A two-view method refuses a third view with an error that says so.
    let third = Camera::new(k, Pose::from_center(Matrix3::identity(), -Vector3::x()))?;
    let three = [
        views[0],
        views[1],
        View::new(&third, pixel(&third, Vector2::zeros())?),
    ];
    if let Err(error) = Method::L1.triangulate(&three, &options) {
        println!("l1 with three views: {error}");
    }
    Ok(())
}
