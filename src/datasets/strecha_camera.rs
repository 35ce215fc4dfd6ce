//! Reader of Strecha et al.'s `.camera` files (EPFL multi-view benchmark).

use nalgebra::{Matrix3, Vector3};

use super::DatasetError;
use crate::geometry::{Camera, Intrinsics, Pose, rotation};

/// Largest accepted `|R^T R - I|` (Frobenius) and `|det R - 1|` of a file's rotation: a
/// hundred times the rounding error of 6 printed digits.
pub const ROTATION_TOLERANCE: f64 = 1e-4;

/// A camera as stored in a `.camera` file, converted to trilab's convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrechaCamera {
    /// The camera, `x_cam = R X + t`.
    pub camera: Camera,
    /// Image columns.
    pub width: usize,
    /// Image rows.
    pub height: usize,
}

/// Parses the 9-line `.camera` format.
///
/// # Method
/// Lines: `K` (3 rows), radial distortion (ignored when zero, rejected otherwise), `R`
/// (3 rows), `C`, `width height`. The file's `R` maps camera to world coordinates
/// (`x_cam = R^T (X - C)`), so trilab's `cam_from_world` is `R^T` and `t = -R^T C`.
/// The files print `R` to 6 significant digits (`|R^T R - I|` about 1e-6), so `R` is
/// accepted within [`ROTATION_TOLERANCE`] and replaced by the nearest rotation
/// ([`rotation::project_to_so3`]).
///
/// # Reference
/// Strecha, von Hansen, Van Gool, Fua, Thoennessen, CVPR 2008; the format is described in
/// the dataset's README.
///
/// # Errors
/// [`DatasetError::CameraFile`] naming the line and the reason: a missing or non-numeric
/// value, non-zero distortion, a matrix that is not a rotation, a non-positive size.
pub fn parse_strecha_camera(name: &str, text: &str) -> Result<StrechaCamera, DatasetError> {
    let err = |line: usize, reason: String| DatasetError::CameraFile {
        file: name.to_string(),
        line,
        reason,
    };
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let expected = [3, 3, 3, 3, 3, 3, 3, 3, 2];
    if lines.len() < expected.len() {
        return Err(err(
            lines.len() + 1,
            format!("expected 9 lines, got {}", lines.len()),
        ));
    }
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(9);
    for (i, (line, &n)) in lines.iter().zip(expected.iter()).enumerate() {
        let values: Vec<f64> = line
            .split_whitespace()
            .map(|v| {
                v.parse::<f64>()
                    .map_err(|_| err(i + 1, format!("not a number: {v}")))
            })
            .collect::<Result<_, _>>()?;
        if values.len() < n || values.iter().any(|v| !v.is_finite()) {
            return Err(err(i + 1, format!("expected {n} finite numbers")));
        }
        rows.push(values);
    }
    let m = |r: usize| Matrix3::from_fn(|i, j| rows[r + i][j]);
    let k = m(0);
    if k[(1, 0)] != 0.0 || k[(2, 0)] != 0.0 || k[(2, 1)] != 0.0 || k[(2, 2)] != 1.0 {
        return Err(err(1, "k must be upper triangular with k33 = 1".into()));
    }
    let intrinsics = Intrinsics::from_matrix(&k).map_err(|e| err(1, e.to_string()))?;
    if rows[3][..3].iter().any(|d| *d != 0.0) {
        return Err(err(4, "non-zero distortion is not supported".into()));
    }
    let world_from_cam = m(4);
    let orthogonality = (world_from_cam.transpose() * world_from_cam - Matrix3::identity()).norm();
    let det = world_from_cam.determinant();
    if orthogonality > ROTATION_TOLERANCE || (det - 1.0).abs() > ROTATION_TOLERANCE {
        return Err(err(
            5,
            format!("not a rotation: |R^T R - I| = {orthogonality:.2e}, det = {det:.6}"),
        ));
    }
    let center = Vector3::new(rows[7][0], rows[7][1], rows[7][2]);
    let (width, height) = (rows[8][0], rows[8][1]);
    if !(width >= 1.0 && height >= 1.0 && width.fract() == 0.0 && height.fract() == 0.0) {
        return Err(err(9, format!("bad image size {width} x {height}")));
    }
    let cam_from_world = rotation::project_to_so3(&world_from_cam).transpose();
    let camera = Camera::new(intrinsics, Pose::from_center(cam_from_world, center))
        .map_err(|e| err(5, e.to_string()))?;
    Ok(StrechaCamera {
        camera,
        width: width as usize,
        height: height as usize,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "2759.48 0 1520.69\n0 2764.16 1006.81\n0 0 1\n0 0 0\n\
        0.0 0.0 1.0\n0.0 1.0 0.0\n-1.0 0.0 0.0\n1.0 2.0 3.0\n3072 2048\n";

    #[test]
    fn the_file_rotation_is_camera_to_world() {
        let parsed = parse_strecha_camera("a.camera", FILE).unwrap();
        assert_eq!((parsed.width, parsed.height), (3072, 2048));
        let camera = parsed.camera;
        assert!((camera.center() - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-12);
        // The file's first column (0, 0, -1) is the camera x axis in the world: a world
        // point one unit along it from the centre has camera coordinates (1, 0, 0).
        let point = Vector3::new(1.0, 2.0, 2.0);
        let in_cam = camera.point_in_cam(&point);
        assert!((in_cam - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn bad_files_name_the_line_and_reason() {
        let err = parse_strecha_camera("a.camera", "1 2 3\n").unwrap_err();
        assert_eq!(
            err.to_string(),
            "camera file a.camera, line 2: expected 9 lines, got 1"
        );
        let bad = FILE.replace("0 0 0\n", "0.1 0 0\n");
        let err = parse_strecha_camera("a.camera", &bad).unwrap_err();
        assert_eq!(
            err.to_string(),
            "camera file a.camera, line 4: non-zero distortion is not supported"
        );
        let bad = FILE.replace("-1.0 0.0 0.0", "1.0 0.0 0.0");
        let err = parse_strecha_camera("a.camera", &bad).unwrap_err();
        assert!(err.to_string().contains("line 5: not a rotation"), "{err}");
        let bad = FILE.replace("2764.16", "x");
        let err = parse_strecha_camera("a.camera", &bad).unwrap_err();
        assert_eq!(
            err.to_string(),
            "camera file a.camera, line 2: not a number: x"
        );
    }
}
