//! COLMAP's text model files (`cameras.txt`, `images.txt`, `points3D.txt`) as
//! `src/colmap/scene/reconstruction_io_text.cc` writes them: `#` comment lines, fields
//! separated by spaces, two lines per image (the pose line, then its keypoints as
//! `X Y POINT3D_ID` triples, `-1` for none, on a line that may be empty).
//!
//! Numbers are written with Rust's shortest round-trip formatting, so reading the text
//! back gives the same `f64`s bit for bit.

use std::fmt::Write as _;
use std::str::{FromStr, SplitAsciiWhitespace};

use super::error::ColmapError;
use super::model::{ColmapCamera, ColmapImage, ColmapModel, ColmapPoint, Point2D, TrackElement};
use crate::geometry::camera_model::{CameraModel, CameraModelId};

/// The three text files of a model.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ColmapTextFiles {
    pub cameras: String,
    pub images: String,
    pub points3d: String,
}

/// The fields of one line, each parsed with its name in the error.
struct Fields<'a> {
    tokens: SplitAsciiWhitespace<'a>,
    line: usize,
    file: &'a str,
}

impl<'a> Fields<'a> {
    fn new(text: &'a str, line: usize, file: &'a str) -> Self {
        Self {
            tokens: text.split_ascii_whitespace(),
            line,
            file,
        }
    }

    fn error(&self, message: String) -> ColmapError {
        ColmapError::Text {
            file: self.file.to_owned(),
            line: self.line,
            message,
        }
    }

    fn token(&mut self, field: &dyn std::fmt::Display) -> Result<&'a str, ColmapError> {
        self.tokens
            .next()
            .ok_or_else(|| self.error(format!("missing {field}")))
    }

    fn parse<T: FromStr>(
        &mut self,
        field: &dyn std::fmt::Display,
        kind: &str,
    ) -> Result<T, ColmapError> {
        let token = self.token(field)?;
        token
            .parse()
            .map_err(|_| self.error(format!("{field}: not {kind}: {token:?}")))
    }

    fn f64(&mut self, field: &dyn std::fmt::Display) -> Result<f64, ColmapError> {
        self.parse(field, "a number")
    }

    fn u32(&mut self, field: &dyn std::fmt::Display) -> Result<u32, ColmapError> {
        self.parse(field, "an unsigned 32-bit integer")
    }

    fn rest(&mut self) -> Vec<&'a str> {
        self.tokens.by_ref().collect()
    }
}

/// A point3D id: `-1` (or `u64::MAX`, COLMAP's invalid id) for none.
fn point3d_id(token: &str) -> Option<Option<u64>> {
    if token == "-1" {
        return Some(None);
    }
    let id: u64 = token.parse().ok()?;
    Some((id != u64::MAX).then_some(id))
}

/// Lines that carry data: numbered from 1, comments and blank lines skipped.
fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

/// The cameras of a cameras.txt (`CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]`).
///
/// # Errors
/// A missing or malformed field, a model name or params the camera model rejects.
pub fn read_cameras_text(text: &str, file: &str) -> Result<Vec<ColmapCamera>, ColmapError> {
    let mut cameras = Vec::new();
    for (line, content) in data_lines(text) {
        let mut f = Fields::new(content, line, file);
        let camera_id = f.u32(&"CAMERA_ID")?;
        let name = f.token(&"MODEL")?;
        let width = f.parse(&"WIDTH", "an unsigned integer")?;
        let height = f.parse(&"HEIGHT", "an unsigned integer")?;
        let mut params = Vec::new();
        for (i, token) in f.rest().into_iter().enumerate() {
            let value = token
                .parse::<f64>()
                .map_err(|_| f.error(format!("PARAMS[{i}]: not a number: {token:?}")))?;
            params.push(value);
        }
        let camera_error = |source| ColmapError::Camera {
            file: file.to_owned(),
            at: format!("line {line}"),
            camera_id,
            source,
        };
        let id = CameraModelId::from_colmap_name(name).map_err(camera_error)?;
        let model = CameraModel::new(id, &params, width, height).map_err(camera_error)?;
        cameras.push(ColmapCamera::new(camera_id, model)?);
    }
    Ok(cameras)
}

