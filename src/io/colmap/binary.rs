//! COLMAP's binary model files (`cameras.bin`, `images.bin`, `points3D.bin`), little
//! endian as `src/colmap/scene/reconstruction_io_binary.cc` writes them:
//! - cameras: `u64` count; per camera `u32` id, `i32` model id, `u64` width, `u64` height,
//!   the model's `f64` params;
//! - images: `u64` count; per image `u32` id, `f64` qw qx qy qz, `f64` tx ty tz, `u32`
//!   camera id, the name ended by a NUL byte, `u64` keypoint count, per keypoint `f64` x y
//!   and `u64` point3D id (`u64::MAX` for none);
//! - points3D: `u64` count; per point `u64` id, `f64` x y z, `u8` r g b, `f64` error,
//!   `u64` track length, per element `u32` image id and `u32` keypoint index.
//!
//! Reading never trusts a count: it is checked against the bytes left before anything is
//! allocated for it, and a short file is an error naming the field and its byte offset.

use super::error::ColmapError;
use super::model::{ColmapCamera, ColmapImage, ColmapModel, ColmapPoint, Point2D, TrackElement};
use crate::geometry::camera_model::{CameraModel, CameraModelId};

/// COLMAP's `kInvalidPoint3DId`: a keypoint that observes no 3D point.
const INVALID_POINT3D_ID: u64 = u64::MAX;

/// Smallest record sizes, to bound allocations by the bytes left.
const MIN_CAMERA_BYTES: usize = 4 + 4 + 8 + 8;
const MIN_IMAGE_BYTES: usize = 4 + 7 * 8 + 4 + 1 + 8;
const POINT2D_BYTES: usize = 8 + 8 + 8;
const MIN_POINT3D_BYTES: usize = 8 + 3 * 8 + 3 + 8 + 8;
const TRACK_ELEMENT_BYTES: usize = 4 + 4;

/// The three binary files of a model.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ColmapBinaryFiles {
    pub cameras: Vec<u8>,
    pub images: Vec<u8>,
    pub points3d: Vec<u8>,
}

/// A reader over one file that knows its name and where it is.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    file: &'a str,
}

impl<'a> Reader<'a> {
    fn new(bytes: &'a [u8], file: &'a str) -> Self {
        Self {
            bytes,
            pos: 0,
            file,
        }
    }

    fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    fn take<const N: usize>(&mut self, what: &dyn Fn() -> String) -> Result<[u8; N], ColmapError> {
        let chunk = self
            .bytes
            .get(self.pos..)
            .and_then(|rest| rest.first_chunk::<N>())
            .ok_or_else(|| self.truncated(N as u128, what()))?;
        self.pos += N;
        Ok(*chunk)
    }

    fn truncated(&self, expected: u128, what: String) -> ColmapError {
        ColmapError::Truncated {
            file: self.file.to_owned(),
            offset: self.pos,
            expected,
            at_least: false,
            what,
        }
    }

    fn u8(&mut self, what: &dyn Fn() -> String) -> Result<u8, ColmapError> {
        Ok(self.take::<1>(what)?[0])
    }

    fn u32(&mut self, what: &dyn Fn() -> String) -> Result<u32, ColmapError> {
        Ok(u32::from_le_bytes(self.take(what)?))
    }

    fn i32(&mut self, what: &dyn Fn() -> String) -> Result<i32, ColmapError> {
        Ok(i32::from_le_bytes(self.take(what)?))
    }

    fn u64(&mut self, what: &dyn Fn() -> String) -> Result<u64, ColmapError> {
        Ok(u64::from_le_bytes(self.take(what)?))
    }

    fn f64(&mut self, what: &dyn Fn() -> String) -> Result<f64, ColmapError> {
        Ok(f64::from_le_bytes(self.take(what)?))
    }

    fn f64s<const N: usize>(&mut self, what: &dyn Fn() -> String) -> Result<[f64; N], ColmapError> {
        self.ensure(8 * N as u128, what)?;
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(what)?;
        }
        Ok(out)
    }

    /// Fails unless `len` more bytes are left.
    fn ensure(&self, len: u128, what: &dyn Fn() -> String) -> Result<(), ColmapError> {
        if (self.remaining() as u128) < len {
            return Err(self.truncated(len, what()));
        }
        Ok(())
    }

    /// A count of records of `record_bytes` each (at least, if `at_least`), checked
    /// against the bytes left.
    fn count(
        &mut self,
        record_bytes: usize,
        at_least: bool,
        what: &dyn Fn() -> String,
        records: &dyn Fn(u64) -> String,
    ) -> Result<usize, ColmapError> {
        let count = self.u64(what)?;
        let expected = u128::from(count) * record_bytes as u128;
        match usize::try_from(count) {
            Ok(count) if self.remaining() as u128 >= expected => Ok(count),
            _ => Err(ColmapError::Truncated {
                file: self.file.to_owned(),
                offset: self.pos,
                expected,
                at_least,
                what: records(count),
            }),
        }
    }

    /// A NUL-terminated UTF-8 string.
    fn name(&mut self, what: &dyn Fn() -> String) -> Result<String, ColmapError> {
        let start = self.pos;
        let rest = self.bytes.get(start..).unwrap_or_default();
        let Some(len) = rest.iter().position(|&b| b == 0) else {
            return Err(ColmapError::Binary {
                file: self.file.to_owned(),
                offset: start,
                message: format!("{} has no terminating NUL byte", what()),
            });
        };
        let name = std::str::from_utf8(&rest[..len]).map_err(|e| ColmapError::Binary {
            file: self.file.to_owned(),
            offset: start + e.valid_up_to(),
            message: format!("{} is not UTF-8", what()),
        })?;
        self.pos = start + len + 1;
        Ok(name.to_owned())
    }

    fn finish(&self) -> Result<(), ColmapError> {
        if self.remaining() > 0 {
            return Err(ColmapError::TrailingBytes {
                file: self.file.to_owned(),
                offset: self.pos,
                len: self.remaining(),
            });
        }
        Ok(())
    }
}

