//! PLY point clouds of triangulated points: `x y z` and the point's mean reprojection error
//! in pixels, as `double`s, little-endian binary or ASCII. A `comment` line says how many
//! points were left out (status other than ok), so the file tells what it is not showing.

/// One vertex: a position and its mean reprojection error in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlyPoint {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub error: f64,
}

const VERTEX_BYTES: usize = 4 * 8;

fn header(points: usize, excluded: usize, ascii: bool) -> String {
    let format = if ascii {
        "ascii"
    } else {
        "binary_little_endian"
    };
    format!(
        "ply\nformat {format} 1.0\n\
         comment trilab: {excluded} points excluded (status other than ok)\n\
         comment error: mean reprojection error in px\n\
         element vertex {points}\n\
         property double x\nproperty double y\nproperty double z\nproperty double error\n\
         end_header\n"
    )
}

/// A PLY file of `points`, `excluded` being the number of points left out of it.
/// ASCII numbers are shortest round-trip (`ryu`); binary ones are the `f64`s' bytes.
pub fn write_ply(points: &[PlyPoint], excluded: usize, ascii: bool) -> Vec<u8> {
    let header = header(points.len(), excluded, ascii);
    let per_point = if ascii { 4 * 25 } else { VERTEX_BYTES };
    let mut out = Vec::with_capacity(header.len() + points.len().saturating_mul(per_point));
    out.extend_from_slice(header.as_bytes());
    if ascii {
        let mut buffer = ryu::Buffer::new();
        for p in points {
            for (i, v) in [p.x, p.y, p.z, p.error].into_iter().enumerate() {
                if i > 0 {
                    out.push(b' ');
                }
                out.extend_from_slice(buffer.format(v).as_bytes());
            }
            out.push(b'\n');
        }
    } else {
        for p in points {
            let mut vertex = [0u8; VERTEX_BYTES];
            for (chunk, v) in vertex.chunks_exact_mut(8).zip([p.x, p.y, p.z, p.error]) {
                chunk.copy_from_slice(&v.to_le_bytes());
            }
            out.extend_from_slice(&vertex);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const POINT: PlyPoint = PlyPoint {
        x: 1.0,
        y: -0.5,
        z: 1e-7,
        error: 0.25,
    };

    #[test]
    fn ascii_ply_has_the_header_and_one_line_per_point() {
        let ply = String::from_utf8(write_ply(&[POINT], 3, true)).unwrap();
        assert_eq!(
            ply,
            "ply\nformat ascii 1.0\ncomment trilab: 3 points excluded (status other than ok)\n\
             comment error: mean reprojection error in px\nelement vertex 1\n\
             property double x\nproperty double y\nproperty double z\nproperty double error\n\
             end_header\n1.0 -0.5 1e-7 0.25\n"
        );
    }

    #[test]
    fn binary_ply_is_the_header_then_32_bytes_per_point() {
        let ply = write_ply(&[POINT, POINT], 0, false);
        let header = header(2, 0, false);
        assert_eq!(ply.len(), header.len() + 64);
        assert!(ply.starts_with(b"ply\nformat binary_little_endian 1.0\n"));
        let first = &ply[header.len()..header.len() + 8];
        assert_eq!(first, 1.0f64.to_le_bytes());
    }
}