/// The images of an images.txt (`IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME`, then the
/// keypoints line). The name is the rest of the line, trimmed.
///
/// # Errors
/// A missing or malformed field, a missing keypoints line, a keypoints line whose
/// numbers are not `X Y POINT3D_ID` triples.
pub fn read_images_text(text: &str, file: &str) -> Result<Vec<ColmapImage>, ColmapError> {
    let mut images = Vec::new();
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim()));
    while let Some((line, content)) = lines.next() {
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let mut f = Fields::new(content, line, file);
        let image_id = f.u32(&"IMAGE_ID")?;
        let mut quaternion_wxyz = [0.0; 4];
        for (v, name) in quaternion_wxyz.iter_mut().zip(["QW", "QX", "QY", "QZ"]) {
            *v = f.f64(&name)?;
        }
        let mut translation = [0.0; 3];
        for (v, name) in translation.iter_mut().zip(["TX", "TY", "TZ"]) {
            *v = f.f64(&name)?;
        }
        let camera_id = f.u32(&"CAMERA_ID")?;
        let name = f.rest().join(" ");
        if name.is_empty() {
            return Err(f.error("missing NAME".to_owned()));
        }
        let Some((points_line, points)) = lines.next() else {
            return Err(ColmapError::Text {
                file: file.to_owned(),
                line: line + 1,
                message: format!("missing the POINTS2D line of image {image_id}"),
            });
        };
        let points2d = read_points2d(points, points_line, file)?;
        images.push(ColmapImage {
            image_id,
            camera_id,
            name,
            quaternion_wxyz,
            translation,
            points2d,
        });
    }
    Ok(images)
}

fn read_points2d(text: &str, line: usize, file: &str) -> Result<Vec<Point2D>, ColmapError> {
    let tokens: Vec<&str> = text.split_ascii_whitespace().collect();
    let error = |message| ColmapError::Text {
        file: file.to_owned(),
        line,
        message,
    };
    if !tokens.len().is_multiple_of(3) {
        return Err(error(format!(
            "POINTS2D[]: {} fields, not (X, Y, POINT3D_ID) triples",
            tokens.len()
        )));
    }
    let mut points = Vec::with_capacity(tokens.len() / 3);
    for (i, t) in tokens.chunks_exact(3).enumerate() {
        let coordinate = |name: &str, token: &str| {
            token
                .parse::<f64>()
                .map_err(|_| error(format!("POINTS2D[{i}] {name}: not a number: {token:?}")))
        };
        let x = coordinate("X", t[0])?;
        let y = coordinate("Y", t[1])?;
        let point3d_id = point3d_id(t[2]).ok_or_else(|| {
            error(format!(
                "POINTS2D[{i}] POINT3D_ID: not -1 or an unsigned integer: {:?}",
                t[2]
            ))
        })?;
        points.push(Point2D {
            xy: [x, y],
            point3d_id,
        });
    }
    Ok(points)
}

/// The points of a points3D.txt (`POINT3D_ID X Y Z R G B ERROR TRACK[]`).
///
/// # Errors
/// A missing or malformed field, a track whose numbers are not
/// `IMAGE_ID POINT2D_IDX` pairs.
pub fn read_points3d_text(text: &str, file: &str) -> Result<Vec<ColmapPoint>, ColmapError> {
    let mut points = Vec::new();
    for (line, content) in data_lines(text) {
        let mut f = Fields::new(content, line, file);
        let point3d_id = f.parse(&"POINT3D_ID", "an unsigned integer")?;
        let mut xyz = [0.0; 3];
        for (v, name) in xyz.iter_mut().zip(["X", "Y", "Z"]) {
            *v = f.f64(&name)?;
        }
        let mut rgb = [0u8; 3];
        for (v, name) in rgb.iter_mut().zip(["R", "G", "B"]) {
            *v = f.parse(&name, "an integer in 0..=255")?;
        }
        let error = f.f64(&"ERROR")?;
        let rest = f.rest();
        if !rest.len().is_multiple_of(2) {
            return Err(f.error(format!(
                "TRACK[]: {} fields, not (IMAGE_ID, POINT2D_IDX) pairs",
                rest.len()
            )));
        }
        let mut track = Vec::with_capacity(rest.len() / 2);
        for (i, pair) in rest.chunks_exact(2).enumerate() {
            let field = |name: &str, token: &str| {
                token.parse::<u32>().map_err(|_| {
                    f.error(format!(
                        "TRACK[{i}] {name}: not an unsigned 32-bit integer: {token:?}"
                    ))
                })
            };
            track.push(TrackElement {
                image_id: field("IMAGE_ID", pair[0])?,
                point2d_idx: field("POINT2D_IDX", pair[1])?,
            });
        }
        points.push(ColmapPoint {
            point3d_id,
            xyz,
            rgb,
            error,
            track,
        });
    }
    Ok(points)
}

/// The three text files of `model`, with COLMAP's headers, numbers to full round trip.
pub fn write_text(model: &ColmapModel) -> ColmapTextFiles {
    ColmapTextFiles {
        cameras: write_cameras(&model.cameras),
        images: write_images(&model.images),
        points3d: write_points(&model.points),
    }
}