fn label(s: &'static str) -> impl Fn() -> String {
    move || s.to_owned()
}

/// The cameras of a cameras.bin.
///
/// # Errors
/// A short file, an unknown or unsupported model id, params the model rejects, bytes
/// after the last camera.
pub fn read_cameras_binary(bytes: &[u8], file: &str) -> Result<Vec<ColmapCamera>, ColmapError> {
    let mut r = Reader::new(bytes, file);
    let count = r.count(MIN_CAMERA_BYTES, true, &label("the camera count"), &|n| {
        format!("{n} camera records")
    })?;
    let mut cameras = Vec::with_capacity(count);
    for index in 0..count {
        let at = |field: &'static str| move || format!("the {field} of camera {index}");
        let camera_id = r.u32(&at("id"))?;
        let at = |field: &'static str| move || format!("the {field} of camera {camera_id}");
        let model_at = r.pos;
        let model_id = r.i32(&at("model id"))?;
        let width = r.u64(&at("width"))?;
        let height = r.u64(&at("height"))?;
        let camera_error = |source| ColmapError::Camera {
            file: file.to_owned(),
            at: format!("byte {model_at}"),
            camera_id,
            source,
        };
        let id = CameraModelId::from_colmap_id(model_id.into()).map_err(camera_error)?;
        let n = id.param_names().len();
        r.ensure(8 * n as u128, &at("params"))?;
        let mut params = Vec::with_capacity(n);
        for _ in 0..n {
            params.push(r.f64(&at("params"))?);
        }
        let model = CameraModel::new(id, &params, width, height).map_err(camera_error)?;
        cameras.push(ColmapCamera::new(camera_id, model)?);
    }
    r.finish()?;
    Ok(cameras)
}

/// The images of an images.bin.
///
/// # Errors
/// A short file, a name without its NUL byte or not UTF-8, bytes after the last image.
pub fn read_images_binary(bytes: &[u8], file: &str) -> Result<Vec<ColmapImage>, ColmapError> {
    let mut r = Reader::new(bytes, file);
    let count = r.count(MIN_IMAGE_BYTES, true, &label("the image count"), &|n| {
        format!("{n} image records")
    })?;
    let mut images = Vec::with_capacity(count);
    for index in 0..count {
        let image_id = r.u32(&|| format!("the id of image {index}"))?;
        let at = |field: &'static str| move || format!("the {field} of image {image_id}");
        let quaternion_wxyz = r.f64s::<4>(&at("quaternion"))?;
        let translation = r.f64s::<3>(&at("translation"))?;
        let camera_id = r.u32(&at("camera id"))?;
        let name = r.name(&at("name"))?;
        let n = r.count(POINT2D_BYTES, false, &at("point2D count"), &|_| {
            at("points2D")()
        })?;
        let mut points2d = Vec::with_capacity(n);
        for _ in 0..n {
            let xy = r.f64s::<2>(&at("points2D"))?;
            let id = r.u64(&at("points2D"))?;
            points2d.push(Point2D {
                xy,
                point3d_id: (id != INVALID_POINT3D_ID).then_some(id),
            });
        }
        images.push(ColmapImage {
            image_id,
            camera_id,
            name,
            quaternion_wxyz,
            translation,
            points2d,
        });
    }
    r.finish()?;
    Ok(images)
}

