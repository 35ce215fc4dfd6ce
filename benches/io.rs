//! Speed of the file formats (src/io): reading a 100 000-point binary COLMAP model (100
//! images, 4-observation tracks, 400 000 keypoints, cross-checks included; target 250 ms),
//! and writing 1M points as binary PLY (target 100 ms), ASCII PLY and CSV. The inputs are
//! synthetic and seeded; the model is made with `write_binary`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use trilab::geometry::CameraModel;
use trilab::io::colmap::{
    ColmapBinaryFiles, ColmapCamera, ColmapImage, ColmapModel, ColmapPoint, Point2D, TrackElement,
    read_binary, write_binary,
};
use trilab::io::{CsvRow, PlyPoint, write_csv, write_ply};

const IMAGES: u32 = 100;
const POINTS: u64 = 100_000;
const TRACK: usize = 4;
const CLOUD: usize = 1_000_000;

/// 100 images of one OPENCV camera; point `i` is seen by images `i, i + 1, ...` (mod 100).
fn model_files(rng: &mut ChaCha8Rng) -> ColmapBinaryFiles {
    let params = [812.4, 815.1, 638.7, 361.2, -0.283, 0.092, 0.00121, -0.00083];
    let camera = CameraModel::from_colmap("OPENCV", &params, 1280, 720).unwrap();
    let mut images: Vec<ColmapImage> = (1..=IMAGES)
        .map(|image_id| ColmapImage {
            image_id,
            camera_id: 1,
            name: format!("frame_{image_id:05}.jpg"),
            quaternion_wxyz: [1.0, 0.0, 0.0, 0.0],
            translation: [0.0, 0.0, f64::from(image_id)],
            points2d: Vec::new(),
        })
        .collect();
    let mut points = Vec::with_capacity(POINTS as usize);
    for point3d_id in 1..=POINTS {
        let mut track = Vec::with_capacity(TRACK);
        for k in 0..TRACK {
            let index = ((point3d_id as usize) + k) % IMAGES as usize;
            let image = &mut images[index];
            track.push(TrackElement {
                image_id: image.image_id,
                point2d_idx: image.points2d.len() as u32,
            });
            image.points2d.push(Point2D {
                xy: [rng.random_range(0.0..1280.0), rng.random_range(0.0..720.0)],
                point3d_id: Some(point3d_id),
            });
        }
        points.push(ColmapPoint {
            point3d_id,
            xyz: [rng.random(), rng.random(), rng.random()],
            rgb: [128, 64, 32],
            error: rng.random(),
            track,
        });
    }
    let model =
        ColmapModel::from_parts(vec![ColmapCamera::new(1, camera).unwrap()], images, points)
            .unwrap();
    write_binary(&model)
}

fn cloud(rng: &mut ChaCha8Rng) -> Vec<PlyPoint> {
    (0..CLOUD)
        .map(|_| PlyPoint {
            x: rng.random_range(-10.0..10.0),
            y: rng.random_range(-10.0..10.0),
            z: rng.random_range(1.0..50.0),
            error: rng.random_range(0.0..2.0),
        })
        .collect()
}

fn bench_io(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let files = model_files(&mut rng);
    let mut group = c.benchmark_group("colmap");
    group.sample_size(10);
    group.throughput(Throughput::Elements(POINTS));
    group.bench_function("read_binary_100k_points", |b| {
        b.iter(|| read_binary(black_box(&files)).unwrap())
    });
    group.finish();

    let points = cloud(&mut rng);
    let ids: Vec<String> = (0..CLOUD).map(|i| format!("p{i}")).collect();
    let mut group = c.benchmark_group("export");
    group.sample_size(10);
    group.throughput(Throughput::Elements(CLOUD as u64));
    group.bench_function("ply_binary_1m", |b| {
        b.iter(|| write_ply(black_box(&points), 0, false))
    });
    group.bench_function("ply_ascii_1m", |b| {
        b.iter(|| write_ply(black_box(&points), 0, true))
    });
    group.bench_function("csv_1m", |b| {
        b.iter(|| {
            write_csv(points.iter().zip(&ids).map(|(p, id)| CsvRow {
                id: Some(id),
                method: "l2",
                position: Some([p.x, p.y, p.z]),
                status: "ok",
                parallax_deg: Some(p.error * 10.0),
                mean_reprojection_error_px: Some(p.error),
            }))
        })
    });
    group.finish();
}

criterion_group!(benches, bench_io);
criterion_main!(benches);