// `write!` into a `String` cannot fail: its results are ignored below.

fn write_cameras(cameras: &[ColmapCamera]) -> String {
    let mut out = String::with_capacity(128 + cameras.len() * 160);
    out.push_str("# Camera list with one line of data per camera:\n");
    out.push_str("#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n");
    let _ = writeln!(out, "# Number of cameras: {}", cameras.len());
    for camera in cameras {
        let (width, height) = camera.size();
        let name = camera.model().id().name();
        let _ = write!(out, "{} {name} {width} {height}", camera.camera_id);
        for p in camera.model().params() {
            let _ = write!(out, " {p}");
        }
        out.push('\n');
    }
    out
}

fn write_images(images: &[ColmapImage]) -> String {
    let observations: usize = images
        .iter()
        .map(|i| i.points2d.iter().filter(|p| p.point3d_id.is_some()).count())
        .sum();
    let mean = if images.is_empty() {
        0.0
    } else {
        observations as f64 / images.len() as f64
    };
    let keypoints: usize = images.iter().map(|i| i.points2d.len()).sum();
    let mut out = String::with_capacity(256 + images.len() * 160 + keypoints * 48);
    out.push_str("# Image list with two lines of data per image:\n");
    out.push_str("#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n");
    out.push_str("#   POINTS2D[] as (X, Y, POINT3D_ID)\n");
    let _ = writeln!(
        out,
        "# Number of images: {}, mean observations per image: {mean}",
        images.len()
    );
    for image in images {
        let [qw, qx, qy, qz] = image.quaternion_wxyz;
        let [tx, ty, tz] = image.translation;
        let _ = writeln!(
            out,
            "{} {qw} {qx} {qy} {qz} {tx} {ty} {tz} {} {}",
            image.image_id, image.camera_id, image.name
        );
        for (i, p) in image.points2d.iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            let _ = write!(out, "{} {} ", p.xy[0], p.xy[1]);
            match p.point3d_id {
                Some(id) => {
                    let _ = write!(out, "{id}");
                }
                None => out.push_str("-1"),
            }
        }
        out.push('\n');
    }
    out
}

fn write_points(points: &[ColmapPoint]) -> String {
    let elements: usize = points.iter().map(|p| p.track.len()).sum();
    let mean = if points.is_empty() {
        0.0
    } else {
        elements as f64 / points.len() as f64
    };
    let mut out = String::with_capacity(256 + points.len() * 120 + elements * 12);
    out.push_str("# 3D point list with one line of data per point:\n");
    out.push_str("#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n");
    let _ = writeln!(
        out,
        "# Number of points: {}, mean track length: {mean}",
        points.len()
    );
    for point in points {
        let [x, y, z] = point.xyz;
        let [r, g, b] = point.rgb;
        let _ = write!(
            out,
            "{} {x} {y} {z} {r} {g} {b} {}",
            point.point3d_id, point.error
        );
        for t in &point.track {
            let _ = write!(out, " {} {}", t.image_id, t.point2d_idx);
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_malformed_number_names_line_and_field() {
        let text = "# c\n1 PINHOLE 640 480 500 500 320 x\n";
        let err = read_cameras_text(text, "cameras.txt").unwrap_err();
        assert_eq!(
            err.to_string(),
            "cameras.txt: line 2: PARAMS[3]: not a number: \"x\""
        );
    }

    #[test]
    fn a_missing_field_is_named() {
        let err = read_images_text("3 1 0 0 0 0 0\n\n", "images.txt").unwrap_err();
        assert_eq!(err.to_string(), "images.txt: line 1: missing TZ");
    }

    #[test]
    fn an_image_with_no_keypoints_has_an_empty_line() {
        let images = read_images_text("3 1 0 0 0 0 0 0 1 a b.png\n\n", "images.txt").unwrap();
        assert_eq!(images[0].name, "a b.png");
        assert!(images[0].points2d.is_empty());
    }

    #[test]
    fn keypoints_must_be_triples() {
        let err =
            read_images_text("3 1 0 0 0 0 0 0 1 a.png\n1 2 -1 4\n", "images.txt").unwrap_err();
        assert_eq!(
            err.to_string(),
            "images.txt: line 2: POINTS2D[]: 4 fields, not (X, Y, POINT3D_ID) triples"
        );
    }

    #[test]
    fn a_colour_out_of_range_is_an_error() {
        let err = read_points3d_text("1 0 0 0 256 0 0 0.5\n", "points3D.txt").unwrap_err();
        assert_eq!(
            err.to_string(),
            "points3D.txt: line 1: R: not an integer in 0..=255: \"256\""
        );
    }
}