/// The 3D points of a points3D.bin.
///
/// # Errors
/// A short file, bytes after the last point.
pub fn read_points3d_binary(bytes: &[u8], file: &str) -> Result<Vec<ColmapPoint>, ColmapError> {
    let mut r = Reader::new(bytes, file);
    let count = r.count(MIN_POINT3D_BYTES, true, &label("the point3D count"), &|n| {
        format!("{n} point3D records")
    })?;
    let mut points = Vec::with_capacity(count);
    for index in 0..count {
        let point3d_id = r.u64(&|| format!("the id of point3D {index}"))?;
        let at = |field: &'static str| move || format!("the {field} of point3D {point3d_id}");
        let xyz = r.f64s::<3>(&at("position"))?;
        let rgb = [
            r.u8(&at("color"))?,
            r.u8(&at("color"))?,
            r.u8(&at("color"))?,
        ];
        let error = r.f64(&at("error"))?;
        let n = r.count(TRACK_ELEMENT_BYTES, false, &at("track length"), &|_| {
            at("track")()
        })?;
        let mut track = Vec::with_capacity(n);
        for _ in 0..n {
            track.push(TrackElement {
                image_id: r.u32(&at("track"))?,
                point2d_idx: r.u32(&at("track"))?,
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
    r.finish()?;
    Ok(points)
}

/// The three binary files of `model`, as COLMAP writes them.
pub fn write_binary(model: &ColmapModel) -> ColmapBinaryFiles {
    ColmapBinaryFiles {
        cameras: write_cameras(&model.cameras),
        images: write_images(&model.images),
        points3d: write_points(&model.points),
    }
}

fn write_cameras(cameras: &[ColmapCamera]) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + cameras.len() * (MIN_CAMERA_BYTES + 12 * 8));
    out.extend_from_slice(&(cameras.len() as u64).to_le_bytes());
    for camera in cameras {
        let (width, height) = camera.size();
        out.extend_from_slice(&camera.camera_id.to_le_bytes());
        // COLMAP's ids fit an i32 (0..=17).
        out.extend_from_slice(&(camera.colmap_model_id() as i32).to_le_bytes());
        out.extend_from_slice(&width.to_le_bytes());
        out.extend_from_slice(&height.to_le_bytes());
        for p in camera.model().params() {
            out.extend_from_slice(&p.to_le_bytes());
        }
    }
    out
}

fn write_images(images: &[ColmapImage]) -> Vec<u8> {
    let len: usize = images
        .iter()
        .map(|i| MIN_IMAGE_BYTES + i.name.len() + i.points2d.len() * POINT2D_BYTES)
        .sum();
    let mut out = Vec::with_capacity(8 + len);
    out.extend_from_slice(&(images.len() as u64).to_le_bytes());
    for image in images {
        out.extend_from_slice(&image.image_id.to_le_bytes());
        for v in image.quaternion_wxyz.iter().chain(&image.translation) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&image.camera_id.to_le_bytes());
        out.extend_from_slice(image.name.as_bytes());
        out.push(0);
        out.extend_from_slice(&(image.points2d.len() as u64).to_le_bytes());
        for p in &image.points2d {
            out.extend_from_slice(&p.xy[0].to_le_bytes());
            out.extend_from_slice(&p.xy[1].to_le_bytes());
            let id = p.point3d_id.unwrap_or(INVALID_POINT3D_ID);
            out.extend_from_slice(&id.to_le_bytes());
        }
    }
    out
}

fn write_points(points: &[ColmapPoint]) -> Vec<u8> {
    let len: usize = points
        .iter()
        .map(|p| MIN_POINT3D_BYTES + p.track.len() * TRACK_ELEMENT_BYTES)
        .sum();
    let mut out = Vec::with_capacity(8 + len);
    out.extend_from_slice(&(points.len() as u64).to_le_bytes());
    for point in points {
        out.extend_from_slice(&point.point3d_id.to_le_bytes());
        for v in &point.xyz {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&point.rgb);
        out.extend_from_slice(&point.error.to_le_bytes());
        out.extend_from_slice(&(point.track.len() as u64).to_le_bytes());
        for t in &point.track {
            out.extend_from_slice(&t.image_id.to_le_bytes());
            out.extend_from_slice(&t.point2d_idx.to_le_bytes());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_point2d_count_is_a_truncation_not_an_allocation() {
        let mut bytes = 1u64.to_le_bytes().to_vec();
        bytes.extend_from_slice(&7u32.to_le_bytes());
        bytes.extend_from_slice(&[0; 7 * 8]);
        bytes.extend_from_slice(&1u32.to_le_bytes());
        bytes.extend_from_slice(b"a.png\0");
        bytes.extend_from_slice(&u64::MAX.to_le_bytes());
        let err = read_images_binary(&bytes, "images.bin").unwrap_err();
        assert_eq!(
            err.to_string(),
            format!(
                "images.bin: truncated at byte 86: expected {} bytes of the points2D of image 7",
                u128::from(u64::MAX) * 24
            )
        );
    }

    #[test]
    fn an_image_name_without_nul_is_an_error() {
        let mut bytes = 1u64.to_le_bytes().to_vec();
        bytes.extend_from_slice(&7u32.to_le_bytes());
        bytes.extend_from_slice(&[0; 7 * 8]);
        bytes.extend_from_slice(&1u32.to_le_bytes());
        bytes.extend_from_slice(b"a.png........");
        let err = read_images_binary(&bytes, "images.bin").unwrap_err();
        assert_eq!(
            err.to_string(),
            "images.bin: at byte 72: the name of image 7 has no terminating NUL byte"
        );
    }

    #[test]
    fn an_empty_file_is_a_truncated_count() {
        let err = read_points3d_binary(&[], "points3D.bin").unwrap_err();
        assert_eq!(
            err.to_string(),
            "points3D.bin: truncated at byte 0: expected 8 bytes of the point3D count"
        );
    }
}
